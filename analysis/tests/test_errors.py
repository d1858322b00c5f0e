"""Clear errors for missing, incomplete, truncated and foreign files, made from a real run
file of the engine: each error names the path and says what is wrong.

The structural checks are tested on edited files opened with ``verify=False``: the completion
record would refuse any edit first (test_integrity.py), and these checks are what stands
behind it, and alone for files opened without a record."""

import json
import shutil

import h5py
import numpy as np
import pytest

import ilgm_analysis as ia
from conftest import reseal_record, run_name
from ilgm_analysis import (CorruptRunError, CorruptRunWarning, ResultsError, RunFile,
                           open_results)


@pytest.fixture
def run_file(se1a, tmp_path):
    """A copy of a real run file and its completion record, in a runs/ folder of their own."""
    src = se1a.dir / se1a.runs["file"].iloc[0]
    d = tmp_path / "runs"
    d.mkdir()
    dst = d / src.name
    shutil.copy(src, dst)
    shutil.copy(src.with_name(src.stem + ".done.json"), d)
    return dst


def test_real_run_file_opens(run_file):
    rf = RunFile(run_file)
    assert rf.verify and rf.key == run_file.stem and rf.n_blocks == 4
    assert RunFile(run_file, verify=False).n_blocks == 4


def test_missing_file(tmp_path):
    p = tmp_path / "runs" / "0123456789abcdef.h5"
    with pytest.raises(ResultsError, match="no such file") as e:
        RunFile(p)
    assert e.value.path == str(p) and str(p) in str(e.value)


def test_truncated_file(run_file):
    data = run_file.read_bytes()
    run_file.write_bytes(data[: len(data) // 2])
    with pytest.raises(ResultsError, match="cannot be opened as HDF5|corrupt") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)
    with pytest.raises(CorruptRunError, match=r"damaged: its bytes \(%d," % (len(data) // 2)):
        RunFile(run_file)  # by default the record refuses it before h5py reads a byte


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
        RunFile(run_file, verify=False)


def test_foreign_files(tmp_path):
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as f:
        f["x"] = np.arange(3)
    # no record beside it: refused unless opened unverified
    with pytest.raises(CorruptRunError, match=r"no completion record \(other.done.json\).*"
                                              r"RunFile\(path, verify=False\)"):
        RunFile(other)
    with pytest.raises(ResultsError, match="foreign file: no root attribute 'format'"):
        RunFile(other, verify=False)
    with h5py.File(other, "a") as f:
        f.attrs["format"] = "netcdf-ish"
    with pytest.raises(ResultsError, match="foreign file: format = 'netcdf-ish', expected 'ilgm-run'"):
        RunFile(other, verify=False)
    with pytest.raises(ResultsError, match="expected 'ilgm-index'"):
        open_results(other)  # taken as an index
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5 at all\n")
    with pytest.raises(ResultsError, match="cannot be opened as HDF5"):
        RunFile(text, verify=False)


def test_unknown_format_version(run_file):
    with h5py.File(run_file, "r+") as f:
        f.attrs["format_version"] = np.int64(99)
    with pytest.raises(ResultsError, match="format_version 99"):
        RunFile(run_file, verify=False)


def test_renamed_file_is_another_run(run_file):
    moved = run_file.with_name("ffffffffffffffff.h5")
    run_file.rename(moved)
    with pytest.raises(ResultsError, match="holds run '.*', expected run 'ffffffffffffffff'"):
        RunFile(moved, verify=False)


def rewrite_table(f, name, data=None, metrics=None, dtype=None):
    """Replaces the 2-D table ``/name`` by a dataset with the given values (default: the same),
    ``metrics`` attribute (default: the same) and dtype, keeping its other attributes."""
    d = f[name]
    attrs = dict(d.attrs)
    values = d[...] if data is None else data
    del f[name]
    new = f.create_dataset(name, data=np.asarray(values, dtype=dtype or np.float64))
    for k, v in attrs.items():
        new.attrs[k] = v
    if metrics is not None:
        new.attrs.create("metrics", np.array(metrics, dtype=object), dtype=h5py.string_dtype())


def to_version_2_layout(f):
    """Rewrites the 2-D tables as format_version 2 had them: a group of one dataset per
    column (``/postures/joints`` [sample, 18], integer columns typed)."""
    for name in ("curve", "test", "postures"):
        d = f[name]
        metrics = list(d.attrs["metrics"])
        values = d[...]
        del f[name]
        g = f.create_group(name)
        joints = []
        for j, c in enumerate(metrics):
            if c in ia.JOINT_NAMES:
                joints.append(values[:, j])
            elif c == "success_rate" or c.startswith(("mean_", "object_")) or c == "E":
                g[c] = values[:, j]
            else:
                g[c] = values[:, j].astype(np.int64)
        if joints:
            g["joints"] = np.stack(joints, axis=1)
    f.attrs["format_version"] = np.int64(2)


def test_version_2_file_is_refused(run_file):
    """A run file of format_version 2 (one dataset per column) is refused by its version,
    with what to do; the engine's `ilgm run` reruns such files."""
    with h5py.File(run_file, "r+") as f:
        to_version_2_layout(f)
    with pytest.raises(ResultsError, match=r"format_version 2 is not one this package knows "
                                           r"\(6\).*rerun with this ilgm") as e:
        RunFile(run_file, verify=False)
    assert e.value.path == str(run_file) and str(run_file) in str(e.value)


def test_version_2_layout_under_the_current_version(run_file):
    """Per-column groups in a file that claims the current format_version: named as the wrong
    layout."""
    with h5py.File(run_file, "r+") as f:
        to_version_2_layout(f)
        f.attrs["format_version"] = np.int64(6)
    with pytest.raises(ResultsError, match=r"/curve is a group, expected one 2-D float64 "
                                           r"dataset \[row, metric\]") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)


def test_missing_dataset(run_file):
    with h5py.File(run_file, "r+") as f:
        del f["curve"]
    with pytest.raises(ResultsError, match="corrupt run file: dataset /curve is missing") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)
    with h5py.File(run_file, "r+") as f:
        f.create_group("curve")
    with pytest.raises(ResultsError, match="/curve is a group") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)


def test_version_3_file_is_refused(run_file):
    """Format 3 had no test mode per condition: refused by its version."""
    with h5py.File(run_file, "r+") as f:
        del f["conditions"], f["test_conditions"]
        f.attrs["format_version"] = np.int64(3)
    with pytest.raises(ResultsError, match=r"format_version 3 is not one this package knows"):
        RunFile(run_file, verify=False)


def test_condition_tables_are_checked(run_file):
    """/conditions and /test_conditions must be there, with one row per /test row and one
    column per condition."""
    rf = RunFile(run_file, verify=False)
    assert rf.n_conditions >= 1
    with h5py.File(run_file, "r+") as f:
        del f["test_conditions"]
    with pytest.raises(ResultsError, match="dataset /test_conditions is missing") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)
    with h5py.File(run_file, "r+") as f:
        f.create_dataset("test_conditions", data=np.zeros((1, rf.n_conditions,
                                                           len(ia.runfile.CONDITION_TEST_COLUMNS))))
        f["test_conditions"].attrs["metrics"] = ia.runfile.CONDITION_TEST_COLUMNS
    with pytest.raises(ResultsError, match=r"/test_conditions has shape \(1, "):
        RunFile(run_file, verify=False)
    with h5py.File(run_file, "r+") as f:
        del f["conditions"]
    with pytest.raises(ResultsError, match="dataset /conditions is missing"):
        RunFile(run_file, verify=False)


def test_missing_test_table_and_optional_postures(run_file):
    with h5py.File(run_file, "r+") as f:
        del f["postures"]
    rf = RunFile(run_file, verify=False)  # /postures is optional: no postures
    assert rf.n_postures == 0 and rf.postures().empty
    assert list(rf.postures().columns) == ia.runfile.POSTURE_COLUMNS
    with h5py.File(run_file, "r+") as f:
        del f["test"]
    with pytest.raises(ResultsError, match="dataset /test is missing") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)


def test_wrong_metrics_attribute(run_file):
    """A table whose column names are not the expected ones: the message names the file, the
    dataset and the difference."""
    with h5py.File(run_file, "r+") as f:
        names = list(f["curve"].attrs["metrics"])
        renamed = ["succes_rate" if n == "success_rate" else n for n in names]
        rewrite_table(f, "curve", metrics=renamed)
    with pytest.raises(ResultsError, match=r"/curve attribute 'metrics' is not the expected 14 "
                                           r"columns: missing success_rate; unexpected "
                                           r"succes_rate") as e:
        RunFile(run_file, verify=False)
    assert e.value.path == str(run_file) and str(run_file) in str(e.value)
    # the same names in another order
    with h5py.File(run_file, "r+") as f:
        swapped = list(names)
        swapped[2], swapped[3] = swapped[3], swapped[2]
        rewrite_table(f, "curve", metrics=swapped)
    with pytest.raises(ResultsError, match=r"/curve attribute 'metrics' .*column 2 is "
                                           r"successes, expected attempts"):
        RunFile(run_file, verify=False)
    # one column fewer (named and stored)
    with h5py.File(run_file, "r+") as f:
        values = f["curve"][...]
        rewrite_table(f, "curve", data=values[:, :-1], metrics=names[:-1])
    with pytest.raises(ResultsError, match=r"/curve attribute 'metrics' .*missing grasp_other"):
        RunFile(run_file, verify=False)
    # no metrics attribute at all (postures)
    with h5py.File(run_file, "r+") as f:
        rewrite_table(f, "curve", data=values, metrics=names)
        del f["postures"].attrs["metrics"]
    with pytest.raises(ResultsError, match=r"/postures has no attribute 'metrics'"):
        RunFile(run_file, verify=False)


def test_wrong_width_and_type(run_file):
    with h5py.File(run_file, "r+") as f:
        values = f["test"][...]
        rewrite_table(f, "test", data=np.hstack([values, values[:, :1]]))
    with pytest.raises(ResultsError, match=r"corrupt run file: /test has 13 columns, its "
                                           r"'metrics' name 12") as e:
        RunFile(run_file, verify=False)
    assert str(run_file) in str(e.value)
    with h5py.File(run_file, "r+") as f:
        rewrite_table(f, "test", data=values, dtype=np.int64)
    with pytest.raises(ResultsError, match=r"/test is 2-D int64, expected a 2-D float64 "
                                           r"dataset \[row, metric\]"):
        RunFile(run_file, verify=False)
    with h5py.File(run_file, "r+") as f:
        rewrite_table(f, "test", data=values[:, 0])
    with pytest.raises(ResultsError, match=r"/test is 1-D float64, expected a 2-D"):
        RunFile(run_file, verify=False)


def test_non_integral_value_in_an_integer_column(run_file):
    """Integer columns are stored as exact float64 values: anything else is named when the
    table is read (file, dataset, column, row, value)."""
    with h5py.File(run_file, "r+") as f:
        col = list(f["curve"].attrs["metrics"]).index("successes")
        f["curve"][1, col] = 2.5
    rf = RunFile(run_file, verify=False)  # the structure is fine
    with pytest.raises(ResultsError, match=r"corrupt run file: /curve column successes holds "
                                           r"2.5 in row 1, not a finite int64") as e:
        rf.curve()
    assert e.value.path == str(run_file) and str(run_file) in str(e.value)
    with h5py.File(run_file, "r+") as f:
        f["curve"][1, col] = 2.0
        t = list(f["test"].attrs["metrics"]).index("trials")
        f["test"][0, t] = np.nan
    assert rf.curve()["successes"].iloc[1] == 2
    with pytest.raises(ResultsError, match=r"/test column trials holds nan in row 0"):
        rf.test()
    with h5py.File(run_file, "r+") as f:
        f["test"][0, t] = np.inf
    with pytest.raises(ResultsError, match=r"/test column trials holds inf in row 0"):
        rf.test()
    with h5py.File(run_file, "r+") as f:
        f["test"][0, t] = 2.0 ** 63  # beyond int64
    with pytest.raises(ResultsError, match=r"/test column trials holds 9.22.*e\+18 in row 0"):
        rf.test()


def test_bad_posture_codes(run_file):
    rf = RunFile(run_file, verify=False)
    assert rf.n_postures > 0, "the test sweep stored no posture"
    with h5py.File(run_file, "r+") as f:
        g = list(f["postures"].attrs["metrics"]).index("grasp_type")
        f["postures"][0, g] = 7
    with pytest.raises(ResultsError, match=r"/postures column grasp_type holds code 7 in row "
                                           r"0") as e:
        rf.postures()
    assert str(run_file) in str(e.value)
    with h5py.File(run_file, "r+") as f:
        f["postures"][0, g] = 0
        c = list(f["postures"].attrs["metrics"]).index("condition")
        f["postures"][0, c] = 0.5
    with pytest.raises(ResultsError, match=r"/postures column condition holds 0.5 in row 0, "
                                           r"not a finite int32"):
        rf.postures()


def test_damaged_table_in_a_directory_without_index(se1a, tmp_path):
    """Without index.h5 a run whose table has the wrong columns is listed as corrupt, with
    the reason naming the dataset."""
    copy = tmp_path / "res"
    shutil.copytree(se1a.dir, copy)
    (copy / "index.h5").unlink()
    key = se1a.runs["key"].iloc[0]
    with h5py.File(run_name(copy, key), "r+") as f:
        names = list(f["test"].attrs["metrics"])
        rewrite_table(f, "test", metrics=names[::-1])
    reseal_record(run_name(copy, key))  # as if published so: the structure is at fault
    res = open_results(copy)
    row = res.runs[res.runs["key"] == key].iloc[0]
    assert row["status"] == "corrupt"
    assert "/test attribute 'metrics'" in row["reason"]
    assert key not in set(res.test_curves()["key"])
    assert len(set(res.test_curves()["key"])) == len(se1a.runs) - 1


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
    with h5py.File(run_name(copy, keys[0]), "r+") as f:
        f.attrs["complete"] = np.int8(0)
    reseal_record(run_name(copy, keys[0]))
    run_name(copy, keys[1]).rename(run_name(copy, keys[1], ".h5.tmp"))
    run_name(copy, keys[2]).unlink()
    run_name(copy, keys[3]).write_bytes(b"garbage")
    run_name(copy, keys[4]).unlink()
    run_name(copy, keys[4], ".failed.json").write_text(json.dumps(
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
    """The index lists a run as complete but its file was truncated since: a warning names it,
    it is left out, and asking for it names the file."""
    copy = tmp_path / "res"
    shutil.copytree(se1a.dir, copy)
    key = se1a.runs["key"].iloc[0]
    data = run_name(copy, key).read_bytes()
    run_name(copy, key).write_bytes(data[:1000])
    with pytest.warns(CorruptRunWarning, match=f"run {key}: .*damaged: its bytes \\(1000,"):
        res = open_results(copy)
    assert set(res.curves()["key"]) == set(se1a.runs["key"]) - {key}
    with pytest.raises(ResultsError, match=key):
        res.run(key)
