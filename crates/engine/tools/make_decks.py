#!/usr/bin/env python3
"""Write the shipped scene files decks/paper/*.toml and decks/small/*.toml (run from the repo root;
the test crates/engine/tests/shipped_decks.rs checks that the shipped files are its output).

Paper tier (Vescovi, Berzi & di Prisco, Table 1): N = 2000, e_n = e_t = 0.7, k_t = 2/7 k_n,
mu = 0.3 during shear, dt = t_c/50. Preparation: stage (i) growth to nu0 + 200 t* of free
frictionless evolution; stage (ii) compression nu0 -> nu over 1.9e4 t* (the paper's duration for
0.53 -> 0.59, used for every nu); stage (iii) background damping b = 0.05 / t* until KE/N < 1e-12
k_n d^2 or 5000 t*. Rates 3.16e-5 (the paper's) and the faster 1e-4, 3.16e-4, 1e-3.
The Table 1(b) packings use the paper's mu0 (0.5, 0.5, 0.1): with it granshear and LAMMPS,
preparing from the same gas, give the same Z0 and p0* (reference/table1b/README.md), both above
the table (p0* 1.4-1.9 times it at N = 500; sensitivity to gas temperature and time, compression
speed and KE threshold in crates/engine/PROTOCOL.md).

Small tier (names start with small_): N = 500, same law, shorter preparation (compression 3000 t*: at N = 500, 1000 t* left nu = 0.59, mu0 = 0.5 a gas,
3000 t* gave Z0 = 4.47, p0* = 1.47e-3; relaxation <= 2000 t*),
rate 1e-3 to strain 0.3 (window 0.01), plus walls-driver variants (N = 1500): for tests and the quick tier.
Two walls variants per scene: `_walls` with the default sliding rule (spring-and-dashpot, LAMMPS's
gran/hooke/history; LIGGGHTS refuses it) and `_walls_springonly` with contact.sliding = "spring-only"
(LIGGGHTS's tangential history; LAMMPS refuses it), so each peer has shipped walls scenes to run.
"""
import os

TABLE_A = [(0.59, 0.53, 0.0), (0.60, 0.56, 0.0), (0.62, 0.58, 0.0)]
TABLE_B = [(0.59, 0.53, 0.5), (0.60, 0.56, 0.5), (0.62, 0.58, 0.1)]
PAPER_B = {0.59: (1.85e-3, 4.54), 0.60: (2.05e-3, 4.73), 0.62: (2.12e-3, 5.75)}
def deck(name, desc, n, nu, nu0, mu0, rate, strain, comp, relax, gas_time=200.0, driver=None,
         seed=1, sliding=None):
    lines = [
        f'name = "{name}"',
        f'description = """{desc}"""',
        f"seed = {seed}",
        "",
        "[particles]",
        f"count = {n}",
        "diameter = 1.0",
        "density = 1.0",
        "",
        "[contact]",
        "kn = 1.0",
        "en = 0.7",
        "et = 0.7",
        "mu = 0.3",
    ]
    if sliding:
        lines.append(f'sliding = "{sliding}"')
    lines += [
        "",
        "[integration]",
        "dt_over_tc = 0.02",
        "skin = 0.2",
        "threads = 1",
        "",
        "[preparation]",
        f"nu0 = {nu0}",
        f"mu0 = {mu0}",
        f"nu = {nu}",
        "gas_temperature = 1e-4",
        f"gas_time = {gas_time}",
        f"compression_time = {comp}",
        "background_damping = 0.05",
        "ke_threshold = 1e-12",
        f"max_relax_time = {relax}",
        "",
        "[shear]",
    ]
    if driver:
        lines.append(f'driver = "{driver}"')
    lines += [
        f"rate = {rate}",
        f"strain = {strain}",
        "window = 0.01",
        'start = "rest"',
        "",
    ]
    return "\n".join(lines)


def tag(x):
    return f"{int(round(x * 100)):03d}"


def main():
    os.makedirs("decks/paper", exist_ok=True)
    os.makedirs("decks/small", exist_ok=True)
    for kind, table in (("gas", TABLE_A), ("packing", TABLE_B)):
        for nu, nu0, mu0 in table:
            ref = (
                "Table 1(a): isotropic athermal gas, Z0 = 0, p0* = 0"
                if kind == "gas"
                else "Table 1(b): isotropic random packing, p0* = %.3g, Z0 = %.2f" % PAPER_B[nu]
            )
            why = ("" if kind == "gas" else
                   " mu0 as the paper's: with it granshear and LAMMPS prepare the same packings"
                   " from the same gas, both a little above the table's Z0 and p0*"
                   " (reference/table1b/README.md).")
            for rate, rtag, strain in ((3.16e-5, "3.16e-5", 1.0), (1e-4, "1e-4", 1.0),
                                        (3.16e-4, "3.16e-4", 1.0), (1e-3, "1e-3", 1.0)):
                name = f"{kind}_nu{tag(nu)}_r{rtag}"
                desc = (f"Paper (Vescovi, Berzi & di Prisco) {ref}: nu = {nu}, nu0 = {nu0}, "
                        f"mu0 = {mu0}, sheared at gamma_dot* = {rtag} with mu = 0.3 from rest "
                        f"(figures 3-6 at 3.16e-5, figures 7-10 for the rate dependence).{why}")
                with open(f"decks/paper/{name}.toml", "w") as f:
                    f.write(deck(name, desc, 2000, nu, nu0, mu0, rate, strain, 19000.0, 5000.0))
            name = f"small_{kind}_nu{tag(nu)}_r1e-3"
            desc = (f"Small fast variant of the paper's {ref} (N = 500, short preparation, "
                    f"gamma_dot* = 1e-3 to strain 0.3): nu = {nu}, nu0 = {nu0}, mu0 = {mu0}. "
                    f"For tests and the quick tier, not for the paper's numbers.")
            with open(f"decks/small/{name}.toml", "w") as f:
                f.write(deck(name, desc, 500, nu, nu0, mu0, 1e-3, 0.3, 3000.0, 2000.0,
                             gas_time=50.0))
            name = f"small_{kind}_nu{tag(nu)}_r1e-3_walls"
            desc = (f"Walls-driver variant (two rough frozen walls at -V, +V, measured 3 d away "
                    f"from them; what LIGGGHTS can run) of the small {ref}: N = 1500 (the smallest N giving "
                    f"L >= 2 (1.5 + 3) d + d), nu = {nu}.")
            with open(f"decks/small/{name}.toml", "w") as f:
                f.write(deck(name, desc, 1500, nu, nu0, mu0, 1e-3, 0.3, 3000.0, 2000.0,
                             gas_time=50.0, driver="walls"))
            name = f"small_{kind}_nu{tag(nu)}_r1e-3_walls_springonly"
            desc = (f"Walls-driver variant for LIGGGHTS (two rough frozen walls at -V, +V, measured "
                    f"3 d away from them; sliding = spring-only: on sliding the tangential spring "
                    f"alone is truncated to mu |f_n| and the tangential dashpot is dropped, the only "
                    f"rule LIGGGHTS has) of the small {ref}: N = 1500, nu = {nu}. The preparation "
                    f"uses the same rule, so its specimen differs from the _walls scene's.")
            with open(f"decks/small/{name}.toml", "w") as f:
                f.write(deck(name, desc, 1500, nu, nu0, mu0, 1e-3, 0.3, 3000.0, 2000.0,
                             gas_time=50.0, driver="walls", sliding="spring-only"))


if __name__ == "__main__":
    main()
