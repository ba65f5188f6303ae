#!/usr/bin/env python3
"""The code mutants' gate table (docs/MUTANTS.md) from OUT/NAME.gate.json and OUT/NAME.gate-exit
as docs/mutants/run.sh or all.sh leave them (common.sh's gate_row; gate_format prints the same
columns uncondensed). Usage: docs/mutants/gate_table.py OUT NAME...

Columns: the statistical layer's failed checks, split into the steady means and onset ("vs
baseline") and the paired transient, per scene as "quantities verdict (on how many of the code
paths)"; the scenes whose golden trajectory deviates; the paths whose series differ from the
widest SIMD level's; the paths where a run failed; the gate's exit status (1 = caught).
"""
import collections
import json
import sys

SIMD = ["scalar", "avx2", "avx512"]


def layer(gate, prefix, paths):
    count = collections.Counter()
    for s in gate["scenes"]:
        for f in s["failures"]:
            if f.startswith(prefix + ": "):
                body = f[len(prefix) + 2:].split(" (")[0]
                q, _, verdict = body.rpartition(" ")
                count[(s["scene"], verdict, q)] += 1
    if not count:
        return "not caught"
    parts = []
    for scene in sorted({k[0] for k in count}):
        groups = collections.defaultdict(list)
        for (sc, verdict, q), n in sorted(count.items()):
            if sc == scene:
                groups[(verdict, n)].append(q)
        parts.append(scene + ": " + "; ".join(
            f"{', '.join(qs)} {verdict} ({n} of {paths})"
            for (verdict, n), qs in sorted(groups.items(), key=lambda x: (-x[0][1], x[0][0]))))
    return "; ".join(parts)


def path_list(scenes):
    by = collections.defaultdict(list)
    for s in scenes:
        by[s["scene"]].append(f"{SIMD[s['path']['simd']]}/{s['path']['threads']}t")
    return "; ".join(f"{k} {', '.join(v)}" for k, v in by.items()) or "-"


def main():
    out = sys.argv[1]
    print("| mutant | statistical: steady means, onset | statistical: paired transient "
          "| trajectory | SIMD bits | runs failed | whole gate (exit) |")
    print("|---|---|---|---|---|---|---|")
    for m in sys.argv[2:]:
        try:
            gate = json.load(open(f"{out}/{m}.gate.json"))
            code = open(f"{out}/{m}.gate-exit").read().strip()
        except (OSError, ValueError):
            print(f"| {m} | not run | | | | | |")
            continue
        sc = gate["scenes"]
        paths = len({json.dumps(s["path"], sort_keys=True) for s in sc})
        traj = sorted({s["scene"] for s in sc
                       if any(f.startswith("trajectory:") for f in s["failures"])})
        simd = [s for s in sc if any("differ from the widest SIMD" in f for f in s["failures"])]
        runs = [s for s in sc if s["run_failures"]]
        print(f"| {m} | {layer(gate, 'vs baseline', paths)} | "
              f"{layer(gate, 'paired transient', paths)} | "
              f"{'caught (' + ', '.join(traj) + ')' if traj else 'not caught'} | "
              f"{path_list(simd)} | {path_list(runs)} | "
              f"{'caught' if code == '1' else 'NOT caught'} ({code}) |")


main()
