"""The interactive report: ``report/interactive.html``, one self-contained page beside
``report.html`` with learning curves to hover and toggle per configuration (plotly.js) and a
3D view of learned grasps — arm, hand and object — to turn and zoom (three.js).

``report.make_report`` calls :func:`add_to_report` last, which writes the page and links it
from ``report.html``. The page loads nothing: plotly.js (``plotly.min.js``) and the page's
bundle (``src/report.js`` with three.js and its OrbitControls, built by esbuild into
``dist/report.js``) are inlined, and so are the data, as JSON. Every library comes from
npm, pinned in ``analysis/web/package-lock.json`` and installed by ``npm ci``
(``scripts/install-deps.sh`` runs it). Without them the page says so and how to install
them, and ``report.html`` says the same; the static report is written either way.

The data block (``<script type="application/json" id="ilgm-data">``) holds ``configs``
(config hash -> label), ``curves`` (per plot: per configuration the x values and the mean,
min, max and n over seeds), ``grasps`` (posture samples with their segment end points and the
placed object) and ``viewer`` (segment names).
"""

from __future__ import annotations

import html
import json
import math
import os
import re
import shutil
import subprocess
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np
import pandas as pd

from . import objects as obj
from .errors import ResultsError
from .figures import representative_sample
from .results import Results
from .runfile import SEGMENT_NAMES, RunFile

#: The npm project whose libraries the page inlines (package.json, package-lock.json).
WEB_DIR = Path(__file__).resolve().parents[1] / "web"

#: Segments of a posture, in the order of the stored ``/posture_segments`` rows' second axis.
SEGMENT_ORDER = SEGMENT_NAMES


#: Visual radius of the upper arm and forearm capsules (mu); the model has no arm thickness.
ARM_RADIUS = 40.0

#: Grasps per configuration in the 3D view: each run's representative posture, up to this many.
GRASPS_PER_CONFIG = 6


# ---- postures -----------------------------------------------------------------------------

def posture_segments(run: RunFile) -> Tuple[np.ndarray, str]:
    """Segment end points of every stored posture of ``run`` (RunFile.posture_segments) and
    where they came from, ``"stored"``: the engine's kinematics, never recomputed here."""
    return run.posture_segments(), "stored"


def _grasps(results: Results) -> Tuple[List[Dict], List[str]]:
    """Per configuration up to GRASPS_PER_CONFIG runs' representative postures (figures'
    representative_sample), and the sources of their segments."""
    grasps, sources = [], []
    runs = results.complete_runs
    for cfg in results.configs["config"]:
        taken = 0
        for key in runs.loc[runs["config"] == cfg, "key"]:
            if taken >= GRASPS_PER_CONFIG:
                break
            rf = results.run(key)
            if rf.n_postures == 0:
                continue
            post = rf.postures()
            sample = representative_sample(post)
            segments, source = posture_segments(rf)
            sources.append(source)
            row = post.iloc[sample]
            model = obj.ObjectModel.from_config(rf.config)
            pose = obj.place_from_posture(model, row)
            o = {"shape": model.shape, "describe": model.describe(),
                 "centre": _round(pose.centre, 2), "R_WO": _round(pose.R_WO, 6)}
            if model.shape == "sphere":
                o["radius"] = model.radius
            elif model.shape == "cylinder":
                o.update(radius=model.radius, half_length=model.half_length)
            else:
                o["half_extents"] = _round(model.half_extents, 3)
            grasps.append({
                "config": cfg, "key": str(key), "sample": sample,
                "grasp_type": str(row["grasp_type"]), "E": _round(row["E"], 4),
                "phalanx_radius": float(rf.config.get("phalanx_radius", 16.0)),
                "arm_radius": ARM_RADIUS,
                "segments": _round(segments[sample], 2), "object": o})
            taken += 1
    return grasps, sources


# ---- curves -------------------------------------------------------------------------------

def _series(df: pd.DataFrame, x: str, y: str, configs: List[str]) -> List[Dict]:
    """Per configuration (in ``configs`` order): mean, min, max and n over seeds of ``y`` at
    each ``x``."""
    out = []
    for cfg in configs:
        d = df[(df["config"] == cfg) & df[y].notna()]
        if d.empty:
            continue
        g = d.groupby(x)[y].agg(["mean", "min", "max", "count"]).sort_index()
        out.append({"config": cfg, "x": [int(v) for v in g.index],
                    "mean": _round(g["mean"], 4), "min": _round(g["min"], 4),
                    "max": _round(g["max"], 4), "n": [int(v) for v in g["count"]]})
    return out


def _curves(results: Results) -> List[Dict]:
    configs = list(results.configs["config"])
    babble = results.curves()
    if not babble.empty:
        babble = babble.assign(attempts_done=babble["first_attempt"] + babble["attempts"])
    test = results.test_curves()
    return [
        {"id": "babbling", "title": "Babbling success rate per block",
         "x_label": "attempts of learning (end of block)", "y_label": "success rate",
         "y_range": [-0.02, 1.02],
         "series": _series(babble, "attempts_done", "success_rate", configs)
         if not babble.empty else []},
        {"id": "test", "title": "Test success rate (learning off)",
         "x_label": "attempts of learning", "y_label": "success rate",
         "y_range": [-0.02, 1.02],
         "series": _series(test, "attempt", "success_rate", configs) if not test.empty else []},
    ]


def _round(a, digits: int):
    """A JSON-ready nested list with NaN as None."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return None if math.isnan(v) else round(v, digits)
    return [_round(v, digits) for v in a]


# ---- libraries ----------------------------------------------------------------------------

def _bundle(web: Path) -> Optional[Path]:
    """The page bundle ``dist/report.js``, built again with the pinned esbuild when a source
    or the lock file is newer (a bundle that does not match its source would be a silent
    mismatch)."""
    dist = web / "dist" / "report.js"
    sources = list((web / "src").glob("*.js")) + [web / "package-lock.json"]
    newest = max((p.stat().st_mtime for p in sources if p.exists()), default=0.0)
    if dist.exists() and dist.stat().st_mtime >= newest:
        return dist
    esbuild = web / "node_modules" / ".bin" / "esbuild"
    if not (esbuild.exists() and shutil.which("node")):
        return dist if dist.exists() else None
    proc = subprocess.run(["npm", "run", "--silent", "build"], cwd=web, capture_output=True,
                          text=True)
    if proc.returncode != 0 or not dist.exists():
        raise RuntimeError(f"building {dist} with `npm run build` failed (exit "
                           f"{proc.returncode}): {(proc.stderr or proc.stdout).strip()[:500]}")
    return dist


def libraries(web: "os.PathLike[str] | str" = WEB_DIR) -> Tuple[Optional[Dict[str, Path]], str]:
    """The inlined scripts — ``plotly`` (plotly.min.js) and ``page`` (the bundle) — or None
    and why they are missing."""
    web = Path(web)
    plotly = web / "node_modules" / "plotly.js-dist-min" / "plotly.min.js"
    three = web / "node_modules" / "three" / "package.json"
    if not (plotly.exists() and three.exists()):
        return None, (f"the JavaScript libraries are not installed in {web}/node_modules: run "
                      f"scripts/install-deps.sh as root, or `npm ci` in {web}")
    try:
        page = _bundle(web)
    except RuntimeError as e:  # the static report still gets written, with this reason
        return None, str(e)
    if page is None:
        return None, (f"the page bundle {web}/dist/report.js is missing and esbuild is not "
                      f"installed: run `npm ci && npm run build` in {web}")
    return {"plotly": plotly, "page": page}, ""


# ---- the page -----------------------------------------------------------------------------

_CSS = """
body { font-family: DejaVu Sans, Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1300px;
       color: #222; line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ddd; }
.small { font-size: 0.85em; color: #666; } .plot { margin: 1em 0; }
.message { padding: 1em; background: #fff4e5; border: 1px solid #f0c36d; }
#grasp-view { width: 100%; height: 560px; border: 1px solid #ddd; }
#grasp-view canvas { display: block; touch-action: none; }
select { max-width: 100%; } button { margin-left: 0.5em; }
"""


def _script(text: str) -> str:
    # A literal "</script" inside would end the element early; "<\/" means the same in JS.
    return "<script>" + re.sub(r"</(script)", r"<\\/\1", text, flags=re.I) + "</script>"


def write_interactive(results: Results, out: "os.PathLike[str] | str",
                      web: "os.PathLike[str] | str" = WEB_DIR) -> Dict:
    """Writes ``out/interactive.html``; returns {"path", "written": bool (False: a page that
    only says why the libraries are missing), "message", "segments": "stored", "computed",
    "mixed" or "none"}."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "interactive.html"
    e = html.escape
    libs, why = libraries(web)
    head = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>ilgm interactive report: "
            f"{e(results.sweep)}</title><style>{_CSS}</style></head><body>"
            f"<h1>ilgm interactive report: {e(results.sweep)}</h1>"
            f"<p class='small'>Results: <code>{e(str(results.dir))}</code>. The static figures, "
            f"tables and statistics are in <a href='report.html'>report.html</a>.</p>")
    if libs is None:
        path.write_text(head + f"<p class='message'>The interactive figures are not available: "
                               f"{e(why)}.</p></body></html>", encoding="utf-8")
        return {"path": path, "written": False, "message": why, "segments": "none"}
    grasps, sources = _grasps(results)
    kinds = set(sources)
    segments = "stored" if kinds else "none"
    source_text = {
        "stored": "segment end points as stored in the run files by the engine's kinematics",
        "none": "no stored postures"}[segments]
    data = {"configs": {c: {"label": str(l)} for c, l in
                        zip(results.configs["config"], results.configs["label"])},
            "curves": _curves(results), "grasps": grasps,
            "viewer": {"segment_names": SEGMENT_ORDER}}
    blob = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    body = [
        head,
        "<h2>Learning curves</h2><p class='small'>Mean over seeds (line) and the range over "
        "seeds (band) per configuration. Hover for the values and n; click a configuration in "
        "the legend to hide or show it, double-click to show it alone; drag to zoom, "
        "double-click the plot to reset.</p><div id='curves'></div>",
        "<h2>Learned grasps in 3D</h2><p class='small'>Per configuration, each run's "
        "representative stored grasp (the lowest-E posture of the grasp type the run stored "
        f"most often), up to {GRASPS_PER_CONFIG} runs; {e(source_text)}. Drag to turn, wheel to "
        "zoom, right-drag (or shift-drag) to pan. Arm and fingers are capsules (arm thickness "
        "for the picture only), the palm a flat polygon, the object translucent; the axes at the "
        "shoulder are x forward (red), y left (green), z up (blue), 200 mu long.</p>",
        "<p><select id='grasp-select'></select><button id='view-arm'>whole arm</button>"
        "<button id='view-hand'>hand close-up</button></p><div id='grasp-view'></div>"
        "<p class='small' id='grasp-caption'></p>",
        f"<script type='application/json' id='ilgm-data'>{blob}</script>",
        _script(libs["plotly"].read_text(encoding="utf-8")),
        _script(libs["page"].read_text(encoding="utf-8")),
        "</body></html>",
    ]
    path.write_text("\n".join(body), encoding="utf-8")
    return {"path": path, "written": True, "message": "", "segments": segments}


def report_link(info: Dict) -> str:
    """The paragraph report.html shows about the interactive page."""
    if info["written"]:
        return ("<p><b><a href='interactive.html'>Interactive report</a></b>: learning curves "
                "to hover and toggle per configuration, and the learned grasps in 3D to turn "
                "and zoom (works offline; needs WebGL for the 3D view).</p>")
    return (f"<p class='note'>The interactive report is not available: "
            f"{html.escape(info['message'])}.</p>")


def add_to_report(results: Results, html_path: "os.PathLike[str] | str") -> Dict:
    """Writes ``interactive.html`` beside a written ``report.html``, puts report_link's
    paragraph into ``report.html`` before its first section heading and records the page in
    ``report.json`` (``interactive``: written, message, segments). Returns write_interactive's
    result. report.py calls this last, so that the static report is made the same with or
    without the interactive page."""
    html_path = Path(html_path)
    info = write_interactive(results, html_path.parent)
    text = html_path.read_text(encoding="utf-8")
    at = text.find("<h2")
    if at < 0:
        at = text.find("</body>")
    if at < 0:
        at = len(text)
    html_path.write_text(text[:at] + report_link(info) + "\n" + text[at:], encoding="utf-8")
    meta_path = html_path.parent / "report.json"
    if meta_path.exists():
        meta = json.loads(meta_path.read_text(encoding="utf-8"))
        meta["interactive"] = {k: info[k] for k in ("written", "message", "segments")}
        meta_path.write_text(json.dumps(meta, indent=1), encoding="utf-8")
    return info
