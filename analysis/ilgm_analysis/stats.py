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
  configurations;
- :func:`factor_effects` — the design's comparisons: each factor's levels pairwise within
  every combination of the other factors' levels, effect sizes with intervals, the primary
  test (permutation) Holm-adjusted over the table; :func:`wilson_interval`, :func:`holm`,
  :func:`hedges_g`, :func:`difference_interval` its parts;
- :func:`condition_statistics` — :func:`describe` of a per-condition test metric (final test
  mode per input condition: tilt, location) per configuration and condition;
- :func:`location_smoothness`, :func:`smoothness_statistics` — how smoothly the learned hand
  position (H mode) varies over the object's location grid (SE4), per run and across seeds.
"""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import asdict, dataclass
from typing import List, Optional, Sequence

import numpy as np
import pandas as pd
from scipy import stats as _st

from .results import format_value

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
    """Percentile bootstrap confidence interval of the mean (``scipy.stats.bootstrap``,
    ``n_boot`` resamples drawn by ``numpy.random.default_rng(seed)``): within the range of the
    values, so within [0, 1] for rates. (nan, nan) for fewer than 2 values or ``n_boot`` < 1
    (no interval wanted)."""
    a = _clean(values)
    if a.size < 2 or n_boot < 1:
        return (math.nan, math.nan)
    if np.ptp(a) == 0:  # every resample has the same mean
        return (float(a[0]), float(a[0]))
    r = _st.bootstrap((a,), np.mean, vectorized=True, confidence_level=confidence,
                      n_resamples=n_boot, method="percentile",
                      random_state=np.random.default_rng(seed))
    return (float(r.confidence_interval.low), float(r.confidence_interval.high))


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
    with warnings.catch_warnings():
        # nearly equal seeds: scipy warns of lost precision; the t is then huge or NaN either way
        warnings.simplefilter("ignore", RuntimeWarning)
        res = _st.ttest_ind(b, a, equal_var=False)
    t, p = float(res.statistic), float(res.pvalue)
    # scipy 1.10's result has neither the degrees of freedom nor the interval.
    df = se2 ** 2 / (va ** 2 / (na - 1) + vb ** 2 / (nb - 1))
    half = _st.t.ppf(0.5 + confidence / 2.0, df) * math.sqrt(se2)
    return (float(t), float(df), float(p), float(diff - half), float(diff + half))


def _abs_mean_difference(x, y, axis):
    return np.abs(np.mean(y, axis=axis) - np.mean(x, axis=axis))


def permutation_test(a, b, n_perm: int = DEFAULT_PERMUTATIONS, seed: int = 0):
    """Two-sided permutation test of the difference of means (``scipy.stats.permutation_test``
    on |mean_b − mean_a|, alternative "greater"): p = share of relabellings of the pooled
    sample with |mean_b − mean_a| at least the observed one. Exact (every relabelling) when
    there are at most ``n_perm`` of them, else Monte Carlo with ``n_perm`` draws seeded by
    ``seed`` and p = (hits + 1) / (n_perm + 1). Returns (p, permutations used, exact)."""
    a, b = _clean(a), _clean(b)
    na, nb = a.size, b.size
    if na == 0 or nb == 0:
        return (math.nan, 0, False)
    total = math.comb(na + nb, na)
    exact = total <= n_perm
    if min(na, nb) == 1 and exact:
        # scipy needs two values per sample; a one-seed sample has na + nb relabellings (which
        # value is alone), enumerated here.
        pooled = np.concatenate([a, b])
        alone_first = na == 1
        observed = _abs_mean_difference(a, b, 0)
        d = np.array([_abs_mean_difference(*((pooled[[i]], np.delete(pooled, i)) if alone_first
                                               else (np.delete(pooled, i), pooled[[i]])), 0)
                      for i in range(pooled.size)])
        if na == nb:  # 1 against 1: the two relabellings give the same |difference|
            return (1.0, total, True)
        hits = int(np.sum(d >= observed - 1e-14 * max(1.0, abs(observed))))
        return (hits / d.size, total, True)
    r = _st.permutation_test((a, b), _abs_mean_difference, permutation_type="independent",
                             vectorized=True, n_resamples=n_perm, alternative="greater",
                             random_state=np.random.default_rng(seed))
    return (float(r.pvalue), total if exact else n_perm, exact)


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


# ---- comparisons that follow the design ----------------------------------------------------

def wilson_interval(successes, n, confidence: float = 0.95):
    """Wilson score interval of a binomial proportion ``successes`` / ``n``: always within
    [0, 1], and not degenerate at 0/n or n/n as the normal (Wald) interval is. (nan, nan) for
    n = 0. Takes scalars or arrays (then returns two arrays)."""
    k, n = np.asarray(successes, float), np.asarray(n, float)
    z = _st.norm.ppf(0.5 + confidence / 2.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        phat = k / n
        den = 1.0 + z * z / n
        centre = (phat + z * z / (2 * n)) / den
        half = z * np.sqrt(phat * (1 - phat) / n + z * z / (4 * n * n)) / den
        lo, hi = np.clip(centre - half, 0.0, 1.0), np.clip(centre + half, 0.0, 1.0)
    lo, hi = np.where(n > 0, lo, np.nan), np.where(n > 0, hi, np.nan)
    if lo.ndim == 0:
        return (float(lo), float(hi))
    return (lo, hi)


def holm(pvalues) -> np.ndarray:
    """Holm's step-down adjustment of a family of p values (scipy 1.10 has none): the i-th
    smallest of m p values becomes max over j ≤ i of min(1, (m − j + 1)·p_(j)). NaN values
    are not part of the family and stay NaN."""
    p = np.asarray(pvalues, float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    m = ok.size
    if m == 0:
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    adj = np.minimum(1.0, (m - np.arange(m)) * p[order])
    out[order] = np.maximum.accumulate(adj)
    return out


def hedges_g(a, b, confidence: float = 0.95):
    """Standardised difference of means (b − a) with the small-sample correction (Hedges' g)
    and its approximate normal CI (Hedges & Olkin 1985: se² = (n_a + n_b)/(n_a n_b) +
    g²/(2(n_a + n_b))): (g, low, high). NaN with fewer than 2 values per sample or a pooled sd
    of 0 (every seed the same value)."""
    a, b = _clean(a), _clean(b)
    na, nb = a.size, b.size
    if na < 2 or nb < 2:
        return (math.nan,) * 3
    sp2 = ((na - 1) * a.var(ddof=1) + (nb - 1) * b.var(ddof=1)) / (na + nb - 2)
    if sp2 <= 0:
        return (math.nan,) * 3
    d = (b.mean() - a.mean()) / math.sqrt(sp2)
    g = d * (1.0 - 3.0 / (4.0 * (na + nb) - 9.0))
    se = math.sqrt((na + nb) / (na * nb) + g * g / (2.0 * (na + nb)))
    z = _st.norm.ppf(0.5 + confidence / 2.0)
    return (float(g), float(g - z * se), float(g + z * se))


def _mean_difference(x, y, axis):
    return np.mean(y, axis=axis) - np.mean(x, axis=axis)


def difference_interval(a, b, confidence: float = 0.95, n_boot: int = DEFAULT_BOOTSTRAP,
                        seed: int = 0):
    """Percentile bootstrap CI of mean(b) − mean(a), each sample resampled on its own
    (``scipy.stats.bootstrap``): within the range of the possible differences, so within
    [−1, 1] for rates. (nan, nan) with fewer than 2 values in a sample."""
    a, b = _clean(a), _clean(b)
    if a.size < 2 or b.size < 2 or n_boot < 1:
        return (math.nan, math.nan)
    if np.ptp(a) == 0 and np.ptp(b) == 0:
        d = float(b[0] - a[0])
        return (d, d)
    r = _st.bootstrap((a, b), _mean_difference, vectorized=True, paired=False,
                      confidence_level=confidence, n_resamples=n_boot, method="percentile",
                      random_state=np.random.default_rng(seed))
    return (float(r.confidence_interval.low), float(r.confidence_interval.high))


def _value_key(v):
    return tuple(v) if isinstance(v, (list, tuple, np.ndarray)) else v


def design_factors(results) -> List[List[str]]:
    """The factors of a sweep's design: the varied keys that take several values, grouped so
    that keys that fix each other (a ``[[zip]]`` pair such as maxTILT with tilt_code_len)
    form one factor, named by its first key. Each factor is a list of keys, the first
    naming it."""
    cfgs = results.configs
    keys = [k for k in results.varied if cfgs[k].map(_value_key).nunique() > 1]

    def fixes(a, b):
        return bool((cfgs.assign(_a=cfgs[a].map(_value_key), _b=cfgs[b].map(_value_key))
                     .groupby("_a")["_b"].nunique() <= 1).all())

    groups: List[List[str]] = []
    for k in keys:
        for g in groups:
            if fixes(g[0], k) and fixes(k, g[0]):
                g.append(k)
                break
        else:
            groups.append([k])
    return groups


def _smallest_p(na: int, nb: int, exact: bool, permutations: int) -> float:
    """The smallest p :func:`permutation_test` can give: exact, the observed split alone (and
    its mirror when the samples are of equal size) among all relabellings."""
    if not na or not nb:
        return math.nan
    if not exact:
        return 1.0 / (permutations + 1)
    return min(1.0, (2.0 if na == nb else 1.0) / math.comb(na + nb, na))


EFFECT_COLUMNS = ["factor", "within", "a", "b", "config_a", "config_b", "n_a", "n_b", "mean_a",
                  "mean_b", "difference", "diff_low", "diff_high", "hedges_g", "g_low", "g_high",
                  "p", "p_holm", "exact", "permutations", "min_p", "welch_p", "welch_low",
                  "welch_high"]


def factor_effects(results, metric: str = "success_rate", confidence: float = 0.95,
                   n_perm: int = DEFAULT_PERMUTATIONS, n_boot: int = DEFAULT_BOOTSTRAP,
                   seed: int = 0) -> pd.DataFrame:
    """The effect of each factor on the final test ``metric``, within each combination of
    the levels of the other factors (simple effects: nothing is averaged over a factor), for
    every pair of its levels, b − a with a before b in the sweep's order.

    Per row: ``factor`` (its first key; a zip partner moves with it), ``within`` (the other
    factors' levels, "" for a one-factor sweep) and one column per other factor, the levels
    ``a`` and ``b`` as text, the configurations and their seeds ``n_a``, ``n_b``, means,
    effect sizes with ``confidence`` intervals — ``difference`` of means with a percentile
    bootstrap interval (``diff_low``/``diff_high``, :func:`difference_interval`) and Hedges'
    ``hedges_g`` (``g_low``/``g_high``, :func:`hedges_g`) — and the tests:

    - ``p``: the **primary test**, a two-sided permutation test of the difference of means
      over the seeds (:func:`permutation_test`; exact when the relabellings are at most
      ``n_perm``). It assumes only that seeds are exchangeable under no effect, which holds
      by design (independent seeds), and needs no normality of rates bounded by 0 and 1;
    - ``p_holm``: ``p`` adjusted by Holm's method over every row of the table (the family is
      all comparisons made): **the p value to read**;
    - ``min_p``: the smallest ``p`` the seeds allow (an exact test of 2 against 2 seeds
      cannot go below 1/3): when it exceeds 0.05, no effect can be shown with these seeds;
    - ``welch_p``, ``welch_low``/``welch_high``: Welch's t-test and its CI of the
      difference, secondary, for comparison with other work (they rely on normality that a
      handful of rates does not have, and the CI can leave [−1, 1]).
    """
    ft = results.final_test(config_keys=False)
    cfgs = results.configs[results.configs["complete"] > 0]
    factors = design_factors(results)
    rows = []
    for fac in factors:
        name = fac[0]
        others = [g[0] for g in factors if g is not fac]
        levels = list(dict.fromkeys(cfgs[name].map(_value_key)))
        combos = [tuple(_value_key(r[o]) for o in others) for _, r in cfgs.iterrows()]
        for gkey in dict.fromkeys(combos):
            g = cfgs[[c == gkey for c in combos]]
            within = ", ".join(f"{o}={format_value(v)}" for o, v in zip(others, gkey))
            by_level = {lv: g[g[name].map(_value_key) == lv]["config"].tolist() for lv in levels}
            present = [lv for lv in levels if by_level[lv]]
            for i, la in enumerate(present):
                for lb in present[i + 1:]:
                    ca, cb = by_level[la][0], by_level[lb][0]
                    xa = ft.loc[ft["config"].isin(by_level[la]), metric].to_numpy(float)
                    xb = ft.loc[ft["config"].isin(by_level[lb]), metric].to_numpy(float)
                    c = compare(xa, xb, confidence, n_perm, seed)
                    dlo, dhi = difference_interval(xa, xb, confidence, n_boot, seed)
                    gg, glo, ghi = hedges_g(xa, xb, confidence)
                    na, nb = c.n_a, c.n_b
                    rows.append({
                        "factor": name, "within": within,
                        **{o: v for o, v in zip(others, gkey)},
                        "a": format_value(la), "b": format_value(lb), "config_a": ca,
                        "config_b": cb, "n_a": na, "n_b": nb, "mean_a": c.mean_a,
                        "mean_b": c.mean_b, "difference": c.difference, "diff_low": dlo,
                        "diff_high": dhi, "hedges_g": gg, "g_low": glo, "g_high": ghi,
                        "p": c.permutation_p, "exact": c.exact,
                        "permutations": c.permutations,
                        "min_p": _smallest_p(na, nb, c.exact, c.permutations),
                        "welch_p": c.welch_p, "welch_low": c.ci_low, "welch_high": c.ci_high})
    others_cols = [g[0] for g in factors]
    out = pd.DataFrame(rows, columns=EFFECT_COLUMNS[:2] + others_cols + EFFECT_COLUMNS[2:])
    if len(out):
        out["p_holm"] = holm(out["p"].to_numpy(float))
    return out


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


# ---- test mode per input condition --------------------------------------------------------

#: Fields that describe a condition (``/conditions``), kept in :func:`condition_statistics`.
CONDITION_FIELDS = ["on_grid", "object_tilt", "object_azimuth", "object_elevation",
                    "object_distance", "grid_0", "grid_1", "grid_2"]


def condition_statistics(results, metric: str = "success_rate", confidence: float = 0.95,
                         n_boot: int = DEFAULT_BOOTSTRAP, seed: int = 0,
                         table: Optional[pd.DataFrame] = None) -> pd.DataFrame:
    """Across-seed statistics of a per-condition metric of the final test evaluation, per
    configuration and condition.

    The sample of a (configuration, condition) is one value per complete run: the ``metric``
    column of ``results.test_conditions(final=True)`` (or of ``table``, a frame of the same
    shape, e.g. with a column added in degrees). A run whose value is NaN (``success_rate`` of a
    condition that got no test trial) is not counted, so ``n`` can be below the seeds. The
    bootstrap interval (``boot_low``/``boot_high``, percentile of resampled means) lies within
    the range of the values, hence within [0, 1] for rates; the t interval
    (``ci_low``/``ci_high``) does not.

    One row per configuration × condition, in the configurations' order then condition order:
    config, label, the varied keys, condition, the condition's fields (on_grid, object_tilt,
    object_azimuth, object_elevation (rad), object_distance, grid_0..2), then n, mean, sd, se,
    ci_low, ci_high, boot_low, boot_high."""
    t = results.test_conditions(final=True) if table is None else table
    if metric not in t.columns and not t.empty:
        raise ValueError(f"no column {metric!r} in the test-mode table per condition")
    s = summarize(t, metric, ["config", "condition"], confidence, n_boot, seed)
    if t.empty:
        return _with_labels(results, s)
    fields = [c for c in CONDITION_FIELDS if c in t.columns]
    place = t.drop_duplicates(["config", "condition"])[["config", "condition"] + fields]
    s = s.merge(place, on=["config", "condition"], how="left")
    s = s[["config", "condition"] + fields + [c for c in s.columns
                                              if c not in {"config", "condition", *fields}]]
    order = {c: i for i, c in enumerate(results.configs["config"])}
    s = s.assign(_o=s["config"].map(order)).sort_values(["_o", "condition"], kind="stable")
    return _with_labels(results, s.drop(columns="_o").reset_index(drop=True))


def _unit_vectors(azimuth, elevation) -> np.ndarray:
    """Unit vectors of directions given by azimuth and elevation (rad), one row each."""
    az, el = np.asarray(azimuth, float), np.asarray(elevation, float)
    return np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)


def angle_between(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Angle (rad) between the rows of two arrays of 3-vectors, by atan2(|u × v|, u · v): exact
    0 for equal directions, where arccos of the dot product would lose half the digits."""
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.sum(u * v, axis=-1))


def _pearson(x, y) -> float:
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok] - x[ok].mean(), y[ok] - y[ok].mean()
    den = math.sqrt(float((x * x).sum() * (y * y).sum()))
    return float((x * y).sum() / den) if den > 0 else math.nan


SMOOTHNESS_COLUMNS = ["n_locations", "neighbour_pairs", "neighbour_angle_deg",
                      "pair_angle_deg", "smoothness_ratio", "corr_azimuth", "corr_elevation"]


def location_smoothness(data, h: str = "mode") -> pd.DataFrame:
    """How smoothly the learned hand position varies with the object's location (SE4), per run
    (and per snapshot when ``data`` holds several).

    ``data`` is a Results (its ``test_conditions(final=True)``) or a DataFrame of that shape
    (columns key, on_grid, grid_0..2, object_azimuth, object_elevation and
    ``H_<h>_azimuth``, ``H_<h>_elevation``; config, replicate, snapshot optional). ``h`` is
    ``"mode"`` (the most probable H unit) or ``"mean"`` (the means of p_H). Only the training
    locations (``on_grid`` = 1) count. Definitions, per run:

    - direction of a location: the unit vector of the H via-point offset angles,
      (cos e cos a, cos e sin a, sin e) for azimuth a, elevation e (the engine's sign convention
      differs by a rotation about the vertical axis, which leaves angles between directions
      unchanged); the angle between two directions is their great-circle angle, in degrees;
    - ``neighbour_angle_deg``: the mean angle over the pairs of grid neighbours, locations
      whose grid positions (grid_0..2) differ by one step along exactly one dimension (4
      neighbours inside a 2-D grid); ``neighbour_pairs`` counts them;
    - ``pair_angle_deg``: the mean angle over every unordered pair of distinct locations, which
      is the expected angle between two locations drawn at random (exact, no sampling);
    - ``smoothness_ratio`` = neighbour_angle_deg / pair_angle_deg: near 0 for modes that change
      gradually over the grid, near 1 for modes unrelated to the location; NaN when every
      location has the same direction (both angles 0);
    - ``corr_azimuth``, ``corr_elevation``: Pearson correlation over the locations of the H
      azimuth with the object azimuth, and of the H elevation with the object elevation (NaN
      when either is constant).

    One row per run (× snapshot): its id columns, then n_locations, neighbour_pairs,
    neighbour_angle_deg, pair_angle_deg, smoothness_ratio, corr_azimuth, corr_elevation.
    Raises ValueError when the data have no location conditions or lack a column."""
    if h not in ("mode", "mean"):
        raise ValueError(f"h must be 'mode' or 'mean', not {h!r}")
    df = data.test_conditions(final=True) if hasattr(data, "test_conditions") else data
    az_col, el_col = f"H_{h}_azimuth", f"H_{h}_elevation"
    need = ["key", "on_grid", "grid_0", "object_azimuth", "object_elevation", az_col, el_col]
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise ValueError(f"location_smoothness needs the columns {missing} of the test-mode "
                         f"table per condition (test_conditions())")
    on = df[df["on_grid"] == 1]
    if on.empty:
        raise ValueError("location_smoothness: no test-mode results per training condition")
    if (on.groupby("key")[["object_azimuth", "object_elevation"]].nunique().max(axis=1)
            <= 1).all():
        raise ValueError("location_smoothness: no location conditions (the object's azimuth "
                         "and elevation take one value in every run); it needs a sweep over "
                         "object locations such as SE4")
    ids = [c for c in ("key", "config", "replicate", "snapshot", "attempt") if c in on.columns]
    grid_cols = [c for c in ("grid_0", "grid_1", "grid_2") if c in on.columns]
    rows = []
    by = [c for c in ("key", "snapshot") if c in on.columns]
    for _, g in on.groupby(by if len(by) > 1 else by[0], sort=False):
        pos = np.rint(g[grid_cols].to_numpy(float)).astype(np.int64)
        u = _unit_vectors(g[az_col].to_numpy(), g[el_col].to_numpy())
        i, j = np.triu_indices(len(g), k=1)
        ang = np.degrees(angle_between(u[i], u[j]))
        ok = np.isfinite(ang)
        near = (np.abs(pos[i] - pos[j]).sum(axis=1) == 1) & ok
        neighbour = float(ang[near].mean()) if near.any() else math.nan
        pair = float(ang[ok].mean()) if ok.any() else math.nan
        row = {c: g[c].iloc[0] for c in ids}
        row.update(n_locations=len(g), neighbour_pairs=int(near.sum()),
                   neighbour_angle_deg=neighbour, pair_angle_deg=pair,
                   smoothness_ratio=neighbour / pair if pair > 0 else math.nan,
                   corr_azimuth=_pearson(g[az_col], g["object_azimuth"]),
                   corr_elevation=_pearson(g[el_col], g["object_elevation"]))
        rows.append(row)
    return pd.DataFrame(rows, columns=ids + SMOOTHNESS_COLUMNS)


def smoothness_statistics(data, h: str = "mode", confidence: float = 0.95,
                          n_boot: int = DEFAULT_BOOTSTRAP, seed: int = 0) -> pd.DataFrame:
    """:func:`location_smoothness` summarised across the seeds of each configuration: one row
    per configuration × statistic (neighbour_angle_deg, pair_angle_deg, smoothness_ratio,
    corr_azimuth, corr_elevation) with n, mean, sd, se, the t interval and the percentile
    bootstrap interval of the mean (:func:`describe`). ``data`` as for
    :func:`location_smoothness`, with one snapshot per run (a Results gives its final one);
    with a Results the rows carry the configuration's label and varied keys."""
    per_run = location_smoothness(data, h)
    if "snapshot" in per_run and per_run.groupby("key")["snapshot"].nunique().max() > 1:
        raise ValueError("smoothness_statistics needs one snapshot per run: pass "
                         "test_conditions(final=True), or select one snapshot")
    if "config" not in per_run:
        per_run = per_run.assign(config="all")
    stats_cols = SMOOTHNESS_COLUMNS[2:]
    long = per_run.melt(id_vars=["key", "config"], value_vars=stats_cols, var_name="statistic")
    s = summarize(long, "value", ["config", "statistic"], confidence, n_boot, seed)
    cfg_order = {c: i for i, c in enumerate(dict.fromkeys(per_run["config"]))}
    s = (s.assign(_c=s["config"].map(cfg_order), _s=s["statistic"].map(stats_cols.index))
         .sort_values(["_c", "_s"], kind="stable").drop(columns=["_c", "_s"])
         .reset_index(drop=True))
    if hasattr(data, "configs"):
        s = _with_labels(data, s)
    return s
