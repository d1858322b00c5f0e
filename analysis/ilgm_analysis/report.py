"""The report of a sweep: every figure of :mod:`ilgm_analysis.figures` as PNG and SVG, and a
``report.html`` with the figures, the summary table and the notes, in ``RESULTS_DIR/report/``.

A figure that does not apply to a sweep is left out with a note in the HTML (and in
``report.json``): the heat map when nothing is swept (a single swept axis gets an axis ×
replicate heat map), the Wrist Rotation map when the configuration has no R layer (SE1a), the
grasp picture when no run recorded a successful grasp, the per-tilt curves when the test
conditions do not vary the object tilt (SE3 has them), the location maps when they do not vary
the object location (SE4 has them).
"""

from __future__ import annotations

import html
import json
import math
import os
from datetime import datetime, timezone
from pathlib import Path
from typing import Dict, List, Optional

import numpy as np
import pandas as pd

from . import figures as F
from .results import Results, open_many
from .stats import factor_effects, final_statistics

#: PNG resolution: print quality (journals ask for 300 dpi); the SVG beside it scales freely.
REPORT_DPI = 300

#: Every figure a report can hold: file stem -> heading.
FIGURES = {
    "learning_curves": "Learning curves",
    "final_success_heatmap": "Final test success",
    "condition_curves": "Test success and learned wrist bank per object tilt",
    "location_maps": "Test success and learned hand position over object location",
    "hand_position_map": "Learned Hand Position map",
    "wrist_rotation_map": "Learned Wrist Rotation map",
    "grasp_types": "Grasp types",
    "grasp_posture": "A learned grasp",
}


def summary_table(results: Results, seed: int = 0) -> pd.DataFrame:
    """Per configuration: runs, complete runs, final test success (n, mean, sd, 95% t CI,
    bootstrap CI), final babbling success (mean over seeds of the last block) and mean wall
    time per run."""
    fs = final_statistics(results, seed=seed)
    cfg = results.configs[["config", "label", "runs", "complete"]]
    out = cfg.merge(fs[["config", "n", "mean", "sd", "ci_low", "ci_high", "boot_low",
                        "boot_high"]], on="config", how="left")
    curves = results.curves()
    if not curves.empty:
        last = curves.loc[curves.groupby("key")["block"].idxmax()]
        out = out.merge(last.groupby("config")["success_rate"].mean().rename("final_babbling"),
                        on="config", how="left")
    else:
        out["final_babbling"] = np.nan
    wall = results.complete_runs.groupby("config")["wall_time_s"].mean().rename("wall_time_s")
    return out.merge(wall, on="config", how="left")


def _fmt(v, digits=3) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.{digits}f}"
    return html.escape(str(v))


def _few(n) -> str:
    """The mark of a summary row whose intervals rest on fewer than 3 seeds."""
    few = not pd.isna(n) and int(n) < 3
    return " <span class='failed'>(n &lt; 3)</span>" if few else ""


def _save(fig, out: Path, stem: str, record: Dict) -> None:
    png, svg = out / f"{stem}.png", out / f"{stem}.svg"
    fig.savefig(png, dpi=REPORT_DPI)
    fig.savefig(svg)
    w, h = fig.get_size_inches()
    record[stem] = {"png": png.name, "svg": svg.name, "inches": [float(w), float(h)],
                    "dpi": REPORT_DPI, "pixels": [int(round(w * REPORT_DPI)),
                                                  int(round(h * REPORT_DPI))]}


def make_report(path, out_dir: "os.PathLike[str] | str | None" = None,
                snapshot: int = -1, seed: int = 0) -> Path:
    """Writes the report of the results at ``path`` — a directory or index.h5, a list of them
    (read together, see ``open_many``), or an opened Results — into ``out_dir`` (default
    ``<first results dir>/report``); returns the path of ``report.html``."""
    results = path if isinstance(path, Results) else open_many(
        path if isinstance(path, (list, tuple)) else [path])
    out = Path(out_dir) if out_dir is not None else results.dir / "report"
    out.mkdir(parents=True, exist_ok=True)
    figs: Dict[str, Dict] = {}
    notes: Dict[str, str] = {}

    failed = _no_complete_run(results)
    if failed:
        return _write(results, out, figs, {stem: failed for stem in FIGURES}, seed, failed)

    _save(F.learning_curves(results, seed=seed), out, "learning_curves", figs)

    mode, keys, note = F.heatmap_axes(results)
    hm = F.final_success_heatmap(results)
    if hm is None:
        notes["final_success_heatmap"] = note
    else:
        _save(hm, out, "final_success_heatmap", figs)
        if note:
            notes["final_success_heatmap"] = note

    _condition_figures(results, out, figs, notes, seed)

    have_weights = any(results.run(k).n_snapshots > 0 for k in results.complete_runs["key"])
    if not have_weights:
        notes["hand_position_map"] = "the runs hold no weight snapshots ([output] weights = false)"
        notes["wrist_rotation_map"] = notes["hand_position_map"]
    else:
        _save(F.hand_position_maps(results, snapshot), out, "hand_position_map", figs)
        try:
            _save(F.wrist_rotation_maps(results, snapshot), out, "wrist_rotation_map", figs)
            notes["wrist_rotation_map"] = ("p_R conditioned on the most likely H and V units "
                                           "(MODEL.md §5.2), summed over heading")
        except ValueError as e:
            notes["wrist_rotation_map"] = (f"skipped: {e}. The hand orients itself "
                                           f"(MODEL.md §4 step 5), so there is no learned wrist "
                                           f"rotation to show.")

    _save(F.grasp_type_mix(results), out, "grasp_types", figs)

    try:
        rf, sample = F.best_posture(results)
        label = results.configs.set_index("config")["label"].get(rf.config_hash, "")
        _save(F.grasp_picture(rf, sample, label=label), out, "grasp_posture", figs)
        kind = str(rf.postures()["grasp_type"].iloc[sample])
        notes["grasp_posture"] = (f"run {rf.key} ({label}), posture sample {sample}: the "
                                  f"lowest-E stored {kind} grasp (the type this run stored most "
                                  f"often) of the configuration with the highest final test "
                                  f"success")
    except ValueError as e:
        notes["grasp_posture"] = f"skipped: {e}"

    return _write(results, out, figs, notes, seed)


def _write(results: Results, out: Path, figs: Dict, notes: Dict, seed: int,
           failed: str = "") -> Path:
    summary = summary_table(results, seed=seed)
    summary.to_csv(out / "summary_table.csv", index=False)
    comparisons = factor_effects(results, seed=seed) if not failed else pd.DataFrame()
    if not comparisons.empty:
        comparisons.to_csv(out / "factor_effects.csv", index=False)
    html_path = out / "report.html"
    html_path.write_text(_html(results, figs, notes, summary, comparisons, failed),
                         encoding="utf-8")
    meta = {"results": str(results.dir), "sweep": results.sweep, "figures": figs,
            "notes": notes, "provenance": provenance(results),
            "generated": datetime.now(timezone.utc).isoformat()}
    (out / "report.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
    from .interactive import add_to_report  # interactive.html beside, linked from report.html
    add_to_report(results, html_path)
    return html_path


def provenance(results: Results) -> Dict:
    """How the results were made, from the folder's manifest (docs/SWEEPS.md, "Provenance"):
    the sweep file's text, the expanded sweep and every ``ilgm run`` on the folder (command,
    working directory, version, commit, host, start, end, exit status). Empty values for a
    folder without a manifest or one written before these fields."""
    m = results.manifest or {}
    sweep = m.get("sweep", {}) or {}
    return {"sweep_file": sweep.get("file", ""), "sweep_text": sweep.get("text", ""),
            "sweep_expanded": sweep.get("expanded", ""),
            "invocations": list(results.invocations)}


def _provenance_html(results: Results) -> List[str]:
    e = html.escape
    p = provenance(results)
    parts = ["<h2>How these results were made</h2>"]
    if not p["invocations"] and not p["sweep_text"] and not p["sweep_expanded"]:
        return parts + ["<p class='small'>The results folder's manifest records no provenance "
                        "(it was written by an ilgm that did not record it).</p>"]
    head = ["command", "working directory", "ilgm", "commit", "host", "started", "ended",
            "exit status"]
    parts.append("<p class='small'>Every <code>ilgm run</code> on this folder (each shard and "
                 "each resume), from <code>invocations.jsonl</code>. An empty end: still running, "
                 "killed, or stopped by an error.</p>")
    parts.append("<table><tr>" + "".join(f"<th class=l>{h}</th>" for h in head) + "</tr>")
    for inv in p["invocations"]:
        commit = str(inv.get("git_commit", ""))
        if inv.get("git_dirty") == 1:
            commit += " (modified)"
        cells = [inv.get("command", ""), inv.get("cwd", ""), inv.get("ilgm_version", ""),
                 commit, inv.get("host", ""), inv.get("started", ""), inv.get("ended", ""),
                 inv.get("exit_status", "")]
        parts.append("<tr>" + "".join(f"<td class=l><code>{e(str(c))}</code></td>"
                                      for c in cells) + "</tr>")
    parts.append("</table>")
    if p["sweep_text"]:
        parts.append(f"<details><summary>The sweep file as read "
                     f"(<code>{e(p['sweep_file'])}</code>)</summary><pre>{e(p['sweep_text'])}"
                     f"</pre></details>")
    if p["sweep_expanded"]:
        parts.append("<details><summary>The whole sweep as one file "
                     "(<code>sweep.toml</code> in the results folder)</summary>"
                     f"<pre>{e(p['sweep_expanded'])}</pre></details>")
    return parts


def _condition_figures(results: Results, out: Path, figs: Dict, notes: Dict, seed: int) -> None:
    """The figures of the final test mode per input condition: per-tilt curves for tilt
    conditions, location maps for location conditions, a note for what does not apply."""
    try:
        table = F.final_conditions(results)
    except ValueError as e:
        notes["condition_curves"] = notes["location_maps"] = f"skipped: {e}"
        return
    kinds = set(F.condition_kinds(results, table).values())
    if "tilt" in kinds:
        _save(F.condition_curves(results, seed=seed, table=table), out, "condition_curves", figs)
        notes["condition_curves"] = (
            "mean over seeds with a 95% percentile-bootstrap interval over seeds; filled "
            "markers: training tilts" + ("; open markers: off-grid tilts, never trained"
                                         if (table["on_grid"] == 0).any() else
                                         " (no off-grid tilts: test_conditions = training)"))
    else:
        notes["condition_curves"] = ("not drawn: the test conditions do not vary the object "
                                     "tilt (" + _kinds_text(kinds) + ")")
    if "location" in kinds:
        _save(F.location_maps(results, table=table), out, "location_maps", figs)
        notes["location_maps"] = ("squares: grid nodes (training locations), circles: off-grid "
                                  "locations; arrows: the via point of the most probable H unit "
                                  "relative to the object, seen from the front, averaged over "
                                  "seeds")
    else:
        notes["location_maps"] = ("not drawn: the test conditions do not vary the object "
                                  "location (" + _kinds_text(kinds) + ")")


def _kinds_text(kinds) -> str:
    if kinds <= {"none"}:
        return "one placement of the object in every run"
    return "they vary the object " + " and ".join(sorted(k for k in kinds if k != "none"))


def _no_complete_run(results: Results) -> str:
    """What to say instead of figures when no run is complete ("" when some run is): how many
    runs failed or are missing, and the failures' reasons, so that a sweep whose every run
    failed reads as that, not as empty data."""
    if len(results.complete_runs):
        return ""
    counts = results.status_counts()
    what = ", ".join(f"{int(v)} {k}" for k, v in counts.items() if v) or "no runs"
    reasons = results.runs.loc[results.runs["status"] == "failed", "reason"]
    common = reasons.value_counts()
    why = (f"; reason: {common.index[0]}" + (f" (and {len(common) - 1} other reasons)"
                                               if len(common) > 1 else "")
           if len(common) else "")
    head = (f"every run failed ({what})" if counts.get("failed", 0) == len(results.runs)
            and len(results.runs) else f"no run is complete ({what})")
    return f"not drawn: {head}{why}. Fix the cause and run the sweep again (`ilgm run` resumes)."


def _effects_html(comp: pd.DataFrame) -> List[str]:
    """The factor effects table (stats.factor_effects) with the words that say which p to
    read."""
    e = html.escape
    m = len(comp)
    parts = ["<h2>Effects of each factor on final test success (b − a)</h2>",
             "<p class='small'>Each factor's levels compared pairwise within every combination "
             "of the other factors' levels (nothing averaged over a factor). Effect sizes: the "
             "difference of mean final test success with a 95% percentile-bootstrap interval, "
             "and Hedges' g with its approximate 95% interval. <b>Primary test: the two-sided "
             "permutation test of the difference of means over seeds; read "
             f"<i>p (Holm)</i>, adjusted over the {m} comparisons of this table.</b> "
             "<i>smallest p</i> is the lowest p these seeds allow: when it is above 0.05, no "
             "difference can be shown with so few seeds; rows with fewer than 3 seeds on a side "
             "are marked <span class='failed'>n &lt; 3</span>: their bootstrap interval spans "
             "only the few seeds' values and is far too narrow. Welch's t-test (secondary, it "
             "assumes normal data) is in factor_effects.csv.</p>",
             "<table><tr><th class=l>factor</th><th class=l>within</th><th class=l>a</th>"
             "<th class=l>b</th><th>n a</th><th>n b</th><th>difference [95% CI]</th>"
             "<th>Hedges' g [95% CI]</th><th>p (permutation)</th><th>p (Holm)</th>"
             "<th>smallest p</th></tr>"]
    for _, r in comp.iterrows():
        perm = "exact" if r["exact"] else f"{int(r['permutations'])} draws"
        parts.append(
            f"<tr><td class=l>{e(r['factor'])}</td><td class=l>{e(r['within']) or '–'}</td>"
            f"<td class=l>{e(r['a'])}</td><td class=l>{e(r['b'])}</td><td>{r['n_a']}</td>"
            f"<td>{r['n_b']}{_few(min(r['n_a'], r['n_b']))}</td>"
            f"<td>{_fmt(r['difference'])} [{_fmt(r['diff_low'])}, "
            f"{_fmt(r['diff_high'])}]</td><td>{_fmt(r['hedges_g'], 2)} [{_fmt(r['g_low'], 2)}, "
            f"{_fmt(r['g_high'], 2)}]</td><td>{_fmt(r['p'])} ({perm})</td>"
            f"<td><b>{_fmt(r['p_holm'])}</b></td><td>{_fmt(r['min_p'])}</td></tr>")
    parts.append("</table><p class='small'>Also as <a href='factor_effects.csv'>"
                 "factor_effects.csv</a>.</p>")
    return parts


_CSS = """
body { font-family: DejaVu Sans, Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1300px;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.l, th.l { text-align: left; }
img { max-width: 100%; border: 1px solid #eee; }
.note { color: #555; font-style: italic; } .failed { color: #b2182b; } .small { font-size: 0.85em; color: #666; }
"""


def _html(results: Results, figs, notes, summary: pd.DataFrame, comp: pd.DataFrame,
          failed: str = "") -> str:
    e = html.escape
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>ilgm report: "
             f"{e(results.sweep)}</title><style>{_CSS}</style></head><body>"]
    desc = (results.manifest or {}).get("sweep", {}).get("description", "")
    parts.append(f"<h1>ilgm report: {e(results.sweep)}</h1>")
    if desc:
        parts.append(f"<p>{e(desc)}</p>")
    counts = results.status_counts()
    parts.append("<p class='small'>Results: <code>" + e(str(results.dir)) + "</code> — "
                 + ", ".join(f"{int(v)} {k}" for k, v in counts.items() if v) + " runs; "
                 + f"{len(results.configs)} configurations; varied keys: "
                 + (e(", ".join(results.varied)) or "none") + ". Read from "
                 + ("index.h5" if results.from_index else "manifest.json and the run files")
                 + ".</p>")
    if failed:
        said = failed[len("not drawn: "):]
        parts.append(f"<p class='failed'><b>{e(said[:1].upper() + said[1:])}</b></p>")
    parts.append("<h2>Summary</h2>")
    parts.append("<p class='small'>Final test success = success rate of the last test-mode "
                 "evaluation (weights at the end of the session, α = 0, learning off) per run; "
                 "statistics across the complete seeds of each configuration: sd with n − 1, "
                 "95% CI of the mean by Student t and by percentile bootstrap (2000 resamples, "
                 "seeded). The t interval can leave [0, 1]; the bootstrap interval cannot, but "
                 "with few seeds it is too narrow: rows with fewer than 3 seeds are marked "
                 "<span class='failed'>n &lt; 3</span>.</p>")
    head = ["configuration", "runs", "complete", "n", "mean", "sd", "95% CI (t)",
            "95% CI (bootstrap)", "final babbling", "wall time / run (s)"]
    parts.append("<table><tr>" + "".join(f"<th{' class=l' if i == 0 else ''}>{h}</th>"
                                         for i, h in enumerate(head)) + "</tr>")
    for _, r in summary.iterrows():
        parts.append(
            "<tr>" + f"<td class=l>{e(str(r['label']))}{_few(r['n'])}</td>"
            f"<td>{_fmt(r['runs'])}</td>"
            f"<td>{_fmt(r['complete'])}</td><td>{_fmt(r['n'] if not pd.isna(r['n']) else None)}"
            f"</td><td>{_fmt(r['mean'])}</td><td>{_fmt(r['sd'])}</td>"
            f"<td>[{_fmt(r['ci_low'])}, {_fmt(r['ci_high'])}]</td>"
            f"<td>[{_fmt(r['boot_low'])}, {_fmt(r['boot_high'])}]</td>"
            f"<td>{_fmt(r['final_babbling'])}</td><td>{_fmt(r['wall_time_s'], 2)}</td></tr>")
    parts.append("</table><p class='small'>Also as <a href='summary_table.csv'>"
                 "summary_table.csv</a>; per step in the sweep's <code>summary.csv</code>.</p>")
    if not comp.empty:
        parts.extend(_effects_html(comp))
    bad = results.runs[results.runs["status"] != "complete"]
    if not bad.empty:
        parts.append("<h2>Runs that are not complete</h2><table><tr><th class=l>key</th>"
                     "<th class=l>status</th><th class=l>reason</th></tr>")
        for _, r in bad.iterrows():
            parts.append(f"<tr><td class=l><code>{e(r['key'])}</code></td><td class=l>"
                         f"{e(r['status'])}</td><td class=l>{e(str(r['reason']))}</td></tr>")
        parts.append("</table>")
    for stem, heading in FIGURES.items():
        parts.append(f"<h2 id='{stem}'>{e(heading)}</h2>")
        if stem in figs:
            f = figs[stem]
            parts.append(f"<p><a href='{f['svg']}'><img src='{f['png']}' alt='{e(heading)}'>"
                         f"</a></p><p class='small'>{f['png']} · <a href='{f['svg']}'>SVG</a>"
                         f"</p>")
        if stem in notes:
            parts.append(f"<p class='note'>{e(notes[stem])}</p>")
    parts.extend(_provenance_html(results))
    parts.append(f"<p class='small'>Generated by ilgm_analysis on "
                 f"{datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}.</p>")
    parts.append("</body></html>")
    return "\n".join(parts)
