import sys, math
# Contacts of every frame of a dump by brute force (Lees-Edwards minimum image), against the
# code's own per-atom contact count (LAMMPS dump column c_gs_c); overlaps inside and across
# the sheared boundary. LAMMPS frames: the forces of a step saw the tilt one step before the
# dumped box (the deck's pre-tilt), hence xz - rate L dt.
# usage: contacts.py dumpfile kind(gs|lmp) rate dt
fn, kind = sys.argv[1], sys.argv[2]
rate, dt = float(sys.argv[3]), float(sys.argv[4])
lines = open(fn).read().split('\n')
k = 0
print('step  Zpos  Zcode  ncont  nbnd(cross z)  maxov  maxov_bnd  meanov  meanov_bnd')
while k < len(lines)-1:
    if lines[k] != 'ITEM: TIMESTEP': k += 1; continue
    step = int(lines[k+1]); n = int(lines[k+3])
    hdr = lines[k+4]
    b = [list(map(float, lines[k+5+i].split())) for i in range(3)]
    if kind == 'lmp':
        L = b[2][1] - b[2][0]; xz = b[1][2] - rate * L * dt
        Lx = L  # orthogonal lengths equal
    else:
        L = b[0][1]; Lx = L
        xz = (rate * L * step * dt) % L
    cols = lines[k+8].split()[2:]
    rows = [lines[k+9+i].split() for i in range(n)]
    k += 9 + n
    pos = {}; cc = {}
    for r in rows:
        d = dict(zip(cols, r))
        i = int(d['id']); pos[i] = (float(d['x']), float(d['y']), float(d['z']))
        if 'c_gs_c' in d: cc[i] = float(d['c_gs_c'])
    ids = sorted(pos)
    cnt = {i: 0 for i in ids}
    ovs = []; ovb = []
    # brute force is fine for N=1000
    P = [pos[i] for i in ids]
    for a in range(n):
        xa, ya, za = P[a]
        for bb in range(a+1, n):
            dx = xa - P[bb][0]; dy = ya - P[bb][1]; dz = za - P[bb][2]
            iz = round(dz / L); dz -= iz * L; dx -= iz * xz
            dx -= round(dx / Lx) * Lx; dy -= round(dy / L) * L
            r2 = dx*dx + dy*dy + dz*dz
            if r2 < 1.0:
                ov = 1.0 - math.sqrt(r2)
                cnt[ids[a]] += 1; cnt[ids[bb]] += 1
                (ovb if iz != 0 else ovs).append(ov)
    nall = len(ovs) + len(ovb)
    zpos = 2.0 * nall / n
    zcode = sum(cc.values()) / n if cc else float('nan')
    allov = ovs + ovb
    print(f'{step:6d} {zpos:.3f} {zcode:.3f} {nall:5d} {len(ovb):4d}  {max(allov) if allov else 0:.3e} {max(ovb) if ovb else 0:.3e} {sum(allov)/max(1,len(allov)):.3e} {sum(ovb)/max(1,len(ovb)):.3e}')
