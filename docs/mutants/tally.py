#!/usr/bin/env python3
"""Merge the JSON lines of tests/gate_power_rates.rs (GATE_POWER_OUT) from one or more runs over
disjoint try ranges into the catch-rate and false-alarm table of docs/MUTANTS.md, with exact
(Clopper-Pearson) 95 % intervals on each rate. The statistical layer catches a mutant when its
steady means or onset ("statistical") or its paired transient ("paired", absent in files of the
first study) fail.
Lines that hold the numbers of the steady checks (`false_alarm_steady`, a mutant's `steady`:
difference, its standard error, df, margin, base mean; the fourth study on) also get the table of
each check's null scatter over the pairs, and the steady part re-judged with the margins of the
first three studies (the comparator's and the old `[extra]`: information only, the verdicts are
those of the margins in force).
Usage: docs/mutants/tally.py FILE.jsonl..."""
import json
import math
import sys
from collections import Counter, defaultdict


from gate_stats import clopper_pearson  # noqa: E402


def rate(k, n):
    lo, hi = clopper_pearson(k, n)
    return f"{k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}] %"


def betacf(a, b, x):
    """Continued fraction of the regularized incomplete beta function (Lentz)."""
    tiny = 1e-300
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
    return h


def t_cdf(t, df):
    x = df / (df + t * t)
    lb = math.lgamma((df + 1) / 2) - math.lgamma(0.5) - math.lgamma(df / 2)
    front = math.exp(lb + (df / 2) * math.log(x) + 0.5 * math.log(1 - x)) if 0 < x < 1 else 0.0
    if x < (df / 2 + 1) / (df / 2 + 0.5 + 2):
        ib = front * betacf(df / 2, 0.5, x) / (df / 2)
    else:
        ib = 1 - front * betacf(0.5, df / 2, 1 - x) / 0.5
    return 1 - 0.5 * ib if t > 0 else 0.5 * ib


def t_quantile(p, df):
    lo, hi = 0.0, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if t_cdf(mid, df) < p else (lo, mid)
    return 0.5 * (lo + hi)


# margins of the first three studies: (rel, abs), the comparator's and the old [extra]
OLD = {"Z": (0.02, 0.02), "p": (0.10, 1e-9), "T": (0.15, 1e-12), "mu_eff": (0.08, 0.01),
       "sliding": (0.0, 0.011), "ekin": (0.10, 0.0)}
TQ = {}


def verdict(d, se, df, margin):
    key = round(df, 6)
    if key not in TQ:
        TQ[key] = t_quantile(0.95, max(df, 1.0))
    q = TQ[key]
    if abs(d) + q * se < margin:
        return "agree"
    if abs(d) - q * se > margin:
        return "differ"
    return "inconclusive"


def old_margin(check, d, base_mean):
    rel, ab = OLD[check.split()[-1]]
    return max(ab, rel * abs(base_mean + d / 2))


tries = defaultdict(int)
stat = defaultdict(int)
steady = defaultdict(int)
paired = defaultdict(int)
traj = defaultdict(int)
whole = defaultdict(int)
failed = defaultdict(int)
checks = defaultdict(Counter)
fa_pairs = 0
fa_fail = 0
fa_checks = Counter()
fa_numbers = defaultdict(list)
old_steady = defaultdict(int)
old_partial = defaultdict(int)
with_numbers = defaultdict(int)
order = []
for path in sys.argv[1:]:
    for line in open(path):
        row = json.loads(line)
        if "false_alarm" in row:
            fa_pairs += 1
            fa_fail += bool(row["false_alarm"])
            fa_checks.update(row["false_alarm"])
            for c, v in row.get("false_alarm_steady", {}).items():
                fa_numbers[c].append(v)
        for name, m in row.get("mutants", {}).items():
            if name not in order:
                order.append(name)
            p = m.get("paired", [])
            tries[name] += 1
            steady[name] += bool(m["statistical"])
            paired[name] += bool(p)
            stat[name] += bool(m["statistical"] or p)
            traj[name] += bool(m["trajectory"])
            failed[name] += bool(m["run_failed"])
            whole[name] += bool(m["statistical"] or p or m["trajectory"] or m["run_failed"])
            checks[name].update(m["statistical"])
            checks[name].update(p)
            if "steady" in m:
                with_numbers[name] += 1
                old = [c for c, (d, se, df, _, b) in m["steady"].items()
                       if verdict(d, se, df, old_margin(c, d, b)) != "agree"]
                old_steady[name] += bool(old)
                # the dense ensemble is not run once the gas scene failed: then the old margins'
                # verdict on the dense scene is unknown (a lower bound when the gas agrees there)
                scenes = {c.split()[0] for c in m["steady"]}
                old_partial[name] += (not old) and len(scenes) < 2

KNOWN = ["kt-scale=1.2", "en=0.6", "mu=0.25", "no-tangent-projection", "no-le-velocity-shift",
         "wrong-meff", "dashpot-wrong-mass", "cap-spring-only", "torque-j-sign", "kt-default-1-3",
         "le-offset-late", "sxz-sign"]
order.sort(key=lambda m: (KNOWN.index(m) if m in KNOWN else len(KNOWN), m))
print("Counts with exact 95 % (Clopper-Pearson) intervals.\n")
print("| mutant | statistical layer | steady means, onset | paired transient | trajectory layer | whole gate | failing checks (tries) |")
print("|---|---|---|---|---|---|---|")
for name in order:
    n = tries[name]
    extra = f", {failed[name]} with a failed run" if failed[name] else ""
    print(
        f"| {name} | {rate(stat[name], n)} | {rate(steady[name], n)} | {rate(paired[name], n)} | "
        f"{rate(traj[name], n)} | {rate(whole[name], n)}{extra} | "
        + ", ".join(f"{c} {k}" for c, k in sorted(checks[name].items()))
        + " |"
    )
if any(with_numbers.values()):
    print()
    print("The steady part re-judged with the margins of the first three studies (information "
          "only; from the recorded differences, standard errors and df):\n")
    print("| mutant | steady part, margins in force | steady part, old margins | old verdict unknown "
          "(gas scene failed in force, so the dense scene was not run, and agrees at the old "
          "margins) |")
    print("|---|---|---|---|")
    for name in order:
        if with_numbers[name]:
            n = with_numbers[name]
            print(f"| {name} | {rate(steady[name], tries[name])} | {rate(old_steady[name], n)} | "
                  f"{old_partial[name]} |")
if fa_numbers:
    print()
    print("Null scatter of each steady check over the false-alarm pairs (Welch, two independent "
          "ensembles): x = (|difference| + t(0.95, df) se) / margin, an alarm when x >= 1.\n")
    print("| check | pairs | margin (first pair) | sd of the difference, % of the base mean | "
          "sd of the difference / margin | median se / margin | largest x | alarms | alarms "
          "under the old margins |")
    print("|---|---|---|---|---|---|---|---|---|")
    for c in sorted(fa_numbers):
        v = fa_numbers[c]
        d = [x[0] / x[3] for x in v]
        md = sum(d) / len(d)
        sd = math.sqrt(sum((x - md) ** 2 for x in d) / max(len(d) - 1, 1))
        ses = sorted(x[1] / x[3] for x in v)
        xs = [(abs(x[0]) + t_quantile(0.95, max(x[2], 1.0)) * x[1]) / x[3] for x in v]
        old = sum(verdict(x[0], x[1], x[2], old_margin(c, x[0], x[4])) != "agree" for x in v)
        dm = [x[0] / abs(x[4]) for x in v]
        mdm = sum(dm) / len(dm)
        sdm = math.sqrt(sum((x - mdm) ** 2 for x in dm) / max(len(dm) - 1, 1))
        print(f"| {c} | {len(v)} | {v[0][3]:.3g} | {100 * sdm:.2f} | {sd:.3f} | "
              f"{ses[len(ses) // 2]:.3f} | "
              f"{max(xs):.2f} | {sum(x >= 1 for x in xs)} | {old} |")
print()
print(
    f"false alarms of the unmutated engine: {rate(fa_fail, fa_pairs)} of independent pairs"
    + (f" ({', '.join(f'{c} {k}' for c, k in sorted(fa_checks.items()))})" if fa_checks else "")
)
