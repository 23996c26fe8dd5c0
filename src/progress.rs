//! Progress display for the CLI: a spinner per stage on a terminal, log lines always.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// A running stage: shows a spinner (hidden when stderr is not a terminal) and logs what
/// the stage did and how long it took when finished.
pub struct Stage {
    bar: ProgressBar,
    name: &'static str,
    start: Instant,
}

impl Stage {
    pub fn start(name: &'static str) -> Stage {
        let bar = ProgressBar::new_spinner();
        bar.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("valid template"));
        bar.set_message(name);
        bar.enable_steady_tick(Duration::from_millis(100));
        Stage { bar, name, start: Instant::now() }
    }

    /// Ends the stage with a summary line; returns its duration in seconds.
    pub fn finish(self, summary: impl std::fmt::Display) -> f64 {
        self.bar.finish_and_clear();
        let secs = self.start.elapsed().as_secs_f64();
        log::info!("{}: {summary} ({secs:.2} s)", self.name);
        secs
    }
}
