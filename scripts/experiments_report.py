#!/usr/bin/python3
"""Tables for docs/EXPERIMENTS.md from results/paper-<preset>/ (summary.csv and the run files).

    /usr/bin/python3 scripts/experiments_report.py [results]     (prints Markdown to stdout)

Per preset: babbling and test success per block/snapshot (mean +- sd over the seeds, from
summary.csv), the grasp-type mix of successful grasps (babbling, all blocks; final test), and
for SE3a/SE3b the learned bank per tilt (A->R weights), for SE4 the learned H mode per object
location (A->H weights), both from the final weight snapshot of every run file.
"""
import csv
import glob
import math
import os
import sys
from collections import defaultdict

import h5py
import numpy as np

ROOT = sys.argv[1] if len(sys.argv) > 1 else "results"
PRESETS = ["se1a", "se1b", "se2", "se3a", "se3b", "se4"]
TYPES = ["power", "precision", "side", "other"]


def summary(preset):
    rows = defaultdict(dict)  # (curve, step) -> metric -> (mean, sd, n)
    with open(os.path.join(ROOT, f"paper-{preset}", "summary.csv")) as f:
        for r in csv.DictReader(f):
            rows[(r["curve"], int(r["step"]))][r["metric"]] = (
                float(r["mean"]), float(r["sd"]), int(r["n"]))
    return rows


def pct(m):
    return f"{100 * m[0]:.1f} ± {100 * m[1]:.1f}"


def positive_softmaxless(x):
    x = np.maximum(x, 0.0)
    s = x.sum()
    return x / s if s > 0 else np.full_like(x, 1.0 / len(x))


def runs(preset):
    return sorted(glob.glob(os.path.join(ROOT, f"paper-{preset}", "runs", "*.h5")))


def report(preset):
    rows = summary(preset)
    learn = sorted(s for c, s in rows if c == "learning")
    test = sorted(s for c, s in rows if c == "test")
    n = rows[("test", test[-1])]["success_rate"][2]
    print(f"### {preset.upper()} ({n} seeds)\n")
    print("| block | first attempt | babbling success % |\n|---|---|---|")
    for s in learn:
        r = rows[("learning", s)]
        print(f"| {s} | {int(r['first_attempt'][0])} | {pct(r['success_rate'])} |")
    print("\n| test at attempt | test success % |\n|---|---|")
    for s in test:
        r = rows[("test", s)]
        print(f"| {int(r['attempt'][0])} | {pct(r['success_rate'])} |")
    # Grasp-type mix of the successful grasps (counts summed over blocks, mean over seeds).
    bab = {t: sum(rows[("learning", s)][f"grasp_{t}"][0] for s in learn) for t in TYPES}
    fin = {t: rows[("test", test[-1])][f"grasp_{t}"][0] for t in TYPES}

    def mix(d):
        tot = sum(d.values())
        return ", ".join(f"{t} {100 * d[t] / tot:.0f}%" for t in TYPES) if tot else "none"

    print(f"\nSuccessful grasps by type — babbling (all blocks): {mix(bab)}; "
          f"final test: {mix(fin)}.\n")


def se3_bank(preset):
    """Learned bank per tilt: the A->R distribution for each tilt unit, summed over pitch."""
    print(f"Learned wrist bank per tilt ({preset.upper()}, final A->R weights; mean of the "
          "p(bank) distribution, deg, mean ± sd over seeds):\n")
    per_tilt = defaultdict(list)
    for path in runs(preset):
        with h5py.File(path, "r") as f:
            W = f["weights/W_AR"][-1]  # (R, A)
            import json
            cfg = json.loads(f["config_json"][()])
        nb, npi, nh = cfg["hand_rotBANK_code_len"], cfg["hand_rotPITCH_code_len"], cfg["hand_rotHEADING_code_len"]
        banks = np.linspace(10.0, -180.0, nb)
        ntilt = cfg["tilt_code_len"]
        tilts = np.linspace(cfg["minTILT"], cfg["maxTILT"], ntilt)
        for t in range(ntilt):
            a = min(t, W.shape[1] - 1)  # SE3a: one A unit for every tilt
            p = positive_softmaxless(W[:, a]).reshape(nb, npi, nh).sum(axis=(1, 2))
            per_tilt[tilts[t]].append(float((p * banks).sum()))
    print("| tilt (deg) | mean learned bank (deg) |\n|---|---|")
    for t in sorted(per_tilt):
        v = per_tilt[t]
        print(f"| {t:.0f} | {np.mean(v):.1f} ± {np.std(v, ddof=1) if len(v) > 1 else 0:.1f} |")
    print()


def se4_modes():
    """Learned H mode (argmax of A->H) per object location, correlated with the location."""
    import json
    print("Learned hand-position mode per object location (SE4, final A->H weights):\n")
    corr_az, corr_el, n_distinct = [], [], []
    for path in runs("se4"):
        with h5py.File(path, "r") as f:
            W = f["weights/W_AH"][-1]  # (H, A)
            cfg = json.loads(f["config_json"][()])
        nm, npar = cfg["hand_locMER_code_len"], cfg["hand_locPAR_code_len"]
        h_az = np.repeat(np.linspace(-30, 90, nm), npar * cfg["hand_locRAD_code_len"])
        h_el = np.tile(np.repeat(np.linspace(-60, 60, npar), cfg["hand_locRAD_code_len"]), nm)
        na = W.shape[1]
        side = int(round(math.sqrt(na)))
        o_az = np.repeat(np.linspace(-45, 45, side), side)
        o_el = np.tile(np.linspace(-45, 45, side), side)
        modes = W.argmax(axis=0)
        n_distinct.append(len(set(modes.tolist())))
        corr_az.append(np.corrcoef(o_az, h_az[modes])[0, 1] if np.std(h_az[modes]) > 0 else 0.0)
        corr_el.append(np.corrcoef(o_el, h_el[modes])[0, 1] if np.std(h_el[modes]) > 0 else 0.0)
    print(f"- distinct H modes over the {na} locations: {np.mean(n_distinct):.1f} ± "
          f"{np.std(n_distinct, ddof=1):.1f} (mean ± sd over seeds)")
    print(f"- correlation of the mode's azimuth with the object azimuth: {np.mean(corr_az):.2f} ± "
          f"{np.std(corr_az, ddof=1):.2f}; of its elevation with the object elevation: "
          f"{np.mean(corr_el):.2f} ± {np.std(corr_el, ddof=1):.2f}\n")


if __name__ == "__main__":
    for p in PRESETS:
        if not os.path.isdir(os.path.join(ROOT, f"paper-{p}")):
            continue
        report(p)
        if p in ("se3a", "se3b"):
            se3_bank(p)
        if p == "se4":
            se4_modes()
