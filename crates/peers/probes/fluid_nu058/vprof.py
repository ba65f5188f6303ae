import sys
fn, kind, rate, dt, s0, s1 = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
nb=10; sv=[0.0]*nb; n_=[0]*nb; fr=0
f=open(fn)
while True:
    l=f.readline()
    if not l: break
    if l.strip()!='ITEM: TIMESTEP': continue
    step=int(f.readline()); f.readline(); n=int(f.readline()); f.readline()
    b=[list(map(float,f.readline().split())) for i in range(3)]
    cols=f.readline().split()[2:]
    rows=[f.readline().split() for i in range(n)]
    s=rate*dt*step
    if s<s0 or s>s1: continue
    L = b[2][1]-b[2][0] if kind=='lmp' else b[0][1]
    iz=cols.index('z'); iv=cols.index('vx')
    for r in rows:
        z=float(r[iz]); vx=float(r[iv])
        # map z into [0,L) with the LE velocity shift
        while z>=L: z-=L; vx-=rate*L
        while z<0: z+=L; vx+=rate*L
        k=min(nb-1,int(z/L*nb)); sv[k]+=vx; n_[k]+=1
    fr+=1
print(f'{fn} strain [{s0},{s1}] {fr} frames: <vx>/(rate L) vs affine (z/L-0.5)')
print(' '.join(f'{(k+0.5)/nb:.2f}:{sv[k]/max(1,n_[k])/(rate*L):+.3f}' for k in range(nb)))
