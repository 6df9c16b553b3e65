//! Progress bars of long runs: shown on a terminal only, and only once a run has lasted about
//! a second (a short run prints nothing), with the time left.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How long a run goes on before its bar appears.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// A progress bar on stderr that appears after `SHOW_AFTER` if stderr is a terminal.
/// It may be shared between threads (map points run in parallel).
#[derive(Debug)]
pub struct Progress {
    bar: ProgressBar,
    start: Instant,
    shown: AtomicBool,
    terminal: bool,
}

impl Progress {
    /// A hidden bar of `len` units of `what`.
    pub fn new(len: u64, what: &str) -> Self {
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
        let style = ProgressStyle::with_template(
            "{msg} [{bar:40}] {percent}% ({elapsed} elapsed, about {eta} left)",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_message(what.to_string());
        Self {
            bar,
            start: Instant::now(),
            shown: AtomicBool::new(false),
            terminal: std::io::stderr().is_terminal(),
        }
    }

    fn show_if_due(&self) {
        if self.terminal
            && !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() >= SHOW_AFTER
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    /// Sets the position; shows the bar once the run has lasted long enough.
    pub fn set(&self, pos: u64) {
        self.show_if_due();
        self.bar.set_position(pos);
    }

    /// Advances the position by `n`.
    pub fn inc(&self, n: u64) {
        self.show_if_due();
        self.bar.inc(n);
    }

    /// Changes the message shown before the bar.
    pub fn set_message(&self, what: &str) {
        self.bar.set_message(what.to_string());
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
