"""Changed and corrupt inputs between runs: a changed image re-measures exactly its state and
its old result is shown nowhere; a corrupt file of each input type (image, calibration JSON,
configuration, ROI mask, stored state, results file) ends with one line naming it (exit 2) or
is measured again, and never leaves a wrong result looking right."""

import json
import shutil

import numpy as np
import pytest
import tifffile
from _faults import (
    FIGURES,
    assert_same_results,
    assert_same_states,
    state_arrays,
    work_copy,
)

from panodic.cli.main import main


@pytest.fixture
def finished(fault_data, baseline, tmp_path):
    """A copy of the inputs whose output folder holds the baseline's finished run."""
    cfg = work_copy(fault_data, tmp_path)
    shutil.copytree(baseline["out"], tmp_path / "out")
    return cfg


def _run(cfg, capsys):
    rc = main(["run", str(cfg), "--quiet", "--json"])
    cap = capsys.readouterr()
    return rc, (json.loads(cap.out) if rc == 0 else None), cap.err.strip().splitlines()


def _stamps(out):
    return {p.name: p.read_bytes() for p in (out / "states").glob("*.npz")}


def test_changed_images_remeasure_exactly_their_state(finished, baseline, capsys):
    out = finished.parent / "out"
    images = finished.parent / "images"
    before = _stamps(out)
    saved = {c: (images / "inflate" / f"{c}.tif").read_bytes() for c in
             ("cam1", "cam2", "cam3", "cam4")}
    for cam in saved:  # the reference images copied over the inflated state's, dates kept
        shutil.copy2(images / "ref" / f"{cam}.tif", images / "inflate" / f"{cam}.tif")
    rc, summary, _ = _run(finished, capsys)
    assert rc == 0 and summary["reused"] == ["ref"] and summary["measured"] == ["inflate"]
    assert _stamps(out)["ref.npz"] == before["ref.npz"]
    # the old inflation (E1 about 0.13) is nowhere: the same images give no strain
    assert abs(summary["E1_mean"]["inflate"]) < 1e-3 < baseline["summary"]["E1_mean"]["inflate"]
    e1 = np.genfromtxt(out / "csv" / "inflate.csv", delimiter=",", names=True)["E1"]
    assert np.nanmax(np.abs(e1)) < 0.02
    FIGURES["files checked"] += 1
    for cam, data in saved.items():  # the images back: the first results again, bit for bit
        (images / "inflate" / f"{cam}.tif").write_bytes(data)
    assert main(["run", str(finished)]) == 0
    cap = capsys.readouterr()
    assert "2 states (1 measured, 1 reused)" in cap.out
    assert "measured: inflate (its images changed)" in cap.out
    assert "reused (same images, options, calibration and code): ref" in cap.out
    assert "measuring 1 state(s): inflate (its images changed)" in cap.err
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")


def test_corrupt_image_is_named_before_any_work(finished, capsys):
    out = finished.parent / "out"
    before = _stamps(out)
    bad = finished.parent / "images" / "inflate" / "cam2.tif"
    bad.write_bytes(bad.read_bytes()[:300])  # truncated
    rc, _, err = _run(finished, capsys)
    assert rc == 2 and len(err) == 1 and "cam2.tif" in err[0]
    assert _stamps(out) == before  # nothing measured, nothing lost


def test_corrupt_configuration_is_named(finished, capsys):
    finished.write_bytes(b"\x00\xff[rig\ntype = ")
    rc, _, err = _run(finished, capsys)
    assert rc == 2 and len(err) == 1 and str(finished.name) in err[0]


def test_corrupt_calibration_file_is_named(finished, capsys):
    cal = finished.parent / "given_cal.json"
    cal.write_text('{"format": "panodic-rig-calibration", "cameras": {"cam1": {"K": "x"')
    finished.write_text(finished.read_text().replace('file = ""', 'file = "given_cal.json"', 1))
    rc, _, err = _run(finished, capsys)
    assert rc == 2 and len(err) == 1 and "given_cal.json" in err[0]


def test_corrupt_cached_calibration_is_made_again(finished, baseline, capsys):
    out = finished.parent / "out"
    (out / "calibration.json").write_text('{"format": "panodic-rig-cal')  # cut short
    rc, summary, _ = _run(finished, capsys)
    assert rc == 0 and summary["calibration_source"] == "new"
    assert summary["measured"] == []  # the same calibration comes out: the states stand
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")


def test_corrupt_mask_is_named(finished, capsys):
    masks = finished.parent / "masks"
    masks.mkdir()
    for cam in ("cam1", "cam2", "cam3", "cam4"):
        (masks / f"{cam}.png").write_bytes(b"\x89PNG\r\n\x1a\n broken")
    text = finished.read_text().replace('mask_pattern = ""', 'mask_pattern = "masks/{camera}.png"')
    assert "masks/{camera}.png" in text
    finished.write_text(text)
    rc, _, err = _run(finished, capsys)
    assert rc == 2 and len(err) == 1 and "roi.mask_pattern" in err[0] and "cam1.png" in err[0]


def test_corrupt_stored_state_is_measured_again(finished, baseline, capsys):
    out = finished.parent / "out"
    f = out / "states" / "inflate.npz"
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0x01  # one flipped bit inside an array
    f.write_bytes(bytes(data))
    rc, summary, _ = _run(finished, capsys)
    assert rc == 0 and summary["reused"] == ["ref"]
    assert summary["why_measured"] == {"inflate": "its stored file is damaged"}
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")


def test_corrupt_results_file_is_refused_and_rewritten(finished, baseline, capsys):
    from panodic.errors import InputError
    from panodic.io.results import load_results

    out = finished.parent / "out"
    path = out / "results.h5"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(InputError, match="results.h5"):
        load_results(path)
    FIGURES["files checked"] += 1
    rc, summary, _ = _run(finished, capsys)
    assert rc == 0 and summary["measured"] == []
    assert_same_results(path, baseline["out"] / "results.h5")
    assert np.isfinite(state_arrays(out, "ref")["points"]).any()


def test_the_reference_images_changed_remeasure_every_state(finished, capsys):
    img = finished.parent / "images" / "ref" / "cam1.tif"
    tifffile.imwrite(img, tifffile.imread(img), description="re-exported")  # same pixels
    rc, summary, _ = _run(finished, capsys)
    assert rc == 0 and sorted(summary["measured"]) == ["inflate", "ref"]
    assert set(summary["why_measured"].values()) == {"the reference images changed"}


def test_images_changed_while_a_state_is_measured_are_not_stored_under_the_old_key(
        fault_data, baseline, tmp_path, monkeypatch, capsys):
    # the key was made from the images as they were when the run started, the state from the
    # images as they were when it was measured: the reference's images copied over the inflated
    # state's just before it was measured stored "no strain" under the key of the inflated
    # images, and once they were back the next run reused it (E1 0 shown for 0.13)
    from panodic.pipelines.run_conical import ConicalRunner

    cfg = work_copy(fault_data, tmp_path, calibration_from=baseline["out"])
    out, images = tmp_path / "out", tmp_path / "images"
    cams = ("cam1", "cam2", "cam3", "cam4")
    saved = {c: (images / "inflate" / f"{c}.tif").read_bytes() for c in cams}
    measure = ConicalRunner.measure

    def replaced_then_measured(self, state):
        if state == "inflate":
            for cam in cams:
                shutil.copy2(images / "ref" / f"{cam}.tif", images / "inflate" / f"{cam}.tif")
        return measure(self, state)

    monkeypatch.setattr(ConicalRunner, "measure", replaced_then_measured)
    rc, _, err = _run(cfg, capsys)
    assert rc == 2 and len(err) == 1, err
    assert "images/inflate/cam1.tif" in err[0] and "changed while state 'inflate'" in err[0]
    assert not (out / "states" / "inflate.npz").exists() and not (out / "results.h5").exists()
    assert_same_states(out, baseline["out"], ["ref"])  # the finished state is kept
    monkeypatch.setattr(ConicalRunner, "measure", measure)
    for cam, data in saved.items():  # the inflated images back
        (images / "inflate" / f"{cam}.tif").write_bytes(data)
    rc, summary, _ = _run(cfg, capsys)
    assert rc == 0 and summary["reused"] == ["ref"] and summary["measured"] == ["inflate"]
    assert_same_states(out, baseline["out"], ["ref", "inflate"])
    assert_same_results(out / "results.h5", baseline["out"] / "results.h5")


def test_an_image_only_touched_while_measured_is_refused_too(fault_data, baseline, tmp_path,
                                                              monkeypatch, capsys):
    # the same bytes, but written while the state was measured: what was read cannot be known
    # (it may have been changed and changed back), so the state is not stored
    from panodic.pipelines.run_conical import ConicalRunner

    cfg = work_copy(fault_data, tmp_path, calibration_from=baseline["out"])
    shutil.copytree(baseline["out"] / "states", tmp_path / "out" / "states")
    (tmp_path / "out" / "states" / "inflate.npz").unlink()
    img = tmp_path / "images" / "ref" / "cam4.tif"
    measure = ConicalRunner.measure

    def rewritten_then_measured(self, state):
        img.write_bytes(img.read_bytes())  # rewritten in place, same content
        return measure(self, state)

    monkeypatch.setattr(ConicalRunner, "measure", rewritten_then_measured)
    rc, _, err = _run(cfg, capsys)
    assert rc == 2 and len(err) == 1 and f"{img} changed while state 'inflate'" in err[0]
    assert not (tmp_path / "out" / "states" / "inflate.npz").exists()
