"""Loaders against the real engine's files, checked by reading the same files by hand with
h5py and against what the engine itself wrote (manifest.json, summary.csv)."""

import json
import math
import shutil

import h5py
import numpy as np
import pandas as pd
import pytest

import ilgm_analysis as ia
from conftest import PUBLISHED, run_name
from ilgm_analysis import layers as lay
from ilgm_analysis import stats


def by_hand(f, table, metric):
    """One column of a run file's 2-D table (``/curve``, ``/test``, ``/postures``: float64
    ``[row, metric]``, columns named by the attribute ``metrics``), read with h5py alone."""
    d = f[table]
    return d[:, list(d.attrs["metrics"]).index(metric)]


def by_hand_int(f, table, metric):
    """An integer column read by hand: every value an exact integer, returned as int64."""
    v = by_hand(f, table, metric)
    assert np.all(np.isfinite(v)) and np.all(v == np.floor(v)), (table, metric, v)
    return v.astype(np.int64)


def by_hand_final_test(results_dir):
    """Final test success of every run read straight from the run files: key -> value."""
    out = {}
    for path in sorted(results_dir.glob(PUBLISHED)):
        with h5py.File(path, "r") as f:
            out[path.stem] = float(by_hand(f, "test", "success_rate")[-1])
    return out


def test_a_runs_configuration_is_the_base_with_its_varied_values(se1a, se1a_dir):
    """Manifest format 3 writes the base configuration once; a run's configuration is it with
    the run's varied values, equal to the configuration stored in the run's own file."""
    from ilgm_analysis.results import manifest_config
    manifest = json.loads((se1a_dir / "manifest.json").read_text())
    assert manifest["format_version"] == 3
    assert all("config" not in r for r in manifest["runs"])
    for r in manifest["runs"]:
        config = manifest_config(manifest, r)
        assert config["Randomness"] == r["varied"]["Randomness"]
        assert config == se1a.run(r["key"]).config
    earlier = dict(manifest["runs"][0], config={"Randomness": 0.5, "MAXBABBLE": 7})
    assert manifest_config(manifest, earlier) == {"Randomness": 0.5, "MAXBABBLE": 7}


def test_invocations_merge_start_and_end_and_skip_a_cut_line(tmp_path):
    from ilgm_analysis.results import read_invocations
    start = {"host": "h", "pid": 1, "started": "T0", "ended": "", "exit_status": -1}
    other = {"host": "h", "pid": 2, "started": "T1", "ended": "", "exit_status": -1}
    end = dict(start, ended="T2", exit_status=0)
    (tmp_path / "invocations.jsonl").write_text(
        "\n".join(json.dumps(x) for x in (start, other, end)) + '\n{"host": "h", "pid"')
    old = {"invocations": [{"host": "g", "pid": 9, "started": "T", "ended": "E"}]}
    assert read_invocations(tmp_path, old) == [old["invocations"][0], end, other]
    assert read_invocations(tmp_path / "none", None) == []


def test_run_table_matches_manifest(se1a, se1a_dir):
    manifest = json.loads((se1a_dir / "manifest.json").read_text())
    runs = se1a.runs
    assert list(runs["key"]) == [r["key"] for r in manifest["runs"]]
    assert list(runs["replicate"]) == [r["replicate"] for r in manifest["runs"]]
    assert [int(s) for s in runs["seed"]] == [int(r["seed"]) for r in manifest["runs"]]
    assert list(runs["Randomness"]) == [r["varied"]["Randomness"] for r in manifest["runs"]]
    assert se1a.varied == ["Randomness"]
    assert set(runs["status"]) == {"complete"}
    assert (runs["wall_time_s"] > 0).all()
    assert list(runs["file"]) == [f"runs/{k[:2]}/{k}.h5" for k in runs["key"]]
    # Two configurations of three replicates each.
    assert len(se1a.configs) == 2
    assert list(se1a.configs["complete"]) == [3, 3]
    assert list(se1a.configs["label"]) == ["Randomness=0.85", "Randomness=1"]


def test_run_file_identity_and_config(se1a, se1a_dir):
    for _, r in se1a.runs.iterrows():
        rf = se1a.run(r["key"])
        with h5py.File(se1a_dir / r["file"], "r") as f:
            assert rf.key == f.attrs["key"] == r["key"]
            assert rf.seed == int(f.attrs["seed"]) == int(r["seed"])
            assert rf.config == json.loads(f["config_json"].asstr()[()])
            assert rf.config_hash == r["config"]
        assert rf.config["Randomness"] == r["Randomness"]
        assert rf.config["MAXBABBLE"] == 200
        assert rf.config["auto_hand_orientation"] is True


def test_tidy_curves_equal_the_run_files(se1a, se1a_dir):
    curves = se1a.curves()
    tests = se1a.test_curves()
    for _, r in se1a.runs.iterrows():
        with h5py.File(se1a_dir / r["file"], "r") as f:
            c = curves[curves["key"] == r["key"]]
            assert list(c["block"]) == list(by_hand_int(f, "curve", "block"))
            for m in ("successes", "attempts", "first_attempt", "grasp_power"):
                assert list(c[m]) == list(by_hand_int(f, "curve", m)), m
            np.testing.assert_array_equal(c["success_rate"], by_hand(f, "curve", "success_rate"))
            t = tests[tests["key"] == r["key"]]
            assert list(t["snapshot"]) == list(range(f["test"].shape[0]))
            assert list(t["attempt"]) == list(by_hand_int(f, "test", "attempt"))
            np.testing.assert_array_equal(t["success_rate"], by_hand(f, "test", "success_rate"))
    # 200 attempts in blocks of 50; a test at every snapshot (50, 100, ...) and at the end.
    assert (curves.groupby("key")["attempts"].sum() == 200).all()
    assert (curves["success_rate"] == curves["successes"] / curves["attempts"]).all()
    assert (tests["success_rate"] == tests["successes"] / tests["trials"]).all()
    assert (tests.groupby("key")["attempt"].max() == 200).all()
    assert curves["block"].dtype == np.int64 and tests["attempt"].dtype == np.int64


def test_run_file_tables_are_2d_float64_with_named_columns(se1a, se1a_dir):
    """format_version 6: /curve, /test and /postures are each one float64 [row, metric]
    dataset whose attributes name and describe the columns; the tables read by the package
    are exactly these values, integer columns as int64 (condition int32, grasp_type codes)."""
    from ilgm_analysis import runfile
    for _, r in se1a.runs.iterrows():
        rf = se1a.run(r["key"])
        with h5py.File(se1a_dir / r["file"], "r") as f:
            assert int(f.attrs["format_version"]) == 6
            for name, columns, frame, rows in (
                    ("curve", runfile.CURVE_COLUMNS, rf.curve(), rf.n_blocks),
                    ("test", runfile.TEST_COLUMNS, rf.test(), rf.n_tests),
                    ("postures", runfile.POSTURE_COLUMNS, rf.postures(), rf.n_postures)):
                d = f[name]
                assert isinstance(d, h5py.Dataset), name
                assert d.dtype == np.float64 and d.shape == (rows, len(columns)), name
                assert list(d.attrs["metrics"]) == columns, name
                assert len(d.attrs["metric_units"]) == len(columns), name
                assert len(d.attrs["metric_descriptions"]) == len(columns), name
                assert isinstance(d.attrs["description"], str) and d.attrs["description"]
                assert isinstance(d.attrs["units"], str)
                assert list(frame.columns) == columns, name
                values = d[...]
                for j, c in enumerate(columns):
                    if c == "grasp_type":
                        codes = {-1: "none", 0: "power", 1: "precision", 2: "side", 3: "other"}
                        assert list(frame[c].astype(str)) == [codes[int(v)] for v in values[:, j]]
                    elif c in runfile.INTEGER_COLUMNS[name]:
                        assert frame[c].dtype == runfile.INTEGER_COLUMNS[name][c], (name, c)
                        np.testing.assert_array_equal(frame[c].to_numpy(dtype=np.float64),
                                                      values[:, j])
                    else:
                        assert frame[c].dtype == np.float64, (name, c)
                        np.testing.assert_array_equal(frame[c], values[:, j])
            units = dict(zip(f["curve"].attrs["metrics"], f["curve"].attrs["metric_units"]))
            assert units["success_rate"] == "1" and units["successes"] == "count"
            assert units["block"] == "index"
            assert int(f["curve"].attrs["curve_block"]) == rf.config["curve_block"] == 50
            assert int(f["test"].attrs["test_attempts"]) == rf.config["test_attempts"] == 20
            post = f["postures"]
            assert list(post.attrs["joint_names"]) == ia.JOINT_NAMES
            assert list(post.attrs["metrics"])[-18:] == ia.JOINT_NAMES
            assert post.attrs["grasp_type_codes"] == "-1=none, 0=power, 1=precision, 2=side, 3=other"
            pu = dict(zip(post.attrs["metrics"], post.attrs["metric_units"]))
            assert pu["object_distance"] == "mu" and pu["elbow"] == "rad"
            assert pu["grasp_type"] == "code"
        assert rf.postures()["condition"].dtype == np.int32
        # /attempts keeps one typed dataset per column
        with h5py.File(se1a_dir / r["file"], "r") as f:
            assert isinstance(f["attempts"], h5py.Group)
            assert f["attempts/attempt"].dtype == np.int64


def test_index_and_manifest_paths_agree(se1a, se1a_dir, tmp_path):
    """A directory without index.h5 (sweep still running / --no-index) gives the same tables."""
    copy = tmp_path / "noindex"
    shutil.copytree(se1a_dir, copy)
    (copy / "index.h5").unlink()
    other = ia.open_results(copy)
    assert se1a.from_index and not other.from_index
    cols = ["key", "config", "replicate", "seed", "status", "Randomness"]
    pd.testing.assert_frame_equal(se1a.runs[cols], other.runs[cols])
    np.testing.assert_allclose(se1a.runs["wall_time_s"], other.runs["wall_time_s"])
    pd.testing.assert_frame_equal(se1a.curves(), other.curves())
    pd.testing.assert_frame_equal(se1a.test_curves(), other.test_curves())


def test_final_statistics_by_hand(se1a, se1a_dir):
    """Mean and sd of final test success per configuration, recomputed from the run files."""
    final = by_hand_final_test(se1a_dir)
    got = stats.final_statistics(se1a)
    for _, c in se1a.configs.iterrows():
        keys = se1a.runs.loc[se1a.runs["config"] == c["config"], "key"]
        values = [final[k] for k in keys]
        n = len(values)
        mean = sum(values) / n
        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
        row = got[got["config"] == c["config"]].iloc[0]
        assert row["n"] == n == 3
        assert row["mean"] == pytest.approx(mean, abs=1e-12)
        assert row["sd"] == pytest.approx(sd, abs=1e-12)
        assert row["se"] == pytest.approx(sd / math.sqrt(n), abs=1e-12)
        # t(0.975, 2) = 4.302653 (table value)
        assert row["ci_low"] == pytest.approx(mean - 4.302653 * sd / math.sqrt(n), abs=1e-5)
        assert row["ci_high"] == pytest.approx(mean + 4.302653 * sd / math.sqrt(n), abs=1e-5)
        assert min(values) - 1e-12 <= row["boot_low"] <= row["boot_high"] <= max(values) + 1e-12


def test_curve_statistics_agree_with_engine_summary_csv(se1a, se1a_dir):
    """The package's across-seed statistics equal the engine's own summary.csv."""
    summary = pd.read_csv(se1a_dir / "summary.csv", dtype={"config": str})
    for curve, name, step in (("test", "test", "snapshot"), ("learning", "learning", "block")):
        mine = stats.curve_statistics(se1a, curve=curve, metric="success_rate")
        theirs = summary[(summary["curve"] == name) & (summary["metric"] == "success_rate")]
        merged = mine.merge(theirs, left_on=["config", step], right_on=["config", "step"],
                            suffixes=("", "_csv"))
        assert len(merged) == len(mine) == len(theirs) > 0
        np.testing.assert_array_equal(merged["n"], merged["n_csv"])
        np.testing.assert_allclose(merged["mean"], merged["mean_csv"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(merged["sd"], merged["sd_csv"], rtol=0, atol=1e-12)
        np.testing.assert_allclose(merged["ci_low"], merged["ci95_low"], rtol=0, atol=1e-9)
        np.testing.assert_allclose(merged["ci_high"], merged["ci95_high"], rtol=0, atol=1e-9)


def test_weights_reshape_to_layer_grids(se1a):
    rf = se1a.run(0)
    L = lay.layers_of(rf.config)
    W = rf.weights(-1)
    c = rf.config
    nH = c["hand_locMER_code_len"] * c["hand_locPAR_code_len"] * c["hand_locRAD_code_len"]
    assert W["W_AH"].shape == (nH, 1) and L.H.shape == (10, 10, 10)
    assert W["W_AV"].shape == (c["virtual_finger_code_len"], 1)
    for m in ("W_AR", "W_HR", "W_VR"):  # SE1a: no R layer
        assert W[m].shape[0] == 0
    assert not L.has_R
    snaps = rf.snapshot_attempts()  # every snapshot_every attempts and at the end
    assert snaps[-1] == 200 and (np.diff(snaps) > 0).all() and (snaps % 50 == 0).all()
    # First snapshot axis is the slowest: unit (i, j, k) = (i*n1 + j)*n2 + k.
    pH = lay.hand_position(W, L, 0)
    flat = lay.normalize(W["W_AH"][:, 0])
    i, j, k = 3, 7, 2
    assert pH[i, j, k] == flat[(i * 10 + j) * 10 + k]
    assert pH.sum() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no R layer"):
        lay.wrist_rotation(W, L, 0)
    with pytest.raises(ia.ResultsError, match="out of range"):
        rf.weights(99)


def test_attempt_table_adds_up_to_the_curve(se1a):
    """Successes per block of the per-attempt table equal the learning curve's counts."""
    for key in se1a.complete_runs["key"]:
        rf = se1a.run(key)
        att = rf.attempts()
        curve = rf.curve()
        assert list(att["attempt"]) == list(range(200))
        assert set(att["outcome"].cat.categories) == set(ia.OUTCOMES)
        assert (att["r_unit"] == -1).all()  # SE1a: no R
        ok = att["outcome"] == "success"
        per_block = ok.groupby(att["attempt"] // 50).sum()
        assert list(per_block) == list(curve["successes"])
        for g in ia.GRASP_TYPES:
            n = (ok & (att["grasp_type"] == g)).groupby(att["attempt"] // 50).sum()
            assert list(n) == list(curve[f"grasp_{g}"]), g
        assert (att.loc[~ok, "grasp_type"] == "none").all()
        # Successful grasps are stable: E below the threshold (MODEL.md §4.10).
        assert (att.loc[ok, "E"] < rf.config["costThreshold"]).all()


def test_postures_are_successful_grasps(se1a):
    post = se1a.postures()
    assert not post.empty, "no successful grasp in the whole test sweep"
    assert (post.groupby("key").size() <= 8).all()
    assert (post["grasp_type"].astype(str) != "none").all()
    for _, r in post.iterrows():
        rf = se1a.run(r["key"])
        assert r["E"] < rf.config["costThreshold"]
        att = rf.attempts()
        assert att.loc[att["attempt"] == r["attempt"], "outcome"].iloc[0] == "success"
    # the joints end the posture columns; the configuration keys follow them
    assert list(se1a.postures(config_keys=False).columns[-18:]) == ia.JOINT_NAMES
    assert np.allclose(post["object_distance"], 1300.0)


def test_find_config_and_compare(se1a, se1a_dir):
    a = se1a.find_config(Randomness=0.85)
    b = se1a.find_config(Randomness=1.0)
    assert a != b
    final = by_hand_final_test(se1a_dir)
    keys_a = se1a.runs.loc[se1a.runs["config"] == a, "key"]
    keys_b = se1a.runs.loc[se1a.runs["config"] == b, "key"]
    direct = stats.compare([final[k] for k in keys_a], [final[k] for k in keys_b])
    c = stats.compare_configs(se1a, a, b)
    assert c.as_dict() == direct.as_dict()
    assert c.n_a == c.n_b == 3 and c.exact and c.permutations == 20
    with pytest.raises(KeyError):
        se1a.find_config(Randomness=0.5)


def test_tilt_and_location_affordance_codes():
    """A's code for conditions, as src/learn/layers.cpp encodes them."""
    base = {"hand_locMER_code_len": 2, "hand_locPAR_code_len": 2, "hand_locRAD_code_len": 1,
            "hand_locMER_range_deg": [-30, 90], "hand_locPAR_range_deg": [-60, 60],
            "hand_locRAD_range": [100, 400], "hand_locRAD_single": 400,
            "virtual_finger_code_len": 10, "auto_hand_orientation": True}
    tilt = dict(base, condition="tilt", affordance_sees_condition=True, tilt_code_len=10,
                minTILT=0.0, maxTILT=90.0)
    L = lay.layers_of(tilt)
    assert list(L.conditions["tilt_deg"]) == pytest.approx([10 * i for i in range(10)])
    assert list(lay.affordance_code(L, 3)) == [0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
    assert np.argmax(lay.affordance_code(L, {"tilt_deg": 34.0})) == 3  # nearest unit
    assert np.argmax(lay.affordance_code(L, {"tilt_deg": 36.0})) == 4
    blind = dict(tilt, affordance_sees_condition=False)
    assert list(lay.affordance_code(lay.layers_of(blind), 7)) == [1.0]
    loc = dict(base, condition="location", affordance_sees_condition=True,
               obj_locMER_code_len=10, obj_locPAR_code_len=10, obj_locRAD_code_len=1,
               obj_locMER_range_deg=[-45, 45], obj_locPAR_range_deg=[-45, 45],
               obj_locRAD_range=[700, 1300], obj_encode_var=1.0)
    L = lay.layers_of(loc)
    a = lay.affordance_code(L, 23).reshape(10, 10, 1)  # unit 23 = (2, 3, 0)
    assert a[2, 3, 0] == 1.0
    assert a[3, 3, 0] == pytest.approx(math.exp(-0.5))
    assert a[3, 4, 0] == pytest.approx(math.exp(-1.0))
    assert L.conditions.loc[23, "azimuth_deg"] == pytest.approx(-45 + 2 * 10)
    assert L.conditions.loc[23, "elevation_deg"] == pytest.approx(-45 + 3 * 10)
    assert L.conditions.loc[23, "distance_mu"] == pytest.approx(1000.0)  # one unit: the centre


def test_two_directories_read_together(sweeps):
    """The paper's SE3a and SE3b are separate sweeps: read together, the key that differs
    between their configurations (affordance_sees_condition) becomes the varied key."""
    a, b = sweeps("se3a"), sweeps("se3b")
    one, two = ia.open_results(a), ia.open_results(b)
    both = ia.open_many(f"{a}:{b}")
    assert isinstance(both, ia.CombinedResults)
    assert both.varied == ["affordance_sees_condition"]
    assert list(both.runs["key"]) == list(one.runs["key"]) + list(two.runs["key"])
    assert list(both.runs["sweep"]) == [one.sweep] * len(one.runs) + [two.sweep] * len(two.runs)
    assert list(both.configs["label"]) == ["affordance_sees_condition=false",
                                           "affordance_sees_condition=true"]
    t = both.test_curves()
    pd.testing.assert_frame_equal(
        t[t["affordance_sees_condition"]].drop(columns="affordance_sees_condition")
        .reset_index(drop=True),
        # alone, SE3b's tables carry affordance_sees_condition as one of its fixed keys
        two.test_curves().drop(columns="affordance_sees_condition").reset_index(drop=True),
        check_like=True)
    cmp = stats.compare_along(both, "affordance_sees_condition", False, True)
    assert len(cmp) == 1 and cmp["n_a"].iloc[0] == len(one.runs)
    final_a = []
    for f in one.runs["file"]:
        with h5py.File(a / f, "r") as h:
            final_a.append(float(by_hand(h, "test", "success_rate")[-1]))
    assert cmp["mean_a"].iloc[0] == pytest.approx(sum(final_a) / len(final_a))
    assert ia.open_many([a]).__class__ is ia.Results


def test_test_conditions_are_tidy_and_add_up(sweeps):
    """SE4 with test_conditions = "both": every evaluation has the 100 grid locations and the
    121 off-grid ones; per-condition trials and successes add up to /test's totals, and the
    index's virtual /test_conditions holds the same values as the run files."""
    d = sweeps("se4")
    res = ia.open_results(d)
    t = res.test_conditions()
    final = res.test_conditions(final=True)
    assert set(final["snapshot"]) == {t["snapshot"].max()}
    for key, g in t.groupby("key"):
        rf = res.run(key)
        tests = rf.test()
        assert g["snapshot"].nunique() == rf.n_tests
        for s, gs in g.groupby("snapshot"):
            assert len(gs) == 221
            on, off = gs[gs["on_grid"] == 1], gs[gs["on_grid"] == 0]
            assert len(on) == 100 and len(off) == 121
            row = tests.iloc[s]
            assert on["trials"].sum() == row["trials"] == 20
            assert on["successes"].sum() == row["successes"]
            assert off["trials"].sum() == row["offgrid_trials"] == 20
            assert off["successes"].sum() == row["offgrid_successes"]
            outcomes = [c for c in gs.columns if c.startswith("outcome_")]
            assert (gs[outcomes].sum(axis=1) + gs["successes"] == gs["trials"]).all()
            assert gs["attempt"].iloc[0] == row["attempt"]
        # off-grid locations are half a grid step from the nodes, some just outside
        assert set(np.round(off["grid_0"] % 1, 6)) == {0.5}
        assert off["grid_0"].min() == -0.5 and off["grid_0"].max() == 9.5
        assert np.isfinite(g["R_mode_bank"]).all() and (g["H_mode_p"] > 0).all()
    with h5py.File(d / "index.h5", "r") as f:
        v = f["test_conditions"]
        assert list(v.attrs["dims"]) == ["run", "snapshot", "condition", "metric"]
        assert list(v.attrs["metrics"]) == ia.runfile.CONDITION_TEST_COLUMNS
        for r, key in enumerate(res.runs["key"]):
            with h5py.File(run_name(d, key), "r") as rf:
                np.testing.assert_array_equal(v[r], rf["test_conditions"][...])


def test_test_conditions_without_r_have_nan_wrist_modes(se1a):
    """SE1a has no R layer: one condition, its R modes NaN, its H modes finite."""
    t = se1a.test_conditions(final=True)
    assert len(t) == len(se1a.complete_runs)
    assert (t["on_grid"] == 1).all() and (t["condition"] == 0).all()
    assert t["R_mode_bank"].isna().all() and np.isfinite(t["H_mode_azimuth"]).all()
