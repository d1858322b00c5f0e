"""Clear errors for missing, incomplete, truncated and foreign files, made from a real run
file of the engine: each error names the path and says what is wrong."""

import json
import shutil

import h5py
import numpy as np
import pytest

import ilgm_analysis as ia
from ilgm_analysis import ResultsError, RunFile, open_results


@pytest.fixture
def run_file(se1a, tmp_path):
    """A copy of a real run file, in a runs/ folder of its own."""
    src = se1a.dir / se1a.runs["file"].iloc[0]
    d = tmp_path / "runs"
    d.mkdir()
    dst = d / src.name
    shutil.copy(src, dst)
    return dst


def test_real_run_file_opens(run_file):
    rf = RunFile(run_file)
    assert rf.key == run_file.stem and rf.n_blocks == 4


def test_missing_file(tmp_path):
    p = tmp_path / "runs" / "0123456789abcdef.h5"
    with pytest.raises(ResultsError, match="no such file") as e:
        RunFile(p)
    assert e.value.path == str(p) and str(p) in str(e.value)


def test_truncated_file(run_file):
    data = run_file.read_bytes()
    run_file.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsError, match="cannot be opened as HDF5|corrupt") as e:
        RunFile(run_file)
    assert str(run_file) in str(e.value)


def test_temporary_file(run_file):
    tmp = run_file.with_name(run_file.name + ".tmp")
    run_file.rename(tmp)
    with pytest.raises(ResultsError, match="temporary run file") as e:
        RunFile(tmp)
    assert str(tmp) in str(e.value)


def test_completion_marker_unset(run_file):
    with h5py.File(run_file, "r+") as f:
        f.attrs["complete"] = np.int8(0)
    with pytest.raises(ResultsError, match=r"incomplete run file: complete = 0"):
        RunFile(run_file)


def test_foreign_files(tmp_path):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(ResultsError, match="foreign file: no root attribute 'format'"):
        RunFile(other)
    with h5py.File(other, "a") as f:
        f.attrs["format"] = "netcdf-ish"
    with pytest.raises(ResultsError, match="foreign file: format = 'netcdf-ish', expected 'ilgm-run'"):
        RunFile(other)
    with pytest.raises(ResultsError, match="expected 'ilgm-index'"):
        open_results(other)  # taken as an index
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5 at all\n")
    with pytest.raises(ResultsError, match="cannot be opened as HDF5"):
        RunFile(text)


def test_unknown_format_version(run_file):
    with h5py.File(run_file, "r+") as f:
        f.attrs["format_version"] = np.int64(99)
    with pytest.raises(ResultsError, match="format_version 99"):
        RunFile(run_file)


def test_renamed_file_is_another_run(run_file):
    moved = run_file.with_name("ffffffffffffffff.h5")
    run_file.rename(moved)
    with pytest.raises(ResultsError, match="holds run '.*', expected run 'ffffffffffffffff'"):
        RunFile(moved)


def test_missing_dataset(run_file):
    with h5py.File(run_file, "r+") as f:
        del f["curve/success_rate"]
    with pytest.raises(ResultsError, match="/curve/success_rate is missing"):
        RunFile(run_file)


def test_results_directory_errors(tmp_path, se1a):
    with pytest.raises(ResultsError, match="no such file or directory"):
        open_results(tmp_path / "nothing")
    with pytest.raises(ResultsError, match="not an ilgm results directory"):
        open_results(tmp_path)
    with pytest.raises(ResultsError, match="is a run file"):
        open_results(se1a.dir / se1a.runs["file"].iloc[0])
    bad = tmp_path / "badmanifest"
    bad.mkdir()
    (bad / "manifest.json").write_text(json.dumps({"format": "something-else"}))
    with pytest.raises(ResultsError, match="foreign file"):
        open_results(bad)


def test_damaged_runs_in_a_directory_without_index(se1a, tmp_path):
    """Without index.h5 the run table reports each damaged run with its reason, and asking
    for such a run raises a clear error; the other runs still load."""
    copy = tmp_path / "res"
    shutil.copytree(se1a.dir, copy)
    (copy / "index.h5").unlink()
    keys = list(se1a.runs["key"])
    with h5py.File(copy / "runs" / f"{keys[0]}.h5", "r+") as f:
        f.attrs["complete"] = np.int8(0)
    (copy / "runs" / f"{keys[1]}.h5").rename(copy / "runs" / f"{keys[1]}.h5.tmp")
    (copy / "runs" / f"{keys[2]}.h5").unlink()
    (copy / "runs" / f"{keys[3]}.h5").write_bytes(b"garbage")
    (copy / "runs" / f"{keys[4]}.h5").unlink()
    (copy / "runs" / f"{keys[4]}.failed.json").write_text(json.dumps(
        {"key": keys[4], "replicate": 1, "seed": 1, "reason": "RunError: boom", "time": "x"}))
    res = open_results(copy)
    status = dict(zip(res.runs["key"], res.runs["status"]))
    assert [status[k] for k in keys] == ["incomplete", "incomplete", "missing", "corrupt",
                                         "failed", "complete"]
    reason = dict(zip(res.runs["key"], res.runs["reason"]))
    assert "complete = 0" in reason[keys[0]] and "boom" in reason[keys[4]]
    with pytest.raises(ResultsError, match="run is failed: RunError: boom"):
        res.run(keys[4])
    assert set(res.curves()["key"]) == {keys[5]}


def test_file_damaged_after_indexing(se1a, tmp_path):
    """The index lists a run as complete but its file went bad: reading names that file."""
    copy = tmp_path / "res"
    shutil.copytree(se1a.dir, copy)
    key = se1a.runs["key"].iloc[0]
    data = (copy / "runs" / f"{key}.h5").read_bytes()
    (copy / "runs" / f"{key}.h5").write_bytes(data[:1000])
    res = open_results(copy)
    with pytest.raises(ResultsError, match=key):
        res.curves()
