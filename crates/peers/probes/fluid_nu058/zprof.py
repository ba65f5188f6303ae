import sys, math
# usage: zprof.py dumpfile kind rate dt smin [nbins]
fn, kind = sys.argv[1], sys.argv[2]
rate, dt, smin = float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5])
nb = int(sys.argv[6]) if len(sys.argv) > 6 else 10
f = open(fn)
zc = [0.0]*nb; pc = [0]*nb; ovs=[0.0]*nb; ovn=[0]*nb
frames = 0
while True:
    l = f.readline()
    if not l: break
    if l.strip() != 'ITEM: TIMESTEP': continue
    step = int(f.readline()); f.readline(); n = int(f.readline()); f.readline()
    b = [list(map(float, f.readline().split())) for i in range(3)]
    cols = f.readline().split()[2:]
    rows = [f.readline().split() for i in range(n)]
    if rate * dt * step < smin: continue
    if kind == 'lmp':
        L = b[2][1] - b[2][0]; xz = b[1][2] - rate * L * dt
    else:
        L = b[0][1]; xz = (rate * L * step * dt) % L
    ix, iy, iz_ = cols.index('x'), cols.index('y'), cols.index('z')
    P = [(float(r[ix]), float(r[iy]), float(r[iz_])) for r in rows]
    cnt = [0]*n
    for a in range(n):
        xa, ya, za = P[a]
        for c in range(a+1, n):
            dz = za - P[c][2]
            dx = xa - P[c][0]; dy = ya - P[c][1]
            iz = round(dz / L); dz -= iz * L; dx -= iz * xz
            dx -= round(dx / L) * L; dy -= round(dy / L) * L
            r2 = dx*dx + dy*dy + dz*dz
            if r2 < 1.0:
                cnt[a] += 1; cnt[c] += 1
                ov = 1.0 - math.sqrt(r2)
                zm = (za - 0.5*dz) % L
                k = min(nb-1, int(zm / L * nb)); ovs[k] += ov; ovn[k] += 1
    for a in range(n):
        k = min(nb-1, int((P[a][2] % L) / L * nb)); zc[k] += cnt[a]; pc[k] += 1
    frames += 1
print(f'{fn}: {frames} frames, strain >= {smin}')
print('bin  z/L   Z(z)   n_particles  contacts  mean_overlap')
for k in range(nb):
    print(f'{k:2d} {(k+0.5)/nb:.2f}  {zc[k]/max(1,pc[k]):.3f}  {pc[k]:6d}  {ovn[k]:6d}  {ovs[k]/max(1,ovn[k]):.3e}')
