#!/usr/bin/env python3
"""Merge the JSON lines of tests/gate_power_rates.rs (GATE_POWER_OUT) from one or more runs over
disjoint try ranges into the catch-rate and false-alarm table of docs/MUTANTS.md, with exact
(Clopper-Pearson) 95 % intervals on each rate. The statistical layer catches a mutant when its
steady means or onset ("statistical") or its paired transient ("paired", absent in files of the
first study) fail.
Usage: docs/mutants/tally.py FILE.jsonl..."""
import json
import sys
from collections import Counter, defaultdict
from math import comb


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


def rate(k, n):
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}] %"


tries = defaultdict(int)
stat = defaultdict(int)
steady = defaultdict(int)
paired = defaultdict(int)
traj = defaultdict(int)
whole = defaultdict(int)
failed = defaultdict(int)
checks = defaultdict(Counter)
fa_pairs = 0
fa_fail = 0
fa_checks = Counter()
order = []
for path in sys.argv[1:]:
    for line in open(path):
        row = json.loads(line)
        if "false_alarm" in row:
            fa_pairs += 1
            fa_fail += bool(row["false_alarm"])
            fa_checks.update(row["false_alarm"])
        for name, m in row.get("mutants", {}).items():
            if name not in order:
                order.append(name)
            p = m.get("paired", [])
            tries[name] += 1
            steady[name] += bool(m["statistical"])
            paired[name] += bool(p)
            stat[name] += bool(m["statistical"] or p)
            traj[name] += bool(m["trajectory"])
            failed[name] += bool(m["run_failed"])
            whole[name] += bool(m["statistical"] or p or m["trajectory"] or m["run_failed"])
            checks[name].update(m["statistical"])
            checks[name].update(p)

KNOWN = ["kt-scale=1.2", "en=0.6", "mu=0.25", "no-tangent-projection", "no-le-velocity-shift",
         "wrong-meff", "dashpot-wrong-mass", "cap-spring-only", "torque-j-sign", "kt-default-1-3",
         "le-offset-late", "sxz-sign"]
order.sort(key=lambda m: (KNOWN.index(m) if m in KNOWN else len(KNOWN), m))
print("Counts with exact 95 % (Clopper-Pearson) intervals.\n")
print("| mutant | statistical layer | steady means, onset | paired transient | trajectory layer | whole gate | failing checks (tries) |")
print("|---|---|---|---|---|---|---|")
for name in order:
    n = tries[name]
    extra = f", {failed[name]} with a failed run" if failed[name] else ""
    print(
        f"| {name} | {rate(stat[name], n)} | {rate(steady[name], n)} | {rate(paired[name], n)} | "
        f"{rate(traj[name], n)} | {rate(whole[name], n)}{extra} | "
        + ", ".join(f"{c} {k}" for c, k in sorted(checks[name].items()))
        + " |"
    )
print()
print(
    f"false alarms of the unmutated engine: {rate(fa_fail, fa_pairs)} of independent pairs"
    + (f" ({', '.join(f'{c} {k}' for c, k in sorted(fa_checks.items()))})" if fa_checks else "")
)
