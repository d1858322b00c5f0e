"""Statistics across seeds (replicates): per configuration and step, and two-configuration
comparisons.

Every function that resamples takes a ``seed`` and builds its own ``numpy.random.Generator``
(PCG64), so a notebook gives the same intervals every time it runs.

- :func:`describe` — n, mean, sd (n−1), standard error, Student-t CI, percentile bootstrap CI
  of the mean, for one sample;
- :func:`summarize` — :func:`describe` per group of a tidy table (e.g. per configuration × block);
- :func:`curve_statistics`, :func:`final_statistics` — the same straight from a
  :class:`~ilgm_analysis.results.Results`;
- :func:`compare` — difference of means of two samples with its Welch CI, Welch's t-test and a
  two-sided permutation test; :func:`compare_configs` applies it to the final test success of two
  configurations.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass
from typing import Optional, Sequence

import numpy as np
import pandas as pd
from scipy import stats as _st

DEFAULT_BOOTSTRAP = 2000
DEFAULT_PERMUTATIONS = 10000


def _clean(values) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    return a[~np.isnan(a)]


def t_interval(values, confidence: float = 0.95):
    """Student-t confidence interval of the mean: mean ∓ t(1 − (1−c)/2, n−1) · sd/√n.
    NaN values are dropped; (nan, nan) when fewer than 2 values remain."""
    a = _clean(values)
    n = a.size
    if n < 2:
        return (math.nan, math.nan)
    m = a.mean()
    half = _st.t.ppf(0.5 + confidence / 2.0, n - 1) * a.std(ddof=1) / math.sqrt(n)
    return (m - half, m + half)


def bootstrap_interval(values, confidence: float = 0.95, n_boot: int = DEFAULT_BOOTSTRAP,
                       seed: int = 0):
    """Percentile bootstrap confidence interval of the mean: ``n_boot`` resamples with
    replacement drawn by ``numpy.random.default_rng(seed)``. (nan, nan) for fewer than 2 values."""
    a = _clean(values)
    if a.size < 2:
        return (math.nan, math.nan)
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, a.size, size=(n_boot, a.size))
    means = a[idx].mean(axis=1)
    lo, hi = np.quantile(means, [0.5 - confidence / 2.0, 0.5 + confidence / 2.0])
    return (float(lo), float(hi))


def describe(values, confidence: float = 0.95, n_boot: int = DEFAULT_BOOTSTRAP,
             seed: int = 0) -> dict:
    """n, mean, sd (n−1 denominator), se = sd/√n, ci_low/ci_high (Student t) and
    boot_low/boot_high (percentile bootstrap) of one sample; NaN values are not counted."""
    a = _clean(values)
    n = int(a.size)
    mean = float(a.mean()) if n else math.nan
    sd = float(a.std(ddof=1)) if n >= 2 else math.nan
    se = sd / math.sqrt(n) if n >= 2 else math.nan
    lo, hi = t_interval(a, confidence)
    blo, bhi = bootstrap_interval(a, confidence, n_boot, seed)
    return {"n": n, "mean": mean, "sd": sd, "se": se, "ci_low": lo, "ci_high": hi,
            "boot_low": blo, "boot_high": bhi}


def summarize(df: pd.DataFrame, value: str, by: Sequence[str], confidence: float = 0.95,
              n_boot: int = DEFAULT_BOOTSTRAP, seed: int = 0) -> pd.DataFrame:
    """:func:`describe` of column ``value`` for every group of ``by`` (group order kept).
    Columns: the ``by`` columns, then n, mean, sd, se, ci_low, ci_high, boot_low, boot_high."""
    by = list(by)
    cols = by + ["n", "mean", "sd", "se", "ci_low", "ci_high", "boot_low", "boot_high"]
    if df.empty:
        return pd.DataFrame(columns=cols)
    rows = []
    codes = df.groupby(by, sort=False, dropna=False).ngroup().to_numpy()
    values = df[value].to_numpy()
    for code in range(int(codes.max()) + 1):  # groups numbered in order of first appearance
        sel = codes == code
        first = np.argmax(sel)
        row = {c: df[c].iloc[first] for c in by}
        row.update(describe(values[sel], confidence, n_boot, seed))
        rows.append(row)
    return pd.DataFrame(rows, columns=cols)


def curve_statistics(results, curve: str = "test", metric: str = "success_rate",
                     confidence: float = 0.95, n_boot: int = DEFAULT_BOOTSTRAP,
                     seed: int = 0) -> pd.DataFrame:
    """Across-seed statistics of a curve metric per configuration and step.

    ``curve`` is ``"test"`` (step column ``snapshot``, plus ``attempt``) or ``"learning"``
    (step column ``block``, plus ``first_attempt``). One row per configuration × step with the
    configuration's varied values and label."""
    if curve == "test":
        df, step, x = results.test_curves(), "snapshot", "attempt"
    elif curve == "learning":
        df, step, x = results.curves(), "block", "first_attempt"
    else:
        raise ValueError(f"curve must be 'test' or 'learning', not {curve!r}")
    s = summarize(df, metric, ["config", step], confidence, n_boot, seed)
    if df.empty:
        return s
    # The x position of each step: the median over runs (identical across seeds in practice).
    xs = df.groupby(["config", step], sort=False)[x].median().rename(x).reset_index()
    if curve == "learning":
        mid = df.assign(_mid=df["first_attempt"] + df["attempts"] / 2.0)
        xs = xs.merge(mid.groupby(["config", step], sort=False)["_mid"].median()
                      .rename("mid_attempt").reset_index(), on=["config", step])
    s = s.merge(xs, on=["config", step], how="left")
    return _with_labels(results, s)


def final_statistics(results, metric: str = "success_rate", confidence: float = 0.95,
                     n_boot: int = DEFAULT_BOOTSTRAP, seed: int = 0) -> pd.DataFrame:
    """Across-seed statistics of the final test evaluation (last snapshot) per configuration."""
    s = summarize(results.final_test(), metric, ["config"], confidence, n_boot, seed)
    return _with_labels(results, s)


def _with_labels(results, s: pd.DataFrame) -> pd.DataFrame:
    cfg = results.configs[["config", "label"] + list(results.varied)]
    out = cfg.merge(s, on="config", how="inner")
    return out


@dataclass
class Comparison:
    """Result of :func:`compare` (b − a)."""
    n_a: int
    n_b: int
    mean_a: float
    mean_b: float
    difference: float          #: mean_b − mean_a
    ci_low: float              #: Welch (Satterthwaite) CI of the difference
    ci_high: float
    welch_t: float
    welch_df: float
    welch_p: float             #: two-sided
    permutation_p: float       #: two-sided, on |mean_b − mean_a|
    permutations: int          #: resamples used (all of them when exact)
    exact: bool                #: every relabelling enumerated

    def as_dict(self) -> dict:
        return asdict(self)


def welch(a, b, confidence: float = 0.95):
    """Welch's unequal-variance t-test of mean(b) − mean(a): (t, df, two-sided p, ci_low,
    ci_high). NaN where a sample has fewer than 2 values or both variances are 0."""
    a, b = _clean(a), _clean(b)
    na, nb = a.size, b.size
    if na < 2 or nb < 2:
        return (math.nan,) * 5
    va, vb = a.var(ddof=1) / na, b.var(ddof=1) / nb
    se2 = va + vb
    diff = b.mean() - a.mean()
    if se2 == 0:
        return (math.nan,) * 5
    df = se2 ** 2 / (va ** 2 / (na - 1) + vb ** 2 / (nb - 1))
    t = diff / math.sqrt(se2)
    p = 2.0 * _st.t.sf(abs(t), df)
    half = _st.t.ppf(0.5 + confidence / 2.0, df) * math.sqrt(se2)
    return (float(t), float(df), float(p), float(diff - half), float(diff + half))


def permutation_test(a, b, n_perm: int = DEFAULT_PERMUTATIONS, seed: int = 0):
    """Two-sided permutation test of the difference of means: p = share of relabellings of the
    pooled sample with |mean_b − mean_a| at least the observed one (tolerance 1e-12). Exact
    (every relabelling) when there are at most ``n_perm`` of them, else Monte Carlo with ``n_perm``
    draws from ``default_rng(seed)`` and p = (hits + 1) / (n_perm + 1).
    Returns (p, permutations used, exact)."""
    a, b = _clean(a), _clean(b)
    na, nb = a.size, b.size
    if na == 0 or nb == 0:
        return (math.nan, 0, False)
    pooled = np.concatenate([a, b])
    n = pooled.size
    observed = abs(b.mean() - a.mean())
    tol = 1e-12 * max(1.0, abs(observed))
    total = pooled.sum()
    if math.comb(n, na) <= n_perm:
        hits = 0
        count = 0
        for idx in itertools.combinations(range(n), na):
            sa = pooled[list(idx)].sum()
            d = abs((total - sa) / nb - sa / na)
            hits += d >= observed - tol
            count += 1
        return (hits / count, count, True)
    rng = np.random.default_rng(seed)
    hits = 0
    for _ in range(n_perm):
        perm = rng.permutation(n)
        sa = pooled[perm[:na]].sum()
        d = abs((total - sa) / nb - sa / na)
        hits += d >= observed - tol
    return ((hits + 1) / (n_perm + 1), n_perm, False)


def compare(a, b, confidence: float = 0.95, n_perm: int = DEFAULT_PERMUTATIONS,
            seed: int = 0) -> Comparison:
    """Compares two samples (e.g. final test success of the seeds of two configurations):
    difference of means b − a with its Welch CI, Welch's t-test and a permutation test."""
    a, b = _clean(a), _clean(b)
    t, df, p, lo, hi = welch(a, b, confidence)
    pp, count, exact = permutation_test(a, b, n_perm, seed)
    return Comparison(
        n_a=int(a.size), n_b=int(b.size),
        mean_a=float(a.mean()) if a.size else math.nan,
        mean_b=float(b.mean()) if b.size else math.nan,
        difference=float(b.mean() - a.mean()) if a.size and b.size else math.nan,
        ci_low=lo, ci_high=hi, welch_t=t, welch_df=df, welch_p=p,
        permutation_p=pp, permutations=count, exact=exact)


def compare_configs(results, a: str, b: str, metric: str = "success_rate",
                    confidence: float = 0.95, n_perm: int = DEFAULT_PERMUTATIONS,
                    seed: int = 0) -> Comparison:
    """:func:`compare` of the final test ``metric`` of configurations ``a`` and ``b`` (hashes as
    in ``results.configs``; see ``results.find_config``), b − a."""
    ft = results.final_test()
    for c in (a, b):
        if c not in set(results.configs["config"]):
            raise KeyError(f"unknown configuration {c!r}")
    return compare(ft.loc[ft["config"] == a, metric], ft.loc[ft["config"] == b, metric],
                   confidence, n_perm, seed)


def compare_along(results, key: str, a_value, b_value, metric: str = "success_rate",
                  confidence: float = 0.95, n_perm: int = DEFAULT_PERMUTATIONS,
                  seed: int = 0) -> pd.DataFrame:
    """Compares, for every setting of the other varied keys, the configuration with
    ``key = a_value`` against the one with ``key = b_value`` (final test ``metric``, b − a).
    E.g. ``compare_along(res, "affordance_sees_condition", False, True)`` for SE3 (tilt input
    or not). One row per matched pair: the other keys' values and the Comparison fields."""
    if key not in results.varied:
        raise KeyError(f"{key!r} is not a varied key of this sweep ({results.varied})")
    others = [k for k in results.varied if k != key]
    cfgs = results.configs

    def same(x, y):
        if isinstance(x, (float, np.floating)) or isinstance(y, (float, np.floating)):
            return bool(np.isclose(float(x), float(y), rtol=1e-12, atol=0))
        return x == y

    rows = []
    for _, a in cfgs.iterrows():
        if not same(a[key], a_value):
            continue
        for _, b in cfgs.iterrows():
            if same(b[key], b_value) and all(same(a[k], b[k]) for k in others):
                c = compare_configs(results, a["config"], b["config"], metric, confidence,
                                    n_perm, seed)
                rows.append({**{k: a[k] for k in others}, "config_a": a["config"],
                             "config_b": b["config"], **c.as_dict()})
    return pd.DataFrame(rows)


def condition_success(results, keys=None, last_fraction: float = 1.0) -> pd.DataFrame:
    """Babbling success per configuration and input condition from the per-attempt tables
    (runs with ``record_attempts = true``): attempts, successes, success_rate, pooled over the
    seeds, over the last ``last_fraction`` of each run's attempts. Empty when no run recorded
    attempts."""
    att = results.attempts(keys)
    if att.empty or "outcome" not in att:
        return pd.DataFrame(columns=["config", "label", "condition", "attempts", "successes",
                                     "success_rate"])
    if last_fraction < 1.0:
        n = att.groupby("key")["attempt"].transform("max") + 1
        att = att[att["attempt"] >= (1.0 - last_fraction) * n]
    att = att.assign(_ok=(att["outcome"].astype(str) == "success").astype(int))
    g = att.groupby(["config", "condition"], sort=False)["_ok"].agg(["count", "sum"])
    g = g.rename(columns={"count": "attempts", "sum": "successes"}).reset_index()
    g["success_rate"] = g["successes"] / g["attempts"]
    out = results.configs[["config", "label"]].merge(g, on="config")
    # The condition's placement (same grid for every run of a configuration).
    from .layers import layers_of
    placements = []
    for cfg in out["config"].unique():
        cond = layers_of(results.config_of(cfg)).conditions.reset_index()
        placements.append(cond.assign(config=cfg))
    return out.merge(pd.concat(placements), on=["config", "condition"], how="left")
