"""One run file ``runs/<ab>/<key>.h5``, checked before it is trusted (layout: docs/HDF5.md).

A :class:`RunFile` first checks the file's bytes against its completion record
``<key>.done.json`` beside it (size and SHA-256, by the engine's rules: ``integrity.py``), so
h5py never parses a damaged or edited file; then it is opened once to check it (format,
version, completion marker, every table of the layout: the 2-D tables ``/curve``, ``/test`` and
``/postures`` with the expected ``metrics``, the per-attempt columns with consistent lengths)
and to read its identity and configuration. Every later read checks the record again (the
digest is reused while the file is unchanged) and opens the file for the duration of that read,
so a notebook never holds hundreds of HDF5 handles open.

Example::

    rf = RunFile("results/default/runs/b5/b558cd18a4cdc9c0.h5")
    rf.config["Randomness"]          # 0.85, from /config_json
    rf.test()                        # DataFrame, one row per test-mode evaluation
    W = rf.weights(-1)               # final snapshot: {"W_AH": [H, A] array, ...}
    RunFile("copy/of/a/run.h5", verify=False)   # a file without its record: structure only
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Dict, List, Optional

import h5py
import numpy as np
import pandas as pd

from .errors import CorruptRunError, ResultsError
from .integrity import RUN_FORMAT_VERSION, DigestCache, _Refused, check_run_path, file_version

RUN_FORMAT = "ilgm-run"
INDEX_FORMAT = "ilgm-index"
#: format_version values this package reads, per format (docs/HDF5.md; ``ilgm run`` reruns
#: files of older versions).
KNOWN_FORMAT_VERSIONS = {"ilgm-run": (RUN_FORMAT_VERSION,), "ilgm-index": (3,)}

#: Columns of ``/curve`` (float64 ``[block, metric]``, docs/HDF5.md), in file order.
CURVE_COLUMNS = [
    "block", "first_attempt", "attempts", "successes", "success_rate", "mean_reward", "mean_E",
    "reach1_failures", "no_contact", "hand_in_object", "grasp_power", "grasp_precision",
    "grasp_side", "grasp_other",
]
#: Columns of ``/test`` (float64 ``[snapshot, metric]``), in file order.
TEST_COLUMNS = [
    "attempt", "trials", "successes", "success_rate", "mean_E",
    "grasp_power", "grasp_precision", "grasp_side", "grasp_other",
    "offgrid_trials", "offgrid_successes", "offgrid_success_rate",
]
#: Fields of ``/conditions`` (float64 ``[condition, field]``): the conditions test mode
#: evaluates, training ones (``on_grid`` 1) first, then off-grid ones (``test_conditions``).
CONDITION_COLUMNS = [
    "on_grid", "object_tilt", "object_azimuth", "object_elevation", "object_distance",
    "grid_0", "grid_1", "grid_2",
]
#: Metrics of ``/test_conditions`` (float64 ``[snapshot, condition, metric]``): each test-mode
#: evaluation per condition; modes and means of H and R in rad (radius in mu), R given the H
#: and V modes.
CONDITION_TEST_COLUMNS = [
    "trials", "successes", "success_rate", "mean_E",
    "outcome_reach1_failed", "outcome_no_contact", "outcome_too_few_contacts",
    "outcome_object_behind_palm", "outcome_unstable", "outcome_hand_in_object",
    "grasp_power", "grasp_precision", "grasp_side", "grasp_other",
    "H_mode_azimuth", "H_mode_elevation", "H_mode_radius", "H_mode_p",
    "H_mean_azimuth", "H_mean_elevation", "H_mean_radius",
    "V_mode", "V_mode_p", "V_mean",
    "R_mode_bank", "R_mode_pitch", "R_mode_heading", "R_mode_p",
    "R_mean_bank", "R_mean_pitch", "R_mean_heading",
]
#: Columns of ``/attempts`` (present when ``record_attempts = true``).
ATTEMPT_COLUMNS = [
    "attempt", "condition", "h_unit", "v_unit", "r_unit", "outcome", "E", "reward",
    "n_contacts", "grasp_type",
]
#: Connection matrices of ``/weights``, each ``[snapshot, post units, pre units]``.
WEIGHT_NAMES = ["W_AH", "W_AV", "W_AR", "W_HR", "W_VR"]
#: (post layer, pre layer) of each matrix.
WEIGHT_LAYERS = {"W_AH": ("H", "A"), "W_AV": ("V", "A"), "W_AR": ("R", "A"),
                 "W_HR": ("R", "H"), "W_VR": ("R", "V")}

#: Grasp types of MODEL.md §6 in code order 0..3 (code -1 = none).
GRASP_TYPES = ["power", "precision", "side", "other"]
#: Outcomes of one attempt in code order 0..6.
OUTCOMES = ["success", "reach1_failed", "no_contact", "too_few_contacts", "object_behind_palm",
            "unstable", "hand_in_object"]
#: Joint order of the joint columns of ``/postures`` (sim::JointVector order).
#: Segments of ``/posture_segments`` (its attribute ``segment_names``): the upper arm (shoulder to
#: elbow), the forearm (elbow to wrist), then the phalanges in the engine's order.
SEGMENT_NAMES = [
    "upper_arm", "forearm",
    "thumb_metacarpal", "thumb_proximal", "thumb_distal",
    "index_proximal", "index_distal", "middle_proximal", "middle_distal",
    "ring_proximal", "ring_distal", "little_proximal", "little_distal",
]

JOINT_NAMES = [
    "shoulder_flex", "shoulder_abd", "shoulder_rot", "elbow", "wrist_pitch", "wrist_heading",
    "wrist_bank", "thumb_cmc_flex", "thumb_cmc_abd", "thumb_mcp", "index_mcp", "index_distal",
    "middle_mcp", "middle_distal", "ring_mcp", "ring_distal", "little_mcp", "little_distal",
]
#: Columns of ``/postures`` (float64 ``[sample, metric]``), in file order: the placement, E and
#: grasp type of each stored posture, then one column per joint (rad).
POSTURE_COLUMNS = [
    "attempt", "condition", "object_tilt", "object_azimuth", "object_elevation",
    "object_distance", "E", "grasp_type",
] + JOINT_NAMES

#: The 2-D tables of a run file: name -> (columns, required).
METRIC_TABLES = {"curve": (CURVE_COLUMNS, True), "test": (TEST_COLUMNS, True),
                 "postures": (POSTURE_COLUMNS, False)}
#: Columns of the 2-D tables that hold integers (counts, indices, codes), stored as exact
#: float64 values and returned as these dtypes; every other column is float64. ``grasp_type`` (code -1..3) becomes a categorical.
INTEGER_COLUMNS = {
    "curve": {c: np.int64 for c in ("block", "first_attempt", "attempts", "successes",
                                    "reach1_failures", "no_contact", "hand_in_object",
                                    "grasp_power", "grasp_precision", "grasp_side",
                                    "grasp_other")},
    "test": {c: np.int64 for c in ("attempt", "trials", "successes", "grasp_power",
                                   "grasp_precision", "grasp_side", "grasp_other",
                                   "offgrid_trials", "offgrid_successes")},
    "conditions": {"on_grid": np.int8},
    "test_conditions": {c: np.int64 for c in CONDITION_TEST_COLUMNS
                        if c in ("trials", "successes") or c.startswith(("outcome_", "grasp_"))},
    "postures": {"attempt": np.int64, "condition": np.int32, "grasp_type": np.int8},
}
#: Code -> name of the ``grasp_type`` column of ``/postures`` (as the enum of ``/attempts``).
GRASP_TYPE_CODES = {-1: "none", 0: "power", 1: "precision", 2: "side", 3: "other"}


def _attr_str(value) -> str:
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        return _attr_str(value[()])
    return str(value)


def read_column(dataset: h5py.Dataset) -> np.ndarray:
    """All values of a dataset as numpy: strings decoded to ``str`` objects, enums as their
    integer codes, h5py booleans as ``bool``."""
    if h5py.check_string_dtype(dataset.dtype) is not None:
        return np.asarray(dataset.asstr()[...], dtype=object)
    return dataset[...]


def enum_names(dataset: h5py.Dataset) -> Dict[int, str]:
    """Code -> name of an HDF5 enum dataset (empty for a non-enum dataset)."""
    mapping = h5py.check_enum_dtype(dataset.dtype)
    if not mapping:
        return {}
    return {int(v): k for k, v in mapping.items()}


def open_h5(path: "os.PathLike[str] | str", what: str) -> h5py.File:
    """Opens an HDF5 file read-only, turning every failure into a ResultsError."""
    p = Path(path)
    if not p.exists():
        raise ResultsError(path, f"no such file (expected {what})")
    if p.is_dir():
        raise ResultsError(path, f"is a directory, expected {what}")
    try:
        return h5py.File(p, "r")
    except OSError as e:
        size = p.stat().st_size
        raise ResultsError(
            path, f"cannot be opened as HDF5 ({size} bytes; truncated, corrupt or not an HDF5 "
                  f"file): {e}") from None


def check_format(f: h5py.File, path, expected: str) -> int:
    """Checks the root attributes ``format`` and ``format_version``; returns the version."""
    fmt = f.attrs.get("format")
    if fmt is None:
        raise ResultsError(path, f"foreign file: no root attribute 'format' (expected "
                                 f"'{expected}'; not written by ilgm?)")
    fmt = _attr_str(fmt)
    if fmt != expected:
        raise ResultsError(path, f"foreign file: format = '{fmt}', expected '{expected}'")
    version = f.attrs.get("format_version")
    known = KNOWN_FORMAT_VERSIONS.get(expected, ())
    if version is None or int(version) not in known:
        raise ResultsError(path, f"format_version {version!r} is not one this package knows "
                                 f"({', '.join(map(str, known))}); update ilgm_analysis, or "
                                 f"rerun with this ilgm if the file is older")
    return int(version)


def _table_length(f: h5py.File, path, group: str, columns: List[str], required: bool) -> int:
    """Checks that every column of a per-column table (a group of 1-D datasets, ``/attempts``)
    exists and all have the same number of rows; -1 for an absent optional table."""
    if group not in f:
        if required:
            raise ResultsError(path, f"incomplete or corrupt run file: group /{group} is missing")
        return -1
    g = f[group]
    if not isinstance(g, h5py.Group):
        raise ResultsError(path, f"corrupt run file: /{group} is a dataset, expected a group "
                                 f"of one dataset per column")
    length = None
    for c in columns:
        if c not in g:
            raise ResultsError(path, f"corrupt run file: dataset /{group}/{c} is missing")
        n = g[c].shape[0] if g[c].ndim > 0 else -1
        if length is None:
            length = n
        elif n != length:
            raise ResultsError(path, f"corrupt run file: /{group}/{c} has {n} rows, "
                                     f"/{group}/{columns[0]} has {length}")
    return int(length or 0)


def _metrics_difference(got: List[str], want: List[str]) -> str:
    """What differs between a table's ``metrics`` attribute and the expected columns."""
    missing = [c for c in want if c not in got]
    extra = [c for c in got if c not in want]
    parts = []
    if missing:
        parts.append("missing " + ", ".join(missing))
    if extra:
        parts.append("unexpected " + ", ".join(extra))
    if not parts:
        if len(got) != len(want):
            dup = sorted({c for c in got if got.count(c) > 1})
            parts.append("repeated " + ", ".join(dup))
        else:
            i = next(i for i, (a, b) in enumerate(zip(got, want)) if a != b)
            parts.append(f"column {i} is {got[i]}, expected {want[i]} (same names in another "
                         f"order)")
    return "; ".join(parts)


def check_metric_table(f: h5py.File, path, name: str, columns: List[str],
                       required: bool) -> int:
    """Checks one 2-D table of format 3 (``/curve``, ``/test``, ``/postures``): a float64
    dataset ``[row, metric]`` whose attribute ``metrics`` is ``columns``. Returns its number of
    rows (-1 for an absent optional table)."""
    if name not in f:
        if required:
            raise ResultsError(path, f"incomplete or corrupt run file: dataset /{name} is "
                                     f"missing")
        return -1
    d = f[name]
    if not isinstance(d, h5py.Dataset):
        raise ResultsError(path, f"corrupt run file: /{name} is a group, expected one 2-D "
                                 f"float64 dataset [row, metric] (format_version 3)")
    if d.ndim != 2 or d.dtype != np.float64:
        raise ResultsError(path, f"corrupt run file: /{name} is {d.ndim}-D {d.dtype}, expected "
                                 f"a 2-D float64 dataset [row, metric]")
    metrics = d.attrs.get("metrics")
    if metrics is None:
        raise ResultsError(path, f"corrupt run file: /{name} has no attribute 'metrics' (the "
                                 f"names of its columns)")
    got = [_attr_str(m) for m in np.atleast_1d(metrics)]
    if got != list(columns):
        raise ResultsError(path, f"corrupt run file: /{name} attribute 'metrics' is not the "
                                 f"expected {len(columns)} columns: "
                                 f"{_metrics_difference(got, list(columns))}")
    if d.shape[1] != len(columns):
        raise ResultsError(path, f"corrupt run file: /{name} has {d.shape[1]} columns, its "
                                 f"'metrics' name {len(columns)}")
    return int(d.shape[0])


def _check_condition_tables(f: h5py.File, path, n_tests: int) -> int:
    """Checks ``/conditions`` [condition, field] and ``/test_conditions`` [snapshot, condition,
    metric] (present whenever ``/test`` has rows); returns the number of conditions."""
    if n_tests == 0:
        return 0
    n = check_metric_table(f, path, "conditions", CONDITION_COLUMNS, True)
    if "test_conditions" not in f:
        raise ResultsError(path, "incomplete or corrupt run file: dataset /test_conditions is "
                                 "missing")
    d = f["test_conditions"]
    if not isinstance(d, h5py.Dataset) or d.ndim != 3 or d.dtype != np.float64:
        raise ResultsError(path, "corrupt run file: /test_conditions is not a 3-D float64 "
                                 "dataset [snapshot, condition, metric]")
    got = [_attr_str(m) for m in np.atleast_1d(d.attrs.get("metrics", []))]
    if got != CONDITION_TEST_COLUMNS:
        raise ResultsError(path, f"corrupt run file: /test_conditions attribute 'metrics' is not "
                                 f"the expected columns: "
                                 f"{_metrics_difference(got, CONDITION_TEST_COLUMNS)}")
    if d.shape != (n_tests, n, len(CONDITION_TEST_COLUMNS)):
        raise ResultsError(path, f"corrupt run file: /test_conditions has shape {d.shape}, "
                                 f"expected ({n_tests}, {n}, {len(CONDITION_TEST_COLUMNS)}): one "
                                 f"row per row of /test, one column per row of /conditions")
    return n


def metric_table_frame(values: np.ndarray, path, name: str, columns: List[str]) -> pd.DataFrame:
    """A checked ``[row, metric]`` array of table ``name`` as a DataFrame: integer columns back
    to their integer dtypes (ResultsError naming the file, dataset and column for a value that
    is not a finite integer), ``grasp_type`` as a categorical, the rest float64."""
    integers = INTEGER_COLUMNS.get(name, {})
    data = {}
    for j, c in enumerate(columns):
        v = np.ascontiguousarray(values[:, j], dtype=np.float64)
        if c in integers:
            dtype = integers[c]
            info = np.iinfo(dtype)
            bad = ~np.isfinite(v)
            ok = v[~bad]
            # float(info.max) + 1 is 2^63 for int64 (info.max itself rounds up to it)
            bad[~bad] = (ok != np.floor(ok)) | (ok < info.min) | (ok >= float(info.max) + 1)
            if bad.any():
                row = int(np.nonzero(bad)[0][0])
                raise ResultsError(path, f"corrupt run file: /{name} column {c} holds "
                                         f"{float(v[row])!r} in row {row}, not a finite "
                                         f"{np.dtype(dtype).name} ({int(bad.sum())} such rows)")
            v = v.astype(dtype)
            if c == "grasp_type":
                codes = sorted(GRASP_TYPE_CODES)
                unknown = ~np.isin(v, codes)
                if unknown.any():
                    row = int(np.nonzero(unknown)[0][0])
                    raise ResultsError(path, f"corrupt run file: /{name} column grasp_type "
                                             f"holds code {int(v[row])} in row {row}, not one of "
                                             f"{GRASP_TYPE_CODES}")
                v = pd.Categorical.from_codes(v.astype(int) - codes[0],
                                              categories=[GRASP_TYPE_CODES[k] for k in codes])
        data[c] = v
    return pd.DataFrame(data, columns=list(columns))


class RunFile:
    """A complete, checked run file.

    ``verify`` (default True) checks the file against its completion record first and raises
    CorruptRunError (a ResultsError naming the run file or the record, with the engine's reason)
    when the record is missing, names another run, file or format, or gives another size or
    SHA-256, or when the name is a symbolic link (never followed) or not a regular file; the
    record is ``<key>.done.json`` beside the file, ``key`` being ``expected_key`` or the file's
    stem. ``verify=False`` opens a file that has no record (a loose copy, a file built by hand)
    with the structural checks below alone: nothing then vouches that its values are the ones
    the engine wrote. ``digests`` (a DigestCache) shares computed digests between run files, as
    ``Results`` does.

    Raises ResultsError (naming the path) for: a missing file; a ``.h5.tmp`` file (a run being
    written or interrupted, never a result); a file that is not HDF5 or is truncated; another
    format; an unknown format version (older files: ``ilgm run`` reruns them); ``complete = 0``;
    a key that differs from ``expected_key`` (or from the file stem); a missing table; a 2-D
    table (``/curve``, ``/test``, ``/postures``) that is not float64 ``[row, metric]`` with the
    expected ``metrics`` attribute and width; inconsistent row counts in ``/attempts``. Reading
    a 2-D table also raises for a value of an integer column that is not a finite integer.

    Attributes: ``path``, ``key``, ``seed``, ``replicate``, ``sweep``, ``config_hash`` (16 hex
    digits, as in the run table), ``config`` (dict of every configuration key), ``provenance``
    (dict), ``n_blocks``, ``n_tests``, ``n_snapshots``, ``n_attempts`` (-1 when not recorded),
    ``n_postures``, ``weight_shapes`` (name -> (post, pre); 0 rows for an absent matrix).
    """

    def __init__(self, path: "os.PathLike[str] | str", expected_key: Optional[str] = None,
                 verify: bool = True, digests: Optional[DigestCache] = None):
        self.path = Path(path)
        self.verify = bool(verify)
        self._digests = digests if digests is not None else DigestCache()
        self._expected_key = expected_key
        name = self.path.name
        if name.endswith(".tmp"):
            raise ResultsError(path, "a temporary run file (a run still being written, or "
                                     "interrupted): never read as a result; rerun the sweep "
                                     "(`ilgm run` resumes) to complete it")
        if name.endswith(".failed.json"):
            raise ResultsError(path, "a failure record, not a run file: "
                                     + _failure_reason(self.path))
        with self._open("an ilgm run file runs/<ab>/<key>.h5") as f:
            check_format(f, path, RUN_FORMAT)
            complete = f.attrs.get("complete")
            if complete is None or int(complete) != 1:
                raise ResultsError(path, f"incomplete run file: complete = {complete!r} (the "
                                         f"writer did not finish; rerun the sweep to redo it)")
            self.key = _attr_str(f.attrs.get("key", ""))
            want = expected_key
            if want is None and name.endswith(".h5"):
                want = name[:-3]
            if want is not None and self.key != want:
                raise ResultsError(path, f"holds run '{self.key}', expected run '{want}' (a "
                                         f"file copied or renamed by hand?)")
            self.seed = int(f.attrs.get("seed", 0))
            self.replicate = int(f.attrs.get("replicate", -1))
            self.sweep = _attr_str(f.attrs.get("sweep", ""))
            self.config_hash = "%016x" % (int(f.attrs.get("config_hash", 0)) & (2**64 - 1))
            if "config_json" not in f:
                raise ResultsError(path, "corrupt run file: /config_json is missing")
            try:
                self.config = json.loads(f["config_json"].asstr()[()])
            except (ValueError, TypeError) as e:
                raise ResultsError(path, f"corrupt run file: /config_json is not JSON: {e}")
            self.provenance = {k: _attr_value(v) for k, v in f["provenance"].attrs.items()} \
                if "provenance" in f else {}
            self.n_blocks = check_metric_table(f, path, "curve", CURVE_COLUMNS, True)
            self.n_tests = check_metric_table(f, path, "test", TEST_COLUMNS, True)
            self.n_conditions = _check_condition_tables(f, path, self.n_tests)
            self.n_attempts = _table_length(f, path, "attempts", ATTEMPT_COLUMNS, False)
            self.n_postures = max(0, check_metric_table(f, path, "postures", POSTURE_COLUMNS,
                                                        False))
            self.n_snapshots = 0
            self.weight_shapes = {}
            if "weights" in f:
                w = f["weights"]
                if "attempt" not in w:
                    raise ResultsError(path, "corrupt run file: /weights/attempt is missing")
                self.n_snapshots = int(w["attempt"].shape[0])
                for m in WEIGHT_NAMES:
                    if m in w:
                        d = w[m]
                        if d.ndim != 3 or d.shape[0] != self.n_snapshots:
                            raise ResultsError(path, f"corrupt run file: /weights/{m} has shape "
                                                     f"{d.shape}, expected [{self.n_snapshots}, "
                                                     f"post, pre]")
                        self.weight_shapes[m] = (int(d.shape[1]), int(d.shape[2]))
            for m in WEIGHT_NAMES:  # absent matrices (no R layer in SE1a): 0 rows
                if m not in self.weight_shapes:
                    post, pre = WEIGHT_LAYERS[m]
                    pre_n = {"A": self.weight_shapes.get("W_AH", (0, 0))[1],
                             "H": self.weight_shapes.get("W_AH", (0, 0))[0],
                             "V": self.weight_shapes.get("W_AV", (0, 0))[0]}[pre]
                    self.weight_shapes[m] = (0, pre_n)

    def check_record(self) -> Optional[tuple]:
        """Raises CorruptRunError unless the file still matches its completion record; the file
        is hashed again only if it changed. Returns the integrity.file_version checked (None
        with ``verify=False``, or when nothing is at the path)."""
        if not self.verify or not os.path.lexists(self.path):
            return None  # nothing at the name: open_h5 says "no such file", as for any path
        try:
            return check_run_path(self.path, self._expected_key, self._digests)
        except _Refused as e:
            problem = e.problem
            if problem.startswith("no completion record"):
                problem += ("; RunFile(path, verify=False) reads a file without its record, "
                            "unverified")
            raise CorruptRunError(e.where, problem) from None

    def _open(self, what: str = "an ilgm run file") -> h5py.File:
        # The bytes are checked before h5py parses them: a damaged file is refused, not read.
        checked = self.check_record()
        f = open_h5(self.path, what)
        # h5py opens by name and follows links: what it opened must be the version checked,
        # not a file (or link) put at the name, or bytes written, since.
        if checked is not None and file_version(os.fstat(f.id.get_vfd_handle())) != checked:
            f.close()
            raise CorruptRunError(self.path, "changed between its completion-record check and "
                                             "its opening (replaced or written to); open it again")
        return f

    def __repr__(self) -> str:
        return (f"RunFile('{self.path}', key={self.key}, replicate={self.replicate}, "
                f"blocks={self.n_blocks}, tests={self.n_tests}, snapshots={self.n_snapshots})")

    # ---- tables ---------------------------------------------------------------------------

    def _table(self, group: str, columns: List[str]) -> pd.DataFrame:
        with self._open() as f:
            g = f[group]
            data = {}
            for c in columns:
                d = g[c]
                values = read_column(d)
                codes = enum_names(d)
                if codes:
                    values = pd.Categorical.from_codes(
                        values.astype(int) - min(codes),
                        categories=[codes[k] for k in sorted(codes)])
                data[c] = values
        return pd.DataFrame(data)

    def _metric_table(self, name: str) -> pd.DataFrame:
        columns = METRIC_TABLES[name][0]
        with self._open() as f:
            # Checked when the file was opened; checked again in case it changed since.
            check_metric_table(f, self.path, name, columns, True)
            values = f[name][...]
        return metric_table_frame(values, self.path, name, columns)

    def curve(self) -> pd.DataFrame:
        """The learning (babbling) curve: one row per block of ``curve_block`` attempts."""
        return self._metric_table("curve")

    def test(self) -> pd.DataFrame:
        """The test curve: one row per test-mode evaluation (weights as at ``attempt``)."""
        return self._metric_table("test")

    def conditions(self) -> pd.DataFrame:
        """The conditions test mode evaluated, one row each (``/conditions``): ``condition``
        (its index), ``on_grid`` (1 training, 0 off-grid), the object placement
        (``object_tilt``/``_azimuth``/``_elevation`` in rad, ``object_distance`` in mu) and the
        fractional grid position ``grid_0..2``."""
        if self.n_conditions == 0:
            return pd.DataFrame(columns=["condition"] + CONDITION_COLUMNS)
        with self._open() as f:
            check_metric_table(f, self.path, "conditions", CONDITION_COLUMNS, True)
            values = f["conditions"][...]
        df = metric_table_frame(values, self.path, "conditions", CONDITION_COLUMNS)
        df.insert(0, "condition", np.arange(len(df), dtype=np.int64))
        return df

    def test_conditions(self) -> pd.DataFrame:
        """Test mode per condition, tidy: one row per test-mode evaluation × condition, with
        ``snapshot``, ``attempt`` (of the weights, as in ``test()``), the condition's fields
        (``conditions()``) and every ``/test_conditions`` metric."""
        cond = self.conditions()
        cols = ["snapshot", "attempt"] + list(cond.columns) + CONDITION_TEST_COLUMNS
        if self.n_conditions == 0:
            return pd.DataFrame(columns=cols)
        with self._open() as f:
            _check_condition_tables(f, self.path, self.n_tests)
            values = f["test_conditions"][...]  # [snapshot, condition, metric]
        attempts = self.test()["attempt"].to_numpy()
        n_snap, n_cond, n_met = values.shape
        df = metric_table_frame(values.reshape(n_snap * n_cond, n_met), self.path,
                                "test_conditions", CONDITION_TEST_COLUMNS)
        rep = cond.loc[np.tile(np.arange(n_cond), n_snap)].reset_index(drop=True)
        df = pd.concat([rep, df], axis=1)
        df.insert(0, "attempt", np.repeat(attempts, n_cond))
        df.insert(0, "snapshot", np.repeat(np.arange(n_snap, dtype=np.int64), n_cond))
        return df[cols]

    @property
    def has_attempts(self) -> bool:
        return self.n_attempts >= 0

    def attempts(self) -> Optional[pd.DataFrame]:
        """The per-attempt table (``outcome`` and ``grasp_type`` as categoricals), or None when
        the run did not record it (``record_attempts = false``)."""
        if not self.has_attempts:
            return None
        return self._table("attempts", ATTEMPT_COLUMNS)

    def postures(self) -> pd.DataFrame:
        """Final postures of successful grasps: one row per sample with the object placement
        (``object_tilt``/``_azimuth``/``_elevation`` in rad, ``object_distance`` in mu), ``E``,
        ``grasp_type`` and one column per joint (rad, names as in JOINT_NAMES)."""
        if self.n_postures == 0:
            df = pd.DataFrame({c: [] for c in POSTURE_COLUMNS})
            df["grasp_type"] = pd.Categorical([], categories=["none"] + GRASP_TYPES)
            return df
        return self._metric_table("postures")

    def posture_segments(self) -> np.ndarray:
        """The segments of every posture of ``postures()``, ``[sample, segment, end, xyz]`` in
        mu in the world frame (origin at the shoulder, x forward, y left, z up), segments in
        SEGMENT_NAMES, end 0 proximal and 1 distal: as the engine's kinematics stored them
        (docs/HDF5.md, ``/posture_segments``). Raises ResultsError for another shape or segment
        list, or a file without them."""
        want = (self.n_postures, len(SEGMENT_NAMES), 2, 3)
        with self._open() as f:
            d = f.get("posture_segments")
            if not hasattr(d, "shape"):
                raise ResultsError(self.path, "no /posture_segments (run files of format "
                                              f"{RUN_FORMAT_VERSION} have them)")
            if tuple(d.shape) != want:
                raise ResultsError(self.path, f"/posture_segments has shape {tuple(d.shape)}, "
                                              f"expected {want} [sample, segment, end, xyz]")
            names = [n.decode() if isinstance(n, bytes) else str(n)
                     for n in d.attrs.get("segment_names", [])]
            if names != SEGMENT_NAMES:
                raise ResultsError(self.path, f"/posture_segments segment_names {names}, "
                                              f"expected {SEGMENT_NAMES}")
            return np.asarray(d[...], dtype=float)

    # ---- weights --------------------------------------------------------------------------

    def snapshot_attempts(self) -> np.ndarray:
        """Attempts of learning done at each weight snapshot, ``[snapshot]``."""
        if self.n_snapshots == 0:
            return np.zeros(0, dtype=np.int64)
        with self._open() as f:
            return f["weights/attempt"][...]

    def weights(self, snapshot: int = -1) -> Dict[str, np.ndarray]:
        """The connection matrices of one snapshot (index into ``snapshot_attempts()``, negative
        from the end): name -> ``[post units, pre units]`` float64. A matrix the configuration
        does not have (no R layer in SE1a) has 0 rows. Raises ResultsError if the run wrote no
        weights or the index is out of range."""
        if self.n_snapshots == 0:
            raise ResultsError(self.path, "holds no weight snapshots (sweep [output] weights = "
                                          "false, or the run took none)")
        s = snapshot + self.n_snapshots if snapshot < 0 else snapshot
        if not 0 <= s < self.n_snapshots:
            raise ResultsError(self.path, f"snapshot {snapshot} out of range: the file has "
                                          f"{self.n_snapshots} snapshots")
        out = {}
        with self._open() as f:
            w = f["weights"]
            for m in WEIGHT_NAMES:
                if m in w:
                    out[m] = w[m][s]
                else:
                    out[m] = np.zeros(self.weight_shapes[m])
        return out

    def weight_history(self, name: str) -> np.ndarray:
        """Every snapshot of one matrix, ``[snapshot, post, pre]``."""
        if name not in WEIGHT_NAMES:
            raise ValueError(f"unknown weight matrix {name!r} (one of {WEIGHT_NAMES})")
        with self._open() as f:
            if "weights" in f and name in f["weights"]:
                return f["weights"][name][...]
        return np.zeros((self.n_snapshots,) + self.weight_shapes[name])


def _attr_value(v):
    if isinstance(v, bytes):
        return v.decode("utf-8", "replace")
    if isinstance(v, np.generic):
        return v.item()
    return v


def _failure_reason(path: Path) -> str:
    try:
        with open(path) as fh:
            rec = json.load(fh)
        return str(rec.get("reason", "(no reason given)"))
    except (OSError, ValueError) as e:
        return f"(unreadable failure record: {e})"
