"""Every notebook executes top to bottom with nbconvert --execute against a small real sweep
of its experiment, without error, and shows its figures (decoded, something drawn, none the
same as another notebook's) and the engine's numbers for its data.

The notebooks run two at a time (the machine has 2 cores) in one session fixture; each test
then checks its notebook's result.
"""

import base64
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import List

import nbformat
import pytest

from conftest import ANALYSIS, drawn_share, engine_final_test, png_pixels

NOTEBOOKS = ANALYSIS / "notebooks"
#: notebook -> test sweeps it runs against (conftest.SWEEPS); SE3 reads two directories
#: together, as the paper's separate SE3a and SE3b sweeps
SWEEP_OF = {"tour": ["se3"], "se1a": ["se1a"], "se1b": ["se1b"], "se2": ["se2"],
            "se3": ["se3a", "se3b"], "se4": ["se4"]}


def nbconvert_command(notebook: Path, out_dir: Path):
    # `jupyter nbconvert` (Debian package jupyter-nbconvert) is the same program as the module.
    return [sys.executable, "-m", "nbconvert", "--to", "notebook", "--execute",
            "--ExecutePreprocessor.timeout=600", "--output-dir", str(out_dir), str(notebook)]


@pytest.fixture(scope="session")
def executed(sweeps, tmp_path_factory):
    results = {name: os.pathsep.join(str(sweeps(s)) for s in names)  # sweeps first, serially
               for name, names in SWEEP_OF.items()}
    out = tmp_path_factory.mktemp("notebooks")

    def run(name):
        env = dict(os.environ, ILGM_RESULTS=results[name], MPLBACKEND="Agg",
                   PYDEVD_DISABLE_FILE_VALIDATION="1")
        env.pop("PYTHONPATH", None)  # the notebook must find the package by itself
        proc = subprocess.run(nbconvert_command(NOTEBOOKS / f"{name}.ipynb", out),
                              capture_output=True, text=True, env=env, cwd=NOTEBOOKS)
        return name, proc

    with ThreadPoolExecutor(max_workers=2) as pool:
        done = dict(pool.map(run, SWEEP_OF))
    return out, done


def outputs_of(out: Path, name: str):
    nb = nbformat.read(out / f"{name}.ipynb", as_version=4)
    return nb, [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]


def numbers_in(outputs) -> List[float]:
    """Every number shown in the text of the outputs (printed, or a table's text/plain form)."""
    text = []
    for o in outputs:
        if o.get("output_type") == "stream":
            text.append(o.get("text", ""))
        text.append(o.get("data", {}).get("text/plain", ""))
    return [float(x) for x in re.findall(r"-?\d+\.\d+(?:e-?\d+)?|-?\d+", "\n".join(text))]


#: Notebooks that show every configuration's final test success (stats.final_statistics, or
#: stats.compare_along's mean_a and mean_b).
SHOW_FINAL = ["tour", "se1a", "se1b", "se3", "se4"]


@pytest.mark.parametrize("name", list(SWEEP_OF))
def test_notebook_executes(name, executed):
    out, done = executed
    proc = done[name]
    assert proc.returncode == 0, f"{name}.ipynb failed:\n{proc.stderr[-4000:]}"
    nb, outputs = outputs_of(out, name)
    errors = [o for o in outputs if o.get("output_type") == "error"]
    assert not errors, errors
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 3, f"{name}.ipynb shows only {len(images)} figures"
    for i, image in enumerate(images):  # each decodes, and has something drawn on it
        w, h, channels, raw = png_pixels(base64.b64decode(image["data"]["image/png"]))
        assert w >= 200 and h >= 150, (name, i, w, h)
        assert drawn_share(raw, w, channels) > 0.005, (name, i)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code), "a cell did not run"


@pytest.mark.parametrize("name", SHOW_FINAL)
def test_notebook_shows_the_engines_final_success(name, executed, sweeps):
    """The numbers a notebook shows are those of its data: every configuration's mean final
    test success as the engine computed it (summary.csv) is among them (pandas shows 6
    decimals)."""
    out, done = executed
    assert done[name].returncode == 0, f"{name}.ipynb failed"
    shown = numbers_in(outputs_of(out, name)[1])
    for sweep in SWEEP_OF[name]:
        for config, final in engine_final_test(sweeps(sweep)).items():
            assert any(abs(x - final["mean"]) <= 5e-6 for x in shown), \
                f"{name}.ipynb does not show {config}'s final success {final['mean']}"


def test_the_tour_counts_the_runs_of_its_sweep(executed):
    out, _ = executed
    text = "".join(o.get("text", "") for o in outputs_of(out, "tour")[1]
                   if o.get("output_type") == "stream")
    # conftest.SWEEPS["se3"]: 4 configurations x 2 replicates; 200 attempts in blocks of 50,
    # a test point every 50 attempts and at attempt 0
    assert "{'complete': 8, 'incomplete': 0, 'failed': 0, 'corrupt': 0, 'missing': 0}" in text
    assert "32 block rows, 40 test rows" in text


def test_notebooks_picture_their_own_data(executed):
    """Different data, different pictures: no figure of one notebook is pixel for pixel a
    figure of another (each reads other sweeps)."""
    out, _ = executed
    seen = {}
    for name in SWEEP_OF:
        for o in outputs_of(out, name)[1]:
            data = o.get("data", {}).get("image/png")
            if data is None:
                continue
            pixels = png_pixels(base64.b64decode(data))[3]
            assert seen.setdefault(pixels, name) == name, \
                f"{name}.ipynb shows a figure of {seen[pixels]}.ipynb"


def test_committed_notebooks_are_the_generators_output(tmp_path):
    """The .ipynb files are what make_notebooks.py writes (no stale or hand-edited copy)."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("make_notebooks",
                                                  NOTEBOOKS / "make_notebooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.HERE = tmp_path
    for name, cells in mod.NOTEBOOKS.items():
        fresh = mod.notebook(name, cells).read_text()
        committed = (NOTEBOOKS / f"{name}.ipynb").read_text()
        assert fresh == committed, f"{name}.ipynb differs from make_notebooks.py's output"
    assert set(mod.NOTEBOOKS) == set(SWEEP_OF)
