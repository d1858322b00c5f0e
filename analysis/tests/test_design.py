"""Statistics that follow a factorial design: Wilson intervals, Holm's adjustment, Hedges' g
by hand; each factor compared within the levels of the others; the report's comparisons,
which say which p is primary; and a sweep whose every run failed."""

import itertools
import json
import math
import os
import subprocess
import textwrap

import numpy as np
import pandas as pd
import pytest

import ilgm_analysis as ia
from ilgm_analysis import stats
from ilgm_analysis.report import FIGURES, make_report

from conftest import ilgm_binary


def test_wilson_interval_stays_in_unit_interval_at_the_edges():
    z = 1.959963984540054
    lo, hi = stats.wilson_interval(0, 2)
    assert lo == 0.0 and hi == pytest.approx(z * z / (2 + z * z))      # 0.6576
    lo, hi = stats.wilson_interval(2, 2)
    assert hi == 1.0 and lo == pytest.approx(2 / (2 + z * z))           # 0.3424
    lo, hi = stats.wilson_interval(5, 10)                               # textbook: 0.2366, 0.7634
    assert lo == pytest.approx(0.2366, abs=1e-4) and hi == pytest.approx(0.7634, abs=1e-4)
    los, his = stats.wilson_interval(np.arange(0, 4), np.full(4, 3))
    assert (los >= 0).all() and (his <= 1).all() and (los < his).all()
    assert all(math.isnan(v) for v in stats.wilson_interval(0, 0))


def test_holm_against_a_hand_computed_case():
    # sorted 0.005, 0.01, 0.03, 0.04 -> x4, x3, x2, x1 = 0.02, 0.03, 0.06, 0.04 -> monotone
    adj = stats.holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(adj, [0.03, 0.06, 0.06, 0.02])
    adj = stats.holm([float("nan"), 0.02, 0.04])  # NaN is not in the family: m = 2
    assert math.isnan(adj[0]) and list(adj[1:]) == pytest.approx([0.04, 0.04])
    assert list(stats.holm([0.5, 0.9])) == [1.0, 1.0]


def test_hedges_g_by_hand():
    g, lo, hi = stats.hedges_g([1, 2, 3], [3, 4, 5])   # pooled sd 1, d = 2, J = 1 - 3/15
    assert g == pytest.approx(1.6)
    se = math.sqrt(6 / 9 + 1.6 ** 2 / 12)
    assert lo == pytest.approx(1.6 - 1.959964 * se, abs=1e-5)
    assert hi == pytest.approx(1.6 + 1.959964 * se, abs=1e-5)
    assert all(math.isnan(v) for v in stats.hedges_g([1, 1], [2, 2]))


def test_difference_interval_stays_within_the_possible_range():
    lo, hi = stats.difference_interval([0.0, 1.0], [0.0, 1.0, 1.0], seed=1)
    assert -1.0 <= lo <= hi <= 1.0
    assert stats.difference_interval([0.2, 0.2], [0.5, 0.5]) == pytest.approx((0.3, 0.3))


def test_permutation_test_with_one_seed_enumerates():
    assert stats.permutation_test([0.0], [1.0, 2.0, 3.0]) == (0.5, 4, True)
    assert stats.permutation_test([0.3], [0.7]) == (1.0, 2, True)


class Design:
    """A stand-in for Results: a 3 x 2 design (A over three levels, B over two), 3 seeds."""

    def __init__(self, values):
        self.varied = ["A", "B"]
        rows, ft = [], []
        for i, (a, b) in enumerate(itertools.product([1, 2, 3], ["x", "y"])):
            rows.append({"config": f"c{i}", "label": f"A={a}, B={b}", "A": a, "B": b,
                         "runs": 3, "complete": 3})
            for rep, v in enumerate(values[(a, b)]):
                ft.append({"key": f"k{i}{rep}", "config": f"c{i}", "replicate": rep,
                           "A": a, "B": b, "success_rate": v})
        self.configs = pd.DataFrame(rows)
        self._ft = pd.DataFrame(ft)

    def final_test(self, config_keys=True):
        return self._ft


def test_factor_effects_compare_within_the_levels_of_the_other_factor():
    rng = np.random.default_rng(3)
    values = {(a, b): list(np.round(rng.uniform(0, 1, 3), 3))
              for a, b in itertools.product([1, 2, 3], ["x", "y"])}
    fx = stats.factor_effects(Design(values), seed=0)
    # A: 3 pairs within B=x and 3 within B=y; B: 1 pair within each of A's 3 levels.
    assert len(fx) == 9
    assert list(fx["factor"]) == ["A"] * 6 + ["B"] * 3
    assert list(fx["within"][:6]) == ["B=x"] * 3 + ["B=y"] * 3
    assert list(zip(fx["a"][:3], fx["b"][:3])) == [("1", "2"), ("1", "3"), ("2", "3")]
    for _, r in fx.iterrows():
        if r["factor"] == "A":
            a = values[(int(r["a"]), r["B"])]
            b = values[(int(r["b"]), r["B"])]
        else:
            a, b = values[(r["A"], r["a"])], values[(r["A"], r["b"])]
        assert r["difference"] == pytest.approx(np.mean(b) - np.mean(a))
        p, count, exact = stats.permutation_test(a, b)
        assert r["p"] == pytest.approx(p) and exact and count == 20
        assert r["min_p"] == pytest.approx(2 / 20)
        assert r["diff_low"] <= r["difference"] <= r["diff_high"]
    np.testing.assert_allclose(fx["p_holm"], stats.holm(fx["p"]))
    assert (fx["p_holm"] >= fx["p"]).all()


def test_factor_effects_on_a_three_factor_sweep(sweeps):
    res = ia.open_results(sweeps("f3"))
    assert [f[0] for f in stats.design_factors(res)] == ["Randomness", "negReinforcement",
                                                         "costThreshold"]
    fx = stats.factor_effects(res)
    # each factor: one pair within each of the 4 combinations of the other two
    assert len(fx) == 12 and (fx.groupby("factor").size() == 4).all()
    assert (fx["n_a"] == 2).all() and (fx["n_b"] == 2).all()
    ft = res.final_test()
    for _, r in fx.iterrows():
        for cfg, mean in ((r["config_a"], r["mean_a"]), (r["config_b"], r["mean_b"])):
            assert ft.loc[ft["config"] == cfg, "success_rate"].mean() == pytest.approx(mean)
        # the two configurations differ in the compared factor only
        ca = res.configs.set_index("config").loc[r["config_a"]]
        cb = res.configs.set_index("config").loc[r["config_b"]]
        assert [k for k in res.varied if ca[k] != cb[k]] == [r["factor"]]


def test_zip_partners_are_one_factor(se3_dir):
    res = ia.open_results(se3_dir)
    assert stats.design_factors(res) == [["affordance_sees_condition"],
                                         ["maxTILT", "tilt_code_len"]]


def test_report_names_the_primary_test(sweeps, tmp_path):
    html_path = make_report(sweeps("f3"), tmp_path / "report")
    html = html_path.read_text()
    assert "Primary test: the two-sided permutation test" in html
    assert "p (Holm)" in html and "adjusted over the 12 comparisons" in html
    assert "Welch p" not in html  # no second p without its role beside the primary one
    # 2 seeds per configuration: every summary row carries the few-seeds mark
    assert html.count("(n &lt; 3)</span></td>") == 8 + 12  # and every comparison
    fx = pd.read_csv(html_path.parent / "factor_effects.csv")
    assert len(fx) == 12 and "p_holm" in fx


@pytest.fixture(scope="module")
def all_failed(tmp_path_factory):
    binary = ilgm_binary()
    version = subprocess.run([str(binary), "--version"], capture_output=True, text=True).stdout
    if "test hooks" not in version:
        pytest.fail(f"{binary} was built without -DILGM_TEST_HOOKS=ON, which this test needs "
                    f"to fail every run (ILGM_INJECT_FAULT)", pytrace=False)
    where = tmp_path_factory.mktemp("all_failed")
    (where / "s.toml").write_text(textwrap.dedent("""\
        name = "t_failed"
        base = "SE1a"
        master_seed = 3
        [set]
        MAXBABBLE = 50
        snapshot_every = 50
        curve_block = 50
        [product]
        Randomness = [0.85, 1.0]
        """))
    env = dict(os.environ, ILGM_INJECT_FAULT="key:")  # every key starts with ""
    proc = subprocess.run([str(binary), "run", str(where / "s.toml"), "--output",
                           str(where / "out")], capture_output=True, text=True, env=env)
    if proc.returncode != 1 or "2 failed" not in proc.stdout + proc.stderr:
        pytest.fail(f"ilgm run with ILGM_INJECT_FAULT=key: did not fail both runs (exit "
                    f"{proc.returncode}):\n{proc.stdout[-1500:]}\n{proc.stderr[-1500:]}",
                    pytrace=False)
    return where / "out"


def test_report_of_a_sweep_whose_every_run_failed(all_failed, tmp_path):
    res = ia.open_results(all_failed)
    assert list(res.runs["status"]) == ["failed", "failed"]
    html_path = make_report(all_failed, tmp_path / "report")
    html = html_path.read_text()
    assert "Every run failed (2 failed); reason: injected fault" in html
    assert "weight snapshots" not in html
    meta = json.loads((html_path.parent / "report.json").read_text())
    assert meta["figures"] == {}
    for stem in FIGURES:
        assert meta["notes"][stem].startswith("not drawn: every run failed")
