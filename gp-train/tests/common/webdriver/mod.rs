//! A minimal W3C WebDriver client for tests: starts `chromedriver` on a free loopback port, opens
//! one headless Chromium session, and speaks JSON over plain HTTP/1.1 (`super::http`).
//!
//! Every call that fails panics with the command and the driver's error; every wait is bounded.
//! Dropping the [`WebDriver`] ends the session (which closes the browser) and kills chromedriver.
//!
//! [`driver`] runs chromedriver and opens the session, [`commands`] sends the session's commands
//! (navigation, scripts, elements, screenshots, the browser log), [`actions`] the element boxes,
//! pointer actions and typing; [`base64`] carries screenshots and pixels.

#![allow(dead_code)]

mod actions;
pub mod base64;
mod commands;
mod driver;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::Child;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

/// The browser the session drives.
pub const CHROMIUM: &str = "/usr/bin/chromium";
/// The driver.
pub const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// The W3C key of an element reference.
const ELEMENT_KEY: &str = "element-6066-11e4-a52e-4f735466cecf";

/// How long one WebDriver command may take (a page load or an async script included).
const COMMAND_TIMEOUT: Duration = Duration::from_secs(90);
/// Page-load and script timeouts given to the session, in ms.
const PAGE_LOAD_MS: u64 = 60_000;
const SCRIPT_MS: u64 = 60_000;

/// Polls `probe` every `poll` until it returns `Ok(Some(value))`, or panics once `timeout` has
/// passed, with `what` and the last message `probe` gave (`Ok(None)` gives none, `Err(msg)`
/// gives `msg`: say there what was seen instead).
pub fn wait_until<T>(
    what: &str,
    timeout: Duration,
    poll: Duration,
    mut probe: impl FnMut() -> Result<Option<T>, String>,
) -> T {
    let start = Instant::now();
    let mut last = String::from("(nothing observed)");
    loop {
        match probe() {
            Ok(Some(value)) => return value,
            Ok(None) => {}
            Err(message) => last = message,
        }
        if start.elapsed() >= timeout {
            panic!(
                "timed out after {:.1} s waiting for {what}; last seen: {last}",
                start.elapsed().as_secs_f64()
            );
        }
        std::thread::sleep(poll);
    }
}

/// A WebDriver error answer.
#[derive(Debug, Clone)]
pub struct WdError {
    /// HTTP status (0: the exchange itself failed).
    pub status: u16,
    /// The W3C error code (`no such element`, `javascript error`, …) or the transport error.
    pub error: String,
    /// The driver's message.
    pub message: String,
}

impl std::fmt::Display for WdError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} (HTTP {}): {}", self.error, self.status, self.message)
    }
}

/// An element found in the current page.
#[derive(Debug, Clone)]
pub struct Element {
    /// The driver's id of the element.
    pub id: String,
    /// The selector it was found by (for messages).
    pub css: String,
}

impl Element {
    /// The W3C element reference, to pass as a script argument (`arguments[i]` is the element).
    pub fn to_json(&self) -> Value {
        json!({ ELEMENT_KEY: self.id })
    }
}

/// An element's box in CSS pixels relative to the viewport (`getBoundingClientRect`).
#[derive(Debug, Clone, Copy)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub width: f64,
    /// Height.
    pub height: f64,
}

/// A running chromedriver with one browser session.
pub struct WebDriver {
    driver: Child,
    addr: SocketAddr,
    session: Option<String>,
    /// The browser's process id, as the session reports it.
    browser_pid: Option<u32>,
    user_data_dir: PathBuf,
    driver_output: Arc<Mutex<String>>,
}
