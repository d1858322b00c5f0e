"""The report: every figure exists as a PNG of the size it was drawn at, with something drawn
on it, and as an SVG; the HTML references each of them (or says why a figure does not apply),
gives the run counts and the engine's numbers in its summary table; from the package and from
the command line."""

import json
from html import escape as html_escape
import math
import os
import re
import subprocess
import sys

import pytest

from ilgm_analysis import figures, open_results
from ilgm_analysis.report import FIGURES, REPORT_DPI, make_report
from ilgm_analysis.results import read_invocations

from conftest import REPO, drawn_share, engine_final_test, png_pixels


def png_size(path):
    w, h, _, _ = png_pixels(path.read_bytes())
    return w, h


def cell(v) -> str:
    return "–" if math.isnan(v) else f"{v:.3f}"


def check_report(html_path, expected, skipped, results_dir=None, runs=None, configs=None,
                 varied=None):
    """The report in html_path's folder: every expected figure as a PNG of its drawn size with
    something drawn on it and an SVG, each referenced by the HTML; every skipped figure's note.
    With results_dir: the run and configuration counts in the HTML, and its summary table
    holding the engine's numbers (summary.csv, written by the C++ engine) for every
    configuration."""
    out = html_path.parent
    html = html_path.read_text()
    meta = json.loads((out / "report.json").read_text())
    assert set(meta["figures"]) == set(expected), meta["notes"]
    for stem in expected:
        png, svg = out / f"{stem}.png", out / f"{stem}.svg"
        w, h, channels, raw = png_pixels(png.read_bytes())
        inches = meta["figures"][stem]["inches"]
        # the drawn size in pixels (matplotlib truncates the product to whole pixels)
        assert abs(w - inches[0] * REPORT_DPI) <= 1 and abs(h - inches[1] * REPORT_DPI) <= 1, stem
        assert w >= 600 and h >= 300, (stem, w, h)
        # a drawn figure, not an empty canvas (which filters to all zeros); filled areas filter
        # to zeros too, so what counts is edges and text, whose share of the pixels falls as
        # 1/dpi: 1% at 110 dpi
        assert drawn_share(raw, w, channels) > 0.01 * 110 / REPORT_DPI, stem
        svg_text = svg.read_text()
        assert "<svg" in svg_text[:2000] and svg_text.count("<path") >= 10, stem
        assert f"src='{stem}.png'" in html and f"href='{stem}.svg'" in html
    for stem, pattern in skipped.items():
        assert not (out / f"{stem}.png").exists()
        assert re.search(pattern, meta["notes"][stem]), meta["notes"][stem]
        assert re.search(pattern, html.replace("&#x27;", "'")), pattern
    for heading in FIGURES.values():
        assert heading in html
    assert "Summary" in html and "summary_table.csv" in html
    if results_dir is not None:
        assert (f"{runs} complete runs; {configs} configurations; varied keys: {varied}."
                in html), re.search(r"Results: .*?</p>", html).group(0)
        final = engine_final_test(results_dir)
        assert len(final) == configs
        for config, f in final.items():
            cells = (f"<td>{int(f['n'])}</td><td>{cell(f['mean'])}</td><td>{cell(f['sd'])}</td>"
                     f"<td>[{cell(f['ci95_low'])}, {cell(f['ci95_high'])}]</td>")
            assert cells in html, (config, cells)
    return html


#: Notes of the per-condition figures when the sweep's conditions are of the other kind.
NO_TILT = {"condition_curves": "do not vary the object tilt"}
NO_LOCATION = {"location_maps": "do not vary the object location"}


@pytest.fixture(scope="module")
def se1a_report(se1a_dir, tmp_path_factory):
    return make_report(se1a_dir, tmp_path_factory.mktemp("se1a_report") / "report")


def test_report_single_axis_sweep_without_R(se1a_dir, se1a_report):
    """SE1a: one swept axis (heat map = axis x replicate), no R layer (map skipped), one
    object placement (neither per-condition figure)."""
    html_path = se1a_report
    skipped = {"wrist_rotation_map": "no R layer", **NO_TILT, **NO_LOCATION}
    expected = [s for s in FIGURES if s not in skipped]
    # conftest.SWEEPS["se1a"]: Randomness 0.85, 1.0 x 3 replicates
    html = check_report(html_path, expected, skipped, se1a_dir, runs=6, configs=2,
                        varied="Randomness")
    assert "one placement of the object" in html
    assert "axis × replicate" in html
    res = open_results(se1a_dir)
    for label in res.configs["label"]:
        assert label in html
    assert figures.heatmap_axes(res)[0] == "replicate"


def test_report_shows_how_the_results_were_made(se1a_dir, se1a_report):
    """The report's provenance: every `ilgm run` on the folder with its command, commit and
    host, the sweep file's text and the expanded sweep, as the manifest records them."""
    manifest = json.loads((se1a_dir / "manifest.json").read_text())
    invocations = read_invocations(se1a_dir, manifest)
    lines = (se1a_dir / "invocations.jsonl").read_text().splitlines()
    assert len(lines) >= 2 * len(invocations), "a start and an end line per invocation"
    html = se1a_report.read_text()
    assert "How these results were made" in html
    assert invocations, "the engine recorded no invocation"
    assert all(inv["ended"] and inv["exit_status"] == 0 for inv in invocations), invocations
    for inv in invocations:
        for field in ("command", "git_commit", "host", "started"):
            assert str(inv[field]) and html_escape(str(inv[field])) in html, field
    assert manifest["sweep"]["expanded"].splitlines()[0] in html.replace("&#x27;", "'")
    meta = json.loads((se1a_report.parent / "report.json").read_text())
    assert meta["provenance"]["invocations"] == invocations


def test_report_two_axes_with_R(se3_dir, se1a_report, tmp_path):
    """SE3 test sweep: two swept dimensions (one a zip pair), an R layer, tilt conditions:
    every figure but the location maps."""
    html_path = make_report(se3_dir, tmp_path / "report")
    # conftest.SWEEPS["se3"]: 2 (affordance_sees_condition) x 2 (zip) configurations x 2
    html = check_report(html_path, [s for s in FIGURES if s not in NO_LOCATION], NO_LOCATION,
                        se3_dir, runs=8, configs=4,
                        varied="affordance_sees_condition, maxTILT, tilt_code_len")
    # Other data, other pictures: the figures both reports draw differ pixel for pixel.
    for stem in ("learning_curves", "final_success_heatmap", "hand_position_map", "grasp_types"):
        if not (html_path.parent / f"{stem}.png").exists():
            continue
        mine = png_pixels((html_path.parent / f"{stem}.png").read_bytes())
        other = png_pixels((se1a_report.parent / f"{stem}.png").read_bytes())
        assert mine[3] != other[3], f"{stem}.png is the same picture for SE1a and SE3 data"
    assert "no off-grid tilts" in html  # this sweep tests the training tilts only
    res = open_results(se3_dir)
    mode, keys, _ = figures.heatmap_axes(res)
    assert mode == "grid" and keys == ["affordance_sees_condition", "maxTILT"]
    assert figures._axis_label(res, "maxTILT") == "maxTILT (paired with tilt_code_len)"


def test_report_of_two_folders_has_the_tilt_curves(sweeps, tmp_path):
    """SE3a and SE3b read together: the per-tilt curves with off-grid tilts, no location
    maps."""
    html_path = make_report([sweeps("se3a"), sweeps("se3b")], tmp_path / "report")
    meta = json.loads((html_path.parent / "report.json").read_text())
    assert "condition_curves" in meta["figures"] and "location_maps" not in meta["figures"]
    assert "open markers: off-grid tilts" in meta["notes"]["condition_curves"]


def test_report_command_line_from_repo_root(se1a_dir, tmp_path):
    """`PYTHONPATH=analysis python3 -m ilgm_analysis report DIR` writes DIR/report/."""
    target = tmp_path / "res"
    import shutil
    shutil.copytree(se1a_dir, target)
    env = dict(os.environ, PYTHONPATH=str(REPO / "analysis"))
    proc = subprocess.run([sys.executable, "-m", "ilgm_analysis", "report", str(target)],
                          capture_output=True, text=True, cwd=REPO, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == str(target / "report" / "report.html")
    assert (target / "report" / "learning_curves.png").exists()
    bad = subprocess.run([sys.executable, "-m", "ilgm_analysis", "report", str(tmp_path / "no")],
                         capture_output=True, text=True, cwd=REPO, env=env)
    assert bad.returncode == 2 and "no such file or directory" in bad.stderr


def test_report_with_nothing_swept(sweeps, tmp_path):
    """One configuration (SE4 test sweep): the heat map is skipped with a note; location
    conditions: the location maps, not the tilt curves."""
    results_dir = sweeps("se4")
    html_path = make_report(results_dir, tmp_path / "report")
    skipped = {"final_success_heatmap": "nothing is swept", **NO_TILT}
    expected = [s for s in FIGURES if s not in skipped]
    res = open_results(results_dir)
    if sum(res.run(k).n_postures for k in res.complete_runs["key"]) == 0:
        expected.remove("grasp_posture")  # a tiny SE4 run may not grasp at all
        skipped["grasp_posture"] = "no run holds a final posture"
    # conftest.SWEEPS["se4"]: nothing swept, 2 replicates
    check_report(html_path, expected, skipped, results_dir, runs=2, configs=1, varied="none")


def test_the_pictured_grasp_is_of_the_most_frequent_type(se1a):
    """The report pictures the lowest-E posture of the grasp type stored most often, not the
    lowest-E posture overall (which may be a rare type)."""
    import pandas as pd
    cats = ["none", "power", "precision", "side", "other"]
    post = pd.DataFrame({
        "E": [0.20, 0.60, 0.50, 0.70, 0.40],
        "grasp_type": pd.Categorical(["other", "power", "power", "power", "precision"],
                                     categories=cats),
    })
    assert figures.representative_sample(post) == 2  # power, E 0.50; not "other" at 0.20
    # A tie between types goes to the first in GRASP_TYPES (power before other).
    tie = post.iloc[[0, 1]].reset_index(drop=True)
    assert figures.representative_sample(tie) == 1
    # On a real sweep the pictured sample has its run's most frequent type and, among those,
    # the lowest E.
    rf, sample = figures.best_posture(se1a)
    stored = rf.postures()
    types = stored["grasp_type"].astype(str)
    counts = types.value_counts()
    assert counts[types.iloc[sample]] == counts.max()
    assert stored["E"].iloc[sample] == stored.loc[types == types.iloc[sample], "E"].min()
