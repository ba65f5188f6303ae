#!/usr/bin/env python3
"""Predicted null (false-alarm) rates of the gate's steady checks, from the measured between-seed
spread of the committed baselines, and the margins at which each check's rate is <= 0.1 %.

For each gate scene and steady check (the comparator's Z, p, T, mu_eff and the gate's sliding
and ekin): the per-seed steady means over [steady_from, end] of the baseline runs
(reference/baselines/<scene>/granshear; for the dense scene also the stored LAMMPS ensemble of the
same specimens, pooled: the within-code spread, df 7 + 7), their sd, and its one-sided 95 % upper
confidence bound (chi-square, Wilson-Hilferty). The gate's TOST (alpha 0.05, "inconclusive" is an
alarm) of two ensembles of m seeds of one engine is simulated on normal seed means (N draws):
Welch on independent seeds (the power study's false-alarm pairs) and seed-paired, difference sd
sqrt 2 (the gate against its baseline after a change that alters the bits but not the physics).
r(0.1 %) is the smallest margin / sd (on a 0.01 grid) at which both rates are <= 0.1 %; the design
margin is r(0.1 %) times the upper sd, rounded up to two significant digits.

Usage: docs/mutants/fa_predict.py [REPO_ROOT] (prints markdown tables)."""
import csv
import glob
import math
import os
import sys

import numpy as np

ROOT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "../..")
from gate_stats import alarm, chi2_lower, draws  # noqa: E402


def seed_means(scene, code, lo, q):
    out = []
    for d in sorted(glob.glob(os.path.join(ROOT, f"reference/baselines/{scene}/{code}/seed-*"))):
        rows = list(csv.DictReader(open(os.path.join(d, "series.csv"))))
        sel = [r for r in rows if float(r["strain"]) >= lo - 1e-12]
        if q == "mu_eff":
            v = [float(r["sxz"]) / float(r["p"]) for r in sel if float(r["p"]) != 0]
        else:
            v = [float(r[q]) for r in sel if r.get(q) not in (None, "", "nan", "NaN")]
            v = [x for x in v if math.isfinite(x)]
        if v:
            out.append(sum(v) / len(v))
    return out


def sig2(x):
    e = math.floor(math.log10(x)) - 1
    return math.ceil(x / 10**e - 1e-9) * 10**e


# scene, m seeds, steady_from, checks: (quantity, current rel, current abs)
SCENES = [
    ("gate_dense", 8, 0.5, [("Z", 0.02, 0.02), ("p", 0.10, 1e-9), ("T", 0.15, 1e-12),
                            ("mu_eff", 0.08, 0.01), ("sliding", 0.0, 0.011), ("ekin", 0.10, 0.0)]),
    ("gate_gas", 16, 1.0, [("p", 0.10, 1e-9), ("T", 0.15, 1e-12), ("mu_eff", 0.08, 0.01),
                           ("sliding", 0.0, 0.011), ("ekin", 0.10, 0.0)]),
]
# alarms of each check in the 80 recorded false-alarm pairs (docs/mutants/study2, study3)
RECORDED = {("gate_gas", "p"): 2, ("gate_dense", "ekin"): 1}

print("| scene | check | seeds (df) | mean | sd per seed | sd upper 95 % | current margin | "
      "margin / sd | predicted alarm: Welch, paired (point sd; upper sd) | recorded /80 | "
      "r(0.1 %) | design margin | predicted alarm at it: Welch, paired (point sd; upper sd) |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
pair_now = {"welch": [1.0, 1.0], "paired": [1.0, 1.0]}
pair_new = {"welch": [1.0, 1.0], "paired": [1.0, 1.0]}
for scene, m, lo, checks in SCENES:
    welch, paired = draws(m, False, 1), draws(m, True, 2)
    for q, rel, ab in checks:
        g = seed_means(scene, "granshear", lo, q)
        groups = [g]
        if scene == "gate_dense":
            lmp = seed_means(scene, "lammps", lo, q)
            if len(lmp) >= 3:
                groups.append(lmp)
        ss = sum(sum((x - np.mean(gr)) ** 2 for x in gr) for gr in groups)
        df = sum(len(gr) - 1 for gr in groups)
        sd = math.sqrt(ss / df)
        up = sd * math.sqrt(df / chi2_lower(df))
        mean = float(np.mean(g))
        cur = max(ab, rel * abs(mean))
        preds = []
        for st in (welch, paired):
            preds.append((alarm(st, cur / sd), alarm(st, cur / up)))
        grid = np.arange(0.5, 6, 0.01)
        r01 = next(r for r in grid if alarm(welch, r) <= 1e-3 and alarm(paired, r) <= 1e-3)
        target = r01 * up
        # the design margin in the form of the current one: relative unless the margin is absolute
        if rel > 0 and rel * abs(mean) >= ab:
            new_rel = sig2(target / abs(mean))
            new = max(ab, new_rel * abs(mean))
            new_s = f"rel {new_rel:g} ({new:.3g})"
        else:
            new = sig2(target)
            new_s = f"abs {new:g}"
        preds_new = [(alarm(st, new / sd), alarm(st, new / up)) for st in (welch, paired)]
        for k, (pn, pu) in zip(("welch", "paired"), preds):
            pair_now[k][0] *= 1 - pn
            pair_now[k][1] *= 1 - pu
        for k, (pn, pu) in zip(("welch", "paired"), preds_new):
            pair_new[k][0] *= 1 - pn
            pair_new[k][1] *= 1 - pu

        def pct(p):
            return f"{100 * p:.2g} %" if p > 0 else "< 0.0003 %"

        print(
            f"| {scene} | {q} | {sum(len(x) for x in groups)} ({df}) | {mean:.4g} | "
            f"{sd:.3g} ({100 * sd / abs(mean):.2f} %) | {up:.3g} ({100 * up / abs(mean):.2f} %) | "
            f"{cur:.3g} | {cur / sd:.2f} | {pct(preds[0][0])}, {pct(preds[1][0])}; "
            f"{pct(preds[0][1])}, {pct(preds[1][1])} | {RECORDED.get((scene, q), 0)} | "
            f"{r01:.2f} | {new_s} | {pct(preds_new[0][0])}, {pct(preds_new[1][0])}; "
            f"{pct(preds_new[0][1])}, {pct(preds_new[1][1])} |"
        )
print()
for name, d in (("current margins", pair_now), ("design margins", pair_new)):
    print(
        f"pair-level predicted alarm, {name} (1 - product over the 11 checks; the onset cannot "
        f"alarm, below): Welch {100 * (1 - d['welch'][0]):.2g} % (point sd), "
        f"{100 * (1 - d['welch'][1]):.2g} % (every sd at its upper bound); seed-paired "
        f"{100 * (1 - d['paired'][0]):.2g} %, {100 * (1 - d['paired'][1]):.2g} %"
    )
# the onset: Z of every baseline run never crosses Z_c = 4.6 from below inside the run
for scene, m, lo, checks in SCENES:
    zs = []
    for d in sorted(glob.glob(os.path.join(ROOT, f"reference/baselines/{scene}/granshear/seed-*"))):
        rows = list(csv.DictReader(open(os.path.join(d, "series.csv"))))
        zs.append([float(r["Z"]) for r in rows[1:]])
    print(f"{scene}: Z over every run after the first sample: min {min(min(z) for z in zs):.3f}, "
          f"max {max(max(z) for z in zs):.3f} (Z_c = 4.6)")
