//! Progress bars that `--quiet` (or a non-terminal stderr) silences.

use indicatif::{ProgressBar, ProgressStyle};

/// Makes progress bars, or hidden ones when quiet.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    quiet: bool,
}

impl Progress {
    /// Visible bars unless `quiet`.
    pub fn new(quiet: bool) -> Self {
        Progress { quiet }
    }

    /// Hidden bars (tests, library use).
    pub fn hidden() -> Self {
        Progress { quiet: true }
    }

    /// A bar of `len` steps labelled `what`.
    pub fn bar(&self, len: u64, what: &str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new(len);
        let style =
            ProgressStyle::with_template("{msg:>14} [{bar:40}] {pos}/{len} {elapsed}<{eta}")
                .expect("template is valid")
                .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(what.to_string());
        bar
    }

    /// A spinner whose message says what is happening now.
    pub fn spinner(&self, what: &str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let bar = ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
        bar.set_message(what.to_string());
        bar
    }
}
