//! A persistent team of worker threads for the per-step parallel phases of a step.
//!
//! Why not a rayon pool: a step lasts about a millisecond, and rayon's workers go to sleep
//! between parallel sections; waking a sleeping vCPU cost about 0.4 ms of every 1 ms step on
//! the benchmark machine, so two threads were slower than one (reference/perf/THROUGHPUT.md).
//! The team's workers instead spin between jobs, as MPI ranks busy-wait, and yield the core
//! after a while without work (a run that is between steps for long, e.g. writing output, does
//! not keep a core hot for ever).
//!
//! [`Team::run`] calls `job(k)` exactly once for every *part* k in 0..threads and returns when
//! all parts are done. Parts are claimed by whichever member is free, the caller from the
//! bottom (part 0 first) and the workers from the top, so that with two threads each member
//! runs the same part every step and keeps that part's particles in its own cache; a worker
//! that the operating system has not scheduled (a loaded machine) leaves its part to the
//! caller instead of making everyone wait for it. Results must therefore depend only on k,
//! never on which thread ran it: then they are deterministic for a given thread count. A step
//! is a few such jobs (integrate, pair loop, reduce) with the serial decisions between them on
//! the caller.
//! A job must not panic (the kernels do not); a panicking worker aborts the process rather than
//! hang the caller.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Spins between checks before a waiting worker starts yielding its core (about 1-4 ms).
const SPINS_BEFORE_YIELD: u32 = 1 << 16;
/// Spins of the caller waiting for a part a worker is running, before it yields (tens of us:
/// a worker that stops running mid-part has been preempted, and the caller's core helps it
/// only by being given away).
const CALLER_SPINS_BEFORE_YIELD: u32 = 1 << 10;

/// [`Shared::state`] holds the job number in its high 32 bits and the unclaimed parts
/// `lo..hi` of that job in two 16-bit fields (`lo` in bits 16..32, `hi` in bits 0..16).
const PART_BITS: u32 = 16;
const PART_MASK: u64 = (1 << PART_BITS) - 1;
const NUMBER_SHIFT: u32 = 2 * PART_BITS;

type Job = dyn Fn(usize) + Sync;

/// A value on a cache line of its own (the counters are written by different threads).
#[repr(align(128))]
struct Line<T>(T);

struct Shared {
    /// (job number, lo, hi): parts lo..hi of job `number` are unclaimed. A new job stores
    /// (number + 1, 0, parts). The caller claims from the bottom, (n, k, hi) -> (n, k + 1, hi),
    /// and the workers from the top, (n, lo, k + 1) -> (n, lo, k): with two threads each member
    /// runs its own part every step (and keeps its particles in its own cache), unless one is
    /// late and the other takes its part. A claim can only succeed for the job it read the
    /// pointer of (numbers do not repeat within 2^32 jobs).
    state: Line<AtomicU64>,
    /// Parts of the current job that are finished.
    done: Line<AtomicUsize>,
    stop: AtomicBool,
    /// The current job, valid while a `run` is in progress (a fat pointer stored as two words).
    job: [AtomicUsize; 2],
}

/// The worker threads (threads - 1 of them; the caller is the first member).
pub struct Team {
    threads: usize,
    shared: Arc<Shared>,
    handles: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Team")
            .field("threads", &self.threads)
            .finish()
    }
}

fn wait_until(limit: u32, mut ready: impl FnMut() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < limit {
            spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

impl Shared {
    /// Claim and run parts of the job numbered `number` until none is left, from the bottom
    /// (the caller) or the top (the workers).
    fn work(&self, number: u64, from_top: bool) {
        let mut s = self.state.0.load(Ordering::Acquire);
        loop {
            let (lo, hi) = ((s >> PART_BITS) & PART_MASK, s & PART_MASK);
            if s >> NUMBER_SHIFT != number || lo >= hi {
                return;
            }
            let (k, next) = if from_top {
                (hi - 1, s - 1)
            } else {
                (lo, s + (1 << PART_BITS))
            };
            let words = [
                self.job[0].load(Ordering::Acquire),
                self.job[1].load(Ordering::Acquire),
            ];
            match self
                .state
                .0
                .compare_exchange_weak(s, next, Ordering::AcqRel, Ordering::Acquire)
            {
                Ok(_) => {
                    // SAFETY: the claim succeeded on (number, lo, hi), so the job was not
                    // replaced since `state` read `number` (a new job is published only after
                    // every part of this one is done, and this part was not); `run` stored a
                    // valid `&Job` in these words before publishing `number` and does not return
                    // (so the job outlives this call) until `done` counts every part.
                    let job: &Job = unsafe { std::mem::transmute::<[usize; 2], &Job>(words) };
                    let guard = AbortOnPanic;
                    job(k as usize);
                    std::mem::forget(guard);
                    self.done.0.fetch_add(1, Ordering::AcqRel);
                    s = self.state.0.load(Ordering::Acquire);
                }
                Err(now) => s = now,
            }
        }
    }
}

impl Team {
    /// A team of `threads` (2 ..= 65535) members: the caller and `threads - 1` workers.
    pub fn new(threads: usize) -> std::io::Result<Team> {
        if !(2..=PART_MASK as usize).contains(&threads) {
            return Err(std::io::Error::other(format!(
                "a force team of {threads} threads: allowed 2 ..= {PART_MASK}"
            )));
        }
        let shared = Arc::new(Shared {
            // job 0 is "done": no part left to claim (lo = hi = 0)
            state: Line(AtomicU64::new(0)),
            done: Line(AtomicUsize::new(0)),
            stop: AtomicBool::new(false),
            job: [AtomicUsize::new(0), AtomicUsize::new(0)],
        });
        let mut handles = Vec::new();
        for k in 1..threads {
            let sh = Arc::clone(&shared);
            let h = std::thread::Builder::new()
                .name(format!("granshear-force-{k}"))
                .spawn(move || {
                    let mut seen = 0u64;
                    loop {
                        let mut s = 0;
                        wait_until(SPINS_BEFORE_YIELD, || {
                            s = sh.state.0.load(Ordering::Acquire);
                            sh.stop.load(Ordering::Acquire) || s >> NUMBER_SHIFT != seen
                        });
                        if sh.stop.load(Ordering::Acquire) {
                            return;
                        }
                        seen = s >> NUMBER_SHIFT;
                        sh.work(seen, true);
                    }
                })?;
            handles.push(h);
        }
        Ok(Team {
            threads,
            shared,
            handles,
        })
    }

    /// Number of parts of a job (= members: the caller and the workers).
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Run `job(k)` once for every k in 0..threads, on whichever members claim the parts (this
    /// thread included), and wait for all.
    pub fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let sh = &self.shared;
        // SAFETY: erasing the lifetime is sound because this function does not return before
        // every part has finished (the wait on `done` below), and no part of this job can be
        // claimed after that (the next job has a new number).
        let words = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), [usize; 2]>(job) };
        let number = ((sh.state.0.load(Ordering::Relaxed) >> NUMBER_SHIFT) + 1) & u32::MAX as u64;
        sh.job[0].store(words[0], Ordering::Release);
        sh.job[1].store(words[1], Ordering::Release);
        sh.done.0.store(0, Ordering::Release);
        let parts = self.threads;
        sh.state
            .0
            .store((number << NUMBER_SHIFT) | parts as u64, Ordering::Release);
        sh.work(number, false);
        wait_until(CALLER_SPINS_BEFORE_YIELD, || {
            sh.done.0.load(Ordering::Acquire) == parts
        });
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::Release);
        for h in self.handles.drain(..) {
            let _ = h.join();
        }
    }
}

/// Aborts the process if dropped during unwinding: a worker that panicked would otherwise leave
/// the caller of [`Team::run`] waiting for ever.
struct AbortOnPanic;

impl Drop for AbortOnPanic {
    fn drop(&mut self) {
        eprintln!("granshear: a force thread panicked; aborting");
        std::process::abort();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn every_part_runs_once_per_job() {
        let team = Team::new(3).unwrap();
        for round in 0..2000u64 {
            let seen = Mutex::new(Vec::new());
            team.run(&|k| seen.lock().unwrap().push((k, round)));
            let mut v = seen.into_inner().unwrap();
            v.sort();
            assert_eq!(v, vec![(0, round), (1, round), (2, round)]);
        }
    }

    #[test]
    fn jobs_see_borrowed_data_and_write_disjoint_slots() {
        let team = Team::new(2).unwrap();
        let input: Vec<f64> = (0..1000).map(|i| i as f64).collect();
        let out: Vec<AtomicU64> = (0..2).map(|_| AtomicU64::new(0)).collect();
        for _ in 0..100 {
            team.run(&|k| {
                let s: f64 = input[k * 500..(k + 1) * 500].iter().sum();
                out[k].store(s.to_bits(), Ordering::Relaxed);
            });
            let a = f64::from_bits(out[0].load(Ordering::Relaxed));
            let b = f64::from_bits(out[1].load(Ordering::Relaxed));
            assert_eq!((a, b), (124750.0, 374750.0));
        }
    }

    #[test]
    fn consecutive_jobs_see_each_others_writes() {
        // a job's writes are visible to the next job's parts, whoever runs them
        let team = Team::new(2).unwrap();
        let cells: Vec<AtomicU64> = (0..2).map(|_| AtomicU64::new(0)).collect();
        for round in 1..3000u64 {
            team.run(&|k| cells[k].store(round, Ordering::Relaxed));
            team.run(&|k| {
                let other = cells[1 - k].load(Ordering::Relaxed);
                assert_eq!(other, round);
            });
        }
    }

    #[test]
    fn too_many_threads_is_an_error() {
        assert!(Team::new(1).is_err());
        assert!(Team::new(1 << 20).is_err());
    }
}
