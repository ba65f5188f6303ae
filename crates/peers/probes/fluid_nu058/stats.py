import csv, sys, math, glob, os
def load(p):
    with open(p) as f:
        r = csv.DictReader(f)
        return [ {k: (float(v) if v not in ('',None) else float('nan')) for k,v in row.items()} for row in r]
def steady(rows, s0, key):
    v = [r[key] for r in rows if r['strain'] >= s0]
    return sum(v)/len(v) if v else float('nan')
def mu(rows,s0):
    v=[-r['sxz']/r['p'] for r in rows if r['strain']>=s0 and r['p']>0]
    return sum(v)/len(v)
tag = sys.argv[1]; s0 = float(sys.argv[2]) if len(sys.argv)>2 else 0.5
res = {'gs':[], 'lmp':[]}
for d in sorted(glob.glob(f'{tag}/s*')):
    line = os.path.basename(d)
    for c in ('gs','lmp'):
        p = f'{d}/{c}/series.csv'
        if not os.path.exists(p): continue
        rows = load(p)
        z, pp, t = steady(rows,s0,'Z'), steady(rows,s0,'p'), steady(rows,s0,'T')
        m = mu(rows,s0)
        res[c].append((z,pp,t,m))
        line += f'  {c}: Z {z:.3f} p {pp:.3e} T {t:.3e} mu {m:.3f}'
    print(line)
def ms(x):
    n=len(x); m=sum(x)/n
    sd = math.sqrt(sum((a-m)**2 for a in x)/(n-1)) if n>1 else float('nan')
    return m, sd, sd/math.sqrt(n)
print(f'steady = strain >= {s0}')
for k,name in enumerate(['Z','p','T','mu_eff']):
    a=[r[k] for r in res['gs']]; b=[r[k] for r in res['lmp']]
    if len(a)<2 or len(b)<2: continue
    ma,sa,ea=ms(a); mb,sb,eb=ms(b)
    diff=ma-mb; se=math.sqrt(ea**2+eb**2)
    print(f'{name:6s} gs {ma:.4g} +- {ea:.2g} (sd {sa:.2g}, n {len(a)})   lmp {mb:.4g} +- {eb:.2g} (sd {sb:.2g}, n {len(b)})   rel {diff/mb:+.3f}  z {diff/se:+.2f}')
