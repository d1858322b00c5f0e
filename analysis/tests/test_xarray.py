"""Run files and index.h5 open in xarray (engine h5netcdf) with named dimensions and
coordinates, holding the same values h5py reads (docs/HDF5.md, "Dimensions")."""
from pathlib import Path

import h5py
import numpy as np
import pytest

import xarray as xr  # scripts/install-deps.sh installs python3-xarray and python3-h5netcdf
from conftest import PUBLISHED, run_name


def a_run_file(results: Path) -> Path:
    return sorted(results.glob(PUBLISHED))[0]


def test_a_run_file_has_named_dimensions_and_metric_coordinates(se1a_dir):
    path = a_run_file(se1a_dir)
    with xr.open_dataset(path, engine="h5netcdf") as ds, h5py.File(path, "r") as f:
        assert ds.curve.dims == ("block", "curve_metric")
        assert ds.test.dims == ("snapshot", "test_metric")
        assert ds.test_conditions.dims == ("snapshot", "condition", "condition_metric")
        assert ds.conditions.dims == ("condition", "condition_field")
        assert ds.postures.dims == ("sample", "posture_metric")
        assert list(ds.curve_metric.values) == list(f["curve"].attrs["metrics"])
        assert list(ds.condition_metric.values) == list(f["test_conditions"].attrs["metrics"])
        np.testing.assert_array_equal(ds.curve.values, f["curve"][...])
        np.testing.assert_array_equal(ds.test_conditions.values, f["test_conditions"][...])
        column = list(f["curve"].attrs["metrics"]).index("success_rate")
        np.testing.assert_array_equal(ds.curve.sel(curve_metric="success_rate").values,
                                      f["curve"][:, column])
        assert ds.sizes["block"] == f["curve"].shape[0]
        assert ds.attrs["key"] == path.stem


def test_the_weights_group_has_snapshot_and_unit_dimensions(se1a_dir):
    path = a_run_file(se1a_dir)
    with xr.open_dataset(path, engine="h5netcdf", group="weights") as w, \
            h5py.File(path, "r") as f:
        assert w.W_AH.dims == ("snapshot", "H_unit", "A_unit")
        assert w.attempt.dims == ("snapshot",)
        np.testing.assert_array_equal(w.W_AH.values, f["weights/W_AH"][...])
        assert w.sizes["snapshot"] == f["weights/attempt"].shape[0]


def test_the_index_stacks_runs_along_a_run_coordinate(se1a_dir):
    path = se1a_dir / "index.h5"
    with xr.open_dataset(path, engine="h5netcdf") as ds, h5py.File(path, "r") as f:
        keys = [k.decode() if isinstance(k, bytes) else k for k in f["run_table/key"][...]]
        assert list(ds.run.values) == keys
        assert ds.curves.dims == ("run", "block", "curve_metric")
        assert ds.test_curves.dims == ("run", "snapshot", "test_metric")
        np.testing.assert_array_equal(ds.curves.values, f["curves"][...])
        one = ds.curves.sel(run=keys[0], curve_metric="success_rate").values
        with h5py.File(run_name(se1a_dir, keys[0]), "r") as run:
            column = list(run["curve"].attrs["metrics"]).index("success_rate")
            np.testing.assert_array_equal(one[: run["curve"].shape[0]], run["curve"][:, column])
    with xr.open_dataset(path, engine="h5netcdf", group="run_table") as table:
        assert table.key.dims == ("run",)
        assert table.sizes["run"] == len(keys)
