import json, math, sys
# Reimplements the set-up force evaluation (zero springs) on a specimen and prints the contact
# shear stresses under both conventions, plus the LAMMPS shrmag==0 quirk.
sp=json.load(open(sys.argv[1])); rate=float(sys.argv[2])
kn=1.0; gn=0.11543990047680633; gt=0.03298282870765895; mu=0.3
L=sp['lx']; off=sp['le_offset']; V=L**3
P=sp['pos']; Vv=sp['vel']; W=sp['omega']; n=len(P)
acc={k:0.0 for k in ['xz_sym_gs','xz_lmp_gs','xz_sym_lq','xz_lmp_lq','xy_sym','xy_lmp','zx']}
nslide=0; ncont=0
for i in range(n):
  for j in range(i+1,n):
    d=[P[i][k]-P[j][k] for k in range(3)]
    iz=round(d[2]/L); d[2]-=iz*L; d[0]-=iz*off
    d[0]-=round(d[0]/L)*L; d[1]-=round(d[1]/L)*L
    r=math.sqrt(sum(x*x for x in d))
    if r>=1.0: continue
    ncont+=1
    nn=[x/r for x in d]; ov=1.0-r
    vr=[Vv[i][k]-Vv[j][k] for k in range(3)]; vr[0]-=iz*rate*L
    vn=sum(vr[k]*nn[k] for k in range(3))
    w=[0.5*W[i][k]+0.5*W[j][k] for k in range(3)]
    wxn=[w[1]*nn[2]-w[2]*nn[1], w[2]*nn[0]-w[0]*nn[2], w[0]*nn[1]-w[1]*nn[0]]
    vt=[vr[k]-vn*nn[k]-wxn[k] for k in range(3)]
    fn=kn*ov-gn*vn
    ft=[-gt*x for x in vt]; fs=math.sqrt(sum(x*x for x in ft)); cap=mu*abs(fn)
    ft_gs=ft; ft_lq=ft
    if fs>cap:
      nslide+=1
      ft_gs=[x*cap/fs for x in ft]; ft_lq=[0.0,0.0,0.0]
    for tag,ftt in (('gs',ft_gs),('lq',ft_lq)):
      f=[fn*nn[k]+ftt[k] for k in range(3)]
      acc['xz_sym_'+tag]+=0.5*(d[0]*f[2]+d[2]*f[0]); acc['xz_lmp_'+tag]+=d[0]*f[2]
      acc.setdefault('xy_sym_'+tag,0.0); acc.setdefault('yz_sym_'+tag,0.0)
      acc['xy_sym_'+tag]+=0.5*(d[0]*f[1]+d[1]*f[0]); acc['yz_sym_'+tag]+=0.5*(d[1]*f[2]+d[2]*f[1])
print(f'contacts {ncont}, dashpot over the cap at set-up: {nslide}')
for k in ['xz_sym_gs','xz_lmp_gs','xz_sym_lq','xz_lmp_lq','xy_sym_lq','yz_sym_lq','xy_sym_gs','yz_sym_gs']:
  print(k, acc[k]/V)
