//! A persistent team of worker threads for the per-step parallel force loop.
//!
//! Why not a rayon pool: a step lasts about a millisecond, and rayon's workers go to sleep
//! between parallel sections; waking a sleeping vCPU cost about 0.4 ms of every 1 ms step on
//! the benchmark machine, so two threads were slower than one (reference/perf/THROUGHPUT.md).
//! The team's workers instead spin on an epoch counter between jobs, as MPI ranks busy-wait,
//! and yield the core after a while without work (a run that is between steps for long, e.g.
//! writing output, does not keep a core hot for ever).
//!
//! [`Team::run`] calls `job(k)` for every k in 0..threads: k = 0 on the calling thread, the
//! others on the workers, and returns when all have finished. Which thread runs which k is
//! fixed, so results that depend only on k are deterministic. A job must not panic (the pair
//! kernel does not); a panicking worker aborts the process rather than hang the caller.

use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Spins between checks before a waiting thread starts yielding its core.
const SPINS_BEFORE_YIELD: u32 = 1 << 16;

type Job = dyn Fn(usize) + Sync;

struct Shared {
    /// Incremented by `run` to start a job; workers wait for it to change.
    epoch: AtomicU64,
    /// Workers that finished the current job.
    done: AtomicUsize,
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

fn wait_until(mut ready: impl FnMut() -> bool) {
    let mut spins = 0u32;
    while !ready() {
        if spins < SPINS_BEFORE_YIELD {
            spins += 1;
            std::hint::spin_loop();
        } else {
            std::thread::yield_now();
        }
    }
}

impl Team {
    /// A team of `threads` (>= 2) members: the caller and `threads - 1` workers.
    pub fn new(threads: usize) -> std::io::Result<Team> {
        let shared = Arc::new(Shared {
            epoch: AtomicU64::new(0),
            done: AtomicUsize::new(0),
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
                        wait_until(|| {
                            sh.stop.load(Ordering::Acquire)
                                || sh.epoch.load(Ordering::Acquire) != seen
                        });
                        if sh.stop.load(Ordering::Acquire) {
                            return;
                        }
                        seen = sh.epoch.load(Ordering::Acquire);
                        let words = [
                            sh.job[0].load(Ordering::Acquire),
                            sh.job[1].load(Ordering::Acquire),
                        ];
                        // SAFETY: `run` stored a valid `&Job` in these two words before it
                        // advanced the epoch, and does not return (so the job outlives this
                        // call) until every worker has counted itself in `done`.
                        let job: &Job = unsafe { std::mem::transmute::<[usize; 2], &Job>(words) };
                        let guard = AbortOnPanic;
                        job(k);
                        std::mem::forget(guard);
                        sh.done.fetch_add(1, Ordering::AcqRel);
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

    /// Run `job(k)` for k in 0..threads (k = 0 here, the rest on the workers) and wait for all.
    pub fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let sh = &self.shared;
        // SAFETY: erasing the lifetime is sound because this function does not return before
        // every worker has finished with the job (the wait on `done` below).
        let words = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), [usize; 2]>(job) };
        sh.job[0].store(words[0], Ordering::Release);
        sh.job[1].store(words[1], Ordering::Release);
        sh.done.store(0, Ordering::Release);
        sh.epoch.fetch_add(1, Ordering::AcqRel);
        job(0);
        let workers = self.threads - 1;
        wait_until(|| sh.done.load(Ordering::Acquire) == workers);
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
    fn every_member_runs_once_per_job_with_its_index() {
        let team = Team::new(3).unwrap();
        for round in 0..1000u64 {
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
        team.run(&|k| {
            let s: f64 = input[k * 500..(k + 1) * 500].iter().sum();
            out[k].store(s.to_bits(), Ordering::Relaxed);
        });
        let a = f64::from_bits(out[0].load(Ordering::Relaxed));
        let b = f64::from_bits(out[1].load(Ordering::Relaxed));
        assert_eq!(a + b, 499500.0);
    }
}
