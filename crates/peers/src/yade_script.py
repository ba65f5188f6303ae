# ---- body of every granshear Yade script (crates/peers/src/yade.rs); the parameters P come first.
import math, time
from yade import *
from yade import utils

print("GRANSHEAR_YADE_VERSION", version, flush=True)


def read_data(path):
    """The LAMMPS-style data file of crates/peers/src/data.rs: box edges, xz tilt, Atoms
    (id type diameter density x y z) and Velocities (id vx vy vz wx wy wz)."""
    box, atoms, vel, sec, tilt = {}, {}, {}, None, 0.0
    for line in open(path):
        t = line.split()
        if not t:
            continue
        if len(t) == 4 and t[2] in ("xlo", "ylo", "zlo"):
            box[t[2][0]] = float(t[1]) - float(t[0])
        elif len(t) == 6 and t[3:] == ["xy", "xz", "yz"]:
            tilt = float(t[1])
        elif t[0] == "Atoms":
            sec = "a"
        elif t[0] == "Velocities":
            sec = "v"
        elif sec == "a" and len(t) == 7:
            atoms[int(t[0])] = [float(x) for x in t[2:7]]
        elif sec == "v" and len(t) == 7:
            vel[int(t[0])] = [float(x) for x in t[1:7]]
    return [box["x"], box["y"], box["z"]], tilt, atoms, vel


L, tilt, atoms, vel = read_data(P["data"])
if len(atoms) != P["n"] or len(vel) != P["n"]:
    raise SystemExit("GRANSHEAR_YADE_ERROR %s: %d atoms and %d velocities, the scene has %d particles"
                     % (P["data"], len(atoms), len(vel), P["n"]))
rate, dt = P["rate"], P["dt"]
O.periodic = True
# A velGrad set now acts from the next step's cell update on: the script spends one step of
# negligible length (below) activating it, and that step's cell update already adds one real
# step of tilt. Starting one step of tilt short puts the image offset of sample k at
# tilt + k rate L dt, with the positions of step k.
O.cell.hSize = Matrix3(L[0], 0, tilt - rate * L[2] * dt, 0, L[1], 0, 0, 0, L[2])

if P["law"] == "frictvisco":
    mat = FrictViscoMat(young=P["young"], poisson=P["poisson"], betan=P["betan"],
                        frictionAngle=P["friction_angle"], density=1.0)
    ip2 = Ip2_FrictViscoMat_FrictViscoMat_FrictViscoPhys()
    law2 = Law2_ScGeom_FrictViscoPhys_CundallStrackVisco()
else:
    mat = ViscElMat(kn=P["viscel_kn"], ks=P["viscel_ks"], cn=P["viscel_cn"], cs=P["viscel_cs"],
                    frictionAngle=P["friction_angle"], density=1.0)
    ip2 = Ip2_ViscElMat_ViscElMat_ViscElPhys()
    law2 = Law2_ScGeom_ViscElPhys_Basic()
O.materials.append(mat)

ids = []
for k in sorted(atoms):
    d, rho, x, y, z = atoms[k]
    b = utils.sphere((x, y, z), 0.5 * d, material=mat)
    b.state.mass = rho * math.pi * d ** 3 / 6
    b.state.inertia = Vector3(1, 1, 1) * (0.1 * b.state.mass * d * d)
    v = vel[k]
    # granshear streams about z = L/2, this cell about z = 0: the boost P["boost"] = rate L / 2
    ux = P["boost"] + (rate * (z - 0.5 * L[2]) if P["start"] == "affine" else 0.0)
    b.state.vel = Vector3(v[0] + ux, v[1], v[2])
    b.state.angVel = Vector3(v[3], v[4], v[5])
    ids.append(O.bodies.append(b))

ig2 = Ig2_Sphere_Sphere_ScGeom()
# the plain relative velocity at the contact point (the default scales it by (R1+R2)/distance)
ig2.avoidGranularRatcheting = False

out = open(P["out"], "w")
out.write("# GRANSHEAR_YADE_VERSION %s\n" % version)
out.write(
    "# GRANSHEAR_YADE_RUN scene_hash %s law %s n %d dt %r rate %r\n"
    % (P["scene_hash"], P["law"], P["n"], P["dt"], P["rate"])
)
out.write("step,Z,C,p,T,sxx,syy,szz,sxy,sxz,syz,ekin,ovl,slope\n")
V = L[0] * L[1] * L[2]
N = len(ids)
STARTED = False


def sample():
    """Sample k = O.iter - 1 (the activation step is iteration 0), run between InteractionLoop
    and NewtonIntegrator: positions and forces of step k, velocities of k - 1/2 (moved to k by
    half a kick; sample 0 has the initial ones)."""
    if not STARTED:
        return
    k = O.iter - 1
    if not (k % P["every"] == 0 or k == P["steps"]):
        return
    c, ovl = 0, 0.0
    for i in O.interactions:
        if i.isReal:
            pen = i.geom.penetrationDepth
            if pen > 0:
                c += 1
                if pen > ovl:
                    ovl = pen
    # Love-Weber contact stress, tension positive, sum of f (x) l: its symmetric part, negated
    sc = utils.getStress()
    kin, u2, erot = Matrix3.Zero, 0.0, 0.0
    half = 0.0 if k == 0 else 0.5 * dt
    sz = szz = sv = szv = 0.0
    lz = O.cell.hSize[2, 2]
    for bid in ids:
        st = O.bodies[bid].state
        m = st.mass
        v = st.vel + O.forces.f(bid) * (half / m)
        w = st.angVel + O.forces.t(bid) * (half / st.inertia[0])
        z = st.pos[2]
        vf = v - Vector3(rate * z, 0, 0)
        kin += vf.outer(vf) * m
        u2 += vf.squaredNorm()
        erot += 0.5 * st.inertia[0] * w.squaredNorm()
        # the velocity profile inside the cell: wrapped z, the image's velocity
        nz = math.floor(z / lz)
        zw, vw = z - nz * lz, v[0] - nz * rate * lz
        sz += zw
        szz += zw * zw
        sv += vw
        szv += zw * vw
    var = szz / N - (sz / N) ** 2
    slope = (szv / N - sz * sv / N / N) / var / rate if rate != 0 else float("nan")
    sig = (kin - 0.5 * (sc + sc.transpose()) * V) / V
    row = [k, 2.0 * c / N, c, sig.trace() / 3, u2 / (3 * N), sig[0, 0], sig[1, 1], sig[2, 2],
           sig[0, 1], sig[0, 2], sig[1, 2], (0.5 * kin.trace() + erot) / N, ovl, slope]
    out.write(str(k) + "," + ",".join(repr(float(x)) for x in row[1:]) + "\n")
    if k % (50 * P["every"]) == 0:
        out.flush()
    if k >= P["steps"]:
        out.flush()
        O.pause()


def flip():
    if abs(O.cell.hSize[0, 2]) > 0.5 * O.cell.hSize[0, 0]:
        O.cell.flipCell()


O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=P["skin"]),
    InteractionLoop([ig2], [ip2], [law2]),
    PyRunner(command="sample()", iterPeriod=1, initRun=True),
    NewtonIntegrator(damping=0.0),
    PyRunner(command="flip()", iterPeriod=1),
]
O.cell.velGrad = Matrix3(0, 0, rate, 0, 0, 0, 0, 0, 0)
# The activation step: no homogeneous velocity kick (homoDeform 0: the velocities are already
# those of the start) and a time step too short to move anything.
O.cell.homoDeform = 0
O.dt = 1e-12 * dt
O.step()
O.cell.homoDeform = 2
O.dt = dt
STARTED = True
print("GRANSHEAR_SHEAR_BEGIN", flush=True)
t0 = time.time()
O.run(P["steps"] + 1, True)
wall = time.time() - t0
out.write("# GRANSHEAR_YADE_DONE steps %d wall %.6f\n" % (O.iter - 2, wall))
out.close()
with open(P["final"], "w") as f:
    f.write("id,vx,vy,vz,wx,wy,wz\n")
    for j, bid in enumerate(ids):
        st = O.bodies[bid].state
        f.write("%d,%s\n" % (j + 1, ",".join(repr(float(x)) for x in list(st.vel) + list(st.angVel))))
print("GRANSHEAR_YADE_DONE steps %d wall %.3f" % (O.iter - 2, wall), flush=True)
