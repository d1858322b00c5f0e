"""Reads an ilgm index.h5 and one run file with h5py and prints what it saw as JSON.

Used by the C++ storage tests (index_test.cpp) to check that Python readers see exactly what
was written: usage `python3 read_with_h5py.py INDEX_H5 RUN_KEY`. Run files of format_version 3:
`/curve`, `/test` and `/postures` are 2-D float64 datasets [row, metric] (docs/HDF5.md).
"""
import json
import math
import sys

import h5py
import numpy as np


def plain(value):
    """numpy values -> JSON-able Python values (NaN -> None)."""
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, (np.floating, float)):
        return None if math.isnan(value) else float(value)
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, bytes):
        return value.decode()
    return value


def table_column(table, metric):
    """Column `metric` of a run file's 2-D table (format_version 3: `/curve`, `/test` and
    `/postures` are float64 [row, metric], the columns named by the attribute `metrics`)."""
    if not isinstance(table, h5py.Dataset) or table.ndim != 2:
        raise SystemExit(f"{table.name} is not a 2-D dataset [row, metric]")
    metrics = list(table.attrs["metrics"])
    if table.shape[1] != len(metrics):
        raise SystemExit(f"{table.name} has {table.shape[1]} columns but {len(metrics)} metrics")
    i = metrics.index(metric)
    return i, table[:, i]


def main(index_path, key):
    out = {}
    with h5py.File(index_path, "r") as index:
        curves = index["curves"]
        out["curves_shape"] = list(curves.shape)
        out["curves_is_virtual"] = bool(curves.is_virtual)
        out["curves"] = plain(curves[...])
        out["metrics"] = list(curves.attrs["metrics"])
        out["test_curves_shape"] = list(index["test_curves"].shape)
        table = index["run_table"]
        out["keys"] = [k.decode() for k in table["key"][...]]
        status_enum = h5py.check_enum_dtype(table["status"].dtype)
        names = {v: k for k, v in status_enum.items()}
        out["status"] = [names[int(s)] for s in table["status"][...]]
        out["Randomness"] = plain(table["Randomness"][...])
        # the external link opens the run file as a group
        run = index["runs"][key]
        out["linked_key"] = run.attrs["key"]
        out["complete"] = plain(run.attrs["complete"])
        out["seed"] = int(run.attrs["seed"])
        curve = run["curve"]
        rate_column, success_rate = table_column(curve, "success_rate")
        out["success_rate"] = plain(success_rate)
        out["mean_E"] = plain(table_column(curve, "mean_E")[1])
        out["W_HR_shape"] = list(run["weights/W_HR"].shape)
        out["W_HR_first"] = plain(run["weights/W_HR"][0, 0, :3])
        out["joint_names"] = [str(n) for n in run["postures"].attrs["joint_names"]]
        out["config_json_randomness"] = json.loads(run["config_json"].asstr()[()])["Randomness"]
        out["config_Randomness"] = plain(run["config"].attrs["Randomness"])
        out["config_use_VR_type"] = type(run["config"].attrs["use_VR"]).__name__
        out["config_use_VR"] = plain(run["config"].attrs["use_VR"])
        out["config_list"] = plain(run["config"].attrs["hand_locMER_range_deg"])
        outcome = h5py.check_enum_dtype(run["attempts/outcome"].dtype)
        out["outcome_codes"] = {k: int(v) for k, v in outcome.items()}
        out["units"] = str(curve.attrs["metric_units"][rate_column])
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
