//! Every pair loop runs the one contact law of `contact/` (generic over `lanes::Lanes`), so
//! these tests check two things apart:
//! * the law in every lane width: on random contacts its f64, four-lane (AVX2) and eight-lane
//!   (AVX-512) instances give the same bits (`law_lanes_match_scalar_bits_on_random_contacts`);
//! * the loops' work around it, packing (the contact test, staging of touching pairs, the
//!   AVX-512 compress), gathers, transposes and the write-back in pair order: the SIMD pair
//!   loops (`force::run_kernel_with(1, ..)`: AVX2, four lanes; `run_kernel_with(2, ..)`:
//!   AVX-512, eight) give the scalar loop's bits: forces, torques, springs, contact flags and
//!   observation records, with and without Lees-Edwards images, observation and spring
//!   advance, both Coulomb-cap conventions, both sliding rules and the no-projection fault,
//!   for equal radii (the uniform-radius instances) and for unequal ones, on a compressed
//!   sheared state with many contacts, sliding ones among them; at 700 particles and at 4800 (where the loops prefetch
//!   the j side of the pairs ahead), and on short pair lists (partly filled groups).
//!
//! On a CPU without AVX2 (or AVX-512) the call runs the next lower level (the test then checks
//! nothing new for it, and says so).

use granshear_engine::contact::{
    normal_and_overlap, ContactLaw, LawLanes, NormalModel, PairForce, TangentialLaw,
};
use granshear_engine::force::{run_kernel_with, Inputs, KernelSpec, PairObs};
use granshear_engine::lanes::Lanes;
use granshear_engine::neighbor::{Pair, Spring};
use granshear_engine::prepare::{random_gas, sim_from_specimen};
use granshear_engine::sim::Sim;
use granshear_engine::state::Wrench;
use granshear_engine::vec3::fdot;
use granshear_engine::vec3::V4;
use granshear_scene::Scene;

fn sheared_dense(count: usize) -> Sim {
    let text = format!(
        r#"
name = "simd"
seed = 11
[particles]
count = {count}
[preparation]
nu0 = 0.60
mu0 = 0.0
nu = 0.60
gas_temperature = 1e-3
[shear]
rate = 5e-2
strain = 1.0
"#
    );
    let sc = Scene::from_toml_str(&text, "simd.toml").unwrap();
    let gas = random_gas(&sc).unwrap();
    let mut s = sim_from_specimen(&sc, &gas, 0.3, 1).unwrap();
    s.set_shear_rate(sc.derived().rate);
    for _ in 0..400 {
        s.step(false);
    }
    // press the packing together: many overlaps, with the history the run built
    s.scale_box(0.985);
    s.rebuild();
    for _ in 0..20 {
        s.step(false);
    }
    s
}

struct Out {
    force: Vec<V4>,
    torque: Vec<V4>,
    pairs: Vec<Pair>,
    springs: Vec<Spring>,
    obs: Vec<PairObs>,
}

/// The kernel's inputs from the state of `s`, with `law` and `radius`.
fn inputs<'a>(s: &'a Sim, law: &'a ContactLaw, radius: &'a [f64], advance: bool) -> Inputs<'a> {
    Inputs {
        law,
        bx: s.bx,
        dt: s.dt,
        le_vel_shift: true,
        advance_history: advance,
        pos: &s.st.pos,
        vel: &s.st.vel,
        omega: &s.st.omega,
        radius,
        uniform: granshear_engine::force::uniform_radius(radius),
    }
}

#[allow(clippy::too_many_arguments)] // the kernel inputs the comparison varies
fn run(
    s: &Sim,
    radius: &[f64],
    (pairs, springs): (&[Pair], &[Spring]),
    simd: u8,
    spec: KernelSpec,
    observe: bool,
    advance: bool,
    law_mod: impl Fn(&mut ContactLaw),
) -> Out {
    let mut law = s.law;
    law_mod(&mut law);
    let n = s.st.len();
    let inp = inputs(s, &law, radius, advance);
    let (mut pairs, mut springs) = (pairs.to_vec(), springs.to_vec());
    let mut obs = vec![PairObs::default(); pairs.len()];
    let mut wrench = vec![Wrench::default(); n];
    run_kernel_with(
        simd,
        spec,
        observe,
        &inp,
        &mut pairs,
        &mut springs,
        &mut obs,
        &mut wrench,
    );
    Out::new(&wrench, pairs, springs, obs)
}

impl Out {
    /// The results of one kernel call: the wrenches split into force and torque rows.
    fn new(wrench: &[Wrench], pairs: Vec<Pair>, springs: Vec<Spring>, obs: Vec<PairObs>) -> Out {
        Out {
            force: wrench.iter().map(|w| w.force).collect(),
            torque: wrench.iter().map(|w| w.torque).collect(),
            pairs,
            springs,
            obs,
        }
    }
}

/// The same bits, or the first particle that differs.
fn same<const K: usize>(a: &[[f64; K]], b: &[[f64; K]], what: &str) {
    assert_eq!(a.len(), b.len());
    if let Some(k) = (0..a.len()).find(|&k| a[k].map(f64::to_bits) != b[k].map(f64::to_bits)) {
        panic!("{what}: particle {k}: scalar {:?}, avx2 {:?}", a[k], b[k]);
    }
}

/// The same observation record, bit for bit: force, separation, overlap and the sliding flag.
fn same_record(p: &PairObs, q: &PairObs, what: &str) {
    assert_eq!(p.f.map(f64::to_bits), q.f.map(f64::to_bits), "{what}");
    assert_eq!(
        p.d.map(f64::to_bits),
        q.d.map(f64::to_bits),
        "separation, {what}"
    );
    assert_eq!(p.overlap.to_bits(), q.overlap.to_bits(), "overlap, {what}");
    assert_eq!(p.sliding, q.sliding, "{what}");
}

#[test]
fn avx2_matches_scalar_bits() {
    matches_scalar_bits(&sheared_dense(700));
}

#[test]
fn avx2_matches_scalar_bits_prefetching() {
    // above force::avx2::PREFETCH_MIN_N = 4096
    matches_scalar_bits(&sheared_dense(4800));
}

fn matches_scalar_bits(s: &Sim) {
    let touching = s.nl.pairs.iter().filter(|p| p.touch).count();
    let springs = s.nl.springs.iter().filter(|p| p.shear != [0.0; 3]).count();
    eprintln!(
        "{} pairs, {touching} touching, {springs} with a spring; avx2 available: {}, avx512f: {}",
        s.nl.pairs.len(),
        std::arch::is_x86_feature_detected!("avx2"),
        std::arch::is_x86_feature_detected!("avx512f")
    );
    assert!(touching > 1000 && springs > 500, "too few contacts to test");
    let mut slid = 0;
    // the scene's equal radii (the loops' uniform-radius instances), and every third particle
    // 3 % larger (the instances that gather radii)
    let poly: Vec<f64> = (s.st.radius.iter().enumerate())
        .map(|(i, &r)| if i % 3 == 0 { 1.03 * r } else { r })
        .collect();
    for radius in [&s.st.radius[..], &poly[..]] {
        for le in [true, false] {
            for observe in [false, true] {
                for advance in [true, false] {
                    for variant in 0..6 {
                        let spec = KernelSpec {
                            fric: true,
                            damp: true,
                            le,
                        };
                        let m = |l: &mut granshear_engine::contact::ContactLaw| match variant {
                            1 => l.tangential.cap_total = false,
                            2 => l.tangential.project = false,
                            4 => l.tangential.spring_only = true,
                            5 => l.torque_j_sign = true,
                            _ => {}
                        };
                        // variant 3: springs turned well out of the tangent plane (the projection's
                        // direct rescale instead of its series)
                        let (pairs, mut springs) = (s.nl.pairs.clone(), s.nl.springs.clone());
                        if variant == 3 {
                            for (_, sp) in pairs.iter().zip(&mut springs).filter(|(p, _)| p.touch) {
                                sp.shear[0] += 1e-4;
                                sp.shear[2] -= 2e-4;
                            }
                        }
                        let list = (&pairs[..], &springs[..]);
                        let a = run(s, radius, list, 0, spec, observe, advance, m);
                        if variant == 5 {
                            // the fault `torque_j_sign` changes the torques, not the forces
                            let c = run(s, radius, list, 0, spec, observe, advance, |_| {});
                            same(&a.force, &c.force, "force under torque_j_sign");
                            assert!(a.torque != c.torque, "torque_j_sign changed no torque");
                        }
                        for level in [1u8, 2] {
                            let b = run(s, radius, list, level, spec, observe, advance, m);
                            let what = format!("level {level} le {le} observe {observe} advance {advance} variant {variant}");
                            same(&a.force, &b.force, &format!("force, {what}"));
                            same(&a.torque, &b.torque, &format!("torque, {what}"));
                            for (p, q) in a.pairs.iter().zip(&b.pairs) {
                                assert_eq!(
                                    (p.i, p.j, p.img, p.touch),
                                    (q.i, q.j, q.img, q.touch),
                                    "{what}"
                                );
                            }
                            for (p, q) in a.springs.iter().zip(&b.springs) {
                                assert_eq!(
                                    p.shear.map(f64::to_bits),
                                    q.shear.map(f64::to_bits),
                                    "spring, {what}"
                                );
                            }
                            if observe {
                                for (p, q) in a.obs.iter().zip(&b.obs) {
                                    same_record(p, q, &what);
                                }
                                slid += a.obs.iter().filter(|o| o.sliding).count();
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(
        slid > 100,
        "too few sliding contacts to test the cap: {slid}"
    );
}

/// Short pair lists: from 0 to 17 pairs (every one of them in a group the SIMD loops fill
/// only partly, the AVX-512 loop's last group read from a padded copy), touching ones and
/// others, give the scalar loop's wrenches, springs, contact flags and observation records bit
/// for bit.
#[test]
fn short_pair_lists_match_scalar_bits() {
    let s = sheared_dense(700);
    let spec = KernelSpec {
        fric: true,
        damp: true,
        le: true,
    };
    // touching pairs and others, interleaved
    type Rec = (Pair, Spring);
    let (touch, apart): (Vec<Rec>, Vec<Rec>) =
        s.nl.with_springs()
            .map(|(p, s)| (*p, *s))
            .partition(|(p, _)| p.touch);
    assert!(
        touch.len() > 20 && apart.len() > 20,
        "too few pairs of either kind"
    );
    let (mixed, mixed_springs): (Vec<Pair>, Vec<Spring>) = (0..18)
        .map(|k| if k % 3 == 2 { apart[k] } else { touch[k] })
        .unzip();
    for len in 0..=17 {
        for observe in [false, true] {
            let pairs = (&mixed[..len], &mixed_springs[..len]);
            let a = run(&s, &s.st.radius, pairs, 0, spec, observe, true, |_| {});
            for level in [1u8, 2] {
                let b = run(&s, &s.st.radius, pairs, level, spec, observe, true, |_| {});
                let what = format!("{len} pairs, level {level}, observe {observe}");
                same(&a.force, &b.force, &format!("force, {what}"));
                same(&a.torque, &b.torque, &format!("torque, {what}"));
                for (k, (p, q)) in a.pairs.iter().zip(&b.pairs).enumerate() {
                    let (ps, qs) = (&a.springs[k], &b.springs[k]);
                    assert_eq!(
                        (p.touch, ps.shear.map(f64::to_bits)),
                        (q.touch, qs.shear.map(f64::to_bits)),
                        "{what}"
                    );
                    // the observation record of every touching pair
                    if observe && p.touch {
                        same_record(&a.obs[k], &b.obs[k], &format!("pair {k}, {what}"));
                    }
                }
                if len > 0 {
                    let moved = a.force.iter().filter(|f| **f != [0.0; 4]).count();
                    assert!(moved >= 2, "{what}: no force from {len} pairs");
                }
            }
        }
    }
}

/// The observation records carry the geometry the observables need (`observe.rs` reads no
/// positions): for every touching pair the separation x_i - x_j - shift of j's image and the
/// overlap r_i + r_j - |d| (|d|^2 by the law's fused dot product), bit for bit as computed
/// from the state; the others get no record.
#[test]
fn observation_records_carry_the_contact_geometry() {
    let s = sheared_dense(700);
    let spec = s.spec;
    let list = (&s.nl.pairs[..], &s.nl.springs[..]);
    let o = run(&s, &s.st.radius, list, 0, spec, true, false, |_| {});
    let mut touching = 0;
    for (p, r) in o.pairs.iter().zip(&o.obs) {
        if !p.touch {
            assert_eq!(*r, PairObs::default(), "pair {} {}", p.i, p.j);
            continue;
        }
        touching += 1;
        let (i, j) = (p.i as usize, p.j as usize);
        let sh = s.bx.image_shift(p.img);
        let d: [f64; 3] = std::array::from_fn(|a| s.st.pos[i][a] - s.st.pos[j][a] - sh[a]);
        let ov = s.st.radius[i] + s.st.radius[j] - granshear_engine::vec3::fdot(d, d).sqrt();
        assert_eq!(r.d.map(f64::to_bits), d.map(f64::to_bits), "pair {i} {j}");
        assert_eq!(r.overlap.to_bits(), ov.to_bits(), "pair {i} {j}");
    }
    assert!(touching > 500, "{touching} touching pairs");
}

/// The scalar loop as a CPU without FMA runs it (`pair_loop_portable`: each fused multiply-add
/// a library call) gives the bits of the dispatched loops (FMA instructions here), for every
/// kernel instance: the law's fused operations are exactly rounded either way.
#[test]
fn portable_scalar_loop_matches_the_fma_loops() {
    use granshear_engine::force::pair_loop_portable;
    let s = sheared_dense(700);
    let n = s.st.len();
    let inp = inputs(&s, &s.law, &s.st.radius, true);
    macro_rules! check {
        ($f:expr, $d:expr, $l:expr) => {{
            let spec = KernelSpec {
                fric: $f,
                damp: $d,
                le: $l,
            };
            let (mut pa, mut pb) = (s.nl.pairs.clone(), s.nl.pairs.clone());
            let (mut sa, mut sb) = (s.nl.springs.clone(), s.nl.springs.clone());
            let (mut oa, mut ob) = (
                vec![PairObs::default(); pa.len()],
                vec![PairObs::default(); pa.len()],
            );
            let (mut wa, mut wb) = (vec![Wrench::default(); n], vec![Wrench::default(); n]);
            pair_loop_portable::<$f, $d, $l, true>(&inp, &mut pa, &mut sa, &mut oa, &mut wa);
            run_kernel_with(2, spec, true, &inp, &mut pb, &mut sb, &mut ob, &mut wb);
            let what = format!("fric {} damp {} le {}", $f, $d, $l);
            let (a, b) = (Out::new(&wa, pa, sa, oa), Out::new(&wb, pb, sb, ob));
            same(&a.force, &b.force, &format!("force, {what}"));
            same(&a.torque, &b.torque, &format!("torque, {what}"));
            assert_eq!(a.pairs, b.pairs, "{what}");
            for (p, q) in a.springs.iter().zip(&b.springs) {
                assert_eq!(
                    p.shear.map(f64::to_bits),
                    q.shear.map(f64::to_bits),
                    "{what}"
                );
            }
            for (p, q) in a.obs.iter().zip(&b.obs) {
                assert_eq!(p.f.map(f64::to_bits), q.f.map(f64::to_bits), "{what}");
                assert_eq!(p.overlap.to_bits(), q.overlap.to_bits(), "{what}");
            }
        }};
    }
    check!(true, true, true);
    check!(true, true, false);
    check!(true, false, true);
    check!(false, true, true);
    check!(false, false, false);
}

/// Random contacts, component by component (slot k of every array is contact k).
struct Contacts {
    d: [Vec<f64>; 3],
    ri: Vec<f64>,
    rj: Vec<f64>,
    vr: [Vec<f64>; 3],
    w: [Vec<f64>; 3],
    spring: [Vec<f64>; 3],
}

/// The law's results for the contacts of [`Contacts`], as bits.
#[derive(Debug, PartialEq)]
struct LawOut {
    f: Vec<[u64; 3]>,
    ti: Vec<[u64; 3]>,
    tj: Vec<[u64; 3]>,
    spring: Vec<[u64; 3]>,
    sliding: Vec<bool>,
}

/// `count` contacts with separations of 0.9-1.0 (radii 0.45-0.55 each, so most overlap),
/// velocities and spins of either sign, and springs: none (every fifth), in the tangent plane
/// with a tiny normal part (the projection's series), or turned well out of it (its direct
/// rescale), of lengths that slide under the Coulomb cap for some and not for others.
fn random_contacts(count: usize, seed: u64) -> Contacts {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut c = Contacts {
        d: Default::default(),
        ri: vec![],
        rj: vec![],
        vr: Default::default(),
        w: Default::default(),
        spring: Default::default(),
    };
    for k in 0..count {
        let mut u: [f64; 3] = std::array::from_fn(|_| rng.gen_range(-1.0..1.0));
        let norm = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt().max(1e-3);
        u = u.map(|x| x / norm);
        let r = rng.gen_range(0.9..1.0);
        // a tangent direction: u x e (e the axis least along u)
        let e = if u[0].abs() < 0.5 {
            [1.0, 0.0, 0.0]
        } else {
            [0.0, 1.0, 0.0]
        };
        let t = [
            u[1] * e[2] - u[2] * e[1],
            u[2] * e[0] - u[0] * e[2],
            u[0] * e[1] - u[1] * e[0],
        ];
        let len = rng.gen_range(0.0..0.08);
        let off = if k % 3 == 0 { 0.3 } else { 1e-5 };
        for a in 0..3 {
            c.d[a].push(r * u[a]);
            c.vr[a].push(rng.gen_range(-0.05..0.05));
            c.w[a].push(rng.gen_range(-0.05..0.05));
            let s = if k % 5 == 0 {
                0.0
            } else {
                len * (t[a] + off * u[a])
            };
            c.spring[a].push(s);
        }
        c.ri.push(rng.gen_range(0.45..0.55));
        c.rj.push(rng.gen_range(0.45..0.55));
    }
    c
}

/// The composed law (`contact::normal_and_overlap`, `LawLanes::trial`, `LawLanes::finish`) on
/// the contacts from slot `k` in lanes `L`, `ld` the width's load of lanes from a slice.
#[inline(always)]
fn law_at<L: Lanes, const FRIC: bool, const DAMP: bool>(
    law: &LawLanes<L>,
    ld: impl Fn(&[f64]) -> L,
    active: L::Mask,
    c: &Contacts,
    k: usize,
) -> PairForce<L> {
    let v3 = |a: &[Vec<f64>; 3]| [ld(&a[0][k..]), ld(&a[1][k..]), ld(&a[2][k..])];
    let (d, ri, rj) = (v3(&c.d), ld(&c.ri[k..]), ld(&c.rj[k..]));
    let (n, overlap) = normal_and_overlap(law.one, d, fdot(d, d), ri, rj);
    let t = law.trial::<FRIC, DAMP>(n, overlap, v3(&c.vr), v3(&c.w), v3(&c.spring), active);
    law.finish::<FRIC, DAMP>(t, ri, rj)
}

impl LawOut {
    fn new() -> LawOut {
        LawOut {
            f: vec![],
            ti: vec![],
            tj: vec![],
            spring: vec![],
            sliding: vec![],
        }
    }

    /// Append `lanes` contacts' results, `get(v, l)` lane l of a vector of lanes.
    fn push<L: Lanes>(
        &mut self,
        pf: &PairForce<L>,
        lanes: usize,
        get: impl Fn(L, usize) -> f64,
        slide: u32,
    ) {
        for l in 0..lanes {
            let b = |v: &[L; 3]| std::array::from_fn(|a| get(v[a], l).to_bits());
            self.f.push(b(&pf.f));
            self.ti.push(b(&pf.ti));
            self.tj.push(b(&pf.tj));
            self.spring.push(b(&pf.spring));
            self.sliding.push(slide & (1 << l) != 0);
        }
    }
}

fn law_scalar<const FRIC: bool, const DAMP: bool>(
    law: &ContactLaw,
    c: &Contacts,
    adv: bool,
) -> LawOut {
    let lw = law.scalar(0.01, adv);
    let mut out = LawOut::new();
    for k in 0..c.ri.len() {
        let pf = law_at::<f64, FRIC, DAMP>(&lw, |s| s[0], true, c, k);
        out.push(&pf, 1, |v, _| v, pf.sliding as u32);
    }
    out
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn law_avx2<const FRIC: bool, const DAMP: bool>(
    law: &ContactLaw,
    c: &Contacts,
    adv: bool,
) -> LawOut {
    use granshear_engine::lanes::{F64x4, M4};
    use std::arch::x86_64::*;
    let lw = unsafe { law.lanes::<F64x4>(0.01, adv) };
    let all = M4(_mm256_castsi256_pd(_mm256_set1_epi64x(-1)));
    let ld = |s: &[f64]| F64x4(unsafe { _mm256_loadu_pd(s.as_ptr()) });
    let get = |v: F64x4, l: usize| {
        let mut a = [0.0; 4];
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v.0) };
        a[l]
    };
    let mut out = LawOut::new();
    for k in (0..c.ri.len()).step_by(4) {
        let pf = law_at::<F64x4, FRIC, DAMP>(&lw, ld, all, c, k);
        out.push(&pf, 4, get, pf.sliding.bits());
    }
    out
}

/// # Safety
/// The CPU must support AVX-512F.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f")]
unsafe fn law_avx512<const FRIC: bool, const DAMP: bool>(
    law: &ContactLaw,
    c: &Contacts,
    adv: bool,
) -> LawOut {
    use granshear_engine::lanes::{F64x8, M8};
    use std::arch::x86_64::*;
    let lw = unsafe { law.lanes::<F64x8>(0.01, adv) };
    let ld = |s: &[f64]| F64x8(unsafe { _mm512_loadu_pd(s.as_ptr()) });
    let get = |v: F64x8, l: usize| {
        let mut a = [0.0; 8];
        unsafe { _mm512_storeu_pd(a.as_mut_ptr(), v.0) };
        a[l]
    };
    let mut out = LawOut::new();
    for k in (0..c.ri.len()).step_by(8) {
        let pf = law_at::<F64x8, FRIC, DAMP>(&lw, ld, M8(0xff), c, k);
        out.push(&pf, 8, get, pf.sliding.bits());
    }
    out
}

/// The law itself, apart from the loops' packing: on random contacts the f64, four-lane and
/// eight-lane instances of the one generic definition give the same bits (force, torques,
/// spring, sliding), for both Coulomb-cap conventions, both sliding rules, with and without
/// the projection and the spring's advance, with and without friction and dashpots, with the
/// linear and the Hertzian normal force (the latter where the projection is off). Where
/// the CPU lacks AVX2 or AVX-512F that width is skipped (and said).
#[test]
fn law_lanes_match_scalar_bits_on_random_contacts() {
    let c = random_contacts(4096, 5);
    let mut slid = 0;
    for cap_total in [true, false] {
        for spring_only in [false, true] {
            for project in [true, false] {
                for adv in [true, false] {
                    let law = ContactLaw {
                        kn: 1.0,
                        gamma_n: 0.4,
                        normal: if project {
                            NormalModel::Linear
                        } else {
                            NormalModel::Hertz
                        },
                        tangential: TangentialLaw::new(
                            2.0 / 7.0,
                            0.15,
                            0.3,
                            cap_total,
                            spring_only,
                            project,
                        )
                        .unwrap(),
                        // the wrong sign of the torque on j (the deliberate fault) in half the cases
                        torque_j_sign: !cap_total,
                    };
                    let what = format!("cap_total {cap_total} spring_only {spring_only} project {project} advance {adv}");
                    macro_rules! widths {
                        ($f:expr, $d:expr) => {{
                            let a = law_scalar::<$f, $d>(&law, &c, adv);
                            #[cfg(target_arch = "x86_64")]
                            {
                                if std::arch::is_x86_feature_detected!("avx2")
                                    && std::arch::is_x86_feature_detected!("fma")
                                {
                                    // SAFETY: the CPU has AVX2 and FMA
                                    let b = unsafe { law_avx2::<$f, $d>(&law, &c, adv) };
                                    assert!(a == b, "AVX2 lanes, fric {} damp {}, {what}", $f, $d);
                                } else {
                                    eprintln!("no AVX2: four lanes not checked");
                                }
                                if std::arch::is_x86_feature_detected!("avx512f") {
                                    // SAFETY: the CPU has AVX-512F (and AVX2, FMA)
                                    let b = unsafe { law_avx512::<$f, $d>(&law, &c, adv) };
                                    assert!(
                                        a == b,
                                        "AVX-512 lanes, fric {} damp {}, {what}",
                                        $f,
                                        $d
                                    );
                                } else {
                                    eprintln!("no AVX-512F: eight lanes not checked");
                                }
                            }
                            a
                        }};
                    }
                    let a = widths!(true, true);
                    slid += a.sliding.iter().filter(|&&s| s).count();
                    widths!(true, false);
                    widths!(false, true);
                }
            }
        }
    }
    assert!(slid > 10_000, "too few sliding contacts: {slid}");
}
