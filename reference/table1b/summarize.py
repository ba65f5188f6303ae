#!/usr/bin/env python3
"""Table 1(b) across codes: Z0 and p0* of each run directory given (the state at strain 0 of its
series.csv, i.e. the prepared specimen), per code (run.json `code`), with mean, sd and the
95 % t interval over seeds, and the Welch difference of the first two codes.

    summarize.py RUN_DIR...                      the runs themselves
    summarize.py --csv table1b.csv --nu 0.59     the per-seed rows stored in table1b.csv
    ... --paper Z0 P0                            also each code's mean minus the paper's value,
                                                 with its 95 % t interval over seeds
"""
import csv, json, math, statistics as st, sys
from collections import defaultdict

T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262}
args = sys.argv[1:]
paper = None
if "--paper" in args:
    i = args.index("--paper")
    paper = (float(args[i + 1]), float(args[i + 2]))
    del args[i : i + 3]
by = defaultdict(list)
if args and args[0] == "--csv":
    path, nu = args[1], float(args[args.index("--nu") + 1])
    for r in csv.DictReader(open(path)):
        if abs(float(r["nu"]) - nu) < 1e-9:
            by[r["code"]].append((int(r["seed"]), float(r["Z0"]), float(r["p0"])))
else:
    for d in args:
        meta = json.load(open(f"{d}/run.json"))
        row = next(csv.DictReader(open(f"{d}/series.csv")))
        by[meta["code"]].append((meta["seed"], float(row["Z"]), float(row["p"])))
for code, rows in by.items():
    rows.sort()
    for s, z, p in rows:
        print(f"{code:<10} seed {s}: Z0 {z:.3f}  p0* {p:.3e}")
    n = len(rows)
    for name, k, fmt in (("Z0", 1, ".3f"), ("p0*", 2, ".3e")):
        v = [r[k] for r in rows]
        m, sd = st.mean(v), st.stdev(v)
        h = T975[n - 1] * sd / math.sqrt(n)
        print(f"{code:<10} {name}: mean {m:{fmt}}  sd {sd:{fmt}}  95% CI [{m - h:{fmt}}, {m + h:{fmt}}]  ({n} seeds)")
        if paper:
            d = m - paper[k - 1]
            print(f"{code:<10} {name} - paper {paper[k - 1]:{fmt}} = {d:+{fmt}}  95% CI [{d - h:+{fmt}}, {d + h:+{fmt}}]")
codes = list(by)
if len(codes) >= 2:
    a, b = by[codes[0]], by[codes[1]]
    for name, k in (("Z0", 1), ("p0*", 2)):
        x, y = [r[k] for r in a], [r[k] for r in b]
        va, vb = st.variance(x) / len(x), st.variance(y) / len(y)
        se = math.sqrt(va + vb)
        df = (va + vb) ** 2 / (va**2 / (len(x) - 1) + vb**2 / (len(y) - 1))
        print(f"{name}: {codes[0]} - {codes[1]} = {st.mean(x) - st.mean(y):.4g} (Welch se {se:.3g}, df {df:.1f})")
