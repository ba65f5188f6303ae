//! Progress reporting for long stages (indicatif): fraction done, integration steps per second
//! and time left on stderr, and nothing at all when stderr is not a terminal or progress is off.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar over `total` steps labelled `label`; hidden unless `enabled` and stderr is a TTY.
    pub fn new(total: u64, label: &str, enabled: bool) -> Progress {
        if !enabled || !std::io::stderr().is_terminal() || total == 0 {
            return Progress { bar: None };
        }
        let bar = ProgressBar::new(total);
        let style = ProgressStyle::with_template(
            "{prefix:>12} [{bar:30}] {percent:>3}% {msg} {rate} ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .with_key(
            "rate",
            |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.0} steps/s", s.per_sec());
            },
        )
        .progress_chars("=> ");
        bar.set_style(style);
        bar.set_prefix(label.to_string());
        Progress { bar: Some(bar) }
    }
    /// Set the position (steps done) and a message (e.g. the strain reached).
    pub fn set(&self, done: u64, msg: impl FnOnce() -> String) {
        if let Some(b) = &self.bar {
            b.set_position(done);
            b.set_message(msg());
        }
    }
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
