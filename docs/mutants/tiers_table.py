#!/usr/bin/env python3
"""The tier-power table (README, docs/MUTANTS.md) from the outputs of docs/mutants/tiers.sh or
all.sh: OUT/NAME-reports/TIER/TIER-*/report.json of `granshear validate --no-peers`.

Usage: docs/mutants/tiers_table.py OUT [NAME...] (default: every NAME with a quick report; `none`,
the unmutated tree, must be among them: it is the control).

Per mutant and tier, two cells: the tier's checks now, and "before", its checks without the
contact-law quantities (erot_frac, ft_fn, sliding). "Before" is the report's checks of the other
quantities, which equal those of a run of the suite without them when the series are the same
bits (checked here on the control whenever OUT has its TIER-without-contact report too: the
line "control check" says whether every check matched). "Seen" means a check that does not
pass and whose status differs from the control's (a check that passes for the control, or
is inconclusive there and fails here); "not seen" is the tier unable to tell the mutant from
correct physics. Percentages: granshear minus the stored peer, relative to their mean
("sign flipped" where the two means have opposite signs).
"""
import glob
import json
import os
import sys

CONTACT = {"erot_frac", "ft_fn", "sliding"}
SHORT = {
    "quick_le500_nu062": "packing",
    "quick_le500_gas": "gas",
    "quick_walls1000_nu062": "walls",
    "ci_le_nu058": "ν=0.58",
    "ci_le_nu062": "ν=0.62",
    "yade_le256_nu060": "Yade ν=0.60",
}
WORD = {"pass": "PASS", "fail": "FAIL", "inconclusive": "INCONCLUSIVE", "error": "ERROR",
        "skipped": "SKIPPED"}
RANK = {"pass": 0, "skipped": 1, "inconclusive": 2, "fail": 3, "error": 4}


def report(out, name, suite):
    files = sorted(glob.glob(f"{out}/{name}-reports/{suite}/*/report.json"))
    return json.load(open(files[-1])) if files else None


def verdicts(rep, before):
    rows = {}
    for sec in rep["sections"]:
        for v in sec.get("verdicts", []):
            if before and v["quantity"] in CONTACT:
                continue
            rows[(v["check"], v["subject"], v["quantity"])] = v
    return rows


def overall(rows):
    worst = max((RANK[v["status"]] for v in rows.values()), default=0)
    return [k for k, r in RANK.items() if r == worst][0]


def describe(v):
    q = v["quantity"].split(" (")[0]
    kind = "" if " vs " in v["check"] else f" ({v['check'].split(' (')[0]})"
    rel = v.get("value_rel")
    means = v["detail"].split(" (")[0].split(" vs ")
    try:
        flipped = len(means) == 2 and float(means[0]) * float(means[1]) < 0
    except ValueError:
        flipped = False
    if flipped:
        amount = " (sign flipped)"
    elif rel is not None and " vs " in v["check"]:
        amount = f" {100 * rel:+.1f}%"
    else:
        amount = ""
    return f"{SHORT.get(v['subject'], v['subject'])} {q}{kind} {v['status']}{amount}"


def cell(rows, control):
    seen = [v for k, v in rows.items()
            if v["status"] != "pass" and v["status"] != control.get(k, {}).get("status")]
    if seen:
        return f"**seen**, {WORD[overall(rows)]}: " + ", ".join(describe(v) for v in seen)
    own = [v for v in rows.values() if v["status"] != "pass"]
    if own:
        return "not seen (only the control's own " + ", ".join(
            sorted({v['status'] for v in own})) + " checks)"
    return "not seen (PASS)"


def main():
    out = sys.argv[1]
    names = sys.argv[2:] or sorted(
        os.path.basename(p)[: -len("-reports")] for p in glob.glob(f"{out}/*-reports")
        if glob.glob(f"{p}/quick/*/report.json"))
    if "none" in names:
        names = ["none"] + [n for n in names if n != "none"]
    tiers = ["quick", "ci"]
    ctrl = {t: report(out, "none", t) for t in tiers}
    for t in tiers:
        full, without = ctrl[t], report(out, "none", f"{t}-without-contact")
        if full and without:
            a, b = verdicts(full, True), verdicts(without, False)
            same = a.keys() == b.keys() and all(
                (a[k]["status"], a[k].get("value"), a[k].get("ci"), a[k]["detail"])
                == (b[k]["status"], b[k].get("value"), b[k].get("ci"), b[k]["detail"])
                for k in a)
            print(f"control check, {t}: {len(a)} checks without the contact-law quantities "
                  f"{'identical to' if same else 'DIFFER from'} the run of {t}-without-contact")
    head = []
    for t in tiers:
        head += [f"{t}, Z p T mu_eff only (before)", f"{t} (now)"]
    print("\n| mutant | " + " | ".join(head) + " |")
    print("|---" * (1 + len(head)) + "|")
    for n in names:
        cells = []
        for t in tiers:
            rep = report(out, n, t)
            if rep is None or ctrl[t] is None:
                txt = f"{out}/{n}.{t}.txt"
                first = open(txt).readline().strip() if os.path.exists(txt) else ""
                c = f"**seen**, no report: {first}" if first else "not run"
                cells += [c, c]
                continue
            for before in (True, False):
                cells.append(cell(verdicts(rep, before), verdicts(ctrl[t], before)))
        print(f"| {n} | " + " | ".join(cells) + " |")


main()
