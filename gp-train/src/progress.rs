//! How long library calls report their progress: to a [`Reporter`] the caller supplies, or to
//! nobody ([`Progress::hidden`]).
//!
//! The library only says "a task of n steps labelled ... started", "k more steps", "finished";
//! what that looks like is the caller's business. The `gp-train` binary's reporter draws
//! terminal progress bars (`cli::progress`, behind the `cli` feature, so a library user does not
//! link a terminal UI); a program embedding the library may log the steps, forward them, or
//! pass [`Progress::hidden`].

use std::fmt;
use std::sync::Arc;

/// Something that shows tasks' progress: makes a [`Task`] for each task the library starts.
/// Tasks are advanced from worker threads, so both are `Send + Sync`.
pub trait Reporter: Send + Sync {
    /// A task of `len` steps, labelled `what`, starts.
    fn bar(&self, len: u64, what: &str) -> Box<dyn Task>;
    /// A task of unknown length whose message (initially `what`) says what is happening now.
    fn spinner(&self, what: &str) -> Box<dyn Task>;
}

/// One running task, as a [`Reporter`] shows it.
pub trait Task: Send + Sync {
    /// `steps` more steps are done.
    fn inc(&self, steps: u64);
    /// `position` steps are done in all.
    fn set_position(&self, position: u64);
    /// What the task is doing now (a spinner's label, or a figure such as the current best).
    fn set_message(&self, message: String);
    /// The task is over; its display goes away.
    fn finish_and_clear(&self);
}

/// Where a library call reports its progress: a shared [`Reporter`], or nobody. Cheap to clone.
#[derive(Clone, Default)]
pub struct Progress {
    reporter: Option<Arc<dyn Reporter>>,
}

impl fmt::Debug for Progress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Progress")
            .field("hidden", &self.reporter.is_none())
            .finish()
    }
}

impl Progress {
    /// Progress told to `reporter`.
    pub fn to(reporter: Arc<dyn Reporter>) -> Self {
        Progress {
            reporter: Some(reporter),
        }
    }

    /// Progress told to nobody (tests, library use).
    pub fn hidden() -> Self {
        Progress { reporter: None }
    }

    /// A task of `len` steps labelled `what`.
    pub fn bar(&self, len: u64, what: &str) -> Bar {
        Bar(self.reporter.as_ref().map(|r| r.bar(len, what)))
    }

    /// A task of unknown length whose message says what is happening now.
    pub fn spinner(&self, what: &str) -> Bar {
        Bar(self.reporter.as_ref().map(|r| r.spinner(what)))
    }
}

/// A running task's handle: forwards to the reporter's [`Task`], or does nothing when hidden.
pub struct Bar(Option<Box<dyn Task>>);

impl Bar {
    /// `steps` more steps are done.
    pub fn inc(&self, steps: u64) {
        if let Some(t) = &self.0 {
            t.inc(steps);
        }
    }

    /// `position` steps are done in all.
    pub fn set_position(&self, position: u64) {
        if let Some(t) = &self.0 {
            t.set_position(position);
        }
    }

    /// What the task is doing now.
    pub fn set_message(&self, message: String) {
        if let Some(t) = &self.0 {
            t.set_message(message);
        }
    }

    /// The task is over.
    pub fn finish_and_clear(&self) {
        if let Some(t) = &self.0 {
            t.finish_and_clear();
        }
    }
}
