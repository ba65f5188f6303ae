//! How fast could the force evaluation be? Lower bounds for the AVX-512 kernel, measured on the
//! contacts of the throughput scene (N = 2000 unless `BATCHES_N` says otherwise, nu = 0.60,
//! mu = 0.3, sheared at gamma_dot* = 1e-3, one thread).
//!
//! The pairs and contacts of one force evaluation are copied out of the simulation into
//! contiguous arrays, one array per component (structure of arrays, contact order), so that
//! eight contacts are eight consecutive f64 of each input: no gathers, transposes, staging or
//! scatter. Then, eight lanes at a time, with the engine's own contact law
//! (`granshear_engine::contact`, the `F64x8` instance every AVX-512 kernel runs):
//! * `test`: every Verlet pair's separation from its position difference and image, and the
//!   overlap test (the lanes that touch counted);
//! * `law`: the law alone (`trial` and `finish`) on the touching contacts, from the unit
//!   normal, overlap, relative velocities and spring, its force, torques and spring stored;
//! * `contact`: the same from the separation and the particles' velocities and spins (unit
//!   normal and overlap with their square root and division, relative velocities, the
//!   Lees-Edwards velocity shift), i.e. everything a contact costs once its inputs are in lanes;
//! * `kernel`: the engine's force evaluation on the same state (`Sim::compute_forces`), for the
//!   ratio;
//! * `step`: the engine's shear loop as `granshear run` steps it (deferred kicks, the observables
//!   every 29th step: `examples/batches shear`), per step.
//!
//! The last line is the bound: how much faster a whole step could be if the force evaluation
//! cost only its floor (`test` + `contact`) and nothing else in the step cost anything.
//!
//! `law` and `contact` advance the springs, as a step's kernel does; the engine's `kernel` line
//! is a set-up evaluation (`compute_forces`, springs not advanced: three fused multiply-adds per
//! contact fewer). Before the timings, the probe's law on the extracted state is compared bit
//! for bit with the engine's forces on that state.
//!
//! Each is timed as the minimum over batches of 20 calls (a shared host's load comes in bursts);
//! the four are alternated batch by batch. Timings only: nothing here asserts a speed.
//!
//! Run: `cargo run --release -p granshear-bench --example floor -- [BATCHES]`.

use granshear_bench::common::sheared_sim;
use granshear_engine::contact;
use granshear_engine::lanes::Lanes;
use granshear_engine::observe::{Observer, Region};
use granshear_engine::vec3::fdot;
use std::hint::black_box;
use std::time::Instant;

/// One force evaluation's inputs, component by component, padded to a multiple of eight lanes
/// (padding lanes copy a real contact, so every lane computes valid numbers).
#[derive(Default)]
struct Soa {
    /// Every Verlet pair: x_i - x_j and the image of j (as f64).
    dp: [Vec<f64>; 3],
    img: [Vec<f64>; 3],
    /// Each touching pair: separation d, |d|^2, velocities and spins of i and j, the image's z,
    /// the stored spring, and the law's inputs derived from them in f64 by the scalar code.
    d: [Vec<f64>; 3],
    r2: Vec<f64>,
    vi: [Vec<f64>; 3],
    vj: [Vec<f64>; 3],
    wi: [Vec<f64>; 3],
    wj: [Vec<f64>; 3],
    iz: Vec<f64>,
    spring: [Vec<f64>; 3],
    n: [Vec<f64>; 3],
    overlap: Vec<f64>,
    vr: [Vec<f64>; 3],
    w: [Vec<f64>; 3],
    /// The pair index of each contact.
    pair_of: Vec<usize>,
    pairs: usize,
    contacts: usize,
}

fn pad8(v: &mut Vec<f64>) {
    let first = v.first().copied().unwrap_or(0.0);
    while !v.len().is_multiple_of(8) {
        v.push(first);
    }
}

fn extract(sim: &granshear_engine::sim::Sim) -> Soa {
    let (st, bx) = (&sim.st, sim.bx);
    let mut s = Soa::default();
    for (p, spring) in sim.nl.pairs.iter().zip(&sim.nl.springs) {
        let (i, j) = (p.i as usize, p.j as usize);
        let img = [p.img[0] as f64, p.img[1] as f64, p.img[2] as f64];
        let dp: [f64; 3] = std::array::from_fn(|a| st.pos[i][a] - st.pos[j][a]);
        for a in 0..3 {
            s.dp[a].push(dp[a]);
            s.img[a].push(img[a]);
        }
        s.pairs += 1;
        // as the engine's loops: the image shift unfused, |d|^2 fused
        let sh = bx.image_shift(p.img);
        let d: [f64; 3] = std::array::from_fn(|a| dp[a] - sh[a]);
        let r2 = fdot(d, d);
        let (ri, rj) = (st.radius[i], st.radius[j]);
        if r2 >= (ri + rj) * (ri + rj) {
            continue;
        }
        s.contacts += 1;
        s.pair_of.push(s.pairs - 1);
        let (n, overlap) = contact::normal_and_overlap(1.0, d, r2, ri, rj);
        for a in 0..3 {
            let (vr, w) = contact::relative_velocity(
                st.vel[i][a],
                st.vel[j][a],
                st.omega[i][a],
                st.omega[j][a],
                ri,
                rj,
            );
            let vr = if a == 0 {
                img[2].fnma(bx.shear_vel, vr)
            } else {
                vr
            };
            s.d[a].push(d[a]);
            s.vi[a].push(st.vel[i][a]);
            s.vj[a].push(st.vel[j][a]);
            s.wi[a].push(st.omega[i][a]);
            s.wj[a].push(st.omega[j][a]);
            s.spring[a].push(spring.shear[a]);
            s.n[a].push(n[a]);
            s.vr[a].push(vr);
            s.w[a].push(w);
        }
        s.r2.push(r2);
        s.iz.push(img[2]);
        s.overlap.push(overlap);
    }
    let all = [
        &mut s.dp,
        &mut s.img,
        &mut s.d,
        &mut s.vi,
        &mut s.vj,
        &mut s.wi,
        &mut s.wj,
        &mut s.spring,
        &mut s.n,
        &mut s.vr,
        &mut s.w,
    ];
    for v3 in all {
        v3.iter_mut().for_each(pad8);
    }
    pad8(&mut s.r2);
    pad8(&mut s.iz);
    pad8(&mut s.overlap);
    s
}

/// Outputs of the law, component by component.
struct Out {
    f: [Vec<f64>; 3],
    ti: [Vec<f64>; 3],
    tj: [Vec<f64>; 3],
    spring: [Vec<f64>; 3],
}

impl Out {
    fn new(len: usize) -> Out {
        let z = || std::array::from_fn(|_| vec![0.0; len]);
        Out {
            f: z(),
            ti: z(),
            tj: z(),
            spring: z(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod wide {
    use super::{Out, Soa};
    use granshear_engine::contact::{self, ContactLaw};
    use granshear_engine::lanes::{F64x8, Lanes};
    use std::arch::x86_64::*;

    #[inline(always)]
    unsafe fn ld(v: &[f64], k: usize) -> F64x8 {
        F64x8(unsafe { _mm512_loadu_pd(v.as_ptr().add(k)) })
    }

    #[inline(always)]
    unsafe fn ld3(v: &[Vec<f64>; 3], k: usize) -> [F64x8; 3] {
        unsafe { [ld(&v[0], k), ld(&v[1], k), ld(&v[2], k)] }
    }

    #[inline(always)]
    unsafe fn st3(v: &mut [Vec<f64>; 3], k: usize, x: [F64x8; 3]) {
        for a in 0..3 {
            unsafe { _mm512_storeu_pd(v[a].as_mut_ptr().add(k), x[a].0) };
        }
    }

    /// The overlap test of every pair; returns the touching lanes.
    ///
    /// # Safety
    /// AVX-512F.
    #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
    pub unsafe fn test(s: &Soa, l: [f64; 3], off: f64, rsum: f64) -> u32 {
        let sp = |x| unsafe { F64x8::splat(x) };
        let (l0, l1, l2, off, rs2) = (sp(l[0]), sp(l[1]), sp(l[2]), sp(off), sp(rsum * rsum));
        let mut touching = 0;
        for k in (0..s.dp[0].len()).step_by(8) {
            let (dp, img) = unsafe { (ld3(&s.dp, k), ld3(&s.img, k)) };
            let sx = img[2].fma(off, img[0] * l0);
            let d = [dp[0] - sx, dp[1] - img[1] * l1, dp[2] - img[2] * l2];
            let r2 = d[2].fma(d[2], d[1].fma(d[1], d[0] * d[0]));
            touching += r2.lt(rs2).bits().count_ones();
        }
        touching
    }

    /// The law on every contact from its law inputs (`geometry` false) or from its separation,
    /// velocities and spins (`geometry` true).
    ///
    /// # Safety
    /// AVX-512F.
    #[target_feature(enable = "avx2,fma,avx512f,avx512vl")]
    #[allow(clippy::too_many_arguments)] // the probe's inputs and two switches
    pub unsafe fn law(
        s: &Soa,
        out: &mut Out,
        law: &ContactLaw,
        dt: f64,
        r: f64,
        shear_vel: f64,
        geometry: bool,
        advance: bool,
    ) {
        let lanes = unsafe { law.lanes::<F64x8>(dt, advance) };
        let sp = |x| unsafe { F64x8::splat(x) };
        let (r, shear_vel) = (sp(r), sp(shear_vel));
        let all = granshear_engine::lanes::M8(0xff);
        for k in (0..s.overlap.len()).step_by(8) {
            let (n, overlap, vr, w) = if geometry {
                let (d, r2) = unsafe { (ld3(&s.d, k), ld(&s.r2, k)) };
                let (n, overlap) = contact::normal_and_overlap(lanes.one, d, r2, r, r);
                let (vi, vj, wi, wj) =
                    unsafe { (ld3(&s.vi, k), ld3(&s.vj, k), ld3(&s.wi, k), ld3(&s.wj, k)) };
                let mut vr = [lanes.zero; 3];
                let mut w = [lanes.zero; 3];
                for a in 0..3 {
                    (vr[a], w[a]) = contact::relative_velocity(vi[a], vj[a], wi[a], wj[a], r, r);
                }
                let iz = unsafe { ld(&s.iz, k) };
                vr[0] = iz.fnma(shear_vel, vr[0]);
                (n, overlap, vr, w)
            } else {
                unsafe { (ld3(&s.n, k), ld(&s.overlap, k), ld3(&s.vr, k), ld3(&s.w, k)) }
            };
            let spring = unsafe { ld3(&s.spring, k) };
            let t = lanes.trial::<true, true>(n, overlap, vr, w, spring, all);
            let pf = lanes.finish::<true, true>(t, r, r);
            unsafe {
                st3(&mut out.f, k, pf.f);
                st3(&mut out.ti, k, pf.ti);
                st3(&mut out.tj, k, pf.tj);
                st3(&mut out.spring, k, pf.spring);
            }
        }
    }
}

fn main() {
    #[cfg(target_arch = "x86_64")]
    {
        if !granshear_engine::cpu::has_avx512() {
            eprintln!("floor: this CPU has no AVX-512; the probe measures the AVX-512 law");
            std::process::exit(2);
        }
        let batches: usize = std::env::args()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .unwrap_or(200);
        let n: usize = std::env::var("BATCHES_N")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(2000);
        let (mut sim, scene) = sheared_sim(n, 1).expect("sheared scene");
        let (rate, sc) = (scene.shear.rate / scene.scales().time, scene.scales());
        let mut ob = Observer::default();
        sim.compute_forces(false);
        let s = extract(&sim);
        let r = sim.st.radius[0];
        assert!(
            sim.st.radius.iter().all(|&x| x == r),
            "the probe assumes one radius"
        );
        let (bx, dt, law) = (sim.bx, sim.dt, sim.law);
        let mut out = Out::new(s.overlap.len());
        // the probe's law gives the engine's forces: a set-up evaluation (springs not advanced)
        // of the extracted state, compared with the engine's observation records
        sim.compute_forces(true);
        // SAFETY: AVX-512 checked above
        unsafe { wide::law(&s, &mut out, &law, dt, r, bx.shear_vel, true, false) };
        let differ = (0..s.contacts)
            .filter(|&c| {
                let f = sim.obs[s.pair_of[c]].f;
                (0..3).any(|a| f[a].to_bits() != out.f[a][c].to_bits())
            })
            .count();
        println!(
            "the probe's forces against the engine's: {differ} of {} contacts differ in any bit",
            s.contacts
        );
        let per = 20;
        let mut t = [vec![], vec![], vec![], vec![], vec![]];
        for _ in 0..batches {
            for (which, times) in t.iter_mut().enumerate() {
                let t0 = Instant::now();
                if which == 4 {
                    for k in 1..=29 {
                        let observe = k == 29;
                        sim.step_deferred(observe, !observe);
                        if observe {
                            black_box(ob.measure(&sim, rate, Region::whole(), &sc));
                        }
                    }
                    times.push(t0.elapsed().as_secs_f64() / 29.0 * 1e6);
                    continue;
                }
                for _ in 0..per {
                    // SAFETY: AVX-512 checked above
                    unsafe {
                        match which {
                            0 => {
                                black_box(wide::test(black_box(&s), bx.l, bx.offset, 2.0 * r));
                            }
                            1 => wide::law(&s, &mut out, &law, dt, r, bx.shear_vel, false, true),
                            2 => wide::law(&s, &mut out, &law, dt, r, bx.shear_vel, true, true),
                            _ => sim.compute_forces(black_box(false)),
                        }
                    }
                    black_box(&mut out);
                }
                times.push(t0.elapsed().as_secs_f64() / per as f64 * 1e6);
            }
        }
        let min = |v: &Vec<f64>| v.iter().copied().fold(f64::INFINITY, f64::min);
        let med = |v: &Vec<f64>| {
            let mut w = v.clone();
            w.sort_by(f64::total_cmp);
            w[w.len() / 2]
        };
        let (pairs, contacts) = (s.pairs as f64, s.contacts as f64);
        println!(
            "N = {n}: {} pairs, {} touching ({batches} batches of {per} calls, minima; medians in brackets)",
            s.pairs, s.contacts
        );
        for (name, v, per_what, count) in [
            ("test (every pair)", &t[0], "pair", pairs),
            ("law alone (contacts)", &t[1], "contact", contacts),
            ("contact from lanes", &t[2], "contact", contacts),
            ("engine kernel", &t[3], "pair", pairs),
            ("engine shear step", &t[4], "pair", pairs),
        ] {
            println!(
                "{name:22} {:8.2} us [{:8.2}]  {:6.2} ns per {per_what}",
                min(v),
                med(v),
                min(v) / count * 1e3
            );
        }
        let half = |v: &Vec<f64>, second: bool| {
            let h = v.len() / 2;
            min(&if second {
                v[h..].to_vec()
            } else {
                v[..h].to_vec()
            })
        };
        println!(
            "engine kernel minima, first and second half of the batches: {:.2} / {:.2} us; pairs now {}",
            half(&t[3], false),
            half(&t[3], true),
            sim.nl.pairs.len()
        );
        let floor = min(&t[0]) + min(&t[2]);
        println!(
            "floor (test + contact from lanes) {floor:.2} us = {:.3} of the engine kernel's {:.2} us",
            floor / min(&t[3]),
            min(&t[3])
        );
        println!(
            "bound: a step at most {:.2}x faster (the kernel at its floor {:.2} us of the step's {:.2} us: {:.2}x; also nothing else: {:.2}x)",
            min(&t[4]) / floor,
            min(&t[3]),
            min(&t[4]),
            min(&t[4]) / (min(&t[4]) - min(&t[3]) + floor),
            min(&t[4]) / floor
        );
    }
}
