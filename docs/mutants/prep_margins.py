#!/usr/bin/env python3
"""Margins of the gate's prepared-state layer ([scene.prepared] in decks/gate/gate.toml), from the
per-seed scatter of the committed baselines' preparations, by the rule of the steady margins
(docs/mutants/fa_predict.py, docs/MUTANTS.md "Steady margins from the measured scatter"):
margin = r(0.1 %) x the one-sided 95 % upper confidence bound of the per-seed sd, rounded up to two
significant digits, where r(0.1 %) is the smallest margin / sd (0.01 grid) at which both the Welch
and the seed-paired TOST (alpha 0.05, "inconclusive" an alarm) of two m-seed ensembles of one
engine alarm in <= 0.1 % of simulated null comparisons (normal seed values).

The per-seed prepared state of each baseline run is read from its run.json note "prepared in ...:
Z0 = ..., p0* = ..., stage times t* = [...]" (every stored run has one; Z0 to 4 decimals, which is
exact: Z0 = 2 contacts / N with N = 500; p0* to 5 significant digits; the stage times in full).
relax_time is stage (iii)'s duration (a multiple of 50 steps: the relaxation checks its kinetic
energy every 50 steps).

Also printed: the structural facts the layer checks exactly (every baseline relaxation ended by
its ke_threshold before max_relax_time; stages (i) and (ii) last the same in every seed).

Usage: docs/mutants/prep_margins.py [REPO_ROOT] (prints a markdown table)."""
import glob
import json
import math
import os
import re
import sys

import numpy as np

ROOT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../..")
ALPHA = 0.05
N = 400_000
NOTE = re.compile(r"prepared in .*: Z0 = (\S+), p0\* = (\S+), stage times t\* = \[(.*)\]")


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
    return 1 - np.searchsorted(stat, r, side="left") / len(stat)


def chi2_lower(df, z=1.6448536):
    h = 2 / (9 * df)
    return df * (1 - h - z * math.sqrt(h)) ** 3


def sig2(x):
    e = math.floor(math.log10(x)) - 1
    return math.ceil(x / 10**e - 1e-9) * 10**e


def prepared(scene):
    out = []
    for d in sorted(glob.glob(os.path.join(ROOT, f"reference/baselines/{scene}/granshear/seed-*"))):
        meta = json.load(open(os.path.join(d, "run.json")))
        m = next(NOTE.match(n) for n in meta["notes"] if NOTE.match(n))
        t = [float(x) for x in m.group(3).split(",")]
        prep = meta["scene"]["preparation"]
        out.append({"z0": float(m.group(1)), "p0": float(m.group(2)), "relax_time": t[2],
                    "t": t, "max_relax_time": prep["max_relax_time"]})
    return out


# scene, seeds, quantities judged
# (the dense relaxation time is printed for the record; it is not judged: docs/MUTANTS.md)
SCENES = [("gate_dense", 8, ["z0", "p0", "relax_time"]), ("gate_gas", 16, ["relax_time"])]
print("| scene | quantity | seeds (df) | mean | sd per seed | sd upper 95 % | r(0.1 %) | design margin (rel) | predicted alarm at it: Welch, paired (point sd; upper sd) |")
print("|---|---|---|---|---|---|---|---|---|")
for scene, m, qs in SCENES:
    runs = prepared(scene)
    assert len(runs) == m, (scene, len(runs))
    welch, paired = draws(m, False, 1), draws(m, True, 2)
    grid = np.arange(0.5, 6, 0.01)
    r01 = next(r for r in grid if alarm(welch, r) <= 1e-3 and alarm(paired, r) <= 1e-3)
    for q in qs:
        v = np.array([r[q] for r in runs])
        mean, sd, df = float(v.mean()), float(v.std(ddof=1)), m - 1
        up = sd * math.sqrt(df / chi2_lower(df))
        rel = sig2(r01 * up / abs(mean))
        mg = rel * abs(mean)

        def pct(p):
            return f"{100 * p:.2g} %" if p > 0 else "< 0.0003 %"

        pr = [pct(alarm(st, mg / s)) for s in (sd, up) for st in (welch, paired)]
        print(f"| {scene} | {q} | {m} ({df}) | {mean:.5g} | {sd:.3g} ({100 * sd / abs(mean):.2f} %) | "
              f"{up:.3g} ({100 * up / abs(mean):.2f} %) | {r01:.2f} | {rel:g} ({mg:.3g}) | "
              f"{pr[0]}, {pr[1]}; {pr[2]}, {pr[3]} |")
print()
for scene, m, _ in SCENES:
    runs = prepared(scene)
    ended = sum(r["relax_time"] < r["max_relax_time"] for r in runs)
    t01 = {tuple(r["t"][:2]) for r in runs}
    print(f"{scene}: relaxation ended by ke_threshold (relax_time < max_relax_time) in {ended} of "
          f"{len(runs)} seeds (relax_time {min(r['relax_time'] for r in runs):.2f}-"
          f"{max(r['relax_time'] for r in runs):.2f}, max_relax_time {runs[0]['max_relax_time']}); "
          f"stage (i), (ii) times: {len(t01)} distinct value(s) {sorted(t01)}")
