#!/usr/bin/env python3
"""Paired effects of the pilot of tests/gate_power_pilot.rs (PILOT_OUT): for every gate scene,
series quantity and strain window, the per-seed paired differences mutant - base and null - base
(the same prepared specimen; null = positions moved by 1e-13 d), in units of the null's per-seed
paired scatter, and the unpaired between-seed spread of base.
Prints, per scene, quantity and window: the between-seed spread of base (unpaired), the largest
|null - base| and |null2t - base| (null2t: base's specimen sheared on two threads), and per
mutant the mean paired effect mutant - base, its per-seed sd and the smallest |mutant - base|,
all in % of the base mean.
Usage: docs/mutants/pilot.py PILOT_OUT"""
import csv
import glob
import os
import sys

import numpy as np

out = sys.argv[1]
COLS = ["p", "mu_eff", "T", "ekin", "eel", "sxz", "sliding", "Z", "max_overlap"]
WINDOWS = [(0.02, 0.1), (0.05, 0.2), (0.02, 0.2), (0.1, 0.3), (0.2, 0.5), (0.5, 1.0), (1.0, 2.0)]
STEADY = {"gate_dense": (0.5, 2.0), "gate_gas": (1.0, 3.0)}


def load(path):
    with open(path) as f:
        r = csv.DictReader(f)
        rows = list(r)
    a = {c: np.array([float(x[c]) for x in rows]) for c in rows[0]}
    a["mu_eff"] = a["sxz"] / a["p"]
    return a


def feature(a, col, lo, hi):
    s = a["strain"]
    m = (s >= lo - 1e-12) & (s <= hi + 1e-12) & (s > 0)
    v = a[col][m]
    v = v[np.isfinite(v)]
    return v.mean() if len(v) else np.nan


for scene in sorted(os.listdir(out)):
    seeds = sorted(glob.glob(f"{out}/{scene}/seed-*"))
    runs = [{os.path.basename(p)[:-4]: load(p) for p in glob.glob(f"{s}/*.csv")} for s in seeds]
    mutants = sorted(set().union(*[r.keys() for r in runs]) - {"base", "null", "null2t"})
    print(f"\n## {scene}: {len(seeds)} seeds (% of the base mean)\n")
    print("| quantity | strain | base sd | max null | max null2t | " + " | ".join(f"{m}: effect, sd, min" for m in mutants) + " |")
    print("|---|---|---|---|---|" + "---|" * len(mutants))
    for col in COLS:
        for lo, hi in WINDOWS + [STEADY[scene]]:
            b = np.array([feature(r["base"], col, lo, hi) for r in runs])
            mb = abs(b.mean())
            pc = lambda v: v / mb * 100
            n1 = np.array([feature(r["null"], col, lo, hi) for r in runs]) - b
            n2 = np.array([feature(r["null2t"], col, lo, hi) for r in runs]) - b
            line = f"| {col} | [{lo}, {hi}] | {pc(b.std(ddof=1)):.2f} | {pc(np.abs(n1).max()):.1e} | {pc(np.abs(n2).max()):.1e} |"
            for m in mutants:
                have = [r for r in runs if m in r]
                d = np.array([feature(r[m], col, lo, hi) - feature(r["base"], col, lo, hi) for r in have])
                line += f" {pc(d.mean()):+.3f}, {pc(d.std(ddof=1)):.3f}, {pc(np.abs(d).min()):.3f} |"
            print(line)
