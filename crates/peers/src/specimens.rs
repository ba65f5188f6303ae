//! Small hand-built initial states for deck tests and the conversion checks: a two-sphere
//! head-on collision and a jittered cubic lattice. Scene units, like every [`Specimen`].

use granshear_scene::Scene;
use granshear_series::Specimen;

fn base(scene: &Scene, n: usize, l: [f64; 3]) -> Specimen {
    let mut s = Specimen::at_rest(
        &scene.name,
        n,
        l,
        scene.particles.diameter,
        scene.derived().mass,
    );
    s.preparation_hash = scene.preparation_hash();
    s.seed = scene.seed;
    s
}

/// Two equal spheres on the x axis of a box of edge `l`, `gap` apart (surface to surface),
/// approaching head-on with speed `v` each.
pub fn two_spheres(scene: &Scene, l: f64, gap: f64, v: f64) -> Specimen {
    let d = scene.particles.diameter;
    let mut s = base(scene, 2, [l, l, l]);
    let c = 0.5 * l;
    s.pos[0] = [c - 0.5 * (d + gap), c, c];
    s.pos[1] = [c + 0.5 * (d + gap), c, c];
    s.vel[0] = [v, 0.0, 0.0];
    s.vel[1] = [-v, 0.0, 0.0];
    s
}

/// `k^3` spheres on a cubic lattice filling the scene's box at `nu` (spacing L/k), each displaced
/// by up to `jitter` times the free space along each axis and given velocities of amplitude `v`,
/// deterministic from `seed`. Needs k d < L (nu < pi/6).
pub fn jittered_lattice(
    scene: &Scene,
    k: usize,
    nu: f64,
    jitter: f64,
    v: f64,
    seed: u64,
) -> Specimen {
    let n = k * k * k;
    let d = scene.particles.diameter;
    let l = (n as f64 * std::f64::consts::PI * d * d * d / (6.0 * nu)).cbrt();
    let a = l / k as f64;
    let free = (a - d).max(0.0);
    let mut s = base(scene, n, [l, l, l]);
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let mut rnd = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    };
    let mut i = 0;
    for ix in 0..k {
        for iy in 0..k {
            for iz in 0..k {
                let c = [ix, iy, iz].map(|q| (q as f64 + 0.5) * a);
                s.pos[i] = [
                    c[0] + jitter * free * rnd(),
                    c[1] + jitter * free * rnd(),
                    c[2] + jitter * free * rnd(),
                ];
                s.vel[i] = [v * rnd(), v * rnd(), v * rnd()];
                i += 1;
            }
        }
    }
    s
}
