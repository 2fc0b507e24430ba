//! How a long job reports its progress: steps done, message lines, items (replicas or
//! sweep points) finished.
//!
//! The libraries never draw a progress bar themselves: they call a [`Progress`] made by
//! the [`ProgressFactory`] they are given. [`Lines`] prints a plain line every 10 s (the
//! default for programs and logs), [`Silent`] prints nothing; the command line brings a
//! terminal bar of its own.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// The progress of one job of `total` steps over `items` items.
pub trait Progress: Sync {
    /// `n` more steps (replica-steps) are done.
    fn steps(&self, n: u64);
    /// A message line (printed above a bar, if there is one).
    fn line(&self, text: &str);
    /// One more item finished; `text` says how it went.
    fn item_done(&self, text: &str);
    /// The job is over: clear what needs clearing.
    fn finish(&self) {}
}

/// Makes the [`Progress`] of a job.
pub trait ProgressFactory: Sync {
    /// A progress report for `total_steps` steps over `items` items; `enabled` is the
    /// run's `output.progress` (messages of finished items are printed regardless).
    fn start(&self, total_steps: u64, items: usize, enabled: bool) -> Box<dyn Progress + '_>;
}

/// Plain lines on standard error: steps every 10 s (when enabled), finished items always.
#[derive(Debug, Default, Clone, Copy)]
pub struct Lines;

/// No output at all.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;

impl ProgressFactory for Lines {
    fn start(&self, total_steps: u64, items: usize, enabled: bool) -> Box<dyn Progress + '_> {
        Box::new(LineProgress::new(total_steps, items, enabled))
    }
}

impl ProgressFactory for Silent {
    fn start(&self, _: u64, _: usize, _: bool) -> Box<dyn Progress + '_> {
        Box::new(SilentProgress)
    }
}

struct SilentProgress;

impl Progress for SilentProgress {
    fn steps(&self, _: u64) {}
    fn line(&self, _: &str) {}
    fn item_done(&self, _: &str) {}
}

/// The plain-line report of [`Lines`], public so that a terminal report can fall back on
/// it when standard error is not a terminal.
#[derive(Debug)]
pub struct LineProgress {
    total: u64,
    done: AtomicU64,
    items_total: usize,
    items: AtomicUsize,
    last_line: Mutex<Instant>,
    start: Instant,
    enabled: bool,
}

impl LineProgress {
    /// A report of `total` steps over `items` items; step lines only when `enabled`.
    pub fn new(total: u64, items: usize, enabled: bool) -> LineProgress {
        LineProgress {
            total,
            done: AtomicU64::new(0),
            items_total: items,
            items: AtomicUsize::new(0),
            last_line: Mutex::new(Instant::now()),
            start: Instant::now(),
            enabled,
        }
    }

    /// Items finished so far, and their total.
    pub fn items(&self) -> (usize, usize) {
        (self.items.load(Ordering::Relaxed), self.items_total)
    }

    /// Counts `n` steps; returns the steps done so far.
    pub fn count(&self, n: u64) -> u64 {
        self.done.fetch_add(n, Ordering::Relaxed) + n
    }

    /// Counts one finished item; returns how many are done.
    pub fn count_item(&self) -> usize {
        self.items.fetch_add(1, Ordering::Relaxed) + 1
    }
}

impl Progress for LineProgress {
    fn steps(&self, n: u64) {
        let done = self.count(n);
        if !self.enabled {
            return;
        }
        let mut last = self.last_line.lock().unwrap_or_else(|p| p.into_inner());
        if last.elapsed().as_secs_f64() >= 10.0 || done == self.total {
            *last = Instant::now();
            let el = self.start.elapsed().as_secs_f64();
            let rate = done as f64 / el.max(1e-9);
            let eta = self.total.saturating_sub(done) as f64 / rate.max(1e-9);
            let finished = self.items.load(Ordering::Relaxed);
            let items = if self.items_total > 1 && finished > 0 {
                format!("{finished}/{} done, ", self.items_total)
            } else {
                String::new()
            };
            eprintln!(
                "progress: {items}{done}/{} steps ({:.1} %), {rate:.0} steps/s, ETA {eta:.0} s",
                self.total,
                100.0 * done as f64 / self.total.max(1) as f64
            );
        }
    }

    fn line(&self, text: &str) {
        eprintln!("{text}");
    }

    fn item_done(&self, text: &str) {
        let k = self.count_item();
        if !text.is_empty() {
            eprintln!("[{k}/{}] {text}", self.items_total);
        }
    }
}
