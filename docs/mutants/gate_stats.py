"""Statistics shared by the gate's study scripts (fa_predict.py, prep_margins.py, tally.py,
prep_tally.py): the exact binomial interval of a detection or false-alarm count, and the
simulated null comparisons of two seed ensembles behind the gate's margins."""

import math
from math import comb

import numpy as np

ALPHA = 0.05
N = 400_000


def binom_cdf(k, n, p):
    return sum(comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))


def clopper_pearson(k, n, alpha=0.05):
    """Exact two-sided interval for a binomial proportion k/n, by bisection on the CDF."""

    def solve(f):
        lo, hi = 0.0, 1.0
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if f(mid) else (lo, mid)
        return 0.5 * (lo + hi)

    lower = 0.0 if k == 0 else solve(lambda p: 1 - binom_cdf(k - 1, n, p) < alpha / 2)
    upper = 1.0 if k == n else solve(lambda p: binom_cdf(k, n, p) > alpha / 2)
    return lower, upper


def t_quantile_table():
    x = np.linspace(0, 60, 600001)
    dfs = np.arange(1, 100.01, 0.25)
    out = []
    for df in dfs:
        c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
        pdf = c * (1 + x * x / df) ** (-(df + 1) / 2)
        cdf = 0.5 + np.concatenate([[0], np.cumsum((pdf[1:] + pdf[:-1]) / 2 * np.diff(x))])
        out.append(float(np.interp(1 - ALPHA, cdf, x)))
    return dfs, np.array(out)


DFS, TQ = t_quantile_table()


def tq(df):
    return np.interp(np.minimum(df, DFS[-1]), DFS, TQ)


def draws(m, paired, seed):
    """(|diff| + t se) / sd of N simulated null comparisons of two m-seed ensembles."""
    rng = np.random.default_rng(seed)
    if paired:
        d = rng.standard_normal((N, m)) * math.sqrt(2)
        diff, se, df = d.mean(1), d.std(1, ddof=1) / math.sqrt(m), np.full(N, m - 1.0)
    else:
        a, b = rng.standard_normal((N, m)), rng.standard_normal((N, m))
        va, vb = a.var(1, ddof=1) / m, b.var(1, ddof=1) / m
        diff, se = a.mean(1) - b.mean(1), np.sqrt(va + vb)
        df = (va + vb) ** 2 / (va * va / (m - 1) + vb * vb / (m - 1))
    return np.sort(np.abs(diff) + tq(df) * se)


def alarm(stat, r):
    """Share of draws whose 90 % interval is not inside (-r, r): not "agree"."""
    return 1 - np.searchsorted(stat, r, side="left") / len(stat)


def chi2_lower(df, z=1.6448536):
    """0.05 quantile of chi-square (Wilson-Hilferty)."""
    h = 2 / (9 * df)
    return df * (1 - h - z * math.sqrt(h)) ** 3
