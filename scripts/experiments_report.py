#!/usr/bin/python3
"""docs/EXPERIMENTS.md's tables from the paper sweeps (scripts/run-experiments.sh).

    /usr/bin/python3 scripts/experiments_report.py [RESULTS_DIR] [--figures DIR]
                                                  (Markdown to stdout; figures as PNG into DIR)

Reads RESULTS_DIR/paper-<name>/ (default results/) for the six presets and the two Appendix 3
sweeps, and prints:

1. the claims table: one row per claim of docs/MODEL.md §6 and Appendix 3, with what was
   measured (mean over seeds and its 95 % percentile-bootstrap interval), the test (t-tests
   over the seeds) and its p-value, and a verdict;
2. per experiment: the test curve, the grasp-type mix, and the per-condition tables (SE3: success
   and learned bank per tilt; SE4: the location statistics);
3. the Appendix 3 curves (final test success against negReinforcement and costThreshold).

Every number is computed here from the run files (through ilgm_analysis); every test is from
scipy.stats. A per-seed value is one number per run (replicate); n is the number of seeds.
"""
from __future__ import annotations

import math
import os
import sys

import numpy as np
import pandas as pd
from scipy import stats as st

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "analysis"))
import ilgm_analysis as ia  # noqa: E402
from ilgm_analysis import stats as ist  # noqa: E402

_args = [a for a in sys.argv[1:]]
FIGURES = None
if "--figures" in _args:
    i = _args.index("--figures")
    FIGURES = _args[i + 1]
    del _args[i:i + 2]
ROOT = _args[0] if _args else "results"
TYPES = ["power", "precision", "side", "other"]
ALPHA = 0.05


def folder(name):
    return os.path.join(ROOT, f"paper-{name}")


def load(name):
    return ia.open_results(folder(name))


def ci(values, confidence=0.95):
    """Mean of per-seed values and its 95 % percentile-bootstrap interval (10,000 resamples of
    the seeds, fixed random state): it stays within the values' range, so a rate's interval
    stays within [0, 1]."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return math.nan, math.nan, math.nan
    m = float(v.mean())
    if len(v) < 2 or np.all(v == v[0]):
        return m, m, m
    r = st.bootstrap((v,), np.mean, confidence_level=confidence, n_resamples=10000,
                     method="percentile", random_state=0)
    return m, float(r.confidence_interval.low), float(r.confidence_interval.high)


def fmt_ci(values, pct=True, digits=1):
    m, lo, hi = ci(values)
    k = 100.0 if pct else 1.0
    unit = " %" if pct else ""
    return f"{k * m:.{digits}f}{unit} [{k * lo:.{digits}f}, {k * hi:.{digits}f}]"


def fmt_p(p):
    if not np.isfinite(p):
        return "–"
    return f"{p:.2g}" if p >= 1e-4 else "< 1e-4"


def per_seed_tests(res):
    """Per run: first and last row of /test, with the varied keys."""
    t = res.test_curves()
    first = t.loc[t.groupby("key")["snapshot"].idxmin()].set_index("key")
    last = t.loc[t.groupby("key")["snapshot"].idxmax()].set_index("key")
    return first, last


def type_share(last, types):
    succ = last["successes"].astype(float)
    num = sum(last[f"grasp_{t}"].astype(float) for t in types)
    return (num / succ.where(succ > 0)).to_numpy()


ROWS = []


def claim(experiment, claim_text, measured, test, p, verdict):
    ROWS.append((experiment, claim_text, measured, test, fmt_p(p), verdict))


def verdict(ok):
    return "reproduced" if ok else "not reproduced"


# ---- SE1a, SE1b ---------------------------------------------------------------------------------

def se1(name, bar):
    res = load(name)
    first, last = per_seed_tests(res)
    f, b = last["success_rate"].to_numpy(), first["success_rate"].to_numpy()
    p = st.ttest_rel(f, b, alternative="greater").pvalue
    m = ci(f)[0]
    claim(name.upper().replace("A", "a").replace("B", "b"),
          f"test success far above the random rate; at least {100 * bar:.0f} %",
          f"final {fmt_ci(f)} vs untrained {fmt_ci(b)} (n = {len(f)})",
          "paired t, final > untrained", p, verdict(p < ALPHA and m >= bar))
    share = type_share(last, ["power"])
    p2 = st.ttest_1samp(share, 0.5, alternative="greater").pvalue
    claim(name.upper().replace("A", "a").replace("B", "b"),
          "whole-hand (power) grasps with the palm",
          f"power share of successful final-test grasps {fmt_ci(share)}",
          "one-sample t, share > 0.5", p2, verdict(p2 < ALPHA))
    return res, first, last


def se1b_palm_toward(res):
    """The learned p_R avoids rotations that turn the palm away: test trials ending with the
    object behind the palm, untrained vs final."""
    t = res.test_conditions()
    g = t.groupby(["key", "snapshot"])[["outcome_object_behind_palm", "trials"]].sum()
    share = (g["outcome_object_behind_palm"] / g["trials"]).rename("share").reset_index()
    first = share.loc[share.groupby("key")["snapshot"].idxmin()].set_index("key")["share"]
    last = share.loc[share.groupby("key")["snapshot"].idxmax()].set_index("key")["share"]
    p = st.ttest_rel(last, first.loc[last.index], alternative="less").pvalue
    claim("SE1b", "the learned p_R concentrates on palm-toward-object rotations",
          f"test trials with the object behind the palm: final {fmt_ci(last)} vs untrained "
          f"{fmt_ci(first)}", "paired t, final < untrained", p, verdict(p < ALPHA))


# ---- SE2 ----------------------------------------------------------------------------------------

def se2(se1b_last):
    res = load("se2")
    first, last = per_seed_tests(res)
    f, b = last["success_rate"].to_numpy(), first["success_rate"].to_numpy()
    p = st.ttest_rel(f, b, alternative="greater").pvalue
    claim("SE2", "the coin is learned", f"final {fmt_ci(f)} vs untrained {fmt_ci(b)}",
          "paired t, final > untrained", p, verdict(p < ALPHA))
    share = type_share(last, ["precision", "side"])
    p1 = st.ttest_1samp(share, 0.5, alternative="greater").pvalue
    claim("SE2", "precision and side grips emerge: at least half of the successful grasps",
          f"precision + side share of successful final-test grasps {fmt_ci(share)}",
          "one-sample t, share > 0.5", p1, verdict(p1 < ALPHA))
    ref = type_share(se1b_last, ["precision", "side"])
    p2 = st.ttest_ind(share, ref, equal_var=False, alternative="greater").pvalue
    claim("SE2", "... and clearly more than on the sphere (SE1b)",
          f"SE2 {fmt_ci(share)} vs SE1b {fmt_ci(ref)}", "Welch t, SE2 > SE1b", p2,
          verdict(p2 < ALPHA))
    return res, first, last


# ---- SE3 ----------------------------------------------------------------------------------------

def se3():
    a, b = load("se3a"), load("se3b")
    _, la = per_seed_tests(a)
    _, lb = per_seed_tests(b)
    fa, fb = la["success_rate"].to_numpy(), lb["success_rate"].to_numpy()
    p = st.ttest_ind(fb, fa, equal_var=False, alternative="greater").pvalue
    claim("SE3", "with tilt input (SE3b) success is higher than without (SE3a)",
          f"SE3b {fmt_ci(fb)} vs SE3a {fmt_ci(fa)}", "Welch t, SE3b > SE3a (one-sided)", p,
          verdict(p < ALPHA))
    tables = {}
    slopes = {}
    for name, res in (("SE3a", a), ("SE3b", b)):
        t = res.test_conditions(final=True)
        t = t.assign(tilt=np.degrees(t["object_tilt"]), bank=np.degrees(t["R_mode_bank"]),
                     bank_mean=np.degrees(t["R_mean_bank"]))
        tables[name] = t
        on = t[t["on_grid"] == 1]
        slopes[name] = on.groupby("key").apply(
            lambda g: st.linregress(g["tilt"], g["bank"]).slope if g["bank"].nunique() > 1 else 0.0)
    s = slopes["SE3b"].to_numpy()
    p = st.ttest_1samp(s, 0.0).pvalue
    claim("SE3", "with tilt input the learned bank follows the tilt",
          f"SE3b: slope of the learned bank (R mode) on the tilt {fmt_ci(s, pct=False, digits=2)} "
          f"deg/deg; SE3a: {slopes['SE3a'].abs().max():.0f} in every run (A carries no tilt)",
          "one-sample t, slope ≠ 0", p, verdict(p < ALPHA))
    for name in ("SE3a", "SE3b"):
        t = tables[name]
        per = t.groupby(["key", "on_grid"])["success_rate"].mean().unstack()
        ratio = (per[0] / per[1]).to_numpy()
        claim("SE3", f"off-grid tilts (between the tilt units) succeed too ({name})",
              f"off-grid / on-grid success {fmt_ci(ratio, pct=False, digits=2)}",
              "one-sample t, ratio > 0.8", st.ttest_1samp(ratio, 0.8, alternative="greater").pvalue,
              verdict(st.ttest_1samp(ratio, 0.8, alternative="greater").pvalue < ALPHA))
    return a, b, tables


# ---- SE4 ----------------------------------------------------------------------------------------

def directions(az, el):
    az, el = np.asarray(az, float), np.asarray(el, float)
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)


def angle(u, v):
    return np.degrees(np.arccos(np.clip(np.sum(u * v, axis=-1), -1.0, 1.0)))


def mode_directions(on, prefix):
    """Per location (grid_0, grid_1) and seed: the learned H mode as a direction (azimuth,
    elevation of the via-point offset), or the R mode as the direction of (bank, pitch)."""
    if prefix == "H":
        u = directions(on["H_mode_azimuth"], on["H_mode_elevation"])
    else:
        u = directions(on["R_mode_bank"], on["R_mode_pitch"])
    keys = sorted(on["key"].unique())
    locs = sorted({(int(round(a)), int(round(b))) for a, b in zip(on["grid_0"], on["grid_1"])})
    index = {k: i for i, k in enumerate(keys)}
    where = {l: j for j, l in enumerate(locs)}
    U = np.full((len(keys), len(locs), 3), np.nan)
    for (k, a, b), v in zip(zip(on["key"], np.rint(on["grid_0"]), np.rint(on["grid_1"])), u):
        U[index[k], where[(int(a), int(b))]] = v
    return U, locs


def corners(U, locs, prefix):
    """The two diagonals of opposite corners: per seed the angle between the corners' modes,
    against the spread of a corner's mode across seeds (mean angle between two seeds' modes
    there); Welch t, between > within."""
    n0 = max(a for a, _ in locs)
    n1 = max(b for _, b in locs)
    out = []
    for c1, c2 in (((0, 0), (n0, n1)), ((0, n1), (n0, 0))):
        i, j = locs.index(c1), locs.index(c2)
        between = angle(U[:, i], U[:, j])
        a, b = np.triu_indices(U.shape[0], k=1)
        within = np.concatenate([angle(U[a, i], U[b, i]), angle(U[a, j], U[b, j])])
        p = st.ttest_ind(between, within, equal_var=False, alternative="greater").pvalue
        out.append((c1, c2, between, within, p))
    return out


def location_dependence(U, n_perm=2000, seed=0):
    """Whether the learned modes depend on the location the same way in every seed: the mean
    angle between each location's across-seed mean direction and the grand mean, against its
    distribution when every seed's locations are shuffled independently (permutation test)."""
    def stat(V):
        m = V.mean(axis=0)
        m /= np.linalg.norm(m, axis=-1, keepdims=True)
        g = m.mean(axis=0)
        g /= np.linalg.norm(g)
        return float(np.mean(angle(m, g[None, :])))
    rng = np.random.default_rng(seed)
    obs = stat(U)
    null = np.array([stat(np.stack([V[rng.permutation(len(V))] for V in U]))
                     for _ in range(n_perm)])
    return obs, float(np.mean(null)), (1 + np.sum(null >= obs)) / (1 + n_perm)


def se4():
    res = load("se4")
    first, last = per_seed_tests(res)
    f, b = last["success_rate"].to_numpy(), first["success_rate"].to_numpy()
    ratio = f / b
    p = st.ttest_1samp(f - 3 * b, 0.0, alternative="greater").pvalue
    claim("SE4", "learns: final success at least 3 times the untrained network's",
          f"final {fmt_ci(f)} vs untrained {fmt_ci(b)}; ratio {fmt_ci(ratio, pct=False, digits=1)}",
          "one-sample t, final − 3 · untrained > 0", p, verdict(p < ALPHA))
    t = res.test_conditions(final=True)
    on = t[t["on_grid"] == 1]
    parts, ps, corner_ps = [], [], []
    for prefix, label in (("H", "H"), ("R", "R (bank, pitch)")):
        U, locs = mode_directions(on, prefix)
        obs, null, p = location_dependence(U)
        ps.append(p)
        pairs = corners(U, locs, prefix)
        corner_ps += [pc for *_, pc in pairs]
        diag = "; ".join(f"corners {c1}–{c2} {np.mean(b):.0f}° apart vs {np.mean(w):.0f}° across "
                         f"seeds (p = {fmt_p(pc)})" for c1, c2, b, w, pc in pairs)
        parts.append(f"{label}: location effect {obs:.0f}° vs {null:.0f}° when shuffled "
                     f"(p = {fmt_p(p)}); {diag}")
    claim("SE4", "the learned H (or R) mode changes with location (not one mode for the whole "
                 "grid: opposite corners differ beyond their spread across seeds)",
          " — ".join(parts), "permutation test over locations (H; R); Welch t per corner pair",
          min(ps), "reproduced" if min(ps) < ALPHA and min(corner_ps) < ALPHA else
          ("partly: a location effect common to the seeds, but no corner pair beyond the seeds' "
           "spread" if min(ps) < ALPHA else "not reproduced"))
    sm = ist.location_smoothness(t, h="mode")
    r = sm["smoothness_ratio"].to_numpy()
    p = st.ttest_1samp(r, 0.5, alternative="less").pvalue
    claim("SE4", "the H mode changes smoothly: neighbours' angle at most half the random pairs'",
          f"ratio {fmt_ci(r, pct=False, digits=2)} (neighbours {np.mean(sm['neighbour_angle_deg']):.0f}°, "
          f"random pairs {np.mean(sm['pair_angle_deg']):.0f}°); correlation with the object's "
          f"azimuth {fmt_ci(sm['corr_azimuth'], pct=False, digits=2)}, elevation "
          f"{fmt_ci(sm['corr_elevation'], pct=False, digits=2)}",
          "one-sample t, ratio < 0.5", p, verdict(p < ALPHA))
    per = t.groupby(["key", "on_grid"])["success_rate"].mean().unstack()
    off = (per[0] / per[1]).to_numpy()
    p = st.ttest_1samp(off, 0.8, alternative="greater").pvalue
    claim("SE4", "off-grid locations succeed too: at least 0.8 of on-grid success",
          f"off-grid / on-grid success {fmt_ci(off, pct=False, digits=2)}",
          "one-sample t, ratio > 0.8", p, verdict(p < ALPHA))
    return res, first, last, t, sm


# ---- Appendix 3 ---------------------------------------------------------------------------------

def appendix(name, key):
    res = load(name)
    first, last = per_seed_tests(res)
    # The hand-position layer at the end: a uniform p_H (mode probability 1 / |H|) means every
    # A->H weight is <= 0, nothing positively reinforced is represented there any more.
    tc = res.test_conditions(final=True).set_index("key")
    h_units = res.run(tc.index[0]).weight_shapes["W_AH"][0]
    rows = []
    for v, g in last.groupby(key):
        base = first.loc[g.index, "success_rate"].to_numpy()
        fin = g["success_rate"].to_numpy()
        p = st.ttest_rel(fin, base, alternative="greater").pvalue if np.any(fin != base) else 1.0
        rows.append({key: v, "final": fin, "untrained": base, "p": p,
                     "mean_E": g["mean_E"].to_numpy(),
                     "power": type_share(g, ["power"]),
                     "collapsed": int(np.sum(fin <= 2 * base)),
                     "h_uniform": int(np.sum(np.abs(tc.loc[g.index, "H_mode_p"] - 1.0 / h_units)
                                             < 1e-9)),
                     "h_single": int(np.sum(tc.loc[g.index, "H_mode_p"] > 0.999)),
                     "reach1": (tc.loc[g.index, "outcome_reach1_failed"]
                                / tc.loc[g.index, "trials"]).to_numpy()})
    return pd.DataFrame(rows).sort_values(key, ascending=(key != "negReinforcement"))


def appendix_claims(neg, cost):
    good = neg[(neg["negReinforcement"] >= -0.1) & (neg["negReinforcement"] <= 0.0)]
    ok = all(r["p"] < ALPHA for _, r in good.iterrows())
    claim("Appendix 3", "negReinforcement between −0.1 and 0 learns well",
          "; ".join(f"{r['negReinforcement']:g}: {fmt_ci(r['final'])}" for _, r in good.iterrows()),
          "paired t, final > untrained, each value", max(good["p"]), verdict(ok))
    # Where does a large negative reinforcement overwhelm learning: the values at which the
    # final success is no longer above the untrained network's (p >= 0.05), and the best value.
    means = {r["negReinforcement"]: float(np.mean(r["final"])) for _, r in neg.iterrows()}
    best = max(means, key=means.get)
    ref = neg[neg["negReinforcement"] == best]["final"].iloc[0]
    lower = []
    for _, r in neg.iterrows():
        if r["negReinforcement"] < best:
            lower.append((r["negReinforcement"],
                          st.ttest_ind(r["final"], ref, equal_var=False, alternative="less").pvalue))
    overwhelmed = [v for _, r in neg.iterrows() for v in [r["negReinforcement"]] if r["p"] >= ALPHA]
    collapsed = [(r["negReinforcement"], r["collapsed"]) for _, r in neg.iterrows() if r["collapsed"]]
    first_worse = max((v for v, p in lower if p < ALPHA), default=None)
    text = (f"best at {best:g} ({100 * means[best]:.1f} %); significantly below it from "
            f"{first_worse:g} on" if first_worse is not None else f"best at {best:g}")
    text += ("; no better than the untrained network at " + ", ".join(f"{v:g}" for v in overwhelmed)
             if overwhelmed else "; above the untrained network at every value")
    if collapsed:
        text += ("; seeds that learned nothing (final at most 2 × untrained): "
                 + ", ".join(f"{n} at {v:g}" for v, n in collapsed))
    uniform = [(r["negReinforcement"], r["h_uniform"]) for _, r in neg.iterrows() if r["h_uniform"]]
    single = [(r["negReinforcement"], r["h_single"]) for _, r in neg.iterrows() if r["h_single"]]
    n = len(neg["final"].iloc[0])
    text += ("; the hand-position layer ends uniform (every A→H weight ≤ 0) in "
             + ", ".join(f"{k} of {n} seeds at {v:g}" for v, k in uniform) if uniform else "")
    text += ("; all its mass on one unit in " + ", ".join(f"{k} at {v:g}" for v, k in single)
             if single else "")
    claim("Appendix 3", "a large negative reinforcement overwhelms the positively reinforced plans",
          text, "Welch t vs the best value; paired t vs untrained",
          min((p for _, p in lower), default=math.nan),
          "reproduced in the hand-position layer" if uniform else
          ("reproduced" if overwhelmed else "partly: worse, never overwhelmed"))
    mid = cost[(cost["costThreshold"] >= 0.5) & (cost["costThreshold"] <= 0.8)]
    learns = [r["costThreshold"] for _, r in mid.iterrows() if r["p"] < ALPHA]
    fails = [r["costThreshold"] for _, r in mid.iterrows() if r["p"] >= ALPHA]
    claim("Appendix 3", "a costThreshold between 0.5 and 0.8 gives good results",
          "; ".join(f"{r['costThreshold']:g}: {fmt_ci(r['final'])}"
                    + (f", E {np.nanmean(r['mean_E']):.2f}" if np.isfinite(r['mean_E']).any()
                       else "") for _, r in cost.iterrows()),
          "paired t, final > untrained, each value", max(mid["p"]),
          "reproduced" if not fails else
          ("not reproduced" if not learns else
           "partly: learns at " + ", ".join(f"{v:g}" for v in learns) + ", not at "
           + ", ".join(f"{v:g}" for v in fails)))


# ---- the per-experiment tables ------------------------------------------------------------------

def curve_table(name, res):
    t = res.test_curves()
    g = t.groupby("attempt")["success_rate"]
    lines = [f"| test at attempt | test success, mean [95 % CI] over {t['key'].nunique()} seeds |",
             "|---|---|"]
    for attempt, v in g:
        lines.append(f"| {attempt} | {fmt_ci(v.to_numpy())} |")
    return "\n".join(lines)


def mix_line(last):
    tot = last["successes"].sum()
    parts = ", ".join(f"{t} {100 * last[f'grasp_{t}'].sum() / tot:.0f} %" for t in TYPES)
    return f"successful final-test grasps, pooled over seeds: {parts} ({tot} grasps)"


def se3_table(tables):
    out = ["| tilt (deg) | grid | SE3a success | SE3b success | SE3a bank (deg) | SE3b bank (deg) |",
           "|---|---|---|---|---|---|"]
    a, b = tables["SE3a"], tables["SE3b"]
    for tilt in sorted(a["tilt"].round(1).unique()):
        ra = a[a["tilt"].round(1) == tilt]
        rb = b[b["tilt"].round(1) == tilt]
        grid = "on" if ra["on_grid"].iloc[0] == 1 else "off"
        out.append(f"| {tilt:g} | {grid} | {fmt_ci(ra['success_rate'])} | {fmt_ci(rb['success_rate'])} "
                   f"| {ra['bank'].mean():.1f} ± {ra['bank'].std():.1f} "
                   f"| {rb['bank'].mean():.1f} ± {rb['bank'].std():.1f} |")
    return "\n".join(out)


def appendix_table(df, key):
    out = [f"| {key} | final test success | untrained | p (final > untrained) | seeds at most 2 × untrained "
           f"| p_H uniform / on one unit | reach 1 failed | mean test E | power share |",
           "|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        e = np.nanmean(r["mean_E"]) if np.isfinite(r["mean_E"]).any() else math.nan
        power = fmt_ci(r["power"]) if np.isfinite(r["power"]).any() else "–"
        out.append(f"| {r[key]:g} | {fmt_ci(r['final'])} | {fmt_ci(r['untrained'])} | {fmt_p(r['p'])} "
                   f"| {r['collapsed']} of {len(r['final'])} | {r['h_uniform']} / {r['h_single']} "
                   f"| {fmt_ci(r['reach1'])} | {e:.2f} | {power} |")
    return "\n".join(out)


def main():
    se1a_res, _, se1a_last = se1("se1a", 0.80)
    se1b_res, _, se1b_last = se1("se1b", 0.60)
    se1b_palm_toward(se1b_res)
    se2_res, _, se2_last = se2(se1b_last)
    se3a_res, se3b_res, tables = se3()
    se4_res, _, se4_last, se4_t, se4_sm = se4()
    neg = appendix("appendix-negreinforcement", "negReinforcement")
    cost = appendix("appendix-costthreshold", "costThreshold")
    appendix_claims(neg, cost)

    print("## Claims\n")
    print("| experiment | claim (docs/MODEL.md §6) | measured, mean [95 % CI] over seeds | test "
          "| p | verdict |")
    print("|---|---|---|---|---|---|")
    for row in ROWS:
        print("| " + " | ".join(row) + " |")
    for name, res, last in (("SE1a", se1a_res, se1a_last), ("SE1b", se1b_res, se1b_last),
                            ("SE2", se2_res, se2_last)):
        print(f"\n### {name}\n\n{curve_table(name, res)}\n\n{mix_line(last)}.")
    _, l3a = per_seed_tests(se3a_res)
    _, l3b = per_seed_tests(se3b_res)
    print(f"\n### SE3a\n\n{curve_table('SE3a', se3a_res)}\n\n{mix_line(l3a)}.")
    print(f"\n### SE3b\n\n{curve_table('SE3b', se3b_res)}\n\n{mix_line(l3b)}.")
    print("\n### SE3: final test per tilt (on: the training tilts; off: between them and half a "
          "step beyond), the learned bank (R mode given the H and V modes, mean ± sd over "
          "seeds)\n")
    print(se3_table(tables))
    print(f"\n### SE4\n\n{curve_table('SE4', se4_res)}\n\n{mix_line(se4_last)}.\n")
    print("Per run, over the 100 grid locations (ilgm_analysis.stats.location_smoothness, H "
          "mode):\n")
    cols = ["replicate", "neighbour_angle_deg", "pair_angle_deg", "smoothness_ratio",
            "corr_azimuth", "corr_elevation"]
    print("| " + " | ".join(cols) + " |\n|" + "---|" * len(cols))
    for _, r in se4_sm.sort_values("replicate").iterrows():
        print("| " + " | ".join(f"{r[c]:.3g}" for c in cols) + " |")
    print("\n### Appendix 3: negReinforcement (SE1b)\n")
    print(appendix_table(neg, "negReinforcement"))
    print("\n### Appendix 3: costThreshold (SE1b)\n")
    print(appendix_table(cost, "costThreshold"))
    if FIGURES:
        import matplotlib
        matplotlib.use("Agg")
        from ilgm_analysis import figures as F
        os.makedirs(FIGURES, exist_ok=True)
        fig = F.condition_curves(ia.open_many([folder("se3a"), folder("se3b")]))
        fig.savefig(os.path.join(FIGURES, "se3_per_tilt.png"), dpi=110, bbox_inches="tight")
        fig = F.location_maps(load("se4"))
        fig.savefig(os.path.join(FIGURES, "se4_locations.png"), dpi=110, bbox_inches="tight")


if __name__ == "__main__":
    main()
