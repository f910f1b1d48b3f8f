//! Terminal progress bars (indicatif) for the library's [`Progress`] reports; `--quiet` (or a
//! non-terminal stderr) silences them.

use std::sync::Arc;

use indicatif::{ProgressBar, ProgressStyle};

use crate::progress::{Progress, Reporter, Task};

/// Draws every task as a bar (or spinner) on stderr.
#[derive(Clone, Copy, Debug, Default)]
pub struct TerminalBars;

/// The progress the commands report: terminal bars, or hidden ones when `quiet`.
pub fn terminal(quiet: bool) -> Progress {
    if quiet {
        Progress::hidden()
    } else {
        Progress::to(Arc::new(TerminalBars))
    }
}

impl Reporter for TerminalBars {
    fn bar(&self, len: u64, what: &str) -> Box<dyn Task> {
        let bar = ProgressBar::new(len);
        let style =
            ProgressStyle::with_template("{msg:>14} [{bar:40}] {pos}/{len} {elapsed}<{eta}")
                .expect("template is valid")
                .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(what.to_string());
        Box::new(Drawn(bar))
    }

    fn spinner(&self, what: &str) -> Box<dyn Task> {
        let bar = ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
        bar.set_message(what.to_string());
        Box::new(Drawn(bar))
    }
}

/// One indicatif bar.
struct Drawn(ProgressBar);

impl Task for Drawn {
    fn inc(&self, steps: u64) {
        self.0.inc(steps);
    }

    fn set_position(&self, position: u64) {
        self.0.set_position(position);
    }

    fn set_message(&self, message: String) {
        self.0.set_message(message);
    }

    fn finish_and_clear(&self) {
        self.0.finish_and_clear();
    }
}
