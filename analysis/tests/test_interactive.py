"""The interactive report (report/interactive.html): written beside report.html and linked from
it, it references nothing on the network; in Debian's headless Chromium (driven by
playwright-core, analysis/web/test/check-report.mjs) it loads without a console error, draws
one curve per configuration in each plot, hides a configuration when its legend entry is
clicked, and draws non-blank pixels in the 3D view, which turns when dragged. Without the
npm libraries the page and report.html say how to install them. The posture loader reads
stored segment end points when a run file has them and otherwise computes them.

The browser test skips when Chromium, node or the npm libraries are missing, unless the
environment variable CI is set: there it fails, because CI must run it."""

import json
import os
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import h5py
import numpy as np
import pytest

from ilgm_analysis import interactive, open_results
from ilgm_analysis.errors import ResultsError
from ilgm_analysis.report import make_report
from ilgm_analysis.runfile import RunFile

from conftest import REPO

WEB = REPO / "analysis" / "web"
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")


class _Refs(HTMLParser):
    """Every src and href attribute of the page's elements (script bodies are not markup)."""

    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        self.refs += [(tag, v) for k, v in attrs if k in ("src", "href") and v]


def remote_refs(text: str):
    p = _Refs()
    p.feed(text)
    return [(t, v) for t, v in p.refs if v.lower().startswith(("http://", "https://", "//"))]


def browser_missing() -> str:
    """Why the browser test cannot run here ('' when it can)."""
    if not (os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK)):
        return f"no Chromium at {CHROMIUM} (apt-get install chromium)"
    if not shutil.which("node"):
        return "no node (apt-get install nodejs npm)"
    if not (WEB / "node_modules" / "playwright-core").is_dir():
        return f"playwright-core is not installed (npm ci in {WEB})"
    libs, why = interactive.libraries()
    return "" if libs else why


@pytest.fixture(scope="module")
def se1b_dir(sweeps):
    """Two factors x two levels: four configurations, two seeds each."""
    return sweeps("se1b")


@pytest.fixture(scope="module")
def report(se1b_dir, tmp_path_factory):
    return make_report(se1b_dir, tmp_path_factory.mktemp("interactive") / "report")


def test_page_beside_report_and_offline(report):
    page = report.parent / "interactive.html"
    meta = json.loads((report.parent / "report.json").read_text())
    if not meta["interactive"]["written"]:
        if os.environ.get("CI"):
            pytest.fail(f"interactive report not written in CI: {meta['interactive']['message']}")
        pytest.skip(f"npm libraries missing: {meta['interactive']['message']}")
    assert "href='interactive.html'" in report.read_text()
    text = page.read_text()
    assert "href='report.html'" in text
    assert remote_refs(text) == [], remote_refs(text)
    assert remote_refs(report.read_text()) == []
    # the run files of these results hold no segments: computed from the joint angles
    assert meta["interactive"]["segments"] == "stored"
    assert "as stored in the run files by the engine" in text


def test_in_headless_chromium(report, se1b_dir, tmp_path):
    why = browser_missing()
    if why:
        if os.environ.get("CI"):
            pytest.fail(f"the browser test must run in CI, but {why}; run scripts/install-deps.sh")
        pytest.skip(f"browser test not run: {why} (scripts/install-deps.sh installs it)")
    page = report.parent / "interactive.html"
    shot = tmp_path / "interactive.png"
    proc = subprocess.run(["node", str(WEB / "test" / "check-report.mjs"), str(page), str(shot)],
                          capture_output=True, text=True, timeout=600, cwd=WEB,
                          env={**os.environ, "CHROMIUM": CHROMIUM})
    assert proc.returncode == 0, proc.stderr[-3000:]
    r = json.loads(proc.stdout.strip().splitlines()[-1])
    assert r["console_errors"] == [] and r["page_errors"] == [], r
    # the page loaded itself and nothing else
    assert r["requests"] == [page.resolve().as_uri()], r["requests"]
    assert r["remote_refs"] == []
    configs = len(open_results(se1b_dir).configs)
    assert configs == 4 and r["configs"] == configs
    assert [p["id"] for p in r["plots"]] == ["curve-babbling", "curve-test"]
    for p in r["plots"]:
        assert p["traces"] == configs and p["configs"] == configs, p
        assert p["drawn_lines"] >= configs, p  # every mean line drawn as an SVG path
    # a legend click hides that one configuration: its mean line and its band
    click = r["legend_click"]
    assert len(click["hidden"]) == 1, click
    assert click["drawn_lines"] < r["plots"][0]["drawn_lines"], (click, r["plots"][0])
    assert r["grasps"] >= 1 and r["message"] == ""
    v, after = r["viewer"], r["viewer_after_drag"]
    assert v["total"] > 0 and v["drawn"] > 0.005 * v["total"], v
    assert after["drawn"] > 0.005 * after["total"] and after["drawn"] != v["drawn"], (v, after)
    assert shot.stat().st_size > 10000


def test_without_libraries(se1b_dir, tmp_path):
    """No node_modules: a page and a report.html note that say what to install."""
    empty = tmp_path / "web"
    empty.mkdir()
    info = interactive.write_interactive(open_results(se1b_dir), tmp_path / "out", web=empty)
    assert not info["written"] and "npm ci" in info["message"]
    text = info["path"].read_text()
    assert "not available" in text and "npm ci" in text and "<script" not in text
    link = interactive.report_link(info)
    assert "not available" in link and "npm ci" in link and "href" not in link


def test_posture_segments_as_the_engine_stored_them(se1b_dir):
    """The engine's segments: one chain from the shoulder (the origin) through the elbow to the
    wrist, the arm segments as long as the configuration says, every phalanx as long as its
    configured length."""
    res = open_results(se1b_dir)
    rf = next(res.run(k) for k in res.complete_runs["key"] if res.run(k).n_postures > 0)
    seg, source = interactive.posture_segments(rf)
    assert source == "stored"
    assert seg.shape == (rf.n_postures, len(interactive.SEGMENT_ORDER), 2, 3)
    c = rf.config
    for i in range(rf.n_postures):
        np.testing.assert_array_equal(seg[i, 0, 0], [0.0, 0.0, 0.0])
        np.testing.assert_allclose(seg[i, 1, 0], seg[i, 0, 1])  # the arm is one chain
        np.testing.assert_allclose(np.linalg.norm(seg[i, 0, 1] - seg[i, 0, 0]),
                                   float(c["upper_arm_length"]))
        np.testing.assert_allclose(np.linalg.norm(seg[i, 1, 1] - seg[i, 1, 0]),
                                   float(c["forearm_length"]))
        # each finger's distal segment starts where its proximal one ends
        for finger in ("index", "middle", "ring", "little"):
            j = interactive.SEGMENT_ORDER.index(f"{finger}_proximal")
            np.testing.assert_allclose(seg[i, j + 1, 0], seg[i, j, 1], atol=1e-9)


def test_posture_segments_stored(se1b_dir, tmp_path):
    """A run file with /posture_segments: read as stored, not recomputed; a wrong shape or
    segment list is an error naming the file."""
    res = open_results(se1b_dir)
    rf = next(res.run(k) for k in res.complete_runs["key"] if res.run(k).n_postures > 0)
    engine, _ = interactive.posture_segments(rf)
    copy = tmp_path / f"{rf.key}.h5"
    shutil.copyfile(rf.path, copy)
    stored = engine + 1.5  # another dataset, so that reading the wrong one would show
    with h5py.File(copy, "a") as f:
        del f["posture_segments"]
        d = f.create_dataset("posture_segments", data=stored)
        d.attrs["segment_names"] = interactive.SEGMENT_ORDER
        d.attrs["units"] = "mu"
    seg, source = interactive.posture_segments(RunFile(copy, verify=False))
    assert source == "stored"
    np.testing.assert_array_equal(seg, stored)
    with h5py.File(copy, "a") as f:
        del f["posture_segments"]
        f.create_dataset("posture_segments", data=stored[:, :5])
    with pytest.raises(ResultsError, match="posture_segments has shape"):
        interactive.posture_segments(RunFile(copy, verify=False))
    with h5py.File(copy, "a") as f:
        del f["posture_segments"]
        d = f.create_dataset("posture_segments", data=stored)
        d.attrs["segment_names"] = list(reversed(interactive.SEGMENT_ORDER))
    with pytest.raises(ResultsError, match="segment_names"):
        interactive.posture_segments(RunFile(copy, verify=False))
