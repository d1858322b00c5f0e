"""The package installs offline into a venv that sees Debian's packages, and its console
command works from any directory without PYTHONPATH; every tidy table carries every
configuration key, the varied ones first; to_xarray gives labelled arrays."""

import os
import subprocess
import sys

import numpy as np
import pytest

import ilgm_analysis as ia

from conftest import ANALYSIS


def test_pip_install_editable_offline_and_console_command(se1a_dir, tmp_path):
    venv = tmp_path / "venv"
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--system-site-packages", str(venv)],
                   check=True, capture_output=True)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "--no-build-isolation",
                          "--no-deps", "--no-index", "-e", str(ANALYSIS)],
                         capture_output=True, text=True)
    assert pip.returncode == 0, pip.stdout + pip.stderr
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    cmd = venv / "bin" / "ilgm-analysis"
    proc = subprocess.run([str(cmd), "runs", str(se1a_dir)], capture_output=True, text=True,
                          cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.count("complete") == 6
    where = subprocess.run([str(venv / "bin" / "python"), "-c",
                            "import ilgm_analysis; print(ilgm_analysis.__file__)"],
                           capture_output=True, text=True, cwd=tmp_path, env=env)
    assert where.stdout.strip() == str(ANALYSIS / "ilgm_analysis" / "__init__.py")
    usage = subprocess.run([str(cmd), "--help"], capture_output=True, text=True, env=env)
    assert usage.stdout.startswith("usage: ilgm-analysis")
    bad = subprocess.run([str(cmd), "report", str(tmp_path / "nothing")], capture_output=True,
                         text=True, env=env)
    assert bad.returncode == 2 and "no such file or directory" in bad.stderr


def test_tables_carry_every_configuration_key_varied_first(se1a):
    full = se1a.config_of(se1a.configs["config"].iloc[0])
    assert list(se1a.config_table().columns) == (["config", "Randomness"]
                                                 + [k for k in full if k != "Randomness"])
    for name, table in (("curves", se1a.curves()), ("test_curves", se1a.test_curves()),
                        ("final_test", se1a.final_test()), ("postures", se1a.postures()),
                        ("attempts", se1a.attempts()),
                        ("test_conditions", se1a.test_conditions(final=True))):
        cols = list(table.columns)
        assert cols[:4] == ["key", "config", "replicate", "Randomness"], name
        for k in full:
            assert k in cols or f"config_{k}" in cols, (name, k)
        # the fixed keys follow the table's own columns
        assert cols.index("MAXBABBLE") > cols.index("Randomness"), name
        for _, r in table.drop_duplicates("config").iterrows():
            cfg = se1a.config_of(r["config"])
            assert r["MAXBABBLE"] == cfg["MAXBABBLE"] == 200
            assert r["elbow_limits_deg"] == tuple(cfg["elbow_limits_deg"])
    tc = se1a.test_conditions(final=True)
    # a key named like one of the table's own columns keeps the table's column
    assert tc["condition"].dtype == np.int64 and "config_condition" in tc
    assert "MAXBABBLE" not in se1a.curves(config_keys=False)


def test_combined_tables_carry_the_keys_that_differ_as_varied(sweeps):
    res = ia.open_many([sweeps("se3a"), sweeps("se3b")])
    t = res.final_test()
    assert "affordance_sees_condition" in res.varied
    assert list(t.columns).count("affordance_sees_condition") == 1
    assert (t["MAXBABBLE"] == 200).all() and t["MAXROTATE"].notna().all()


def test_to_xarray_has_a_dimension_per_factor(sweeps):
    res = ia.open_results(sweeps("se1b"))   # negReinforcement x Randomness x 2 replicates
    ds = res.to_xarray("test")
    assert ds.success_rate.dims == ("negReinforcement", "Randomness", "replicate", "snapshot")
    assert list(ds.negReinforcement.values) == [-0.1, 0.0]
    assert list(ds.Randomness.values) == [0.95, 1.0]
    t = res.test_curves()
    row = t[(t["negReinforcement"] == 0.0) & (t["Randomness"] == 0.95)
            & (t["replicate"] == 1) & (t["snapshot"] == 2)].iloc[0]
    assert ds.success_rate.sel(negReinforcement=0.0, Randomness=0.95, replicate=1,
                               snapshot=2).item() == row["success_rate"]
    assert ds.attrs["MAXROTATE"] == 5
    final = res.to_xarray("final")
    assert final.success_rate.dims == ("negReinforcement", "Randomness", "replicate")
    runs = res.to_xarray("learning", dims="run")
    assert runs.success_rate.dims == ("run", "block")
    assert set(runs["run"].values) == set(res.complete_runs["key"])
    assert list(runs.Randomness.dims) == ["run"]
    with pytest.raises(ValueError, match="table must be"):
        res.to_xarray("nope")
