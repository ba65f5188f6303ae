#!/usr/bin/env python3
"""Tally of the prepared-state layer's study (tests/gate_prepared_rates.rs lines, docs/MUTANTS.md
"Prepared-state layer"): detections per mutant and false alarms per kind, with exact two-sided 95 %
Clopper-Pearson intervals, the failing checks, and for every statistical check the largest null
x = (|difference| + half-width of its 90 % interval) / margin over the pairs (an alarm at x >= 1).

Usage: docs/mutants/prep_tally.py FILE.jsonl... (prints markdown)."""
import json
import sys
from collections import Counter, defaultdict


from gate_stats import clopper_pearson  # noqa: E402


def cp(k, n):
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} [{100 * lo:.3g}, {100 * hi:.3g}] %"


lines = [json.loads(l) for f in sys.argv[1:] for l in open(f) if l.strip()]
scenes = ["gate_dense", "gate_gas"]
mutants = sorted({k[: -len("_caught")] for l in lines for k in l if k.endswith("_caught")})
print("| mutant | tries | caught (95 % interval) | failing checks (tries) | difference / baseline mean, % (median, range) |")
print("|---|---|---|---|---|")
for m in mutants:
    ls = [l for l in lines if f"{m}_caught" in l]
    k = sum(l[f"{m}_caught"] for l in ls)
    fails, diffs = Counter(), defaultdict(list)
    for l in ls:
        for s in scenes:
            r = l.get(f"{m}_{s}")
            if not r:
                continue
            for f in r["exact_failures"]:
                fails[f"{s} exact: " + f.split(": ", 1)[1].split(" ")[0]] += 1
            for q in r["quantities"]:
                if q["verdict"] != "agree":
                    fails[f"{s} {q['quantity']} {q['verdict']}"] += 1
                if q["base_mean"]:
                    diffs[f"{s} {q['quantity']}"].append(100 * q["diff"] / q["base_mean"])
    dtxt = "; ".join(
        f"{n} {sorted(v)[len(v) // 2]:+.2f} ({min(v):+.2f}, {max(v):+.2f})" for n, v in sorted(diffs.items())
        if any(abs(x) > 0 for x in v))
    ftxt = ", ".join(f"{n} {c}" for n, c in sorted(fails.items())) or "-"
    print(f"| {m} | {len(ls)} | {cp(k, len(ls))} | {ftxt} | {dtxt or '0 (no scene changed)'} |")
print()
tot_k = tot_n = 0
print("| false alarms | pairs | alarms (95 % interval) | failing checks | largest null x per check (x >= 1 alarms) |")
print("|---|---|---|---|---|")
for kind, label in (("welch", "independent seeds (Welch)"), ("threads", "same seeds, two threads (seed-paired)")):
    ls = [l for l in lines if f"{kind}_pass" in l]
    k = sum(not l[f"{kind}_pass"] for l in ls)
    tot_k, tot_n = tot_k + k, tot_n + len(ls)
    fails, xs = Counter(), defaultdict(float)
    for l in ls:
        for s in scenes:
            r = l.get(f"{kind}_{s}")
            if not r:
                continue
            for f in r["exact_failures"]:
                fails[f"{s} exact"] += 1
            for q in r["quantities"]:
                if q["verdict"] != "agree":
                    fails[f"{s} {q['quantity']} {q['verdict']}"] += 1
                x = (abs(q["diff"]) + (q["ci_hi"] - q["diff"])) / q["margin"]
                xs[f"{s} {q['quantity']}"] = max(xs[f"{s} {q['quantity']}"], x)
    ftxt = ", ".join(f"{n} {c}" for n, c in sorted(fails.items())) or "-"
    xtxt = ", ".join(f"{n} {x:.2f}" for n, x in sorted(xs.items()))
    print(f"| {label} | {len(ls)} | {cp(k, len(ls))} | {ftxt} | {xtxt} |")
print(f"| pooled (approximate: the two kinds of one k share side a) | {tot_n} | {cp(tot_k, tot_n)} | | |")
