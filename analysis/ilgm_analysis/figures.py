"""Figures of a sweep (matplotlib; every function returns a ``matplotlib.figure.Figure`` built
without pyplot, so it works under Agg and in notebooks alike: ``fig.savefig("x.png")``, or end
a notebook cell with ``fig``).

- :func:`learning_curves` — babbling and test success per configuration, mean across seeds with
  a 95% CI band;
- :func:`final_success_heatmap` — final test success over two swept axes (one axis: axis ×
  replicate); :func:`heatmap_axes` says which axes it would use, or why none;
- :func:`hand_position_maps`, :func:`wrist_rotation_maps` — the learned H map (azimuth ×
  elevation, summed over radius) and R map (bank × pitch, summed over heading) at any snapshot
  and input condition, averaged over a configuration's seeds;
- :func:`grasp_type_mix` — grasp types of successful grasps per configuration (stacked bars);
- :func:`grasp_picture` — a stored final posture in 3D with the object;
- :func:`mode_vs_condition` — the most likely H/R values as a function of the input condition
  (SE3: bank vs tilt; SE4: over location).
"""

from __future__ import annotations

import math
import textwrap
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib import colormaps
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from . import kinematics as kin
from . import layers as lay
from . import objects as obj
from .results import Results, format_value
from .runfile import GRASP_TYPES, RunFile
from .stats import curve_statistics

GRASP_COLORS = {"power": "#4c72b0", "precision": "#dd8452", "side": "#55a868", "other": "#8c8c8c"}
FINGER_COLORS = {"thumb": "#c44e52", "index": "#dd8452", "middle": "#55a868", "ring": "#4c72b0",
                 "little": "#8172b3"}


def config_colors(n: int) -> List:
    cmap = colormaps["tab10"] if n <= 10 else colormaps["viridis"]
    return [cmap(i if n <= 10 else i / max(1, n - 1)) for i in range(n)]


# ---- learning curves ------------------------------------------------------------------------

def learning_curves(results: Results, confidence: float = 0.95, seed: int = 0) -> Figure:
    """Two panels: babbling success per block (x = block centre) and test success at each
    snapshot (x = attempts of learning done), one line per configuration: mean across seeds,
    band = Student-t CI of the mean (no band where a configuration has one seed)."""
    learn = curve_statistics(results, "learning", "success_rate", confidence, seed=seed)
    test = curve_statistics(results, "test", "success_rate", confidence, seed=seed)
    fig = Figure(figsize=(11.5, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, sharey=True)
    cfgs = results.configs
    colors = config_colors(len(cfgs))
    for (_, c), color in zip(cfgs.iterrows(), colors):
        for ax, df, x in ((ax1, learn, "mid_attempt"), (ax2, test, "attempt")):
            d = df[df["config"] == c["config"]]
            if d.empty:
                continue
            n = int(d["n"].max())
            ax.plot(d[x], d["mean"], color=color, marker="o", ms=3.5, lw=1.6,
                    label=f"{c['label']} (n={n})")
            ok = d["n"] >= 2
            if ok.any():
                ax.fill_between(d[x][ok], d["ci_low"][ok].clip(0, 1), d["ci_high"][ok].clip(0, 1),
                                color=color, alpha=0.18, lw=0)
    block = _first_config_value(results, "curve_block")
    ax1.set_title(f"babbling success per block of {block} attempts" if block else
                  "babbling success per block")
    ax2.set_title("test success (α = 0, learning off)")
    for ax in (ax1, ax2):
        ax.set_xlabel("attempts of learning")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
    ax1.set_ylabel("success rate")
    handles, labels = ax2.get_legend_handles_labels() or ax1.get_legend_handles_labels()
    if not handles:
        handles, labels = ax1.get_legend_handles_labels()
    if handles:
        ax2.legend(handles, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                   frameon=False)
    pct = int(round(confidence * 100))
    fig.suptitle(f"{results.sweep}: success across seeds (line = mean, band = {pct}% CI, "
                 f"Student t)", fontsize=11)
    return fig


def _first_config_value(results: Results, key: str):
    done = results.complete_runs
    if done.empty:
        return None
    return results.run(done["key"].iloc[0]).config.get(key)


# ---- final success heat map -----------------------------------------------------------------

def heatmap_axes(results: Results) -> Tuple[str, List[str], str]:
    """Which heat map a sweep gets: (mode, keys, note). mode ``"grid"``: keys = [x, y], two
    swept keys that each take several values and are not paired with each other (a zip
    partner is named in the axis label); ``"replicate"``: keys = [x], a single swept axis, shown
    as axis × replicate; ``"none"``: nothing is swept (note says so)."""
    cfgs = results.configs
    keys = [k for k in results.varied if cfgs[k].map(_key).nunique() > 1]
    chosen: List[str] = []
    for k in keys:
        if all(not _determines(cfgs, c, k) for c in chosen):
            chosen.append(k)
    if len(chosen) >= 2:
        extra = chosen[2:]
        note = "" if not extra else f"mean over the other swept keys ({', '.join(extra)})"
        return "grid", chosen[:2], note
    if len(chosen) == 1:
        return "replicate", chosen, ("a single swept axis: the heat map shows one cell per run "
                                     "(axis × replicate)")
    return "none", [], "nothing is swept in this sweep (one configuration): no heat map"


def _key(v):
    return tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else v


def _determines(cfgs: pd.DataFrame, a: str, b: str) -> bool:
    """True when the value of key a fixes the value of key b (a zip pair)."""
    return bool((cfgs.assign(_a=cfgs[a].map(_key), _b=cfgs[b].map(_key))
                 .groupby("_a")["_b"].nunique() <= 1).all())


def _partners(results: Results, key: str) -> List[str]:
    cfgs = results.configs
    return [k for k in results.varied if k != key and cfgs[k].map(_key).nunique() > 1
            and _determines(cfgs, key, k) and _determines(cfgs, k, key)]


def _axis_label(results: Results, key: str) -> str:
    p = _partners(results, key)
    return key + (f" (paired with {', '.join(p)})" if p else "")


def final_success_heatmap(results: Results, metric: str = "success_rate") -> Optional[Figure]:
    """Final test ``metric`` (mean over seeds) as a heat map over the axes of
    :func:`heatmap_axes`; None when nothing is swept."""
    mode, keys, note = heatmap_axes(results)
    if mode == "none":
        return None
    ft = results.final_test()
    fig = Figure(figsize=(7.2, 5.4), layout="constrained")
    ax = fig.subplots()
    if mode == "grid":
        xk, yk = keys
        xs = sorted(results.configs[xk].map(_key).unique(), key=_sort_key)
        ys = sorted(results.configs[yk].map(_key).unique(), key=_sort_key)
        M = np.full((len(ys), len(xs)), np.nan)
        N = np.zeros_like(M, dtype=int)
        if not ft.empty:
            g = ft.assign(_x=ft[xk].map(_key), _y=ft[yk].map(_key)).groupby(["_x", "_y"])[metric]
            for (xv, yv), s in g:
                M[ys.index(yv), xs.index(xv)] = s.mean()
                N[ys.index(yv), xs.index(xv)] = s.count()
        xlabels, ylabels = [format_value(v) for v in xs], [format_value(v) for v in ys]
        ax.set_xlabel(_axis_label(results, xk))
        ax.set_ylabel(_axis_label(results, yk))
        title = f"final test {metric.replace('_', ' ')}: mean over seeds"
    else:
        xk = keys[0]
        xs = sorted(results.configs[xk].map(_key).unique(), key=_sort_key)
        reps = sorted(results.runs["replicate"].unique())
        M = np.full((len(reps), len(xs)), np.nan)
        N = np.zeros_like(M, dtype=int)
        for _, r in ft.iterrows():
            M[reps.index(r["replicate"]), xs.index(_key(r[xk]))] = r[metric]
            N[reps.index(r["replicate"]), xs.index(_key(r[xk]))] = 1
        xlabels, ylabels = [format_value(v) for v in xs], [str(r) for r in reps]
        ax.set_xlabel(_axis_label(results, xk))
        ax.set_ylabel("replicate (seed)")
        title = f"final test {metric.replace('_', ' ')} of every run"
    vmax = 1.0 if metric == "success_rate" else np.nanmax(M) if np.isfinite(M).any() else 1.0
    im = ax.imshow(M, origin="lower", cmap="viridis", vmin=0.0, vmax=vmax, aspect="auto")
    ax.set_xticks(range(len(xlabels)), xlabels, rotation=30 if len(xlabels) > 6 else 0)
    ax.set_yticks(range(len(ylabels)), ylabels)
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            text = "no run" if N[i, j] == 0 else (f"{M[i, j]:.2f}" if mode == "replicate"
                                                 else f"{M[i, j]:.2f}\nn={N[i, j]}")
            light = np.isfinite(M[i, j]) and M[i, j] < 0.55 * vmax
            ax.text(j, i, text, ha="center", va="center", fontsize=8,
                    color="white" if light else "black")
    fig.colorbar(im, ax=ax, label=metric.replace("_", " "), shrink=0.9)
    ax.set_title(title + (f"\n({note})" if note else ""), fontsize=10)
    fig.suptitle(results.sweep, fontsize=11)
    return fig


def _sort_key(v):
    if isinstance(v, tuple):
        return (1, v)
    if isinstance(v, (bool, np.bool_)):
        return (0, int(v))
    if isinstance(v, (int, float, np.integer, np.floating)):
        return (0, float(v))
    return (2, str(v))


# ---- learned maps ---------------------------------------------------------------------------

def default_conditions(layers: lay.Layers, k: int = 4) -> List[int]:
    """Up to ``k`` condition numbers spread over the condition grid; [0] when A does not see
    the condition (every condition then gives the same map)."""
    n = len(layers.conditions)
    if not layers.sees_condition or n == 1:
        return [0]
    return sorted(set(int(round(x)) for x in np.linspace(0, n - 1, min(k, n))))


def condition_text(layers: lay.Layers, condition) -> str:
    """A short description of a condition ("tilt 30°", "object at az 10°, el −20°")."""
    row = layers.conditions.iloc[condition] if isinstance(condition, (int, np.integer)) else \
        pd.Series({**layers.conditions.iloc[0].to_dict(), **condition})
    if not layers.sees_condition:
        return "A blind to the condition" if layers.condition_kind != "none" else "object present"
    if layers.condition_kind == "tilt":
        return f"tilt {row['tilt_deg']:.0f}°"
    t = f"object at az {row['azimuth_deg']:.0f}°, el {row['elevation_deg']:.0f}°"
    if layers.A.shape[2] > 1:
        t += f", d {row['distance_mu']:.0f}"
    return t


def mean_distribution(results: Results, config: str, which: str, snapshot: int = -1,
                      condition=0, given="mode") -> Tuple[np.ndarray, lay.Layers, int]:
    """The distribution ``which`` ("H" or "R") averaged over the complete seeds of a
    configuration at ``snapshot``: (array of the layer grid's shape, layers, seeds used)."""
    keys = results.complete_runs[results.complete_runs["config"] == config]["key"]
    acc, layers, n = None, None, 0
    for key in keys:
        rf = results.run(key)
        if rf.n_snapshots == 0:
            continue
        layers = lay.layers_of(rf.config)
        W = rf.weights(snapshot)
        p = (lay.hand_position(W, layers, condition) if which == "H"
             else lay.wrist_rotation(W, layers, condition, given))
        acc = p if acc is None else acc + p
        n += 1
    if n == 0:
        raise ValueError(f"configuration {config} has no complete run with weight snapshots")
    return acc / n, layers, n


def _edges(values: np.ndarray) -> np.ndarray:
    v = np.asarray(values, float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[:-1] + v[1:]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def _map_figure(panels, xlabel, ylabel, title) -> Figure:
    """panels: list of rows (one per configuration); each row a list of (M [nx, ny], xvals,
    yvals, subtitle), one per condition. When every row has one panel (A blind to the
    condition), the configurations are laid out side by side, up to 4 per row."""
    if all(len(r) == 1 for r in panels) and len(panels) > 1:
        flat = [r[0] for r in panels]
        ncols = min(4, len(flat))
        panels = [flat[i:i + ncols] for i in range(0, len(flat), ncols)]
    nrows = len(panels)
    ncols = max(len(r) for r in panels)
    fig = Figure(figsize=(max(7.0, 3.3 * ncols + 1.4), 3.1 * nrows + 1.0), layout="constrained")
    axes = np.atleast_2d(fig.subplots(nrows, ncols, squeeze=False))
    vmax = max(float(np.nanmax(M)) for row in panels for (M, *_r) in row) or 1.0
    mesh = None
    for i, row in enumerate(panels):
        for j in range(ncols):
            ax = axes[i, j]
            if j >= len(row):
                ax.set_visible(False)
                continue
            M, xv, yv, sub = row[j]
            mesh = ax.pcolormesh(_edges(xv), _edges(yv), M.T, cmap="magma", vmin=0, vmax=vmax,
                                 shading="flat")
            a, b = np.unravel_index(int(np.nanargmax(M)), M.shape)
            ax.plot(xv[a], yv[b], marker="+", color="cyan", ms=10, mew=2)
            ax.set_title(sub, fontsize=8.5)
            ax.set_xlabel(xlabel, fontsize=8.5)
            ax.set_ylabel(ylabel, fontsize=8.5)
            ax.tick_params(labelsize=7.5)
    fig.colorbar(mesh, ax=axes, label="probability (+ = most likely unit)", shrink=0.85)
    fig.suptitle(textwrap.fill(title, 95), fontsize=10.5)
    return fig


def _short(label: str) -> str:
    """A configuration label with one varied key per line (for small panels)."""
    return label.replace(", ", "\n")


def _configs_to_map(results: Results, configs, max_configs: int) -> List[str]:
    if configs is None:
        configs = list(results.configs.loc[results.configs["complete"] > 0, "config"])
    return list(configs)[:max_configs]


def hand_position_maps(results: Results, snapshot: int = -1, conditions=None, configs=None,
                       max_configs: int = 6) -> Figure:
    """The learned Hand Position map p_H = N(W_AH·a) over azimuth × elevation (summed over
    radius), rows = configurations, columns = input conditions (default
    :func:`default_conditions`), averaged over each configuration's seeds."""
    panels = []
    labels = results.configs.set_index("config")["label"]
    attempt = None
    for cfg in _configs_to_map(results, configs, max_configs):
        layers = lay.layers_of(results.config_of(cfg))
        row = []
        for cond in (conditions if conditions is not None else default_conditions(layers)):
            p, layers, n = mean_distribution(results, cfg, "H", snapshot, cond)
            H = layers.H
            row.append((p.sum(axis=2), H.values[0], H.values[1],
                        f"{_short(labels[cfg])}\n{condition_text(layers, cond)} (n={n})"))
        panels.append(row)
        attempt = _snapshot_attempt(results, cfg, snapshot)
    title = ("Hand Position map p_H = N(W_AH·a), summed over radius"
             + (f", weights at attempt {attempt}" if attempt is not None else ""))
    return _map_figure(panels, "azimuth (deg)", "elevation (deg)", title)


def wrist_rotation_maps(results: Results, snapshot: int = -1, conditions=None, configs=None,
                        given="mode", max_configs: int = 6) -> Figure:
    """The learned Wrist Rotation map over bank × pitch (summed over heading). ``given =
    "mode"``: p_R conditioned on the most likely H and V units (MODEL.md §5.2, what the learner
    would do with its preferred hand position); ``"none"``: N(W_AR·a) alone. Raises ValueError
    when the sweep has no R layer (SE1a)."""
    panels = []
    labels = results.configs.set_index("config")["label"]
    attempt = None
    for cfg in _configs_to_map(results, configs, max_configs):
        layers = lay.layers_of(results.config_of(cfg))
        if not layers.has_R:
            raise ValueError(f"configuration {labels[cfg]} has no R layer (automatic hand "
                             f"orientation, SE1a): no wrist rotation map")
        row = []
        for cond in (conditions if conditions is not None else default_conditions(layers)):
            p, layers, n = mean_distribution(results, cfg, "R", snapshot, cond, given)
            R = layers.R
            row.append((p.sum(axis=2), R.values[0], R.values[1],
                        f"{_short(labels[cfg])}\n{condition_text(layers, cond)} (n={n})"))
        panels.append(row)
        attempt = _snapshot_attempt(results, cfg, snapshot)
    what = ("p_R = N(N(W_AR·a) ⊙ N(W_HR·h*) ⊙ N(W_VR·v*)) at the most likely H and V units h*, v*"
            if given == "mode" else "N(W_AR·a) alone (not conditioned on H and V)"
            if given == "none" else f"p_R given H, V units {given}")
    title = (f"Wrist Rotation map {what}, summed over heading"
             + (f", weights at attempt {attempt}" if attempt is not None else ""))
    return _map_figure(panels, "bank (deg)", "pitch (deg)", title)


def _snapshot_attempt(results: Results, cfg: str, snapshot: int):
    keys = results.complete_runs[results.complete_runs["config"] == cfg]["key"]
    for k in keys:
        a = results.run(k).snapshot_attempts()
        if a.size:
            return int(a[snapshot])
    return None


def mode_table(results: Results, snapshot: int = -1, configs=None) -> pd.DataFrame:
    """Per complete run × input condition: the condition's placement and the most likely
    H unit (azimuth, elevation, radius of the via point), V value and, where there is an R
    layer, the most likely R unit given them (bank, pitch, heading), plus the expected bank
    E[bank] under that p_R. One row per (run, condition)."""
    rows = []
    runs = results.complete_runs
    if configs is not None:
        runs = runs[runs["config"].isin(list(configs))]
    for _, r in runs.iterrows():
        rf = results.run(r["key"])
        if rf.n_snapshots == 0:
            continue
        layers = lay.layers_of(rf.config)
        W = rf.weights(snapshot)
        for cond in range(len(layers.conditions)):
            m = lay.mode_units(W, layers, cond)
            row = {"key": r["key"], "config": r["config"], "replicate": r["replicate"],
                   "condition": cond, **layers.conditions.iloc[cond].to_dict(),
                   "H_azimuth": m["H"]["azimuth"], "H_elevation": m["H"]["elevation"],
                   "H_radius": m["H"]["radius"], "V_v": m["V"]["v"]}
            if "R" in m:
                pR = lay.wrist_rotation(W, layers, cond, (m["h_unit"], m["v_unit"]))
                bank = layers.R.values[0]
                row.update(R_bank=m["R"]["bank"], R_pitch=m["R"]["pitch"],
                           R_heading=m["R"]["heading"],
                           R_bank_mean=float((pR.sum(axis=(1, 2)) * bank).sum()))
            rows.append(row)
    df = pd.DataFrame(rows)
    if not df.empty:
        df = results.configs[["config", "label"]].merge(df, on="config")
    return df


def mode_vs_condition(results: Results, x: str = "tilt_deg", y: str = "R_bank",
                      snapshot: int = -1, table: Optional[pd.DataFrame] = None) -> Figure:
    """A learned parameter (``y``, a column of :func:`mode_table`) against a condition
    coordinate (``x``), one line per configuration (mean over seeds, seeds as dots). With
    x = tilt_deg, y = R_bank_mean this is SE3's "bank follows the tilt"."""
    t = mode_table(results, snapshot) if table is None else table
    fig = Figure(figsize=(7.5, 4.6), layout="constrained")
    ax = fig.subplots()
    if t.empty or y not in t:
        ax.text(0.5, 0.5, f"no {y} in these runs", ha="center", transform=ax.transAxes)
        return fig
    for (cfg, g), color in zip(t.groupby("config", sort=False),
                               config_colors(t["config"].nunique())):
        m = g.groupby(x)[y].mean()
        ax.plot(m.index, m.values, color=color, marker="o", label=g["label"].iloc[0])
        ax.scatter(g[x], g[y], color=color, s=10, alpha=0.4)
    ax.set_xlabel(x.replace("_deg", " (deg)").replace("_mu", " (mu)"))
    ax.set_ylabel(y.replace("_", " ") + (" (deg)" if "bank" in y or "pitch" in y or
                                          "azimuth" in y or "elevation" in y else ""))
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, frameon=False)
    ax.set_title(f"learned {y.replace('_', ' ')} vs {x.replace('_', ' ')} (line = mean over "
                 f"seeds, dots = seeds)", fontsize=10)
    return fig


def location_maps(results: Results, values: Sequence[str] = ("H_azimuth", "R_bank_mean"),
                  config: Optional[str] = None, snapshot: int = -1,
                  table: Optional[pd.DataFrame] = None) -> Figure:
    """SE4: learned parameters over the object's location grid (azimuth × elevation), mean
    over seeds of one configuration (default the first)."""
    t = mode_table(results, snapshot) if table is None else table
    if t.empty:
        raise ValueError("no complete run with weights")
    config = config or t["config"].iloc[0]
    t = t[t["config"] == config]
    values = [v for v in values if v in t]
    fig = Figure(figsize=(4.6 * len(values) + 0.6, 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(values)))
    for ax, v in zip(axes, values):
        m = t.groupby(["azimuth_deg", "elevation_deg"])[v].mean().unstack()
        mesh = ax.pcolormesh(_edges(m.index.to_numpy()), _edges(m.columns.to_numpy()),
                             m.to_numpy().T, cmap="coolwarm", shading="flat")
        fig.colorbar(mesh, ax=ax, label=v.replace("_", " ") + " (deg)", shrink=0.85)
        ax.set_xlabel("object azimuth (deg)")
        ax.set_ylabel("object elevation (deg)")
        ax.set_title(v.replace("_", " "), fontsize=10)
    fig.suptitle(f"{t['label'].iloc[0]}: learned modes over object location (mean over "
                 f"{t['key'].nunique()} seeds)", fontsize=10.5)
    return fig


# ---- grasp types ----------------------------------------------------------------------------

def grasp_counts(results: Results) -> pd.DataFrame:
    """Successful grasps by type per configuration: babbling (all blocks) and final test,
    summed over seeds. Columns config, label, phase, power, precision, side, other, total."""
    cols = [f"grasp_{g}" for g in GRASP_TYPES]
    rows = []
    for phase, df in (("babbling", results.curves()), ("final test", results.final_test())):
        if df.empty:
            continue
        s = df.groupby("config", sort=False)[cols].sum()
        for cfg, r in s.iterrows():
            row = {"config": cfg, "phase": phase}
            row.update({g: int(r[f"grasp_{g}"]) for g in GRASP_TYPES})
            row["total"] = sum(row[g] for g in GRASP_TYPES)
            rows.append(row)
    out = pd.DataFrame(rows, columns=["config", "phase"] + GRASP_TYPES + ["total"])
    return results.configs[["config", "label"]].merge(out, on="config")


def grasp_type_mix(results: Results) -> Figure:
    """Stacked horizontal bars: the share of each grasp type among the successful grasps of
    each configuration, in babbling (all attempts) and in the final test; n = successful
    grasps counted."""
    counts = grasp_counts(results)
    phases = [p for p in ("babbling", "final test") if p in set(counts["phase"])] or ["babbling"]
    labels = list(results.configs["label"])
    fig = Figure(figsize=(11, max(3.2, 0.55 * len(labels) + 2.0)), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(phases), sharey=True))
    for ax, phase in zip(axes, phases):
        c = counts[counts["phase"] == phase].set_index("label").reindex(labels)
        left = np.zeros(len(labels))
        total = c["total"].fillna(0).to_numpy()
        for g in GRASP_TYPES:
            share = np.where(total > 0, c[g].fillna(0).to_numpy() / np.maximum(total, 1), 0.0)
            ax.barh(range(len(labels)), share, left=left, color=GRASP_COLORS[g], label=g,
                    height=0.7)
            left += share
        for i, n in enumerate(total):
            ax.text(1.01, i, f"n={int(n)}", va="center", fontsize=8)
        ax.set_xlim(0, 1.12)
        ax.set_xticks([0, 0.25, 0.5, 0.75, 1.0])
        ax.set_xlabel("share of successful grasps")
        ax.set_title(phase, fontsize=10)
    axes[0].invert_yaxis()  # shared y axis: invert once, first configuration on top
    axes[0].set_yticks(range(len(labels)), labels, fontsize=8)
    axes[-1].legend(loc="upper left", bbox_to_anchor=(1.08, 1.0), frameon=False, fontsize=8)
    fig.suptitle(f"{results.sweep}: grasp types of successful grasps (MODEL.md §6), summed over "
                 f"seeds", fontsize=10.5)
    return fig


# ---- 3D grasp picture -----------------------------------------------------------------------

def representative_sample(post: pd.DataFrame) -> int:
    """Position of the posture to picture among ``post`` (one run's stored postures): the
    lowest-E one of the grasp type stored most often (ties: the type listed first in
    GRASP_TYPES), so the picture shows the kind of grasp the run learned rather than one rare
    grasp that happened to be the most stable."""
    types = post["grasp_type"].astype(str).to_numpy()
    counts = {t: int((types == t).sum()) for t in GRASP_TYPES}
    common = max(GRASP_TYPES, key=lambda t: (counts[t], -GRASP_TYPES.index(t)))
    positions = np.flatnonzero(types == common)
    if positions.size == 0:  # no typed grasp: fall back to the lowest E overall
        return int(post["E"].to_numpy().argmin())
    return int(positions[post["E"].to_numpy()[positions].argmin()])


def best_posture(results: Results) -> Tuple[RunFile, int]:
    """A run and posture sample to picture: the configuration with the highest mean final test
    success, its first run with postures, and in it the lowest-E posture of its most frequent
    grasp type (representative_sample). Raises ValueError when no run holds a posture (no
    successful grasp was recorded)."""
    ft = results.final_test()
    order = (ft.groupby("config")["success_rate"].mean().sort_values(ascending=False).index
             if not ft.empty else results.configs["config"])
    for cfg in list(order) + list(results.configs["config"]):
        for key in results.complete_runs[results.complete_runs["config"] == cfg]["key"]:
            rf = results.run(key)
            if rf.n_postures > 0:
                return rf, representative_sample(rf.postures())
    raise ValueError("no run holds a final posture (no successful grasp was recorded)")


def grasp_picture(rf: RunFile, sample: Optional[int] = None, label: str = "") -> Figure:
    """A stored final posture of a successful grasp in 3D: the object as its primitive, placed
    as recorded; upper arm and forearm, the 11 phalanx segments as thick lines (drawn to the
    capsule radius on the close-up's scale), the palm as a polygon. Left: the whole arm from the
    shoulder; right: a close-up of the hand. ``sample`` defaults to the lowest-E posture."""
    post = rf.postures()
    if post.empty:
        raise ValueError(f"{rf.path}: no posture samples (no successful grasp recorded)")
    if sample is None:
        sample = int(post["E"].to_numpy().argmin())
    row = post.iloc[sample]
    geo = kin.HandGeometry.from_config(rf.config)
    pose = kin.forward_kinematics(row, geo)
    model = obj.ObjectModel.from_config(rf.config)
    opose = obj.place_from_posture(model, row)
    fig = Figure(figsize=(12, 6.0), layout="constrained")
    views = [("whole arm", None), ("close-up of the hand", None)]
    hand_pts = np.array([p for s in pose.segments.values() for p in s] + [pose.wrist])
    for k, (name, _) in enumerate(views):
        # Draw in call order (object first, hand on top): mplot3d's depth sort of whole
        # collections often hides the fingers inside a transparent object.
        ax = fig.add_subplot(1, 2, k + 1, projection="3d", computed_zorder=False)
        if k == 0:
            pts = np.vstack([hand_pts, [pose.shoulder, pose.elbow], opose.centre[None, :]])
            half = 0.5 * np.ptp(pts, axis=0).max() + 80
            centre = (pts.max(axis=0) + pts.min(axis=0)) / 2
        else:
            pts = np.vstack([hand_pts, opose.centre[None, :]])
            half = 0.5 * np.ptp(pts, axis=0).max() + 40
            centre = (pts.max(axis=0) + pts.min(axis=0)) / 2
        scale = 290.0 / half  # points per mu, roughly, for line widths
        _draw_object(ax, model, opose)
        _draw_arm_hand(ax, pose, geo, scale, whole=(k == 0))
        for i, lim in enumerate((ax.set_xlim, ax.set_ylim, ax.set_zlim)):
            lim(centre[i] - half, centre[i] + half)
        ax.set_box_aspect((1, 1, 1))
        ax.set_xlabel("x forward (mu)", fontsize=8)
        ax.set_ylabel("y left (mu)", fontsize=8)
        ax.set_zlabel("z up (mu)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.view_init(elev=18 if k == 0 else 25, azim=-60 if k == 0 else -35)
        ax.set_title(name, fontsize=10)
    gt = str(row["grasp_type"])
    tilt = math.degrees(float(row["object_tilt"]))
    fig.suptitle(
        f"{gt} grasp of the {model.describe()} (tilt {tilt:.0f}°), E = {float(row['E']):.3f}, "
        f"attempt {int(row['attempt'])}\nrun {rf.key}" + (f" — {label}" if label else ""),
        fontsize=10.5)
    handles = [_line_handle(FINGER_COLORS[f], f) for f in FINGER_COLORS]
    fig.legend(handles=handles, loc="lower center", ncol=5, frameon=False, fontsize=8)
    return fig


def _line_handle(color, label):
    from matplotlib.lines import Line2D
    return Line2D([0], [0], color=color, lw=4, label=label)


def _draw_object(ax, model: obj.ObjectModel, pose: obj.ObjectPose) -> None:
    for X, Y, Z in obj.surface_mesh(model, pose):
        ax.plot_surface(X, Y, Z, color="#9ecae1", alpha=0.35, linewidth=0.2,
                        edgecolor="#6baed6", shade=True)


def _draw_arm_hand(ax, pose: kin.Pose, geo: kin.HandGeometry, scale: float, whole: bool) -> None:
    arm_w = max(2.0, min(14.0, 40.0 * scale))
    if whole:
        arm = np.array([pose.shoulder, pose.elbow, pose.wrist])
    else:  # the close-up shows the last 150 mu of the forearm only (3D axes do not clip)
        back = pose.elbow - pose.wrist
        arm = np.array([pose.wrist + back * min(1.0, 150.0 / np.linalg.norm(back)), pose.wrist])
    ax.plot(*arm.T, color="#7f7f7f", lw=arm_w, solid_capstyle="round", alpha=0.9)
    ax.scatter(*arm.T, color="#333333", s=12)
    if whole:
        ax.text(*pose.shoulder, " shoulder", fontsize=7)
    palm = Poly3DCollection([pose.palm_polygon()], facecolor="#e6b89c", edgecolor="#a0522d",
                            alpha=0.75)
    ax.add_collection3d(palm)
    width = max(1.5, min(16.0, 2 * geo.phalanx_radius * scale))
    for name, (a, b) in pose.segments.items():
        finger = name.split("_")[0]
        ax.plot(*np.array([a, b]).T, color=FINGER_COLORS[finger], lw=width,
                solid_capstyle="round")
    joints = np.array([s[0] for s in pose.segments.values()])
    ax.scatter(*joints.T, color="black", s=4)
    # Palm normal p from the palm centre (the side the fingers close toward).
    c = pose.palm_centre
    ax.quiver(*c, *(pose.p * 80), color="#a0522d", lw=1.2, arrow_length_ratio=0.25)
