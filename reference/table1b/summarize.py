#!/usr/bin/env python3
"""Table 1(b) across codes: Z0 and p0* of each run directory given (the state at strain 0 of its
series.csv, i.e. the prepared specimen), per code (run.json `code`), with mean, sd and the
95 % t interval over seeds, and the Welch difference of the first two codes.

    summarize.py RUN_DIR...                      the runs themselves (all of one N)
    summarize.py --csv table1b.csv --nu 0.59 [--n 2000]
                                                 the per-seed rows stored in table1b.csv; --n
                                                 is needed when the file holds several N at nu
    summarize.py --rows RUN_DIR...               print the runs as table1b.csv rows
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
    n_want = int(args[args.index("--n") + 1]) if "--n" in args else None
    rows = [r for r in csv.DictReader(open(path)) if abs(float(r["nu"]) - nu) < 1e-9]
    ns = sorted({int(r["N"]) for r in rows})
    if n_want is None and len(ns) > 1:
        sys.exit(f"{path} holds N = {', '.join(map(str, ns))} at nu = {nu}: give --n (one of them)")
    for r in rows:
        if n_want is None or int(r["N"]) == n_want:
            by[r["code"]].append((int(r["seed"]), float(r["Z0"]), float(r["p0"])))
    if not by:
        sys.exit(f"{path} has no row with nu = {nu}" + (f" and N = {n_want}" if n_want else "") + f" (N there: {ns})")
    print(f"N = {n_want or ns[0]}, nu = {nu} ({path})")
else:
    rows_only = bool(args) and args[0] == "--rows"
    if rows_only:
        args = args[1:]
        print("N,nu,nu0,mu0,code,seed,Z0,p0")
    ns = set()
    for d in args:
        meta = json.load(open(f"{d}/run.json"))
        row = next(csv.DictReader(open(f"{d}/series.csv")))
        if float(row["strain"]) != 0.0:
            sys.exit(f"{d}/series.csv: first row at strain {row['strain']}, not the prepared state (strain 0)")
        ns.add(meta["particles"])
        if rows_only:
            pr = meta["scene"]["preparation"]
            print(f"{meta['particles']},{pr['nu']},{pr['nu0']},{pr['mu0']},{meta['code']},{meta['seed']},"
                  f"{float(row['Z']):.3f},{float(row['p']):.3e}")
        by[meta["code"]].append((meta["seed"], float(row["Z"]), float(row["p"])))
    if rows_only:
        sys.exit(0)
    if len(ns) > 1:
        sys.exit(f"the run directories mix N = {sorted(ns)}: give runs of one N")
    print(f"N = {ns.pop()}")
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
