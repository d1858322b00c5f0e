"""Figures of a sweep (matplotlib; every function returns a ``matplotlib.figure.Figure`` built
without pyplot, so it works under Agg and in notebooks alike: ``fig.savefig("x.png")``, or end
a notebook cell with ``fig``).

- :func:`learning_curves` — babbling and test success, colour = the levels of the design's
  first factor, a row of panels per combination of the others; mean across seeds, each seed's
  points and a 95% bootstrap band, a warning below 3 seeds;
- :func:`final_success_heatmap` — final test success over two swept axes, a panel per
  combination of further swept keys (one axis: axis × replicate); :func:`heatmap_axes` says
  which axes it would use, or why none;
- :func:`hand_position_maps`, :func:`wrist_rotation_maps` — the learned H map (azimuth ×
  elevation, summed over radius) and R map (bank × pitch, summed over heading) at any snapshot
  and input condition, averaged over a configuration's seeds;
- :func:`grasp_type_mix` — grasp types of successful grasps per configuration: mean of the
  seeds' shares and each seed's share;
- :func:`grasp_picture` — a stored final posture in 3D with the object;
- :func:`condition_curves` — final test success and learned wrist bank per input condition
  against the object tilt (SE3), mean across seeds with bootstrap intervals, off-grid
  conditions as open markers;
- :func:`location_maps` — final test success over the object's location grid and the learned
  via-point direction per location as arrows (SE4);
- :func:`mode_table` — the most likely H/V/R units per run and condition recomputed from the
  weight snapshots (any snapshot; the engine stores the same per test evaluation in
  ``/test_conditions``, which the two figures above read).
"""

from __future__ import annotations

import math
import textwrap
from typing import Dict, List, Optional, Tuple

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib import colormaps
from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from . import layers as lay
from . import objects as obj
from .results import Results, format_value
from .runfile import GRASP_TYPES, SEGMENT_NAMES, RunFile
from .stats import curve_statistics

GRASP_COLORS = {"power": "#4c72b0", "precision": "#dd8452", "side": "#55a868", "other": "#8c8c8c"}
FINGER_COLORS = {"thumb": "#c44e52", "index": "#dd8452", "middle": "#55a868", "ring": "#4c72b0",
                 "little": "#8172b3"}


def config_colors(n: int) -> List:
    """n categorical colours: tab10, then tab20, then tab20 again. A sequential map would
    make neighbouring configurations look alike and suggest an order they need not have."""
    cmap = colormaps["tab10"] if n <= 10 else colormaps["tab20"]
    return [cmap(i % cmap.N) for i in range(n)]


def _facets(results: Results):
    """(hue, facets): the first factor of the design (stats.design_factors) to colour by, and
    one entry per combination of the other factors' levels (a panel each), as (title,
    configuration hashes). Every varied key is thus either a colour or a panel: nothing is
    averaged over a key that the figure does not show."""
    from .stats import design_factors
    cfgs = results.configs[results.configs["complete"] > 0]
    factors = design_factors(results)
    hue = factors[0][0] if factors else None
    rest = [f[0] for f in factors[1:]]
    combos = [tuple(_key(r[k]) for k in rest) for _, r in cfgs.iterrows()]
    facets = []
    for combo in dict.fromkeys(combos):
        title = ", ".join(f"{k}={format_value(v)}" for k, v in zip(rest, combo))
        facets.append((title, [c for c, cc in zip(cfgs["config"], combos) if cc == combo]))
    return hue, facets


# ---- learning curves ------------------------------------------------------------------------

def learning_curves(results: Results, confidence: float = 0.95, seed: int = 0) -> Figure:
    """Babbling success per block (x = block centre; left) and test success at each snapshot
    (x = attempts of learning done; right). Colour: the levels of the design's first factor
    (categorical palette); one row of panels per combination of the other factors' levels.
    Per configuration and step: the mean across seeds (line), each seed's value (small points
    just beside it) and a ``confidence`` percentile-bootstrap interval over seeds (band; it
    stays within [0, 1], and is not drawn for one seed). Below 3 seeds a red warning names the
    configurations: with so few seeds the band says little."""
    learn = curve_statistics(results, "learning", "success_rate", confidence, seed=seed)
    test = curve_statistics(results, "test", "success_rate", confidence, seed=seed)
    raw = {"learning": results.curves(config_keys=False),
           "test": results.test_curves(config_keys=False)}
    if not raw["learning"].empty:
        raw["learning"] = raw["learning"].assign(
            _x=raw["learning"]["first_attempt"] + raw["learning"]["attempts"] / 2.0)
    if not raw["test"].empty:
        raw["test"] = raw["test"].assign(_x=raw["test"]["attempt"])
    hue, facets = _facets(results)
    cfgs = results.configs.set_index("config")
    levels = (list(dict.fromkeys(cfgs[hue].map(_key))) if hue else [None])
    colors = dict(zip(levels, config_colors(len(levels))))
    nrows = max(1, len(facets))
    fig = Figure(figsize=(12.0, 3.9 * nrows + 0.9), layout="constrained")
    axes = np.atleast_2d(fig.subplots(nrows, 2, sharey=True, squeeze=False))
    seeds = {}
    block = _first_config_value(results, "curve_block")
    for row, (ftitle, members) in zip(axes, facets or [("", [])]):
        for ax, name, df, x in ((row[0], "learning", learn, "mid_attempt"),
                                (row[1], "test", test, "attempt")):
            step = max(1.0, float(np.nanmin(np.diff(np.unique(df[x])))) if df[x].nunique() > 1
                       else 1.0) if len(df) else 1.0
            for k, cfg in enumerate(members):
                level = _key(cfgs.loc[cfg, hue]) if hue else None
                color = colors[level]
                d = df[df["config"] == cfg]
                if d.empty:
                    continue
                n = int(d["n"].max())
                seeds[cfg] = n
                label = (f"{hue}={format_value(level)}" if hue else "all runs") + f" (n={n})"
                ax.plot(d[x], d["mean"], color=color, marker="o", ms=3.5, lw=1.6, label=label,
                        gid=f"mean:{cfg}:{name}", zorder=3)
                ok = d["n"] >= 2
                if ok.any():
                    ax.fill_between(d[x][ok], d["boot_low"][ok], d["boot_high"][ok],
                                    color=color, alpha=0.18, lw=0, gid=f"band:{cfg}:{name}")
                r = raw[name]
                r = r[r["config"] == cfg]
                # just right of the mean, each configuration at its own offset within a
                # third of a step, so that seeds of different lines do not stack
                ax.scatter(r["_x"] + step * (0.05 + 0.3 * k / max(1, len(members))),
                           r["success_rate"], s=7,
                           color=color, alpha=0.55, lw=0, gid=f"seeds:{cfg}:{name}", zorder=2)
            what = ((f"babbling success per block of {block} attempts" if block else
                     "babbling success per block") if name == "learning"
                    else "test success (α = 0, learning off)")
            ax.set_title(what + (f"\n{ftitle}" if ftitle else ""), fontsize=9.5)
            ax.set_xlabel("attempts of learning")
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
        row[0].set_ylabel("success rate")
        handles, labels = row[1].get_legend_handles_labels()
        if not handles:
            handles, labels = row[0].get_legend_handles_labels()
        if handles:
            row[1].legend(handles, labels, fontsize=8, loc="upper left",
                          bbox_to_anchor=(1.02, 1.0), frameon=False)
    pct = int(round(confidence * 100))
    fig.suptitle(f"{results.sweep}: success across seeds (line: mean; points: seeds; band: "
                 f"{pct}% bootstrap interval over seeds)", fontsize=11)
    labels = cfgs["label"].to_dict()
    _seed_warning(fig, seeds, labels)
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
    chosen = _independent_keys(results)
    if len(chosen) >= 2:
        extra = chosen[2:]
        note = "" if not extra else (f"one panel per combination of the other swept keys "
                                     f"({', '.join(extra)}), so no cell averages over them")
        return "grid", chosen[:2], note
    if len(chosen) == 1:
        return "replicate", chosen, ("a single swept axis: the heat map shows one cell per run "
                                     "(axis × replicate)")
    return "none", [], "nothing is swept in this sweep (one configuration): no heat map"


def _independent_keys(results: Results) -> List[str]:
    """The swept keys that take several values, without the zip partners of earlier ones."""
    cfgs = results.configs
    keys = [k for k in results.varied if cfgs[k].map(_key).nunique() > 1]
    chosen: List[str] = []
    for k in keys:
        if all(not _determines(cfgs, c, k) for c in chosen):
            chosen.append(k)
    return chosen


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
    """Final test ``metric`` as a heat map over the axes of :func:`heatmap_axes`; None when
    nothing is swept. Two or more swept keys: each cell is the mean over the seeds of one
    configuration (n = its seeds), one panel per combination of the swept keys beyond the
    first two. One swept key: one cell per run (axis × replicate)."""
    mode, keys, note = heatmap_axes(results)
    if mode == "none":
        return None
    ft = results.final_test(config_keys=False)
    if mode == "grid":
        xk, yk = keys
        extra = _independent_keys(results)[2:]
        xs = sorted(results.configs[xk].map(_key).unique(), key=_sort_key)
        ys = sorted(results.configs[yk].map(_key).unique(), key=_sort_key)
        combos = sorted(dict.fromkeys(tuple(_key(r[k]) for k in extra)
                                      for _, r in results.configs.iterrows()),
                        key=lambda c: tuple(_sort_key(v) for v in c))
        panels = []
        for combo in combos:
            M = np.full((len(ys), len(xs)), np.nan)
            N = np.zeros_like(M, dtype=int)
            sel = ft
            for k, v in zip(extra, combo):
                sel = sel[sel[k].map(_key) == v]
            if not sel.empty:
                g = sel.assign(_x=sel[xk].map(_key), _y=sel[yk].map(_key)).groupby(
                    ["_x", "_y"])[metric]
                for (xv, yv), v in g:
                    M[ys.index(yv), xs.index(xv)] = v.mean()
                    N[ys.index(yv), xs.index(xv)] = v.count()
            sub = ", ".join(f"{k}={format_value(v)}" for k, v in zip(extra, combo))
            panels.append((M, N, sub))
        xlabels, ylabels = [format_value(v) for v in xs], [format_value(v) for v in ys]
        xlabel, ylabel = _axis_label(results, xk), _axis_label(results, yk)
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
        panels = [(M, N, "")]
        xlabels, ylabels = [format_value(v) for v in xs], [str(r) for r in reps]
        xlabel, ylabel = _axis_label(results, xk), "replicate (seed)"
        title = f"final test {metric.replace('_', ' ')} of every run"
    finite = [P[0] for P in panels if np.isfinite(P[0]).any()]
    vmax = 1.0 if metric == "success_rate" else (max(float(np.nanmax(M)) for M in finite)
                                                 if finite else 1.0)
    ncols = min(3, len(panels))
    nrows = int(math.ceil(len(panels) / ncols))
    fig = Figure(figsize=(max(7.2, 4.6 * ncols + 1.2), 4.3 * nrows + 1.1), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False).ravel())
    im = None
    for ax, (M, N, sub) in zip(axes, panels):
        im = ax.imshow(M, origin="lower", cmap="viridis", vmin=0.0, vmax=vmax, aspect="auto",
                       gid=f"heatmap:{sub}")
        ax.set_xticks(range(len(xlabels)), xlabels, rotation=30 if len(xlabels) > 6 else 0)
        ax.set_yticks(range(len(ylabels)), ylabels)
        for i in range(M.shape[0]):
            for j in range(M.shape[1]):
                text = "no run" if N[i, j] == 0 else (f"{M[i, j]:.2f}" if mode == "replicate"
                                                     else f"{M[i, j]:.2f}\nn={N[i, j]}")
                light = np.isfinite(M[i, j]) and M[i, j] < 0.55 * vmax
                ax.text(j, i, text, ha="center", va="center", fontsize=8,
                        color="white" if light else "black", gid=f"cell:{sub}:{i}:{j}")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        if sub:
            ax.set_title(sub, fontsize=9.5)
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    fig.colorbar(im, ax=axes[:len(panels)].tolist(), label=metric.replace("_", " "), shrink=0.9)
    fig.suptitle(f"{results.sweep}: {title}" + (f"\n({note})" if note else ""), fontsize=10.5)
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


def _left_out(results: Results, configs, max_configs: int) -> str:
    """A title's words for the configurations a map figure leaves out ("" when none)."""
    every = (list(results.configs.loc[results.configs["complete"] > 0, "config"])
             if configs is None else list(configs))
    if len(every) <= max_configs:
        return ""
    return (f" — the first {max_configs} of {len(every)} configurations (pass configs=[...] "
            f"for others)")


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
             + (f", weights at attempt {attempt}" if attempt is not None else "")
             + _left_out(results, configs, max_configs))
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
             + (f", weights at attempt {attempt}" if attempt is not None else "")
             + _left_out(results, configs, max_configs))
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


# ---- test mode per input condition ----------------------------------------------------------

#: Condition coordinates a figure can put on an axis: name -> (column, unit, to display units).
CONDITION_AXES = {"tilt": ("object_tilt", "deg", math.degrees),
                  "azimuth": ("object_azimuth", "deg", math.degrees),
                  "elevation": ("object_elevation", "deg", math.degrees),
                  "distance": ("object_distance", "mu", float)}
#: Seeds below which a figure across seeds warns that its intervals mean little.
MIN_SEEDS = 3


def final_conditions(results: Results) -> pd.DataFrame:
    """``results.test_conditions(final=True)``, or ValueError when no run has a test-mode
    evaluation per condition (no complete run, or no test evaluation)."""
    t = results.test_conditions(final=True)
    if t.empty or "success_rate" not in t.columns:
        raise ValueError(f"{results.sweep}: no test-mode results per condition "
                         f"(/test_conditions) in any complete run")
    return t


def condition_kinds(results: Results, table: Optional[pd.DataFrame] = None) -> Dict[str, str]:
    """What the test conditions of each configuration vary, from its final test mode per
    condition: config -> ``"tilt"`` (object tilt, SE3), ``"location"`` (object azimuth,
    elevation or distance, SE4) or ``"none"`` (a single placement). Configurations without any
    complete run with a test evaluation are left out."""
    t = final_conditions(results) if table is None else table
    kinds = {}
    for cfg, g in t.groupby("config", sort=False):
        n = {k: g[c].nunique() for k, (c, _u, _f) in CONDITION_AXES.items()}
        kinds[cfg] = ("tilt" if n["tilt"] > 1 else "location"
                      if max(n["azimuth"], n["elevation"], n["distance"]) > 1 else "none")
    return kinds


def _seed_warning(fig: Figure, seeds: Dict[str, int], labels: Dict[str, str]) -> None:
    """A red line under the panels (the figure's x label, so the layout makes room for it)
    when a configuration has fewer than MIN_SEEDS seeds."""
    few = {c: n for c, n in seeds.items() if n < MIN_SEEDS}
    if not few:
        return
    if len(few) == len(seeds) and len(set(few.values())) == 1:
        who = (f"every configuration has {next(iter(few.values()))} seed(s)" if len(seeds) > 1
               else f"{next(iter(few.values()))} seed(s) only")
    else:
        who = "; ".join(f"{labels[c]} (n = {n})" for c, n in few.items())
    fig.supxlabel(textwrap.fill(f"Warning: fewer than {MIN_SEEDS} seeds — {who}: the "
                                f"intervals over seeds are not reliable.", 140),
                  color="#b2182b", fontsize=9.5, fontweight="bold", gid="seed_warning")


def condition_curves(results: Results, x: str = "tilt", confidence: float = 0.95,
                     n_boot: int = 2000, seed: int = 0,
                     table: Optional[pd.DataFrame] = None) -> Figure:
    """Final test mode per input condition against a condition coordinate ``x`` (``"tilt"``,
    SE3; or ``"azimuth"``, ``"elevation"``, ``"distance"`` for conditions that vary along that
    one coordinate), one series per configuration in categorical colours (SE3a beside SE3b when
    their folders are read together with ``open_many``).

    Left: final test success rate; right: the learned wrist bank, the mean of p_R given the H
    and V modes (``R_mean_bank``, deg). Per condition and configuration: the mean over seeds
    (large marker), a 95% (``confidence``) **percentile bootstrap** interval over seeds
    (``n_boot`` resamples of the per-seed values, ``default_rng(seed)``; it lies within the
    range of the seeds' values, so within [0, 1] for the success rate; no interval with one
    seed) as a vertical bar, and each seed's value as a small point just right of it. Training
    conditions (grid nodes) have filled markers on a solid line, off-grid conditions
    (``test_conditions = "offgrid"`` or ``"both"``) open markers on a dotted line. A
    configuration's series are shifted a little along x so that intervals do not overlap.
    Below 3 seeds a red warning names the configurations.

    Built only from ``results.test_conditions(final=True)`` (or ``table``, that frame); the
    numbers are those of :func:`ilgm_analysis.stats.condition_statistics`. Raises ValueError
    when no configuration's conditions vary along ``x``."""
    from .stats import condition_statistics
    if x not in CONDITION_AXES:
        raise ValueError(f"x must be one of {list(CONDITION_AXES)}, not {x!r}")
    col, unit, conv = CONDITION_AXES[x]
    t = final_conditions(results) if table is None else table
    others = [c for k, (c, _u, _f) in CONDITION_AXES.items() if k != x]
    nx = t.groupby("config", sort=False)[col].nunique()
    cfgs = [c for c in results.configs["config"] if nx.get(c, 0) > 1]
    if not cfgs:
        raise ValueError(f"{results.sweep}: no {x} conditions — {col} takes one value in the "
                         f"test conditions of every configuration; condition_curves needs a "
                         f"sweep whose test conditions vary the object {x} (SE3 for tilt)")
    t = t[t["config"].isin(cfgs)]
    mixed = [c for c in cfgs if any(t.loc[t["config"] == c, o].nunique() > 1 for o in others)]
    if mixed:
        raise ValueError(f"{results.sweep}: the test conditions of {len(mixed)} configuration(s) "
                         f"vary more than the {x}; use location_maps for location grids")
    bank_deg = np.degrees(t["R_mean_bank"].to_numpy(float))
    t = t.assign(R_mean_bank_deg=bank_deg, _x=t[col].map(conv))
    panels = [("success_rate", "final test success rate", "test success per object " + x),
              ("R_mean_bank_deg", "learned wrist bank (deg)",
               "learned wrist bank per object " + x)]
    labels = results.configs.set_index("config")["label"].to_dict()
    seeds = t.groupby("config", sort=False)["key"].nunique().to_dict()
    colors = dict(zip(results.configs["config"], config_colors(len(results.configs))))
    # The x step of the finest configuration's own conditions (configurations with other
    # tilt ranges interleave, which must not shrink the dodge to nothing).
    step = min(float(np.diff(np.unique(np.round(g.to_numpy(float), 9))).min())
               for _, g in t.groupby("config")["_x"])
    slot = 0.7 * step / len(cfgs)  # each configuration's share of one x step

    fig = Figure(figsize=(13.0, 5.2), layout="constrained")
    axes = fig.subplots(1, 2)
    for ax, (metric, ylabel, title) in zip(axes, panels):
        stats = condition_statistics(results, metric, confidence, n_boot, seed, table=t)
        stats = stats.assign(_x=stats[col].map(conv))
        for i, cfg in enumerate(cfgs):
            color = colors[cfg]
            dx = (i - (len(cfgs) - 1) / 2.0) * slot
            s = stats[stats["config"] == cfg]
            runs = t[t["config"] == cfg]
            for on, style in ((1, "on_grid"), (0, "off_grid")):
                d = s[s["on_grid"] == on].sort_values("_x")
                if d.empty:
                    continue
                filled = on == 1
                ax.plot(d["_x"] + dx, d["mean"], ls="-" if filled else ":", lw=1.6 if filled
                        else 1.1, color=color, marker="o", ms=6.5 if filled else 6.0,
                        mfc=color if filled else "none", mec=color, mew=1.3,
                        gid=f"mean:{cfg}:{style}", zorder=3)
                ok = d["n"] >= 2
                ax.vlines((d["_x"] + dx)[ok], d["boot_low"][ok], d["boot_high"][ok],
                          color=color, lw=1.3, alpha=0.85, gid=f"interval:{cfg}:{style}",
                          zorder=2)
                r = runs[runs["on_grid"] == on]
                reps = sorted(r["replicate"].unique())
                off = {rep: dx + slot * (0.18 + 0.22 * k / max(1, len(reps) - 1))
                       for k, rep in enumerate(reps)}
                ax.scatter(r["_x"] + r["replicate"].map(off), r[metric], s=9, lw=0.7,
                           facecolors=color if filled else "none", edgecolors=color,
                           alpha=0.6, gid=f"seeds:{cfg}:{style}", zorder=2)
        ax.set_xlabel(f"object {x} ({unit})")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10.5)
        ax.grid(alpha=0.3)
        if metric == "success_rate":
            ax.set_ylim(-0.03, 1.03)
        elif not np.isfinite(bank_deg).any():
            ax.text(0.5, 0.5, "no learned wrist rotation (no R layer)", ha="center",
                    transform=ax.transAxes, color="#555555")
        else:
            ax.axhline(0.0, color="#999999", lw=0.8, zorder=1)
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], color=colors[c], lw=2.0, marker="o",
                      label=f"{labels[c]} (n = {seeds[c]} seeds)") for c in cfgs]
    handles += [Line2D([], [], color="#444444", ls="-", marker="o", mfc="#444444",
                       label="training condition (grid node)"),
                Line2D([], [], color="#444444", ls=":", marker="o", mfc="none",
                       label="off-grid condition (not trained)"),
                Line2D([], [], color="#444444", ls="none", marker="o", ms=3, alpha=0.6,
                       label="one seed"),
                Line2D([], [], color="#444444", ls="none", marker="|", ms=12, mew=1.3,
                       label=f"{int(round(confidence * 100))}% interval (bootstrap over seeds)")]
    axes[1].legend(handles=handles, fontsize=8, frameon=False, loc="upper left",
                   bbox_to_anchor=(1.02, 1.0))
    fig.suptitle(f"Final test mode per object {x}: mean over seeds", fontsize=11.5)
    _seed_warning(fig, {c: seeds[c] for c in cfgs}, labels)
    return fig


def _via_frontal(azimuth, elevation) -> np.ndarray:
    """Unit via-point offset directions (rad; the engine's sign convention: x forward, y left,
    z up, offset (−cos e cos a, −cos e sin a, sin e)) as rows (x, y, z)."""
    az, el = np.asarray(azimuth, float), np.asarray(elevation, float)
    return np.stack([-np.cos(el) * np.cos(az), -np.cos(el) * np.sin(az), np.sin(el)], axis=-1)


def location_directions(t: pd.DataFrame, h: str = "mode") -> pd.DataFrame:
    """Per configuration × training location of a final test-mode table (``test_conditions
    (final=True)``): the seeds' H via-point offset directions averaged as unit vectors.
    Columns config, condition, object_azimuth, object_elevation, n, then ``u``, ``v`` (the
    normalised mean direction seen from the front, in the map's axes: u toward increasing
    object azimuth, v up; length 1 = a via point straight beside or above the object, 0 =
    straight behind it, toward the shoulder) and ``agreement`` (length of the mean of the
    seeds' unit vectors: 1 when every seed has the same direction)."""
    az, el = f"H_{h}_azimuth", f"H_{h}_elevation"
    on = t[(t["on_grid"] == 1) & np.isfinite(t[az]) & np.isfinite(t[el])]
    w = _via_frontal(on[az], on[el])
    d = on[["config", "condition", "object_azimuth", "object_elevation"]].assign(
        wx=w[:, 0], wy=w[:, 1], wz=w[:, 2])
    g = d.groupby(["config", "condition"], sort=False).agg(
        object_azimuth=("object_azimuth", "first"), object_elevation=("object_elevation", "first"),
        n=("wx", "size"), wx=("wx", "mean"), wy=("wy", "mean"), wz=("wz", "mean")).reset_index()
    norm = np.sqrt(g["wx"] ** 2 + g["wy"] ** 2 + g["wz"] ** 2)
    safe = norm.where(norm > 0)
    # The map's x axis is the object azimuth, which grows toward −y (MODEL.md's placement).
    return g.assign(u=-g["wy"] / safe, v=g["wz"] / safe, agreement=norm).drop(
        columns=["wx", "wy", "wz"])


def location_maps(results: Results, h: str = "mode", table: Optional[pd.DataFrame] = None,
                  max_configs: int = 6, vmax: Optional[float] = None) -> Figure:
    """Final test mode over the object's location grid (azimuth × elevation, SE4), one row of
    two panels per configuration (up to ``max_configs``):

    - left: the final test success rate per location, mean over seeds of the per-seed rates
      (seeds whose location got no test trial do not count; grey: no seed had a trial);
      training locations (grid nodes) as squares, off-grid locations (``test_conditions =
      "offgrid"`` / ``"both"``) as circles, on one colour scale from 0 to ``vmax`` for every
      panel (default: the highest mean rounded up to a tenth, so that low rates stay
      distinguishable; pass 1.0 to compare figures);
    - right: where the learned hand position (``h``: ``"mode"`` = most probable H unit,
      ``"mean"`` = means of p_H) puts the via point relative to the object at each training
      location: an arrow from the location along the via-point offset direction seen from the
      front (:func:`location_directions`: the seeds' unit vectors averaged and normalised; a
      full-length arrow is a via point straight beside or above the object, a dot one
      straight behind it); arrow colour = how well the seeds agree (length of the mean unit
      vector, 1 = every seed the same direction).

    Built only from ``results.test_conditions(final=True)`` (or ``table``). A location grid
    with several distances is averaged over distance. Raises ValueError when no configuration
    has location conditions."""
    from matplotlib.collections import PatchCollection
    from matplotlib.colors import Normalize
    from matplotlib.patches import Ellipse, Rectangle
    from .stats import condition_statistics
    if h not in ("mode", "mean"):
        raise ValueError(f"h must be 'mode' or 'mean', not {h!r}")
    t = final_conditions(results) if table is None else table
    kinds = condition_kinds(results, t)
    cfgs = [c for c in results.configs["config"] if kinds.get(c) == "location"]
    if not cfgs:
        raise ValueError(f"{results.sweep}: no location conditions — the object's azimuth, "
                         f"elevation and distance take one value in the test conditions of "
                         f"every configuration; location_maps needs a sweep over object "
                         f"locations (SE4)")
    cfgs = cfgs[:max_configs]
    t = t[t["config"].isin(cfgs)]
    labels = results.configs.set_index("config")["label"].to_dict()
    seeds = t.groupby("config", sort=False)["key"].nunique().to_dict()
    stats = condition_statistics(results, "success_rate", n_boot=0, table=t)
    several_d = t.groupby("config")["object_distance"].nunique().max() > 1
    if several_d:
        stats = (stats.groupby(["config", "on_grid", "object_azimuth", "object_elevation"],
                               sort=False)["mean"].mean().reset_index())
    dirs = location_directions(t, h)
    if vmax is None:
        top = float(np.nanmax(stats["mean"])) if np.isfinite(stats["mean"]).any() else 1.0
        vmax = min(1.0, max(0.1, math.ceil(top * 10 - 1e-9) / 10))
    norm = Normalize(0.0, vmax)
    cmap = colormaps["viridis"].copy()
    cmap.set_bad("#d0d0d0")
    fig = Figure(figsize=(12.5, 5.4 * len(cfgs) + 0.6), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(cfgs), 2, squeeze=False))
    success_mappable = arrow_mappable = None
    for row, cfg in zip(axes, cfgs):
        s = stats[stats["config"] == cfg]
        on = s[s["on_grid"] == 1]
        az_n = np.unique(np.round(np.degrees(on["object_azimuth"].to_numpy(float)), 9))
        el_n = np.unique(np.round(np.degrees(on["object_elevation"].to_numpy(float)), 9))
        daz = float(np.diff(az_n).min()) if az_n.size > 1 else 10.0
        del_ = float(np.diff(el_n).min()) if el_n.size > 1 else 10.0
        ax = row[0]
        for flag, shape in ((1, "node"), (0, "offgrid")):
            d = s[s["on_grid"] == flag]
            if d.empty:
                continue
            xa, ya = np.degrees(d["object_azimuth"]), np.degrees(d["object_elevation"])
            w, hgt = 0.62 * daz, 0.62 * del_
            patches = ([Rectangle((a - w / 2, e - hgt / 2), w, hgt) for a, e in zip(xa, ya)]
                       if flag == 1 else [Ellipse((a, e), w, hgt) for a, e in zip(xa, ya)])
            pc = PatchCollection(patches, cmap=cmap, norm=norm, edgecolor="#333333"
                                 if flag == 1 else "#777777", linewidth=0.5,
                                 gid=f"success:{cfg}:{'on_grid' if flag else 'off_grid'}")
            pc.set_array(np.ma.masked_invalid(d["mean"].to_numpy(float)))
            ax.add_collection(pc)
            success_mappable = pc
        allx = np.degrees(s["object_azimuth"].to_numpy(float))
        ally = np.degrees(s["object_elevation"].to_numpy(float))
        ax.set_xlim(allx.min() - 0.6 * daz, allx.max() + 0.6 * daz)
        ax.set_ylim(ally.min() - 0.6 * del_, ally.max() + 0.6 * del_)
        ax.set_aspect("equal")
        ax.set_title(f"{_short(labels[cfg])}\nfinal test success (mean over {seeds[cfg]} seeds)"
                     + ("; mean over distances" if several_d else ""), fontsize=9.5)
        ax = row[1]
        d = dirs[dirs["config"] == cfg]
        xa, ya = np.degrees(d["object_azimuth"]), np.degrees(d["object_elevation"])
        ax.scatter(xa, ya, s=6, color="#555555", zorder=1)
        q = ax.quiver(xa, ya, d["u"] * 0.9 * daz, d["v"] * 0.9 * del_, d["agreement"],
                      cmap="plasma", norm=Normalize(0.0, 1.0), angles="xy", scale_units="xy",
                      scale=1.0, width=0.006, zorder=2, gid=f"direction:{cfg}")
        arrow_mappable = q
        ax.set_xlim(xa.min() - 1.2 * daz, xa.max() + 1.2 * daz)
        ax.set_ylim(ya.min() - 1.2 * del_, ya.max() + 1.2 * del_)
        ax.set_aspect("equal")
        ax.set_title(f"{_short(labels[cfg])}\nvia point relative to the object, seen from the "
                     f"front (H {h})", fontsize=9.5)
        for a in row:
            a.set_xlabel("object azimuth (deg)")
            a.set_ylabel("object elevation (deg)")
            a.grid(alpha=0.25)
    fig.colorbar(success_mappable, ax=axes[:, 0], shrink=0.8, label="final test success rate "
                 "(square: grid node, circle: off-grid)")
    fig.colorbar(arrow_mappable, ax=axes[:, 1], shrink=0.8,
                 label="seed agreement (1 = every seed the same direction)")
    fig.suptitle("Final test mode over the object's location: success and learned hand "
                 "position", fontsize=11.5)
    _seed_warning(fig, {c: seeds[c] for c in cfgs}, labels)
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


def grasp_shares(results: Results) -> pd.DataFrame:
    """Per complete run and phase (babbling: every block; final test: the last evaluation):
    the share of each grasp type among the run's successful grasps. Columns key, config,
    replicate, phase, total (successful grasps of the run), power, precision, side, other
    (shares; NaN for a run without a successful grasp)."""
    cols = [f"grasp_{g}" for g in GRASP_TYPES]
    frames = []
    for phase, df in (("babbling", results.curves(config_keys=False)),
                      ("final test", results.final_test(config_keys=False))):
        if df.empty:
            continue
        s = df.groupby(["key", "config", "replicate"], sort=False)[cols].sum().reset_index()
        total = s[cols].sum(axis=1)
        out = s[["key", "config", "replicate"]].assign(phase=phase, total=total.astype(int))
        for g in GRASP_TYPES:
            out[g] = (s[f"grasp_{g}"] / total.where(total > 0)).to_numpy()
        frames.append(out)
    if not frames:
        return pd.DataFrame(columns=["key", "config", "replicate", "phase", "total"]
                            + GRASP_TYPES)
    return pd.concat(frames, ignore_index=True)


def grasp_type_mix(results: Results) -> Figure:
    """The grasp types of successful grasps per configuration, in babbling (every attempt;
    top) and in the final test (bottom): per type a bar of the mean over seeds of each seed's
    share, and each seed's share as a point on it, so that seeds that disagree show as
    spread rather than being pooled into one mix. n = seeds with a successful grasp (a seed
    without one has no mix and is not counted)."""
    shares = grasp_shares(results)
    phases = [p for p in ("babbling", "final test") if p in set(shares["phase"])] or ["babbling"]
    cfgs = list(results.configs.loc[results.configs["complete"] > 0, "config"]) or \
        list(results.configs["config"])
    labels = results.configs.set_index("config")["label"].to_dict()
    width = 0.8 / len(GRASP_TYPES)
    fig = Figure(figsize=(max(8.0, 1.35 * len(cfgs) + 3.5), 3.6 * len(phases) + 1.2),
                 layout="constrained")
    axes = np.atleast_1d(fig.subplots(len(phases), 1, sharex=True, squeeze=False).ravel())
    seeds = {}
    for ax, phase in zip(axes, phases):
        p = shares[shares["phase"] == phase]
        for i, cfg in enumerate(cfgs):
            d = p[(p["config"] == cfg) & (p["total"] > 0)]
            if phase == phases[0]:
                seeds[cfg] = len(d)
            for k, g in enumerate(GRASP_TYPES):
                x = i - 0.4 + width * (k + 0.5)
                if len(d):
                    ax.bar(x, d[g].mean(), width=width * 0.92, color=GRASP_COLORS[g],
                           alpha=0.75, label=g if i == 0 else None, gid=f"mean:{phase}:{cfg}:{g}")
                    jitter = (np.arange(len(d)) - (len(d) - 1) / 2) * width * 0.12
                    ax.scatter(x + jitter, d[g], s=10, color="black", zorder=3, lw=0,
                               gid=f"seeds:{phase}:{cfg}:{g}")
            ax.text(i, 1.04, f"n={len(d)}", ha="center", fontsize=8)
        ax.set_ylim(0, 1.12)
        ax.set_ylabel("share of a seed's\nsuccessful grasps")
        ax.set_title(phase, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    axes[-1].set_xticks(range(len(cfgs)), [_short(labels[c]) for c in cfgs], fontsize=8,
                        rotation=30 if len(cfgs) > 4 else 0)
    handles = [_patch(GRASP_COLORS[g], g) for g in GRASP_TYPES]
    from matplotlib.lines import Line2D
    handles.append(Line2D([], [], color="black", marker="o", ls="none", ms=3, label="one seed"))
    axes[0].legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                   frameon=False, fontsize=8)
    fig.suptitle(f"{results.sweep}: grasp types of successful grasps (bar: mean over seeds "
                 f"of each seed's share; points: seeds)", fontsize=10.5)
    _seed_warning(fig, seeds, labels)
    return fig


def _patch(color, label):
    from matplotlib.patches import Patch
    return Patch(facecolor=color, alpha=0.75, label=label)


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
    pose = _StoredPose(rf.posture_segments()[sample])
    radius = float(rf.config.get("phalanx_radius", 16.0))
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
        _draw_arm_hand(ax, pose, radius, scale, whole=(k == 0))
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


class _StoredPose:
    """One posture's points from its stored segments (RunFile.posture_segments), world frame,
    mu: the arm chain, the phalanges by name, the palm from the wrist and the knuckles (the
    proximal ends of the thumb metacarpal and of the long fingers' proximal phalanges)."""

    def __init__(self, segments: np.ndarray):
        ends = dict(zip(SEGMENT_NAMES, segments))
        self.shoulder, self.elbow = ends["upper_arm"]
        self.wrist = ends["forearm"][1]
        self.segments = {n: (a, b) for n, (a, b) in ends.items() if n not in ("upper_arm", "forearm")}
        self.knuckles = {f: ends[f"{f}_proximal"][0] for f in ("index", "middle", "ring", "little")}
        self.thumb_base = ends["thumb_metacarpal"][0]
        # MODEL.md §2: the palm centre is the mean of wrist, index and little knuckles; the palm
        # normal p = r × d, with d from the wrist towards the knuckles and r from the little to
        # the index knuckle (the side the fingers close toward).
        self.palm_centre = (self.wrist + self.knuckles["index"] + self.knuckles["little"]) / 3.0
        d = (self.knuckles["index"] + self.knuckles["little"]) / 2.0 - self.wrist
        r = self.knuckles["index"] - self.knuckles["little"]
        p = np.cross(r, d)
        self.p = p / np.linalg.norm(p)

    def palm_polygon(self) -> np.ndarray:
        return np.array([self.wrist, self.thumb_base, self.knuckles["index"],
                         self.knuckles["middle"], self.knuckles["ring"], self.knuckles["little"]])


def _draw_arm_hand(ax, pose: _StoredPose, radius: float, scale: float, whole: bool) -> None:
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
    width = max(1.5, min(16.0, 2 * radius * scale))
    for name, (a, b) in pose.segments.items():
        finger = name.split("_")[0]
        ax.plot(*np.array([a, b]).T, color=FINGER_COLORS[finger], lw=width,
                solid_capstyle="round")
    joints = np.array([s[0] for s in pose.segments.values()])
    ax.scatter(*joints.T, color="black", s=4)
    # Palm normal p from the palm centre (the side the fingers close toward).
    c = pose.palm_centre
    ax.quiver(*c, *(pose.p * 80), color="#a0522d", lw=1.2, arrow_length_ratio=0.25)
