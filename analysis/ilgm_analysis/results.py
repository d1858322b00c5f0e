"""A sweep's results directory as pandas tables (layout: docs/HDF5.md, docs/SWEEPS.md).

:func:`open_results` takes a results directory (``results/<sweep>``) or its ``index.h5``.
With an index it reads the run table and the curve stacks ``[run, block, metric]`` from it;
a directory whose index has not been built yet (a sweep still running, or run with
``--no-index``) is read from ``manifest.json`` and the run files themselves, with the same
columns.

Tidy tables (one row per observation, ready for ``groupby``):

- ``runs`` — one row per run: key, config (hash), replicate, seed, status, reason,
  wall_time_s, file, and one column per varied key (list-typed keys as tuples);
- ``curves()`` — one row per run × block of the learning (babbling) curve;
- ``test_curves()`` — one row per run × test-mode evaluation;
- ``final_test()`` — one row per complete run: its last test evaluation;
- ``test_conditions()`` — one row per run × test evaluation × condition (``final=True``: the
  last evaluation only);
- ``configs`` — one row per configuration with its varied values and a readable label;
- ``config_table()`` — one row per configuration with every configuration key.

Every table above but ``runs`` and ``configs`` ends with one column per configuration key
that is not varied (``config_keys=False`` leaves them out), so a saved or filtered table still
says how its rows were made; :meth:`Results.to_xarray` gives the curves as labelled arrays.

Only run files that match their completion records are read (``integrity.py``; the engine's
rules): a run listed as complete whose file fails the check is counted as ``corrupt`` with the
engine's reason, left out of every table, and named in a :class:`CorruptRunWarning`. Each file
is hashed once per Results object while it is unchanged; the records are checked again before
every table is read, so a file damaged after opening is left out too.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from pathlib import Path
from typing import Dict, Iterable, List, Optional, Sequence, Union

import h5py
import numpy as np
import pandas as pd

from .errors import CorruptRunError, CorruptRunWarning, ResultsError
from .integrity import DigestCache, run_dir_refusal, run_path, verify_run_file
from .runfile import (CURVE_COLUMNS, INDEX_FORMAT, TEST_COLUMNS, RunFile, check_format,
                      enum_names, open_h5, read_column)

STATUS_NAMES = ["complete", "incomplete", "failed", "corrupt", "missing"]
#: Metrics of ``/curves`` (``/curve`` columns except ``block``) and of ``/test_curves``.
CURVE_METRICS = [c for c in CURVE_COLUMNS if c != "block"]
TEST_METRICS = list(TEST_COLUMNS)
_INTEGER_METRICS = {"block", "first_attempt", "attempts", "successes", "reach1_failures",
                    "no_contact", "hand_in_object", "grasp_power", "grasp_precision", "grasp_side", "grasp_other",
                    "attempt", "trials", "offgrid_trials", "offgrid_successes"}
_RUN_READ_SLICE = 256  # runs per read of an index stack: memory stays that of a slice


def _hashable(v):
    if isinstance(v, (list, tuple, np.ndarray)):
        return tuple(float(x) for x in v)
    if isinstance(v, np.generic):
        return v.item()
    return v


def _outside_package() -> int:
    """The ``stacklevel`` of the caller's first frame outside this package, so that a warning
    names the user's line (open_results, curves, ...) however deep inside it was raised."""
    here = os.path.dirname(os.path.abspath(__file__))
    frame, level = sys._getframe(1), 1
    while frame is not None and os.path.dirname(os.path.abspath(frame.f_code.co_filename)) == here:
        frame, level = frame.f_back, level + 1
    return level


def format_value(v) -> str:
    """A configuration value as a short label ("0.85", "true", "[150, 150, 30]")."""
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (tuple, list, np.ndarray)):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return str(int(f)) if f.is_integer() and abs(f) < 1e15 else f"{f:g}"
    return str(v)


class Results:
    """The results of one sweep. Build with :func:`open_results`.

    Attributes:
        dir: the results directory (Path).
        index_path: its ``index.h5`` (may not exist: see ``from_index``).
        from_index: True when the tables were read from ``index.h5``, False when rebuilt from
            ``manifest.json`` and the run files.
        sweep: the sweep's name.
        manifest: the parsed ``manifest.json`` (None if the directory has none).
        varied: the varied configuration keys (sweep axis order first).
        runs: the run table (DataFrame, manifest order).
        configs: one row per configuration (DataFrame): config, the varied keys, label, runs,
            complete.
    """

    def __init__(self, directory: Path, index_path: Path, require_index: bool):
        self.dir = directory
        self.index_path = index_path
        self.manifest = None
        manifest_path = directory / "manifest.json"
        if manifest_path.exists():
            try:
                with open(manifest_path) as fh:
                    self.manifest = json.load(fh)
            except ValueError as e:
                raise ResultsError(manifest_path, f"not valid JSON: {e}") from None
            if self.manifest.get("format") != "ilgm-manifest":
                raise ResultsError(manifest_path, f"foreign file: format = "
                                                  f"{self.manifest.get('format')!r}, expected "
                                                  f"'ilgm-manifest'")
        self.invocations = read_invocations(directory, self.manifest)
        self._run_files: Dict[str, RunFile] = {}
        self._digests = DigestCache()
        if index_path.exists():
            self.from_index = True
            self._read_index()
        elif require_index:
            raise ResultsError(index_path, "no such file (expected an ilgm index.h5)")
        elif self.manifest is not None:
            self.from_index = False
            self._read_manifest()
        else:
            raise ResultsError(directory, "not an ilgm results directory: it has neither "
                                          "index.h5 nor manifest.json")
        self._exclude_corrupt()
        self._make_configs()

    # ---- building the run table ---------------------------------------------------------

    def _read_index(self) -> None:
        path = self.index_path
        with open_h5(path, "an ilgm index.h5") as f:
            check_format(f, path, INDEX_FORMAT)
            self.sweep = str(f.attrs.get("sweep", ""))
            if "run_table" not in f:
                raise ResultsError(path, "corrupt index: /run_table is missing")
            t = f["run_table"]
            columns = [str(c) for c in t.attrs.get("columns", list(t.keys()))]
            self.varied = [str(k) for k in t.attrs.get("varied_keys", [])]
            data = {}
            for c in columns:
                if c not in t:
                    raise ResultsError(path, f"corrupt index: /run_table/{c} is missing")
                d = t[c]
                values = read_column(d)
                if c == "status":
                    names = enum_names(d) or dict(enumerate(STATUS_NAMES))
                    values = np.array([names.get(int(v), str(v)) for v in values], dtype=object)
                elif d.ndim == 2:
                    values = [tuple(float(x) for x in row) for row in values]
                elif values.dtype == np.bool_:
                    values = values.astype(bool)
                data[c] = values
            self.runs = pd.DataFrame(data)
            if "seed" in self.runs:
                self.runs["seed"] = self.runs["seed"].astype(np.uint64)

    def _read_manifest(self) -> None:
        m = self.manifest
        self.sweep = str(m.get("sweep", {}).get("name", ""))
        runs = m.get("runs", [])
        all_varied = set()
        for r in runs:
            all_varied.update(r.get("varied", {}).keys())
        axes = [a for a in m.get("sweep", {}).get("axes", []) if a in all_varied]
        self.varied = axes + sorted(all_varied - set(axes))
        rows = []
        for r in runs:
            key = r["key"]
            row = {"key": key, "config": "%016x" % (int(r.get("config_hash", 0)) & (2**64 - 1)),
                   "replicate": int(r.get("replicate", 0)), "seed": np.uint64(r.get("seed", 0))}
            status, reason, wall, file = self._inspect(key)
            row.update(status=status, reason=reason, wall_time_s=wall, file=file)
            for k in self.varied:
                row[k] = _hashable(r.get("varied", {}).get(k, manifest_config(m, r).get(k)))
            rows.append(row)
        cols = ["key", "config", "replicate", "seed", "status", "reason", "wall_time_s", "file"]
        self.runs = pd.DataFrame(rows, columns=cols + self.varied)
        if len(self.runs):
            self.runs["seed"] = self.runs["seed"].astype(np.uint64)

    def _inspect(self, key: str):
        """(status, reason, wall time, file) of one run, as ``ilgm index`` would record it."""
        refusal = run_dir_refusal(self.dir, key)
        if refusal:
            return "corrupt", refusal, np.nan, ""
        final = run_path(self.dir, key)
        if os.path.lexists(final):  # a link at the name is corrupt, even a dangling one
            try:
                rf = RunFile(final, expected_key=key, digests=self._digests)
            except CorruptRunError as e:
                return "corrupt", str(e), np.nan, ""
            except ResultsError as e:
                incomplete = "incomplete run file" in e.problem
                return ("incomplete" if incomplete else "corrupt"), e.problem, np.nan, ""
            self._run_files[key] = rf
            return "complete", "", float(rf.provenance.get("wall_time_s", np.nan)), \
                final.relative_to(self.dir).as_posix()
        failed = run_path(self.dir, key, ".failed.json")
        if failed.exists():
            from .runfile import _failure_reason
            return "failed", _failure_reason(failed), np.nan, ""
        if run_path(self.dir, key, ".h5.tmp").exists():
            return "incomplete", "only a temporary file (interrupted run)", np.nan, ""
        return "missing", "not run yet", np.nan, ""

    def _exclude_corrupt(self) -> bool:
        """Checks every run the table lists as complete against its completion record and
        moves each that fails to ``corrupt`` (reason: the engine's; no file, no wall time: as
        ``ilgm index`` would list it now), warning with a CorruptRunWarning that names them.
        Returns whether any run moved."""
        runs = self.runs
        bad = []
        for i in np.nonzero(runs["status"].to_numpy() == "complete")[0]:
            key = str(runs["key"].iloc[i])
            ok, reason = verify_run_file(self.dir, key, self._digests)
            if not ok:
                bad.append((i, key, reason))
        if not bad:
            return False
        rows = runs.index[[i for i, _, _ in bad]]
        runs.loc[rows, "status"] = "corrupt"
        runs.loc[rows, "reason"] = [reason for _, _, reason in bad]
        runs.loc[rows, "wall_time_s"] = np.nan
        runs.loc[rows, "file"] = ""
        for _, key, _ in bad:
            self._run_files.pop(key, None)
        if hasattr(self, "configs"):
            self._make_configs()
        listed = "index.h5 lists" if self.from_index else "were listed"
        warnings.warn(CorruptRunWarning(
            f"{self.dir}: {len(bad)} run(s) {listed} as complete but fail the completion-record "
            f"check; counted as corrupt and left out of every table (`ilgm run` reruns them):\n"
            + "\n".join(f"  run {key}: {reason}" for _, key, reason in bad)),
            stacklevel=_outside_package())
        return True

    def _make_configs(self) -> None:
        rows = []
        for cfg, g in self.runs.groupby("config", sort=False):
            row = {"config": cfg}
            for k in self.varied:
                row[k] = g[k].iloc[0]
            row["runs"] = len(g)
            row["complete"] = int((g["status"] == "complete").sum())
            rows.append(row)
        self.configs = pd.DataFrame(rows, columns=["config"] + self.varied + ["runs", "complete"])
        self.configs.insert(1, "label", [self.label(r) for _, r in self.configs.iterrows()])

    # ---- identity ---------------------------------------------------------------------------

    def __repr__(self) -> str:
        n = len(self.runs)
        c = int((self.runs["status"] == "complete").sum()) if n else 0
        return (f"Results('{self.dir}', sweep='{self.sweep}', {n} runs ({c} complete), "
                f"{len(self.configs)} configurations, varied={self.varied})")

    def label(self, row) -> str:
        """A readable label of a configuration from its varied values ("Randomness=0.85")."""
        if not self.varied:
            return "all runs"
        return ", ".join(f"{k}={format_value(row[k])}" for k in self.varied)

    @property
    def complete_runs(self) -> pd.DataFrame:
        return self.runs[self.runs["status"] == "complete"]

    def status_counts(self) -> pd.Series:
        """Number of runs per status (complete, incomplete, failed, corrupt, missing)."""
        return self.runs["status"].value_counts().reindex(STATUS_NAMES, fill_value=0)

    def run(self, key: Union[str, int]) -> RunFile:
        """The checked run file of run ``key`` (a key, or a row position in ``runs``). Raises
        ResultsError for a run that is not complete, with the reason the index recorded (or the
        completion-record check found), and CorruptRunError for a file that fails that check
        now."""
        if isinstance(key, (int, np.integer)):
            key = self.runs["key"].iloc[int(key)]
        if key in self._run_files:
            return self._run_files[key]
        rows = self.runs[self.runs["key"] == key]
        if rows.empty:
            raise ResultsError(self.dir, f"no run '{key}' in sweep '{self.sweep}'")
        r = rows.iloc[0]
        if r["status"] != "complete":
            raise ResultsError(run_path(self.dir, key), f"run is {r['status']}: {r['reason']}")
        rf = RunFile(self.dir / r["file"], expected_key=key, digests=self._digests)
        self._run_files[key] = rf
        return rf

    def config_of(self, config: str) -> dict:
        """The full configuration (every key) of configuration hash ``config``."""
        keys = self.complete_runs[self.complete_runs["config"] == config]["key"]
        if keys.empty:
            if self.manifest is not None:
                for r in self.manifest.get("runs", []):
                    if "%016x" % (int(r.get("config_hash", 0)) & (2**64 - 1)) == config:
                        return manifest_config(self.manifest, r)
            raise ResultsError(self.dir, f"configuration {config} has no complete run")
        return self.run(keys.iloc[0]).config

    def find_config(self, **varied) -> str:
        """The configuration hash whose varied keys have the given values
        (``res.find_config(Randomness=0.85)``); the keys not given may take any value but must
        leave exactly one configuration."""
        mask = np.ones(len(self.configs), dtype=bool)
        for k, v in varied.items():
            if k not in self.varied:
                raise KeyError(f"{k!r} is not a varied key of this sweep ({self.varied})")
            col = self.configs[k].map(_hashable)
            target = _hashable(v)
            if isinstance(target, float) or isinstance(target, int) and not isinstance(target, bool):
                mask &= np.isclose(col.astype(float), float(target), rtol=1e-12, atol=0)
            else:
                mask &= (col == target).to_numpy()
        hits = self.configs[mask]
        if len(hits) != 1:
            raise KeyError(f"{len(hits)} configurations match {varied} (need exactly one): "
                           f"{list(hits['label'])}")
        return str(hits["config"].iloc[0])

    # ---- curves -----------------------------------------------------------------------------

    def _id_columns(self) -> List[str]:
        return ["key", "config", "replicate"] + self.varied

    def _stack(self, dataset: str, metrics: Sequence[str], step_name: str,
               group: str, columns: Sequence[str]) -> pd.DataFrame:
        # A run whose file no longer matches its record is left out here as everywhere.
        self._exclude_corrupt()
        runs = self.runs
        complete = runs["status"].to_numpy() == "complete"
        frames = []
        if self.from_index:
            with open_h5(self.index_path, "an ilgm index.h5") as f:
                if dataset not in f:
                    raise ResultsError(self.index_path, f"corrupt index: /{dataset} is missing")
                d = f[dataset]
                names = [str(m) for m in d.attrs.get("metrics", metrics)]
                n_runs = d.shape[0]
                if n_runs != len(runs):
                    raise ResultsError(self.index_path, f"/{dataset} has {n_runs} runs, the run "
                                                        f"table {len(runs)}")
                for start in range(0, n_runs, _RUN_READ_SLICE):
                    try:
                        block = d[start:start + _RUN_READ_SLICE]  # [run, step, metric]
                    except OSError as e:
                        raise ResultsError(self.index_path, f"reading /{dataset} failed: {e}")
                    for i in range(block.shape[0]):
                        r = start + i
                        if not complete[r]:
                            continue
                        values = block[i]
                        rows = ~np.all(np.isnan(values), axis=1)
                        df = pd.DataFrame(values[rows], columns=names)
                        df.insert(0, step_name, np.nonzero(rows)[0])
                        df.insert(0, "_run", r)
                        frames.append(df)
        else:
            for r in np.nonzero(complete)[0]:
                rf = self.run(runs["key"].iloc[r])
                df = rf.curve() if group == "curve" else rf.test()
                if group == "curve":
                    df = df.rename(columns={"block": step_name})
                else:
                    df.insert(0, step_name, np.arange(len(df)))
                df.insert(0, "_run", r)
                frames.append(df)
        cols = self._id_columns() + [step_name] + list(metrics)
        if not frames:
            return pd.DataFrame(columns=cols)
        out = pd.concat(frames, ignore_index=True)
        ids = runs.iloc[out["_run"].to_numpy()][self._id_columns()].reset_index(drop=True)
        out = pd.concat([ids, out.drop(columns="_run")], axis=1)
        for c in [step_name] + list(metrics):
            if c in _INTEGER_METRICS or c == step_name:
                out[c] = out[c].astype(np.int64)
        return out[cols]

    def curves(self, config_keys: bool = True) -> pd.DataFrame:
        """Learning (babbling) curves, tidy: one row per complete run × block, columns key,
        config, replicate, the varied keys, ``block``, every ``/curve`` metric
        (first_attempt, attempts, successes, success_rate, mean_reward, mean_E, ...) and then
        every other configuration key (see :meth:`with_config_keys`; ``config_keys=False``
        leaves them out)."""
        t = self._stack("curves", CURVE_METRICS, "block", "curve", CURVE_COLUMNS)
        return self.with_config_keys(t) if config_keys else t

    def test_curves(self, config_keys: bool = True) -> pd.DataFrame:
        """Test curves, tidy: one row per complete run × test evaluation, columns key, config,
        replicate, the varied keys, ``snapshot`` (0-based evaluation index), ``attempt``
        (attempts of learning done), trials, successes, success_rate, mean_E, grasp_*, then
        every other configuration key."""
        t = self._stack("test_curves", TEST_METRICS, "snapshot", "test", TEST_COLUMNS)
        return self.with_config_keys(t) if config_keys else t

    def final_test(self, config_keys: bool = True) -> pd.DataFrame:
        """One row per complete run: its last test evaluation (the weights at the end of the
        session). Runs without any test evaluation are left out."""
        t = self.test_curves(config_keys)
        if t.empty:
            return t
        idx = t.groupby("key", sort=False)["snapshot"].idxmax()
        return t.loc[idx].reset_index(drop=True)

    # ---- every configuration key --------------------------------------------------------------

    def config_table(self) -> pd.DataFrame:
        """One row per configuration with a complete run: ``config`` and every configuration
        key, the varied keys first (list values as tuples, so that the columns group)."""
        rows = []
        for cfg in self.complete_runs["config"].unique():
            try:
                full = self.config_of(cfg)
            except ResultsError:
                continue
            rows.append({"config": cfg, **{k: _hashable(v) for k, v in full.items()}})
        keys = list(dict.fromkeys(k for r in rows for k in r if k != "config"))
        order = [k for k in self.varied if k in keys] + [k for k in keys if k not in self.varied]
        return pd.DataFrame(rows, columns=["config"] + order)

    def with_config_keys(self, table: pd.DataFrame) -> pd.DataFrame:
        """``table`` (with a ``config`` column) with one column per configuration key it lacks,
        appended after its own columns, so that a table filtered or saved on its own still
        says every setting its rows were made with. A key whose name is already a column of
        the table (``condition``, ``object_distance`` of the per-condition tables) comes as
        ``config_<key>``."""
        if "config" not in table.columns:
            return table
        full = self.config_table()
        full = full[[k for k in full.columns if k not in self.varied or k not in table.columns]]
        have = set(table.columns)
        rename = {k: (f"config_{k}" if k in have else k) for k in full.columns if k != "config"}
        extra = full.rename(columns=rename)
        extra = extra[["config"] + [rename[k] for k in full.columns
                                    if k != "config" and rename[k] not in have]]
        if extra.shape[1] == 1:
            return table
        if table.empty:
            return pd.DataFrame(columns=list(table.columns) + list(extra.columns[1:]))
        out = table.merge(extra, on="config", how="left", sort=False)
        out.index = table.index
        return out

    def to_xarray(self, table: str = "test", dims: str = "factors"):
        """A tidy table as an ``xarray.Dataset`` with labelled dimensions, one data variable
        per numeric metric.

        ``table``: ``"test"`` (test curves, step dimension ``snapshot``), ``"learning"``
        (babbling curves, ``block``) or ``"final"`` (last test evaluation, no step).
        ``dims="factors"``: one dimension per varied key, then ``replicate`` and the step, so
        that ``ds.success_rate.sel(Randomness=0.85).mean("replicate")`` is a curve; key
        combinations that the sweep did not run (a ``[[zip]]`` pair takes only matched
        values) are NaN. ``dims="run"``: dimensions ``run`` (the run key) and the step, with
        config, replicate and the varied keys as coordinates along ``run``. List-valued keys
        become their text ("[150, 150, 30]"). The keys that are not varied are in
        ``ds.attrs``."""
        import xarray as xr
        if table == "test":
            df, step = self.test_curves(config_keys=False), "snapshot"
        elif table == "learning":
            df, step = self.curves(config_keys=False), "block"
        elif table == "final":
            df, step = self.final_test(config_keys=False), None
        else:
            raise ValueError(f"table must be 'test', 'learning' or 'final', not {table!r}")
        if dims not in ("factors", "run"):
            raise ValueError(f"dims must be 'factors' or 'run', not {dims!r}")
        df = df.copy()
        for k in self.varied:
            if df[k].map(lambda v: isinstance(v, tuple)).any():
                df[k] = df[k].map(format_value)
        ids = {"key", "config", "replicate", *self.varied}
        metrics = [c for c in df.columns if c not in ids and c != step
                   and pd.api.types.is_numeric_dtype(df[c])]
        steps = [step] if step else []
        if dims == "factors":
            ds = df.set_index(list(self.varied) + ["replicate"] + steps)[metrics].to_xarray()
        else:
            ds = df.rename(columns={"key": "run"}).set_index(["run"] + steps)[metrics].to_xarray()
            per_run = df.drop_duplicates("key").set_index("key")
            for c in ["config", "replicate"] + list(self.varied):
                ds = ds.assign_coords({c: ("run", per_run.loc[ds["run"].values, c].to_numpy())})
        full = self.config_table()
        if len(full):
            for k in full.columns:
                if k != "config" and k not in self.varied:
                    v = full[k].iloc[0]
                    ds.attrs[k] = list(v) if isinstance(v, tuple) else v
        ds.attrs["sweep"] = self.sweep
        return ds

    # ---- per-run tables concatenated --------------------------------------------------------

    def _concat(self, getter, keys: Optional[Iterable[str]]) -> pd.DataFrame:
        self._exclude_corrupt()
        keys = list(self.complete_runs["key"] if keys is None else keys)
        frames = []
        for key in keys:
            df = getter(self.run(key))
            if df is None:
                continue
            ids = self.runs[self.runs["key"] == key][self._id_columns()].iloc[0]
            for i, c in enumerate(self._id_columns()):
                df.insert(i, c, [ids[c]] * len(df))
            frames.append(df)
        if not frames:
            return pd.DataFrame(columns=self._id_columns())
        return pd.concat(frames, ignore_index=True)

    def attempts(self, keys: Optional[Iterable[str]] = None,
                 config_keys: bool = True) -> pd.DataFrame:
        """Per-attempt tables of the given runs (default: every complete run), concatenated
        with the run's id columns, then every other configuration key. Runs that did not
        record attempts contribute nothing."""
        t = self._concat(lambda rf: rf.attempts(), keys)
        return self.with_config_keys(t) if config_keys else t

    def postures(self, keys: Optional[Iterable[str]] = None,
                 config_keys: bool = True) -> pd.DataFrame:
        """Final postures of successful grasps of the given runs (default: every complete run),
        then every other configuration key."""
        t = self._concat(lambda rf: rf.postures(), keys)
        return self.with_config_keys(t) if config_keys else t

    def test_conditions(self, keys: Optional[Iterable[str]] = None,
                        final: bool = False, config_keys: bool = True) -> pd.DataFrame:
        """Test mode per condition, tidy: one row per run × test evaluation × condition
        (``RunFile.test_conditions()`` with the run's id columns); ``final=True`` keeps only each
        run's last evaluation. Angles in rad; add degrees with ``numpy.degrees``."""
        def get(rf):
            df = rf.test_conditions()
            if final and len(df):
                df = df[df["snapshot"] == df["snapshot"].max()].reset_index(drop=True)
            return df
        t = self._concat(get, keys)
        return self.with_config_keys(t) if config_keys else t


def manifest_config(manifest: dict, run: dict) -> dict:
    """The full configuration of a run line of ``manifest``: its own ``config`` (an earlier run,
    or a manifest of format 2), else the manifest's ``base_config`` with the run's varied
    values (docs/SWEEPS.md, "The manifest")."""
    if "config" in run:
        return dict(run["config"])
    config = dict(manifest.get("base_config", {}))
    config.update(run.get("varied", {}))
    return config


def read_invocations(directory: Path, manifest: Optional[dict]) -> List[dict]:
    """Every ``ilgm run`` on the folder, in start order: those a manifest of format 2 holds,
    then the lines of ``invocations.jsonl``, where a line with the host, pid and start of an
    earlier one is its end and replaces it. A line that does not parse (cut by a crash) is
    skipped."""
    found: List[dict] = list((manifest or {}).get("invocations", []) or [])

    def same(a, b):
        return all(a.get(f) == b.get(f) for f in ("host", "pid", "started"))

    path = Path(directory) / "invocations.jsonl"
    if path.is_symlink():
        raise ResultsError(path, "is a symbolic link (never followed)")
    if path.exists():
        for line in path.read_text(errors="replace").splitlines():
            try:
                inv = json.loads(line)
            except ValueError:
                continue
            if not isinstance(inv, dict):
                continue
            for i, old in enumerate(found):
                if same(old, inv):
                    found[i] = inv
                    break
            else:
                found.append(inv)
    return found


def open_results(path: "os.PathLike[str] | str") -> Results:
    """Opens a sweep's results: a results directory (``results/<sweep>``) or its ``index.h5``.

    A directory without ``index.h5`` but with ``manifest.json`` is read from the manifest and the
    run files (same tables). Raises ResultsError for a missing path, a foreign or corrupt index,
    or a directory that holds no ilgm results.
    """
    p = Path(path)
    if not p.exists():
        raise ResultsError(path, "no such file or directory (expected a results directory "
                                 "results/<sweep> or its index.h5)")
    if p.is_dir():
        return Results(p, p / "index.h5", require_index=False)
    in_runs = "runs" in (p.parent.name, p.parent.parent.name)  # runs/<ab>/, or the flat runs/
    if p.suffix == ".h5" and p.name != "index.h5" and in_runs:
        raise ResultsError(path, "is a run file; open it with RunFile(path), or open the results "
                                 "directory")
    return Results(p.parent, p, require_index=True)


def combined_name(members: Sequence[Results]) -> str:
    """The name of several results read together, for titles: their sweep names joined by
    " + " when these differ; otherwise each name with its folder (two folders of one sweep
    file must not read as "negrand + negrand"), the folder as given, or its full path where
    the names given are alike too."""
    names = [m.sweep or m.dir.name for m in members]
    if len(set(names)) == len(names):
        return " + ".join(names)
    given = [str(m.dir) for m in members]
    if len(set(given)) < len(given):
        given = [str(m.dir.resolve()) for m in members]
    return " + ".join(f"{n} ({d})" for n, d in zip(names, given))


class CombinedResults(Results):
    """Several results directories read as one (e.g. the paper's SE3a and SE3b sweeps, which
    are separate sweeps): the run tables are stacked, and the varied keys are recomputed as the
    configuration keys whose values differ between the configurations of all members (so
    ``affordance_sees_condition`` is varied across ``paper-se3a`` and ``paper-se3b``). The
    column ``sweep`` of ``runs`` names each run's sweep. Build with :func:`open_many`."""

    def __init__(self, members: Sequence[Results]):
        if not members:
            raise ValueError("open_many needs at least one results path")
        self.members = list(members)
        self.dir = self.members[0].dir
        self.index_path = self.members[0].index_path
        self.from_index = all(m.from_index for m in self.members)
        self.sweep = combined_name(self.members)
        self.manifest = None
        self.invocations = [i for m in self.members for i in m.invocations]
        self._run_files = {}
        self._owner: Dict[str, Results] = {}
        configs: Dict[str, dict] = {}
        for m in self.members:
            for key in m.runs["key"]:
                if key in self._owner:
                    raise ResultsError(m.dir, f"run {key} is also in {self._owner[key].dir}: "
                                              f"the same run in two results directories")
                self._owner[key] = m
            for cfg in m.configs["config"]:
                try:
                    configs[cfg] = m.config_of(cfg)
                except ResultsError:
                    configs[cfg] = {}
        order = [k for m in self.members for k in m.varied]
        all_keys = sorted({k for c in configs.values() for k in c})
        differ = [k for k in all_keys
                  if len({json.dumps(c.get(k), sort_keys=True) for c in configs.values()}) > 1]
        self.varied = list(dict.fromkeys([k for k in order if k in differ] + differ))
        rows = []
        for m in self.members:
            base = m.runs[["key", "config", "replicate", "seed", "status", "reason",
                           "wall_time_s", "file"]].copy()
            base["file"] = [str(Path(m.dir) / f) if f else "" for f in base["file"]]
            base.insert(1, "sweep", m.sweep)
            for k in self.varied:
                base[k] = [_hashable(configs.get(c, {}).get(k)) for c in base["config"]]
            rows.append(base)
        self.runs = pd.concat(rows, ignore_index=True)
        self._configs_full = configs
        self._make_configs()

    def _id_columns(self) -> List[str]:
        return ["key", "config", "replicate"] + self.varied

    def _exclude_corrupt(self) -> bool:
        """Each member checks its runs (and warns); the stacked run table follows them."""
        changed = [m._exclude_corrupt() for m in self.members]
        if not any(changed):
            return False
        state = {}
        for m in self.members:
            for _, r in m.runs.iterrows():
                state[r["key"]] = (r["status"], r["reason"], r["wall_time_s"],
                                   str(Path(m.dir) / r["file"]) if r["file"] else "")
        cols = ["status", "reason", "wall_time_s", "file"]
        self.runs[cols] = pd.DataFrame([state[k] for k in self.runs["key"]], columns=cols,
                                       index=self.runs.index)
        self._make_configs()
        return True

    def _member(self, key: str) -> Results:
        if key not in self._owner:
            raise ResultsError(self.dir, f"no run '{key}' in {self.sweep}")
        return self._owner[key]

    def run(self, key: Union[str, int]) -> RunFile:
        if isinstance(key, (int, np.integer)):
            key = self.runs["key"].iloc[int(key)]
        return self._member(key).run(key)

    def config_of(self, config: str) -> dict:
        if self._configs_full.get(config):
            return self._configs_full[config]
        raise ResultsError(self.dir, f"configuration {config} has no complete run")

    def _relabel(self, frames: List[pd.DataFrame]) -> pd.DataFrame:
        frames = [f for f in frames if not f.empty]
        if not frames:
            return pd.DataFrame(columns=self._id_columns())
        ids = self.runs[self._id_columns()]
        out = []
        for f in frames:
            rest = f.drop(columns=[c for c in f.columns if c in ("config", "replicate")
                                   or c in set(self.varied) or c in
                                   {k for m in self.members for k in m.varied}])
            out.append(ids.merge(rest, on="key", how="inner"))
        return pd.concat(out, ignore_index=True)

    # The members' tables come without configuration keys; they are added once here, from
    # the configurations of every member, so that a key fixed within each member but
    # different between them is a varied key and not two columns.
    def _keys(self, t: pd.DataFrame, config_keys: bool) -> pd.DataFrame:
        return self.with_config_keys(t) if config_keys else t

    def curves(self, config_keys: bool = True) -> pd.DataFrame:
        self._exclude_corrupt()
        return self._keys(self._relabel([m.curves(False) for m in self.members]), config_keys)

    def test_curves(self, config_keys: bool = True) -> pd.DataFrame:
        self._exclude_corrupt()
        return self._keys(self._relabel([m.test_curves(False) for m in self.members]),
                          config_keys)

    def attempts(self, keys: Optional[Iterable[str]] = None,
                 config_keys: bool = True) -> pd.DataFrame:
        self._exclude_corrupt()
        keys = None if keys is None else set(keys)
        return self._keys(self._relabel([m.attempts(None if keys is None else
                                                    [k for k in m.runs["key"] if k in keys],
                                                    False)
                                         for m in self.members]), config_keys)

    def postures(self, keys: Optional[Iterable[str]] = None,
                 config_keys: bool = True) -> pd.DataFrame:
        self._exclude_corrupt()
        keys = None if keys is None else set(keys)
        return self._keys(self._relabel([m.postures(None if keys is None else
                                                    [k for k in m.runs["key"] if k in keys],
                                                    False)
                                         for m in self.members]), config_keys)

    def test_conditions(self, keys: Optional[Iterable[str]] = None,
                        final: bool = False, config_keys: bool = True) -> pd.DataFrame:
        self._exclude_corrupt()
        keys = None if keys is None else set(keys)
        return self._keys(self._relabel([m.test_conditions(None if keys is None else
                                                           [k for k in m.runs["key"]
                                                            if k in keys],
                                                           final=final, config_keys=False)
                                         for m in self.members]), config_keys)


def open_many(paths: Sequence["os.PathLike[str] | str"]) -> Results:
    """Opens several results directories (or index.h5 files) as one table set (see
    :class:`CombinedResults`); a single path gives the ordinary :class:`Results`. A string
    with several paths separated by ``os.pathsep`` (":") is split, as the notebooks do with
    the environment variable ILGM_RESULTS."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [p for p in str(paths).split(os.pathsep) if p]
    members = [open_results(p) for p in paths]
    return members[0] if len(members) == 1 else CombinedResults(members)
