"""Every ``from panodic... import name`` in the package, the benchmarks and the tests resolves,
also the ones inside functions (imported lazily, so an import error there shows only when that
path runs: after a module moved, ``panodic demo conical`` failed this way while the suite was
green)."""

import ast
import importlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _panodic_imports():
    for folder in ("src/panodic", "benchmarks", "tests"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if (isinstance(node, ast.ImportFrom) and node.level == 0 and node.module
                        and node.module.split(".")[0] == "panodic"):
                    names = [a.name for a in node.names if a.name != "*"]
                    yield f"{path.relative_to(ROOT)}:{node.lineno}", node.module, names


def _resolves(module: str, name: str) -> bool:
    mod = importlib.import_module(module)
    if hasattr(mod, name):
        return True
    try:  # a submodule: from panodic.io import results
        importlib.import_module(f"{module}.{name}")
    except ModuleNotFoundError:
        return False
    return True


def test_every_panodic_import_resolves():
    missing = []
    for where, module, names in _panodic_imports():
        try:
            missing += [f"{where}: {module}.{n}" for n in names if not _resolves(module, n)]
        except ModuleNotFoundError as exc:
            missing.append(f"{where}: {module} ({exc})")
    assert not missing, "imports that do not resolve:\n" + "\n".join(missing)


@pytest.mark.parametrize("bad", ["from panodic.synth.scenes import no_such_name",
                                 "from panodic.no_such_module import x"])
def test_the_check_sees_a_stale_import(bad):
    # the scanner itself: a stale name or module is reported, not passed over
    node = ast.parse(bad).body[0]
    with pytest.raises((AssertionError, ModuleNotFoundError)):
        assert all(_resolves(node.module, a.name) for a in node.names)
