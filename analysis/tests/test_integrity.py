"""Completion records: a run file is read only if its bytes are the ones the engine published.

Made from copies of a real sweep (SE1a, 6 runs): one run is damaged (a flipped byte, a value
edited with h5py, its record removed, a symbolic link at its name) and must be left out of
every table, named, while the others load exactly as from the intact folder. The reasons are
checked against the engine's own (`ilgm index` on the same folder)."""

import json
import os
import re
import shutil
import subprocess
import sys
import warnings

import h5py
import numpy as np
import pandas as pd
import pytest

import ilgm_analysis as ia
from conftest import PUBLISHED, REPO, ilgm_binary, run_name, to_flat_layout
from ilgm_analysis import CorruptRunError, CorruptRunWarning, ResultsError, RunFile
from ilgm_analysis import integrity, stats
from ilgm_analysis.report import make_report, summary_table

#: Every per-run table of a Results object, by name.
TABLES = {
    "curves": lambda r: r.curves(),
    "test_curves": lambda r: r.test_curves(),
    "final_test": lambda r: r.final_test(),
    "attempts": lambda r: r.attempts(),
    "postures": lambda r: r.postures(),
    "test_conditions": lambda r: r.test_conditions(),
}


@pytest.fixture
def folder(se1a_dir, tmp_path):
    """A copy of the SE1a results folder (index.h5, manifest, run files and their records)."""
    copy = tmp_path / "res"
    shutil.copytree(se1a_dir, copy, symlinks=True)
    return copy


@pytest.fixture(scope="module")
def intact(se1a_dir):
    """Every table of the intact SE1a folder."""
    res = ia.open_results(se1a_dir)
    return {name: get(res) for name, get in TABLES.items()}


def keys_of(folder):
    """The run keys in manifest order."""
    return [r["key"] for r in json.loads((folder / "manifest.json").read_text())["runs"]]


def flip_middle_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x5A
    path.write_bytes(bytes(data))


def open_quietly(path):
    """open_results, failing on any CorruptRunWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", CorruptRunWarning)
        return ia.open_results(path)


def open_warned(path, key, reason):
    """open_results, which must warn naming ``key`` with ``reason`` (a regex)."""
    with pytest.warns(CorruptRunWarning, match=rf"run {key}: .*{reason}"):
        return ia.open_results(path)


def without(table, key):
    return table[table["key"] != key].reset_index(drop=True)


def assert_left_out(res, key, reason, intact):
    """Run ``key`` is corrupt with ``reason``, in no table, and every table is the intact
    folder's without it; asking for the run names it."""
    row = res.runs.set_index("key").loc[key]
    assert row["status"] == "corrupt" and row["file"] == "" and np.isnan(row["wall_time_s"])
    assert re.search(reason, row["reason"]), row["reason"]
    assert (res.runs["status"] == "complete").sum() == 5
    assert res.status_counts()["corrupt"] == 1
    assert sorted(res.configs["complete"]) == [2, 3]
    for name, get in TABLES.items():
        got = get(res)
        assert key not in set(got["key"]), name
        pd.testing.assert_frame_equal(got.reset_index(drop=True), without(intact[name], key),
                                      obj=name)
    with pytest.raises(ResultsError, match=f"{key}.*corrupt"):
        res.run(key)


def engine_index(folder):
    """Runs `ilgm index` on ``folder``; returns its run table: key -> (status, reason)."""
    proc = subprocess.run([str(ilgm_binary()), "index", str(folder)], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    with h5py.File(folder / "index.h5", "r") as f:
        t = f["run_table"]
        names = {int(v): k for k, v in h5py.check_enum_dtype(t["status"].dtype).items()}
        return {k: (names[int(s)], r) for k, s, r in
                zip(t["key"].asstr()[...], t["status"][...], t["reason"].asstr()[...])}


@pytest.mark.parametrize("with_index", [True, False], ids=["index", "manifest"])
def test_a_folder_of_the_flat_layout_reads_alike(folder, intact, with_index):
    """A results folder as older versions of the engine wrote it, every run's files in runs/
    itself: read as the engine reads it (its index rebuilt by `ilgm index`, or without an
    index), every table as from the folder of subfolders."""
    to_flat_layout(folder)
    keys = keys_of(folder)
    assert not list(folder.glob(PUBLISHED)) and (folder / "runs" / f"{keys[0]}.h5").is_file()
    (folder / "index.h5").unlink()
    if with_index:
        assert {s for s, _ in engine_index(folder).values()} == {"complete"}
    res = open_quietly(folder)
    assert res.from_index == with_index
    assert list(res.runs["file"]) == [f"runs/{k}.h5" for k in keys]
    for name, get in TABLES.items():
        pd.testing.assert_frame_equal(get(res), intact[name], obj=name)
    assert all(ia.verify_run_file(folder, k) == (True, "") for k in keys)
    flip_middle_byte(folder / "runs" / f"{keys[1]}.h5")
    ok, reason = ia.verify_run_file(folder, keys[1])
    assert not ok and "damaged" in reason, reason


def test_a_link_at_a_run_subfolder_is_never_followed(folder, tmp_path):
    """runs/<ab> replaced by a link to a folder holding its genuine files: its runs are corrupt
    with the engine's reason, never read through the link; the others load."""
    keys = keys_of(folder)
    sub = keys[0][:2]
    behind = {k for k in keys if k.startswith(sub)}
    elsewhere = tmp_path / "elsewhere"
    (folder / "runs" / sub).rename(elsewhere)
    os.symlink(elsewhere, folder / "runs" / sub)
    (folder / "index.h5").unlink()
    reason = f"{folder / 'runs' / sub}: is a symbolic link (never followed)"
    engine = engine_index(folder)
    assert {k for k, (s, _) in engine.items() if s == "corrupt"} == behind
    assert all(engine[k][1] == reason for k in behind)
    for with_index in (True, False):
        if not with_index:
            (folder / "index.h5").unlink()
        runs = open_quietly(folder).runs.set_index("key")
        assert set(runs.index[runs["status"] == "corrupt"]) == behind, with_index
        assert all(runs.loc[k, "reason"] == reason for k in behind)
        assert (runs["status"] == "complete").sum() == len(keys) - len(behind)
        assert ia.verify_run_file(folder, keys[0]) == (False, reason)


@pytest.mark.parametrize("with_index", [True, False], ids=["index", "manifest"])
def test_flipped_byte_is_left_out_and_named(folder, intact, with_index):
    """One byte flipped in the middle of a run file: named in a warning, corrupt with the
    engine's reason, in no table; RunFile on it raises with the path and the reason."""
    key = keys_of(folder)[2]
    path = run_name(folder, key)
    if not with_index:
        (folder / "index.h5").unlink()
    flip_middle_byte(path)
    if with_index:
        res = open_warned(folder, key, r"damaged: its bytes")
    else:
        res = ia.open_results(folder)  # listed as corrupt from the start: nothing to warn of
    assert_left_out(res, key, r"damaged: its bytes \(\d+, SHA-256 [0-9a-f]{12}\.\.\.\) differ "
                              r"from those recorded at publication", intact)
    with pytest.raises(CorruptRunError, match="damaged: its bytes") as e:
        RunFile(path)
    assert e.value.path == str(path)


def test_value_edited_with_h5py_is_never_averaged(folder, intact):
    """A success rate set to 5.0 with h5py (a well-formed file, only its values differ): the
    run is left out, so no table, statistic or summary ever sees the 5.0."""
    keys = keys_of(folder)
    key = keys[0]
    path = run_name(folder, key)
    with h5py.File(path, "r+") as f:
        for table in ("curve", "test"):
            col = [str(m) for m in f[table].attrs["metrics"]].index("success_rate")
            f[table][:, col] = 5.0
    # The edit is there for a reader that does not check the record.
    assert (RunFile(path, verify=False).test()["success_rate"] == 5.0).all()
    res = open_warned(folder, key, "damaged")
    assert_left_out(res, key, "damaged", intact)
    assert res.curves()["success_rate"].max() <= 1 and res.final_test()["success_rate"].max() <= 1
    cfg = res.runs.set_index("key").loc[key, "config"]
    final = res.final_test()
    want = final.loc[final["config"] == cfg, "success_rate"]
    got = stats.final_statistics(res).set_index("config").loc[cfg]
    assert got["n"] == 2 and got["mean"] == pytest.approx(want.mean(), abs=1e-12)
    summary = summary_table(res).set_index("config").loc[cfg]
    assert summary["complete"] == 2
    assert max(stats.curve_statistics(res, curve="test")["mean"]) <= 1


@pytest.mark.parametrize("with_index", [True, False], ids=["index", "manifest"])
def test_removed_record_is_left_out(folder, intact, with_index):
    key = keys_of(folder)[4]
    if not with_index:
        (folder / "index.h5").unlink()
    run_name(folder, key, ".done.json").unlink()
    reason = rf"no completion record \({key}\.done\.json\)"
    res = open_warned(folder, key, reason) if with_index else ia.open_results(folder)
    assert_left_out(res, key, reason, intact)
    with pytest.raises(CorruptRunError, match=reason + r".*verify=False"):
        RunFile(run_name(folder, key))


@pytest.mark.parametrize("with_index", [True, False], ids=["index", "manifest"])
def test_symbolic_link_at_a_run_name_is_left_out(folder, intact, with_index):
    """runs/A.h5 replaced by a link to run B's file (A's record kept): A is corrupt, never
    read through the link; B is read once, as itself."""
    keys = keys_of(folder)
    a, b = keys[1], keys[3]
    if not with_index:
        (folder / "index.h5").unlink()
    run_name(folder, a).unlink()
    link = run_name(folder, a)
    os.symlink(os.path.relpath(run_name(folder, b), link.parent), link)
    reason = r"is a symbolic link \(never followed\)"
    res = open_warned(folder, a, reason) if with_index else ia.open_results(folder)
    assert_left_out(res, a, reason, intact)
    assert res.runs.set_index("key").loc[b, "status"] == "complete"
    with pytest.raises(CorruptRunError, match=reason):
        RunFile(run_name(folder, a))
    # a dangling link at a run's name is corrupt too, not a missing run
    run_name(folder, a).unlink()
    os.symlink("nowhere.h5", run_name(folder, a))
    (folder / "index.h5").unlink(missing_ok=True)
    row = ia.open_results(folder).runs.set_index("key").loc[a]
    assert row["status"] == "corrupt" and re.search(reason, row["reason"]), row["reason"]


def test_intact_folder_loads_as_before(folder, intact):
    """Nothing damaged: no warning, every run complete, every table the same as read without
    the record check, and each file hashed exactly once for all the tables."""
    res = open_quietly(folder)
    assert set(res.runs["status"]) == {"complete"} and list(res.configs["complete"]) == [3, 3]
    for name, get in TABLES.items():
        pd.testing.assert_frame_equal(get(res), intact[name], obj=name)
    # Unverified RunFiles read the same tables: the check leaves intact data alone.
    by_hand = pd.concat([RunFile(folder / f, verify=False).curve().assign(key=k)
                         for k, f in zip(res.runs["key"], res.runs["file"])], ignore_index=True)
    np.testing.assert_array_equal(res.curves()["success_rate"], by_hand["success_rate"])
    for key in res.runs["key"]:
        res.run(key).test()
    assert res._digests.computed == len(res.runs)
    # The command line prints no warning for it.
    env = dict(os.environ, PYTHONPATH=str(REPO / "analysis"))
    proc = subprocess.run([sys.executable, "-m", "ilgm_analysis", "runs", str(folder)],
                          capture_output=True, text=True, env=env)
    assert proc.returncode == 0 and proc.stderr == ""


def test_file_damaged_after_opening_is_left_out(folder, intact):
    """The records are checked again before each table: a file edited after open_results is
    hashed again (its size, times or inode changed) and left out from then on."""
    res = open_quietly(folder)
    key = res.runs["key"].iloc[5]
    pd.testing.assert_frame_equal(res.curves(), intact["curves"])
    flip_middle_byte(run_name(folder, key))
    with pytest.warns(CorruptRunWarning, match=f"run {key}: .*damaged"):
        curves = res.curves()
    pd.testing.assert_frame_equal(curves, without(intact["curves"], key))
    assert_left_out(res, key, "damaged", intact)
    assert res._digests.computed == len(res.runs) + 1


def test_report_names_the_damaged_run(folder, tmp_path):
    """The report and the command line leave the run out and name it."""
    key = keys_of(folder)[0]
    flip_middle_byte(run_name(folder, key))
    with pytest.warns(CorruptRunWarning, match=key):
        html = make_report(folder, tmp_path / "report").read_text()
    table = html.split("Runs that are not complete", 1)[1]
    assert key in table.split("</table>", 1)[0] and "damaged" in table.split("</table>", 1)[0]
    env = dict(os.environ, PYTHONPATH=str(REPO / "analysis"))
    proc = subprocess.run([sys.executable, "-m", "ilgm_analysis", "summary", str(folder)],
                          capture_output=True, text=True, env=env)
    assert proc.returncode == 0
    assert "warning: " in proc.stderr and f"run {key}: " in proc.stderr
    assert "Traceback" not in proc.stderr


def test_runs_read_together_leave_the_damaged_run_out(sweeps, tmp_path):
    """open_many: a damaged run of one member is corrupt in the stacked table too."""
    a, b = tmp_path / "a", tmp_path / "b"
    shutil.copytree(sweeps("se3a"), a)
    shutil.copytree(sweeps("se3b"), b)
    key = ia.open_results(b).runs["key"].iloc[0]
    both = ia.open_many([a, b])
    before = both.test_conditions(final=True)
    flip_middle_byte(run_name(b, key))
    with pytest.warns(CorruptRunWarning, match=key):
        after = both.test_conditions(final=True)
    assert key in set(before["key"]) and key not in set(after["key"])
    pd.testing.assert_frame_equal(after, without(before, key))
    assert both.runs.set_index("key").loc[key, "status"] == "corrupt"
    assert both.configs["complete"].sum() == len(both.runs) - 1


def test_loose_files(folder, tmp_path):
    """A run file outside a results folder: verified when its record lies beside it, refused
    without one unless opened with verify=False."""
    key = keys_of(folder)[0]
    loose = tmp_path / "loose"
    loose.mkdir()
    shutil.copy(run_name(folder, key), loose)
    with pytest.raises(CorruptRunError, match="no completion record"):
        RunFile(loose / f"{key}.h5")
    assert RunFile(loose / f"{key}.h5", verify=False).key == key
    shutil.copy(run_name(folder, key, ".done.json"), loose)
    rf = RunFile(loose / f"{key}.h5")
    assert rf.key == key and len(rf.curve()) == 4
    # checked again at each read, not only when opened
    flip_middle_byte(loose / f"{key}.h5")
    with pytest.raises(CorruptRunError, match="damaged"):
        rf.curve()
    # under another name its record does not vouch for it
    shutil.copy(run_name(folder, key), loose / "copy.h5")
    with pytest.raises(CorruptRunError, match="no completion record"):
        RunFile(loose / "copy.h5")
    with pytest.raises(CorruptRunError, match=f"not named {key}.h5"):
        RunFile(loose / "copy.h5", expected_key=key)


def rewrite_record(path, change):
    r = json.loads(path.read_text())
    change(r)
    path.write_text(json.dumps(r))


#: Damages of one run each (by position in the manifest), as (what, how).
DAMAGES = [
    ("flipped byte", lambda runs, k: flip_middle_byte(at(runs, k, ".h5"))),
    ("truncated", lambda runs, k: at(runs, k, ".h5").write_bytes(
        at(runs, k, ".h5").read_bytes()[:-1])),
    ("no record", lambda runs, k: at(runs, k, ".done.json").unlink()),
    ("record of another run", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(key="0000000000000000"))),
    ("record of another file", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(file="other.h5"))),
    ("older format", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(format_version=3))),
    ("no sha256", lambda runs, k: rewrite_record(at(runs, k, ".done.json"),
                                                 lambda r: r.pop("sha256"))),
    ("short sha256", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(sha256=r["sha256"][:63]))),
    ("upper-case sha256", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(sha256=r["sha256"].upper()))),
    ("other size", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(bytes=r["bytes"] + 1))),
    ("record version 2", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(record_version=2))),
    ("foreign record", lambda runs, k: rewrite_record(
        at(runs, k, ".done.json"), lambda r: r.update(format="other"))),
    ("not JSON", lambda runs, k: at(runs, k, ".done.json").write_text("{not json")),
    ("record is a link", lambda runs, k: (
        at(runs, k, ".done.json").unlink(),
        os.symlink(beside(runs, k, keys_in(runs)[0], ".done.json"), at(runs, k, ".done.json")))),
    ("directory at the name", lambda runs, k: (
        at(runs, k, ".h5").unlink(), at(runs, k, ".h5").mkdir())),
    ("link at the name, no record", lambda runs, k: (
        at(runs, k, ".h5").unlink(), at(runs, k, ".done.json").unlink(),
        os.symlink(beside(runs, k, keys_in(runs)[0], ".h5"), at(runs, k, ".h5")))),
    ("dangling link at the name", lambda runs, k: (
        at(runs, k, ".h5").unlink(), os.symlink("nowhere.h5", at(runs, k, ".h5")))),
]


def at(runs, k, suffix):
    """Run ``k``'s file ``<k><suffix>`` in the folder ``runs``."""
    return runs / k[:2] / (k + suffix)


def beside(runs, k, other, suffix):
    """Run ``other``'s file ``<other><suffix>`` as a link beside run ``k``'s files names it."""
    return os.path.relpath(at(runs, other, suffix), at(runs, k, suffix).parent)


def keys_in(runs):
    return sorted(p.name[:-len(".done.json")] for p in runs.glob("*/*.done.json"))


def test_same_verdicts_and_reasons_as_the_engine(se1a_dir, tmp_path):
    """For each damage, `ilgm index` (the engine's run_status) and verify_run_file agree: the
    same runs corrupt, with the same reason (the engine's JSON errors carry a library prefix),
    and the intact runs pass both."""
    verdicts = {}
    for i in range(0, len(DAMAGES), 5):
        group = DAMAGES[i:i + 5]
        copy = tmp_path / f"res{i}"
        shutil.copytree(se1a_dir, copy)
        (copy / "index.h5").unlink()
        keys = keys_of(copy)
        for (what, damage), key in zip(group, keys[1:]):
            damage(copy / "runs", key)
        engine = engine_index(copy)
        for n, key in enumerate(keys):
            ok, reason = ia.verify_run_file(copy, key)
            what = group[n - 1][0] if 0 < n <= len(group) else "intact"
            status, engine_reason = engine[key]
            engine_reason = re.sub(r"\[json\.exception\.[a-z_]+\.\d+\] ", "", engine_reason)
            verdicts[what] = (status, ok)
            assert (status == "complete") == ok, (what, status, engine_reason, reason)
            assert reason == ("" if ok else engine_reason), what
    assert verdicts.pop("intact") == ("complete", True)
    assert set(verdicts) == {what for what, _ in DAMAGES}
    assert set(verdicts.values()) == {("corrupt", False)}


def test_digests_are_computed_once_per_version(folder):
    key = keys_of(folder)[0]
    path = run_name(folder, key)
    cache = integrity.DigestCache()
    assert ia.verify_run_file(folder, key, cache) == (True, "")
    assert ia.verify_run_file(folder, key, cache) == (True, "")
    assert cache.computed == 1
    # same size, same modification time: still hashed again (the change time moved)
    st = os.stat(path)
    flip_middle_byte(path)
    os.utime(path, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert os.stat(path).st_size == st.st_size and os.stat(path).st_mtime_ns == st.st_mtime_ns
    ok, reason = ia.verify_run_file(folder, key, cache)
    assert not ok and "damaged" in reason and cache.computed == 2


def test_file_swapped_after_its_check_is_not_read(folder, monkeypatch):
    """h5py opens by name: a link (or another file) put at the name after the record check
    passed is caught by what h5py actually opened, never read as the run."""
    keys = keys_of(folder)
    a = run_name(folder, keys[0])
    b = os.path.relpath(run_name(folder, keys[1]), a.parent)
    real_open = ia.runfile.open_h5

    def swap_then_open(path, what):
        if not os.path.islink(a):
            a.unlink()
            os.symlink(b, a)
        return real_open(path, what)

    monkeypatch.setattr(ia.runfile, "open_h5", swap_then_open)
    with pytest.raises(CorruptRunError, match="changed between its completion-record check "
                                              "and its opening"):
        RunFile(a)
