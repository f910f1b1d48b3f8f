//! The session's commands: navigation, scripts, finding elements, screenshots, window size
//! and the browser log.

use std::path::Path;

use serde_json::{json, Value};

use super::base64::base64_decode;
use super::{Element, WdError, WebDriver, COMMAND_TIMEOUT, ELEMENT_KEY};

impl WebDriver {
    /// `method /session/ID{path}`; `Err` on a WebDriver error.
    pub fn try_command(
        &self,
        method: &str,
        path: &str,
        body: Option<Value>,
    ) -> Result<Value, WdError> {
        let session = self.session.as_deref().ok_or_else(|| WdError {
            status: 0,
            error: "no session".to_string(),
            message: String::new(),
        })?;
        self.raw(
            method,
            &format!("/session/{session}{path}"),
            body.as_ref(),
            COMMAND_TIMEOUT,
        )
    }

    /// `method /session/ID{path}`; panics on a WebDriver error.
    pub fn command(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        self.try_command(method, path, body)
            .unwrap_or_else(|e| panic!("WebDriver {method} {path}: {e}"))
    }

    /// Loads `url` and waits for the load event (the session's page-load timeout).
    pub fn navigate(&self, url: &str) {
        self.command("POST", "/url", Some(json!({ "url": url })));
    }

    /// The current page's address.
    pub fn current_url(&self) -> String {
        let v = self.command("GET", "/url", None);
        v.as_str()
            .unwrap_or_else(|| panic!("GET /url gave {v}"))
            .to_string()
    }

    /// Runs `script` as a function body with `arguments` = `args`; returns what it returns.
    pub fn try_execute(&self, script: &str, args: &[Value]) -> Result<Value, WdError> {
        self.try_command(
            "POST",
            "/execute/sync",
            Some(json!({ "script": script, "args": args })),
        )
    }

    /// [`WebDriver::try_execute`], panicking with the script's error.
    pub fn execute(&self, script: &str, args: &[Value]) -> Value {
        self.try_execute(script, args).unwrap_or_else(|e| {
            panic!("script failed: {e}\n--- script ---\n{script}\n--------------")
        })
    }

    /// Runs `script` with a callback as the last argument (`arguments[arguments.length - 1]`);
    /// returns the value passed to it (within the session's script timeout).
    pub fn execute_async(&self, script: &str, args: &[Value]) -> Value {
        self.try_command(
            "POST",
            "/execute/async",
            Some(json!({ "script": script, "args": args })),
        )
        .unwrap_or_else(|e| {
            panic!("async script failed: {e}\n--- script ---\n{script}\n--------------")
        })
    }

    /// The first element matching `css`; panics if there is none.
    pub fn find(&self, css: &str) -> Element {
        self.try_find(css)
            .unwrap_or_else(|e| panic!("finding {css:?}: {e}"))
    }

    /// The first element matching `css`.
    pub fn try_find(&self, css: &str) -> Result<Element, WdError> {
        let v = self.try_command(
            "POST",
            "/element",
            Some(json!({"using": "css selector", "value": css})),
        )?;
        let id = v[ELEMENT_KEY]
            .as_str()
            .unwrap_or_else(|| panic!("an element reference without its key: {v}"));
        Ok(Element {
            id: id.to_string(),
            css: css.to_string(),
        })
    }

    /// A PNG of the viewport.
    pub fn screenshot(&self) -> Vec<u8> {
        self.try_screenshot()
            .unwrap_or_else(|e| panic!("screenshot: {e}"))
    }

    /// A PNG of the viewport.
    pub fn try_screenshot(&self) -> Result<Vec<u8>, WdError> {
        let v = self.try_command("GET", "/screenshot", None)?;
        let text = v.as_str().ok_or_else(|| WdError {
            status: 200,
            error: "not a string".to_string(),
            message: v.to_string(),
        })?;
        base64_decode(text).map_err(|message| WdError {
            status: 200,
            error: "bad base64".to_string(),
            message,
        })
    }

    /// Saves a screenshot of the viewport as `path`.
    pub fn save_screenshot(&self, path: &Path) {
        let png = self.screenshot();
        std::fs::write(path, png).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
    }

    /// Sets the window's outer size.
    pub fn set_window_size(&self, width: u32, height: u32) {
        self.command(
            "POST",
            "/window/rect",
            Some(json!({"width": width, "height": height})),
        );
    }

    /// The browser log entries since the last call (`level`, `message`, `source`, `timestamp`):
    /// console messages, uncaught exceptions, failed loads. Needs `goog:loggingPrefs`, which
    /// [`WebDriver::start`] sets.
    pub fn browser_log(&self) -> Vec<Value> {
        let v = self.command("POST", "/se/log", Some(json!({"type": "browser"})));
        v.as_array()
            .unwrap_or_else(|| panic!("the browser log is not a list: {v}"))
            .clone()
    }
}
