"""Paired per-seed steady means of two caches of `granshear validate` runs of the same scenes
(docs/yade-conventions/README.md): python3 pair_seeds.py CACHE_A CACHE_B SCENE_PREFIX [LO [HI]].
A run's steady mean is the mean of its series.csv rows with LO <= strain <= HI (default 0.5, 1e9);
runs pair by name (scene and seed); B - A is given relative to the mean of the two sides' means,
+- its standard error over the pairs."""
import csv, glob, math, os, sys


def steady(path, lo, hi):
    rows = [r for r in csv.DictReader(open(path)) if lo <= float(r["strain"]) <= hi]
    out = {q: sum(float(r[q]) for r in rows) / len(rows) for q in ("Z", "p", "T")}
    out["mu_eff"] = sum(float(r["sxz"]) / float(r["p"]) for r in rows) / len(rows)
    return out


def runs(cache, prefix):
    found = {}
    for p in glob.glob(os.path.join(cache, "runs", prefix + "*-granshear-*", "series.csv")):
        found[os.path.basename(os.path.dirname(p)).split("-granshear-")[0]] = p
    return found


def main():
    ca, cb, prefix = sys.argv[1:4]
    lo = float(sys.argv[4]) if len(sys.argv) > 4 else 0.5
    hi = float(sys.argv[5]) if len(sys.argv) > 5 else 1e9
    a, b = runs(ca, prefix), runs(cb, prefix)
    keys = sorted(set(a) & set(b))
    if len(keys) < 2:
        sys.exit("fewer than two runs of %s in both caches" % prefix)
    sa = {k: steady(a[k], lo, hi) for k in keys}
    sb = {k: steady(b[k], lo, hi) for k in keys}
    n = len(keys)
    for q in ("Z", "p", "T", "mu_eff"):
        xa = [sa[k][q] for k in keys]
        xb = [sb[k][q] for k in keys]
        d = [y - x for x, y in zip(xa, xb)]
        centre = abs(0.5 * (sum(xa) + sum(xb)) / n)
        md = sum(d) / n
        sd = math.sqrt(sum((x - md) ** 2 for x in d) / (n - 1))
        print("%-6s n %d  A %.5g  B %.5g  B - A %+.2f %% +- %.2f %%"
              % (q, n, sum(xa) / n, sum(xb) / n, 100 * md / centre, 100 * sd / math.sqrt(n) / centre))


main()
