"""Every notebook executes top to bottom with nbconvert --execute against a small real sweep
of its experiment, without error, and shows its figures.

The notebooks run two at a time (the machine has 2 cores) in one session fixture; each test
then checks its notebook's result.
"""

import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import nbformat
import pytest

from conftest import ANALYSIS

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


@pytest.mark.parametrize("name", list(SWEEP_OF))
def test_notebook_executes(name, executed):
    out, done = executed
    proc = done[name]
    assert proc.returncode == 0, f"{name}.ipynb failed:\n{proc.stderr[-4000:]}"
    nb = nbformat.read(out / f"{name}.ipynb", as_version=4)
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    errors = [o for o in outputs if o.get("output_type") == "error"]
    assert not errors, errors
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 3, f"{name}.ipynb shows only {len(images)} figures"
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.get("execution_count") for c in code), "a cell did not run"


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
