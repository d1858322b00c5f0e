"""The statistics of the final test mode per input condition: per-condition summaries across
seeds against the run files read by hand, and the smoothness of the learned hand position over
the location grid on constructed grids with a known answer."""

import math

import numpy as np
import pandas as pd
import pytest

import ilgm_analysis as ia
from ilgm_analysis import stats

from conftest import final_conditions_by_hand


def test_condition_statistics_match_the_run_files(sweeps):
    se3_dirs = [sweeps("se3a"), sweeps("se3b")]
    se3 = ia.open_many(se3_dirs)
    s = stats.condition_statistics(se3)
    hand = pd.concat([final_conditions_by_hand(d) for d in se3_dirs])
    assert len(s) == 2 * 21
    for (cfg, cond), g in hand.groupby(["config", "condition"]):
        row = s[(s["config"] == cfg) & (s["condition"] == cond)].iloc[0]
        assert row["n"] == g["success_rate"].notna().sum() == 2
        assert row["mean"] == pytest.approx(g["success_rate"].mean(), abs=1e-12)
        assert row["sd"] == pytest.approx(g["success_rate"].std(ddof=1), abs=1e-12)
        assert 0.0 <= row["boot_low"] <= row["boot_high"] <= 1.0
        assert row["object_tilt"] == g["object_tilt"].iloc[0]
        assert row["on_grid"] == g["on_grid"].iloc[0]
    assert list(s["label"].unique()) == list(se3.configs["label"])


# ---- smoothness over the location grid ------------------------------------------------------

def grid_frame(modes, keys=("r0",)):
    """A final test-mode table of a 10 x 10 location grid (azimuth and elevation -45..45 deg in
    steps of 10) whose H modes are modes(az, el) (rad)."""
    rows = []
    for key in keys:
        for i in range(10):
            for j in range(10):
                a, e = math.radians(-45 + 10 * i), math.radians(-45 + 10 * j)
                ha, he = modes(a, e)
                rows.append({"key": key, "config": "c", "on_grid": 1, "grid_0": float(i),
                             "grid_1": float(j), "grid_2": 0.0, "object_azimuth": a,
                             "object_elevation": e, "H_mode_azimuth": ha,
                             "H_mode_elevation": he})
    return pd.DataFrame(rows)


def test_smoothness_of_modes_that_follow_the_location():
    """H modes equal to the object's direction: a neighbour along elevation is exactly one
    grid step (10 deg) away, one along azimuth cos(e)·... (spherical law of cosines), so the
    mean neighbour angle is known; random pairs are far apart; both correlations are 1."""
    df = grid_frame(lambda a, e: (a, e))
    r = stats.location_smoothness(df).iloc[0]
    assert r["n_locations"] == 100 and r["neighbour_pairs"] == 180
    els = np.radians(-45 + 10 * np.arange(10))
    along_az = np.degrees(np.arccos(np.sin(els) ** 2 + np.cos(els) ** 2 * np.cos(np.radians(10))))
    want = (90 * 10.0 + 9 * along_az.sum()) / 180
    assert r["neighbour_angle_deg"] == pytest.approx(want, abs=1e-9)
    assert r["pair_angle_deg"] > 3 * r["neighbour_angle_deg"]
    assert r["smoothness_ratio"] == pytest.approx(r["neighbour_angle_deg"] / r["pair_angle_deg"])
    assert r["corr_azimuth"] == pytest.approx(1.0) and r["corr_elevation"] == pytest.approx(1.0)


def test_smoothness_of_constant_and_of_shuffled_modes():
    const = stats.location_smoothness(grid_frame(lambda a, e: (0.3, -0.2))).iloc[0]
    assert const["neighbour_angle_deg"] == 0.0 and const["pair_angle_deg"] == 0.0
    assert math.isnan(const["smoothness_ratio"]) and math.isnan(const["corr_azimuth"])
    # the same modes assigned to random locations: neighbours no closer than random pairs
    df = grid_frame(lambda a, e: (a, e))
    perm = np.random.default_rng(7).permutation(len(df))
    df[["H_mode_azimuth", "H_mode_elevation"]] = df[["H_mode_azimuth",
                                                     "H_mode_elevation"]].to_numpy()[perm]
    shuffled = stats.location_smoothness(df).iloc[0]
    assert 0.8 < shuffled["smoothness_ratio"] < 1.2
    assert abs(shuffled["corr_azimuth"]) < 0.3


def test_smoothness_statistics_across_seeds(sweeps):
    se4 = ia.open_results(sweeps("se4"))
    per_run = stats.location_smoothness(se4)
    assert len(per_run) == len(se4.complete_runs) == 2
    assert (per_run["n_locations"] == 100).all() and (per_run["neighbour_pairs"] == 180).all()
    s = stats.smoothness_statistics(se4)
    assert list(s["statistic"]) == stats.SMOOTHNESS_COLUMNS[2:]
    row = s[s["statistic"] == "neighbour_angle_deg"].iloc[0]
    assert row["n"] == 2
    assert row["mean"] == pytest.approx(per_run["neighbour_angle_deg"].mean())
    assert row["label"] == se4.configs["label"].iloc[0]
    two = pd.concat([grid_frame(lambda a, e: (a, e), keys=("a", "b"))])
    s2 = stats.smoothness_statistics(two)
    assert s2.loc[s2["statistic"] == "corr_azimuth", "mean"].iloc[0] == pytest.approx(1.0)
    with pytest.raises(ValueError, match="no location conditions"):
        stats.location_smoothness(grid_frame(lambda a, e: (a, e)).assign(object_azimuth=0.0,
                                                                          object_elevation=0.0))
    with pytest.raises(ValueError, match="H_mode_elevation"):
        stats.location_smoothness(two.drop(columns="H_mode_elevation"))


def test_stored_modes_are_the_modes_of_the_stored_weights(sweeps):
    """The engine's H and R modes per training tilt (/test_conditions) equal the modes that
    figures.mode_table recomputes from the final weight snapshot with layers.py, so figures
    built on either show the same plans."""
    from ilgm_analysis import figures
    res = ia.open_results(sweeps("se3b"))
    t = res.test_conditions(final=True)
    t = t[t["on_grid"] == 1]
    m = figures.mode_table(res)
    j = m.merge(t, on=["key", "condition"])
    assert len(j) == len(t) == len(m) == 2 * 10
    assert (t["attempt"] == res.run(t["key"].iloc[0]).snapshot_attempts()[-1]).all()
    for mine, stored in (("H_azimuth", "H_mode_azimuth"), ("H_elevation", "H_mode_elevation"),
                         ("R_bank", "R_mode_bank"), ("R_pitch", "R_mode_pitch"),
                         ("R_bank_mean", "R_mean_bank")):
        np.testing.assert_allclose(np.radians(j[mine]), j[stored], rtol=0, atol=1e-9)
    np.testing.assert_allclose(j["H_radius"], j["H_mode_radius"], rtol=0, atol=1e-9)
