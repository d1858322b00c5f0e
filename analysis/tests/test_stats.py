"""Statistics against hand-computed values and table quantiles on constructed data."""

import math

import numpy as np
import pandas as pd
import pytest

from ilgm_analysis import stats


def test_t_interval_of_a_known_sample():
    # 1..5: mean 3, sd sqrt(2.5); t(0.975, 4) = 2.7764 (table)
    lo, hi = stats.t_interval([1, 2, 3, 4, 5])
    half = 2.7764 * math.sqrt(2.5) / math.sqrt(5)
    assert lo == pytest.approx(3 - half, abs=1e-4)
    assert hi == pytest.approx(3 + half, abs=1e-4)
    # 90%: t(0.95, 4) = 2.1318
    lo, hi = stats.t_interval([1, 2, 3, 4, 5], confidence=0.90)
    assert hi - 3 == pytest.approx(2.1318 * math.sqrt(2.5) / math.sqrt(5), abs=1e-4)


def test_describe_counts_and_nan():
    d = stats.describe([2.0, 4.0, float("nan"), 6.0])
    assert d["n"] == 3 and d["mean"] == 4.0
    assert d["sd"] == pytest.approx(2.0) and d["se"] == pytest.approx(2.0 / math.sqrt(3))
    one = stats.describe([0.5])
    assert one["n"] == 1 and one["mean"] == 0.5
    assert all(math.isnan(one[k]) for k in ("sd", "se", "ci_low", "ci_high", "boot_low"))


def test_bootstrap_is_seeded_and_sane():
    x = np.random.default_rng(5).normal(10.0, 2.0, size=200)
    a = stats.bootstrap_interval(x, seed=3)
    assert a == stats.bootstrap_interval(x, seed=3)
    assert a != stats.bootstrap_interval(x, seed=4)
    lo, hi = a
    assert lo < x.mean() < hi
    tlo, thi = stats.t_interval(x)
    # For n = 200 the percentile bootstrap and the t interval agree to within ~10%.
    assert (hi - lo) == pytest.approx(thi - tlo, rel=0.15)
    assert stats.bootstrap_interval([0.3, 0.3, 0.3]) == (0.3, 0.3)


def test_welch_against_hand_computation():
    a, b = [1, 2, 3, 4], [2, 4, 6, 8, 10]
    # var(a) = 5/3, var(b) = 10: se^2 = 5/12 + 2; df by Welch-Satterthwaite.
    se2 = 5 / 12 + 2
    t_hand = 3.5 / math.sqrt(se2)
    df_hand = se2 ** 2 / ((5 / 12) ** 2 / 3 + 2 ** 2 / 4)
    t, df, p, lo, hi = stats.welch(a, b)
    assert t == pytest.approx(t_hand) and t == pytest.approx(2.25144, abs=1e-5)
    assert df == pytest.approx(df_hand) and df == pytest.approx(5.52079, abs=1e-5)
    from scipy import stats as st
    ref = st.ttest_ind(b, a, equal_var=False)
    assert p == pytest.approx(ref.pvalue) and t == pytest.approx(ref.statistic)
    q = st.t.ppf(0.975, df_hand)
    assert lo == pytest.approx(3.5 - q * math.sqrt(se2)) and hi == pytest.approx(3.5 + q * math.sqrt(se2))
    assert all(math.isnan(v) for v in stats.welch([1], [2, 3]))


def test_permutation_exact_known_p():
    # 20 relabellings of [0,0,0 | 1,1,1]; only the 2 extreme splits reach |diff| = 1.
    p, n, exact = stats.permutation_test([0, 0, 0], [1, 1, 1])
    assert exact and n == 20 and p == pytest.approx(2 / 20)
    p, n, exact = stats.permutation_test([1, 2, 3], [1, 2, 3])
    assert p == 1.0
    # a = [0, 1], b = [2, 3]: 6 relabellings, |diff| values 2, 1, 0, 0, 1, 2 -> p = 2/6.
    p, n, exact = stats.permutation_test([0, 1], [2, 3])
    assert n == 6 and p == pytest.approx(2 / 6)


def test_permutation_monte_carlo_matches_exact():
    rng = np.random.default_rng(1)
    a, b = rng.normal(0, 1, 8), rng.normal(0.8, 1, 8)  # C(16, 8) = 12870 relabellings
    exact, n, is_exact = stats.permutation_test(a, b, n_perm=20000)
    assert is_exact and n == 12870
    mc, n, is_exact = stats.permutation_test(a, b, n_perm=4000, seed=2)
    assert not is_exact and n == 4000
    assert mc == pytest.approx(exact, abs=0.025)


def _t_quantile(q, df):
    """The q-quantile of Student's t with df degrees of freedom, by bisection on the CDF, the
    density integrated with Simpson's rule (independent of scipy)."""
    coef = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)

    def cdf(x):  # x >= 0
        n = 20000
        h = x / n
        f = [coef * (1 + (i * h) ** 2 / df) ** (-(df + 1) / 2) for i in range(n + 1)]
        return 0.5 + h / 3 * (f[0] + f[-1] + 4 * sum(f[1:-1:2]) + 2 * sum(f[2:-1:2]))

    lo, hi = 0.0, 50.0
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if cdf(mid) < q else (lo, mid)
    return (lo + hi) / 2


def test_t_quantile_helper_matches_the_table():
    assert _t_quantile(0.975, 4) == pytest.approx(2.776445, abs=1e-6)
    assert _t_quantile(0.95, 10) == pytest.approx(1.812461, abs=1e-6)


def test_compare_fields():
    c = stats.compare([0.1, 0.2, 0.3], [0.5, 0.6, 0.7, 0.8])
    assert c.n_a == 3 and c.n_b == 4
    assert c.difference == pytest.approx(0.65 - 0.2)
    assert c.ci_low < c.difference < c.ci_high
    # Welch interval by hand: se^2 = 0.01/3 + (0.05/3)/4 = 0.0075, df = 4.95915...; the t
    # quantile from the t density integrated numerically (no scipy, which stats itself uses).
    se2 = 0.01 / 3 + (0.05 / 3) / 4
    df = se2 ** 2 / ((0.01 / 3) ** 2 / 2 + ((0.05 / 3) / 4) ** 2 / 3)
    half = _t_quantile(0.975, df) * math.sqrt(se2)
    assert c.ci_low == pytest.approx(0.45 - half, abs=1e-9)
    assert c.ci_high == pytest.approx(0.45 + half, abs=1e-9)
    # equal sizes and variances: df = 4 exactly, t(0.975, 4) = 2.776445 (table)
    c4 = stats.compare([0.1, 0.2, 0.3], [0.5, 0.6, 0.7])
    assert c4.welch_df == pytest.approx(4.0)
    half4 = 2.776445 * math.sqrt(2 * 0.01 / 3)
    assert c4.ci_low == pytest.approx(0.4 - half4, abs=1e-6)
    assert c4.ci_high == pytest.approx(0.4 + half4, abs=1e-6)
    assert c.exact and c.permutations == 35
    # The most extreme split out of 35 (and its mirror cannot occur with unequal n): p = 1/35.
    assert c.permutation_p == pytest.approx(1 / 35)


def test_summarize_groups_in_order():
    df = pd.DataFrame({"g": ["b", "b", "a", "a", "a"], "s": [0, 1, 0, 0, 1],
                       "v": [1.0, 3.0, 2.0, 4.0, 6.0]})
    s = stats.summarize(df, "v", ["g"])
    assert list(s["g"]) == ["b", "a"]
    assert list(s["n"]) == [2, 3] and list(s["mean"]) == [2.0, 4.0]
    s2 = stats.summarize(df, "v", ["g", "s"])
    assert list(zip(s2["g"], s2["s"], s2["mean"])) == [("b", 0, 1.0), ("b", 1, 3.0),
                                                      ("a", 0, 3.0), ("a", 1, 6.0)]
