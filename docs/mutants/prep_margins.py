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

With --estimate, instead: the design margins of the dense Z0 and p0* at m = 8, 16, 32, 64 seeds
(the baselines' point sd taken as known, its upper bound as if estimated from m seeds) and the
share of 20000 simulated seed-paired comparisons, paired differences of sd sqrt 2 x sd, that do
not "agree" under a shift of +2.7 % (Z0) and +28 % (p0*), the median shifts of `prep-nu0=0.45`
in the fifth measurement (an estimate of the catch rate, not a measurement).

Usage: docs/mutants/prep_margins.py [REPO_ROOT] [--estimate] (prints a markdown table)."""
import glob
import json
import math
import os
import re
import sys

import numpy as np

ARGS = [a for a in sys.argv[1:] if a != "--estimate"]
ESTIMATE = "--estimate" in sys.argv[1:]
ROOT = ARGS[0] if ARGS else os.path.join(os.path.dirname(__file__), "../..")
NOTE = re.compile(r"prepared in .*: Z0 = (\S+), p0\* = (\S+), stage times t\* = \[(.*)\]")


import gate_stats  # noqa: E402
from gate_stats import alarm, chi2_lower, draws, tq  # noqa: E402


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
if ESTIMATE:
    gate_stats.N = 100_000  # fewer null draws for the estimate
    runs = prepared("gate_dense")
    grid = np.arange(0.3, 6, 0.01)
    print("| seeds m | r(0.1 %) | sd upper bound / sd | Z0: margin, caught | p0*: margin, caught |")
    print("|---|---|---|---|---|")
    for m in (8, 16, 32, 64):
        welch, paired = draws(m, False, 1), draws(m, True, 2)
        r = next(x for x in grid if alarm(welch, x) <= 1e-3 and alarm(paired, x) <= 1e-3)
        up = math.sqrt((m - 1) / chi2_lower(m - 1))
        rng = np.random.default_rng(3)
        cells = []
        for q, delta in (("z0", 2.7), ("p0", 28.0)):
            v = np.array([x[q] for x in runs])
            sd = 100 * float(v.std(ddof=1)) / abs(float(v.mean()))
            margin = r * up * sd
            d = rng.standard_normal((20000, m)) * math.sqrt(2) * sd + delta
            hi = np.abs(d.mean(1)) + tq(np.full(20000, m - 1.0)) * d.std(1, ddof=1) / math.sqrt(m)
            cells.append(f"{margin:.2f} %, {100 * np.mean(hi >= margin):.0f} %")
        print(f"| {m} | {r:.2f} | {up:.2f} | {cells[0]} | {cells[1]} |")
    sys.exit(0)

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
