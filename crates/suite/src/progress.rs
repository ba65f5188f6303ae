//! The overall progress line of `validate` (local executor): preparations and runs done out of
//! planned, and an ETA. Each work item is weighed by its planned cost: its particle-steps
//! ([`Work::particle_steps`]) at its code's throughput ([`Throughputs`]), so that a LAMMPS run
//! counts for more than a granshear run of the same scene. Before any work has finished the ETA
//! is the plan's (the planned CPU seconds left, spread over the workers); after, it is the
//! planned cost left at the rate measured when work last finished (planned cost finished per
//! second of wall time until then), counting down until the next finish; this takes the
//! machine's real speed and load into account. Drawn with indicatif on stderr, and not
//! at all with `--quiet` or when stderr is not a terminal; while it is shown, the suite's log
//! lines are printed above it.

use crate::work::{Throughputs, Work};
use indicatif::{ProgressBar, ProgressState, ProgressStyle};
use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// What is planned and what is done, in counts and in planned CPU seconds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tally {
    pub preps: (usize, usize),
    pub runs: (usize, usize),
    /// (done, total) planned CPU seconds.
    pub cpu: (f64, f64),
    /// Wall seconds from the start to the last finished work.
    pub last: f64,
}

impl Tally {
    /// Seconds left after `elapsed` seconds on `jobs` workers; None when nothing is left to
    /// estimate from.
    pub fn eta(&self, elapsed: f64, jobs: usize) -> Option<f64> {
        let (done, total) = self.cpu;
        if total <= done {
            return Some(0.0);
        }
        if done > 0.0 && self.last > 0.0 {
            return Some(((total - done) * self.last / done - (elapsed - self.last)).max(0.0));
        }
        let left = total - done;
        let items = (self.preps.1 - self.preps.0) + (self.runs.1 - self.runs.0);
        (left > 0.0).then(|| (left / jobs.clamp(1, items.max(1)) as f64 - elapsed).max(0.0))
    }
    /// "prep 2/2, runs 3/10".
    pub fn counts(&self) -> String {
        let mut s = String::new();
        if self.preps.1 > 0 {
            s = format!("prep {}/{}, ", self.preps.0, self.preps.1);
        }
        s + &format!("runs {}/{}", self.runs.0, self.runs.1)
    }
}

fn hms(s: f64) -> String {
    let s = s.round() as u64;
    match (s / 3600, (s / 60) % 60, s % 60) {
        (0, 0, x) => format!("{x}s"),
        (0, m, x) => format!("{m}m {x:02}s"),
        (h, m, _) => format!("{h}h {m:02}m"),
    }
}

/// The progress line; every method does nothing when it is hidden.
pub struct SuiteProgress {
    bar: Option<ProgressBar>,
    tally: Arc<Mutex<Tally>>,
    rates: Throughputs,
    start: std::time::Instant,
}

impl SuiteProgress {
    /// A line over `preps` and `runs`; hidden unless `enabled` and stderr is a terminal.
    pub fn new(
        enabled: bool,
        preps: &[Work],
        runs: &[Work],
        rates: Throughputs,
        jobs: usize,
    ) -> SuiteProgress {
        let all = || preps.iter().chain(runs);
        let tally = Tally {
            preps: (0, preps.len()),
            runs: (0, runs.len()),
            cpu: (0.0, all().map(|w| rates.cpu_seconds(w)).sum()),
            last: 0.0,
        };
        let tally = Arc::new(Mutex::new(tally));
        let shown =
            enabled && std::io::stderr().is_terminal() && !(preps.is_empty() && runs.is_empty());
        let bar = shown.then(|| {
            let b = ProgressBar::new(1000);
            let t = tally.clone();
            let style = ProgressStyle::with_template("suite [{elapsed_precise}] [{bar:30}] {left}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .with_key(
                    "left",
                    move |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let t = t.lock().unwrap_or_else(|e| e.into_inner());
                        let eta = t
                            .eta(s.elapsed().as_secs_f64(), jobs)
                            .map(hms)
                            .unwrap_or_else(|| "?".into());
                        let _ = write!(w, "{}, ETA {eta}", t.counts());
                    },
                )
                .progress_chars("=> ");
            b.set_style(style);
            b.enable_steady_tick(Duration::from_secs(1));
            b
        });
        SuiteProgress {
            bar,
            tally,
            rates,
            start: std::time::Instant::now(),
        }
    }

    /// Count `w` as finished (done or failed).
    pub fn done(&self, w: &Work) {
        let mut t = self.tally.lock().unwrap_or_else(|e| e.into_inner());
        match w {
            Work::Prepare { .. } => t.preps.0 += 1,
            Work::Run { .. } => t.runs.0 += 1,
        }
        t.cpu.0 += self.rates.cpu_seconds(w);
        t.last = self.start.elapsed().as_secs_f64();
        if let Some(b) = &self.bar {
            let f = if t.cpu.1 > 0.0 {
                t.cpu.0 / t.cpu.1
            } else {
                1.0
            };
            b.set_position((1000.0 * f).round() as u64);
        }
    }

    /// Print a line above the bar (or on stderr when hidden); false when hidden.
    pub fn println(&self, line: &str) -> bool {
        match &self.bar {
            Some(b) => {
                b.println(line);
                true
            }
            None => false,
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_from_the_plan_then_from_the_measured_rate() {
        let mut t = Tally {
            preps: (0, 1),
            runs: (0, 3),
            cpu: (0.0, 80.0),
            last: 0.0,
        };
        // nothing finished: 80 planned CPU seconds over 2 workers, 10 s already elapsed
        assert_eq!(t.eta(10.0, 2), Some(30.0));
        // more workers than items left: the items bound the parallelism
        assert_eq!(t.eta(0.0, 16), Some(20.0));
        // a quarter of the planned cost done in 50 s: 150 s left, counting down
        t.preps.0 = 1;
        t.cpu.0 = 20.0;
        t.last = 50.0;
        assert_eq!(t.eta(50.0, 2), Some(150.0));
        assert_eq!(t.eta(80.0, 2), Some(120.0));
        assert_eq!(t.eta(500.0, 2), Some(0.0));
        assert_eq!(t.counts(), "prep 1/1, runs 0/3");
        t.cpu.0 = 80.0;
        assert_eq!(t.eta(70.0, 2), Some(0.0));
        assert_eq!(hms(3725.0), "1h 02m");
        assert_eq!(hms(125.0), "2m 05s");
    }
}
