#!/usr/bin/env python3
"""Merge the JSON lines of tests/gate_power_rates.rs (GATE_POWER_OUT) from one or more runs over
disjoint try ranges into the catch-rate and false-alarm table of docs/MUTANTS.md.
Usage: docs/mutants/tally.py FILE.jsonl..."""
import json
import sys
from collections import Counter, defaultdict

tries = defaultdict(int)
stat = defaultdict(int)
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
            tries[name] += 1
            stat[name] += bool(m["statistical"])
            traj[name] += bool(m["trajectory"])
            failed[name] += bool(m["run_failed"])
            whole[name] += bool(m["statistical"] or m["trajectory"] or m["run_failed"])
            checks[name].update(m["statistical"])

print("| mutant | statistical layer | trajectory layer | whole gate | failing checks (tries) |")
print("|---|---|---|---|---|")
for name in order:
    n = tries[name]
    pct = lambda k: f"{k}/{n} ({100 * k / n:.0f} %)"
    extra = f", {failed[name]} with a failed run" if failed[name] else ""
    print(
        f"| {name} | {pct(stat[name])} | {pct(traj[name])} | {pct(whole[name])}{extra} | "
        + ", ".join(f"{c} {k}" for c, k in sorted(checks[name].items()))
        + " |"
    )
print()
print(
    f"false alarms of the unmutated engine: {fa_fail}/{fa_pairs} independent pairs"
    + (f" ({', '.join(f'{c} {k}' for c, k in sorted(fa_checks.items()))})" if fa_checks else "")
)
