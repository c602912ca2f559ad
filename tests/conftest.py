"""Shared fixtures: the location of the real test data in ../shared/data."""

import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHARED_DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data():
    """Path of ../shared/data; tests that need a set skip with a clear reason when it is absent."""

    def get(*parts) -> pathlib.Path:
        path = SHARED_DATA.joinpath(*parts)
        if not path.exists():
            pytest.skip(f"real data set not present: {path} (see ../shared/data/MANIFEST.md)")
        return path

    return get
