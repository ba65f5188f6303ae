#!/usr/bin/env python3
"""Tally cargo-mutants outcomes per source file: mutants tested, caught, missed, unviable,
timeout, and the mutation score (caught + timeout) / (caught + missed + timeout) with its exact
95 % (Clopper-Pearson) interval over the viable mutants tested.

Usage: cargo_mutants_tally.py OUT_DIR... (each a cargo-mutants --output dir, holding
mutants.out/outcomes.json); prints a Markdown table, then the missed mutants."""
import json
import math
import sys
from collections import defaultdict


def binom_cdf(k, n, p):
    return sum(math.comb(n, i) * p**i * (1 - p) ** (n - i) for i in range(k + 1))


def clopper_pearson(k, n, alpha=0.05):
    """Exact two-sided interval for k successes in n trials (bisection on the binomial tails)."""
    if n == 0:
        return (0.0, 1.0)

    def solve(f):
        lo, hi = 0.0, 1.0
        for _ in range(100):
            mid = (lo + hi) / 2
            if f(mid):
                hi = mid
            else:
                lo = mid
        return (lo + hi) / 2

    lower = 0.0 if k == 0 else solve(lambda p: 1 - binom_cdf(k - 1, n, p) >= alpha / 2)
    upper = 1.0 if k == n else solve(lambda p: binom_cdf(k, n, p) <= alpha / 2)
    return (lower, upper)


KIND = {"CaughtMutant": "caught", "MissedMutant": "missed", "Unviable": "unviable", "Timeout": "timeout"}


def main(dirs):
    rows = defaultdict(lambda: defaultdict(int))
    missed = []
    for d in dirs:
        o = json.load(open(f"{d}/mutants.out/outcomes.json"))
        for x in o["outcomes"]:
            s = x["scenario"]
            if not isinstance(s, dict):
                continue  # the unmutated baseline
            m = s["Mutant"]
            k = KIND.get(x["summary"], x["summary"])
            rows[m["file"]][k] += 1
            if k == "missed":
                missed.append(m["name"])
    print("| file | tested | caught | missed | unviable | timeout | score (caught + timeout) / viable, 95 % CP |")
    print("|---|---|---|---|---|---|---|")
    tot = defaultdict(int)
    for f in sorted(rows) + ["all"]:
        r = tot if f == "all" else rows[f]
        if f != "all":
            for k, v in r.items():
                tot[k] += v
        n = r["caught"] + r["missed"] + r["timeout"]
        k = r["caught"] + r["timeout"]
        lo, hi = clopper_pearson(k, n)
        score = f"{k}/{n} = {100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] %" if n else "-"
        tested = n + r["unviable"]
        name = "**all**" if f == "all" else f"`{f}`"
        print(f"| {name} | {tested} | {r['caught']} | {r['missed']} | {r['unviable']} | {r['timeout']} | {score} |")
    print()
    for m in missed:
        print(f"- missed: `{m}`")


if __name__ == "__main__":
    main(sys.argv[1:])
