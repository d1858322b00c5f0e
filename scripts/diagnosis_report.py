#!/usr/bin/python3
"""docs/EXPERIMENTS.md's diagnosis tables from the sweeps of scripts/run-diagnosis.sh.

    /usr/bin/python3 scripts/diagnosis_report.py [RESULTS_DIR]     (Markdown to stdout)

Reads RESULTS_DIR/diagnosis-<name>/ (default results/): the palm rules on every preset, SE3's
learning mechanisms and length, SE2's palm variants, SE4's object distance. Per configuration:
the final test success (mean [95 % percentile-bootstrap interval] over seeds), the grasp-type mix
of the successful final-test grasps, and what the end state of the circuit says (SE3: SE3b
against SE3a with a one-sided Welch t-test; the hand-position layer's collapse onto one
unreachable unit, seen as reach-1 failures in the test).
"""
from __future__ import annotations

import os
import sys

import numpy as np
from scipy import stats as st

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "analysis"))
import ilgm_analysis as ia  # noqa: E402
from experiments_report import ci, fmt_ci, fmt_p, per_seed_tests, type_share  # noqa: E402

ROOT = sys.argv[1] if len(sys.argv) > 1 else "results"


def load(name):
    return ia.open_results(os.path.join(ROOT, f"diagnosis-{name}"))


def finals(res, keys):
    """Per configuration (values of `keys`): per-seed final success, shares, reach-1 failures."""
    _, last = per_seed_tests(res)
    tc = res.test_conditions(final=True)
    r1 = (tc.groupby("key")["outcome_reach1_failed"].sum() / tc.groupby("key")["trials"].sum())
    out = []
    for values, g in last.groupby(keys if len(keys) > 1 else keys[0], sort=True):
        values = values if len(keys) > 1 else (values,)
        out.append((values, g["success_rate"].to_numpy(), type_share(g, ["power"]),
                    type_share(g, ["precision", "side"]), r1.loc[g.index].to_numpy(), g))
    return out


def table(name, keys, title):
    res = load(name)
    print(f"\n### {title}\n")
    print("| " + " | ".join(keys) + " | final test success | power share | precision + side "
          "share | reach 1 failed in the test |")
    print("|" + "---|" * (len(keys) + 4))
    for values, f, pw, ps, r1, _ in finals(res, keys):
        cells = [("[" + ", ".join(f"{x:g}" for x in v) + "]") if isinstance(v, tuple)
                 else str(v).strip('"').lower() if isinstance(v, (bool, np.bool_)) else
                 str(v).strip('"') for v in values]
        share = lambda x: fmt_ci(x) if np.isfinite(x).any() else "–"  # noqa: E731
        print("| " + " | ".join(cells) + f" | {fmt_ci(f)} | {share(pw)} | {share(ps)} | "
              f"{fmt_ci(r1)} |")
    return res


def se3_learning():
    res = table("se3-learning", ["affordance_sees_condition", "re_enclose", "eta_AH_factor"],
                "SE3: SE3a (affordance_sees_condition false) and SE3b (true), one or 30 "
                "reinforcements per touched grasp, the paper's or the original's A→H rate")
    print("\n| re_enclose | eta_AH_factor | SE3b − SE3a | p (Welch, SE3b > SE3a) |\n|---|---|---|---|")
    rows = {v: f for v, f, *_ in finals(res, ["affordance_sees_condition", "re_enclose",
                                             "eta_AH_factor"])}
    for re in (False, True):
        for eta in (1.0, 5.0):
            a, b = rows[(False, re, eta)], rows[(True, re, eta)]
            p = st.ttest_ind(b, a, equal_var=False, alternative="greater").pvalue
            print(f"| {str(re).lower()} | {eta:g} | {100 * (b.mean() - a.mean()):+.1f} points | "
                  f"{fmt_p(p)} |")


def main():
    for p in ("se1a", "se1b", "se2", "se3a", "se3b", "se4"):
        table(f"palm-rules-{p}", ["palm_rule", "re_enclose"],
              f"{p.upper().replace('A', 'a').replace('B', 'b')} under the three palm rules "
              f"(geometric with palm_min_force 1)")
    se3_learning()
    res = table("se3-length", ["affordance_sees_condition"],
                "SE3 at ten times the paper's length (200000 attempts, re_enclose false, 5 seeds)")
    rows = {v: f for v, f, *_ in finals(res, ["affordance_sees_condition"])}
    p = st.ttest_ind(rows[(True,)], rows[(False,)], equal_var=False, alternative="greater").pvalue
    print(f"\nSE3b − SE3a: {100 * (rows[(True,)].mean() - rows[(False,)].mean()):+.1f} points, "
          f"p (Welch, SE3b > SE3a) = {fmt_p(p)}.")
    table("se2-palm", ["palm_min_force", "enclosure_mode"],
          "SE2: the palm's lower force bound and the original's fingers that do not close "
          "before contact")
    table("se4-distance", ["obj_locRAD_range"], "SE4 at the range centre and at 1300 mu")
    table("via-inside", ["affordance_sees_condition", "via_inside"],
          "SE3a and SE3b with the hand that starts inside the object retreating or failing")
    table("initial-weights", ["initial_weights", "re_enclose"],
          "SE1a with the initial weights normalized per pre- or per post-synaptic unit")


if __name__ == "__main__":
    main()
