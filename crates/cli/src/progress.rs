//! The terminal's progress report, one for runs, sweeps and reproductions: a bar on a
//! terminal (steps, items done, ETA), the libraries' plain lines otherwise.

use indicatif::{ProgressBar, ProgressStyle};
use polytube_runs::progress::{LineProgress, Progress, ProgressFactory};
use std::io::IsTerminal;

/// Makes a progress bar when standard error is a terminal and progress is enabled, else plain
/// lines.
#[derive(Debug, Default, Clone, Copy)]
pub struct Terminal {
    /// Print finished items' lines (summaries of replicas) through the report; off for
    /// `polytube run`, which prints its summaries on standard output at the end.
    pub quiet_items: bool,
}

/// A bar with the plain-line report behind it (for the counts).
struct Bar {
    bar: Option<ProgressBar>,
    lines: LineProgress,
    quiet_items: bool,
}

impl ProgressFactory for Terminal {
    fn start(&self, total_steps: u64, items: usize, enabled: bool) -> Box<dyn Progress + '_> {
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::new(total_steps.max(1));
            let template = if items > 1 {
                "{bar:40.cyan/blue} {msg}  {pos}/{len} steps  {per_sec}  ETA {eta}"
            } else {
                "{bar:40.cyan/blue} {pos}/{len} steps  {per_sec}  ETA {eta}"
            };
            if let Ok(style) = ProgressStyle::with_template(template) {
                b.set_style(style);
            }
            if items > 1 {
                b.set_message(format!("0/{items} done"));
            }
            b
        });
        Box::new(Bar {
            bar,
            lines: LineProgress::new(total_steps, items, enabled),
            quiet_items: self.quiet_items,
        })
    }
}

impl Progress for Bar {
    fn steps(&self, n: u64) {
        match &self.bar {
            Some(b) => {
                self.lines.count(n);
                b.inc(n);
            }
            None => self.lines.steps(n),
        }
    }

    fn line(&self, text: &str) {
        match &self.bar {
            Some(b) => b.println(text),
            None => self.lines.line(text),
        }
    }

    fn item_done(&self, text: &str) {
        if self.quiet_items {
            self.lines.count_item();
            return;
        }
        match &self.bar {
            Some(b) => {
                let k = self.lines.count_item();
                let (_, total) = self.lines.items();
                b.set_message(format!("{k}/{total} done"));
                b.println(format!("[{k}/{total}] {text}"));
            }
            None => self.lines.item_done(text),
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
