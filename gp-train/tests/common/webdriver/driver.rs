//! The chromedriver process: started on a free port, with one headless Chromium session; the
//! raw exchange with it; ended (browser and driver) when the [`WebDriver`] is dropped.

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use super::{
    wait_until, WdError, WebDriver, CHROMEDRIVER, CHROMIUM, COMMAND_TIMEOUT, PAGE_LOAD_MS,
    SCRIPT_MS,
};
use crate::common::http;

impl WebDriver {
    /// Starts chromedriver (`--port=0`: it picks a free port and names it on stdout), waits for
    /// it to be ready, and opens a headless Chromium session whose profile is `user_data_dir`
    /// (created fresh). The browser log (`console.*`, uncaught errors, failed loads) is kept for
    /// [`WebDriver::browser_log`].
    pub fn start(user_data_dir: &Path) -> WebDriver {
        let _ = std::fs::remove_dir_all(user_data_dir);
        std::fs::create_dir_all(user_data_dir).unwrap_or_else(|e| {
            panic!(
                "creating the profile folder {}: {e}",
                user_data_dir.display()
            )
        });
        let mut driver = Command::new(CHROMEDRIVER)
            .arg("--port=0")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {CHROMEDRIVER}: {e}"));
        let driver_output = Arc::new(Mutex::new(String::new()));
        let (port_tx, port_rx) = mpsc::channel::<u16>();
        let stdout = driver.stdout.take().unwrap();
        let stderr = driver.stderr.take().unwrap();
        {
            let output = Arc::clone(&driver_output);
            std::thread::spawn(move || {
                for line in BufReader::new(stdout).lines() {
                    let Ok(line) = line else { break };
                    // "ChromeDriver was started successfully on port 44459."
                    if let Some(rest) = line.split("started successfully on port ").nth(1) {
                        let digits: String =
                            rest.chars().take_while(char::is_ascii_digit).collect();
                        if let Ok(port) = digits.parse() {
                            let _ = port_tx.send(port);
                        }
                    }
                    let mut out = output.lock().unwrap();
                    out.push_str(&line);
                    out.push('\n');
                }
            });
        }
        {
            let output = Arc::clone(&driver_output);
            std::thread::spawn(move || {
                for line in BufReader::new(stderr).lines() {
                    let Ok(line) = line else { break };
                    let mut out = output.lock().unwrap();
                    out.push_str(&line);
                    out.push('\n');
                }
            });
        }
        let mut wd = WebDriver {
            driver,
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            session: None,
            browser_pid: None,
            user_data_dir: user_data_dir.to_path_buf(),
            driver_output,
        };
        let port_deadline = Instant::now() + Duration::from_secs(30);
        let port = loop {
            match port_rx.recv_timeout(Duration::from_millis(100)) {
                Ok(port) => break port,
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => {
                    std::thread::sleep(Duration::from_millis(100));
                    panic!(
                        "chromedriver closed its output without naming its port ({:?}); it said:\n{}",
                        wd.driver.try_wait(),
                        wd.driver_output()
                    );
                }
            }
            if let Ok(Some(status)) = wd.driver.try_wait() {
                panic!(
                    "chromedriver exited ({status}) before naming its port; it said:\n{}",
                    wd.driver_output()
                );
            }
            if Instant::now() >= port_deadline {
                panic!(
                    "chromedriver named no port within 30 s; it said:\n{}",
                    wd.driver_output()
                );
            }
        };
        wd.addr = SocketAddr::from(([127, 0, 0, 1], port));
        wait_until(
            "chromedriver's /status to say ready",
            Duration::from_secs(30),
            Duration::from_millis(100),
            || match wd.raw("GET", "/status", None, Duration::from_secs(5)) {
                Ok(v) if v["ready"] == json!(true) => Ok(Some(())),
                Ok(v) => Err(format!("status {v}")),
                Err(e) => Err(e.to_string()),
            },
        );
        let capabilities = json!({
            "capabilities": {
                "alwaysMatch": {
                    "browserName": "chrome",
                    "pageLoadStrategy": "normal",
                    "goog:loggingPrefs": {"browser": "ALL"},
                    "goog:chromeOptions": {
                        "binary": CHROMIUM,
                        "args": [
                            "--headless=new",
                            "--no-sandbox",
                            "--disable-gpu",
                            "--disable-quic",
                            "--no-first-run",
                            "--disable-background-networking",
                            "--disable-component-update",
                            "--disable-sync",
                            "--window-size=1280,900",
                            format!("--user-data-dir={}", user_data_dir.display()),
                        ],
                    },
                },
            },
        });
        let created = wd
            .raw("POST", "/session", Some(&capabilities), COMMAND_TIMEOUT)
            .unwrap_or_else(|e| {
                panic!(
                    "creating a Chromium session: {e}\nchromedriver said:\n{}",
                    wd.driver_output()
                )
            });
        let session = created["sessionId"]
            .as_str()
            .unwrap_or_else(|| panic!("a new session without a sessionId: {created}"))
            .to_string();
        wd.browser_pid = created["capabilities"]["goog:processID"]
            .as_u64()
            .and_then(|p| u32::try_from(p).ok());
        wd.session = Some(session);
        wd.command(
            "POST",
            "/timeouts",
            Some(json!({"implicit": 0, "pageLoad": PAGE_LOAD_MS, "script": SCRIPT_MS})),
        );
        wd
    }

    /// What chromedriver wrote to stdout and stderr so far.
    pub fn driver_output(&self) -> String {
        self.driver_output.lock().unwrap().clone()
    }

    /// One exchange with the driver: `path` is absolute (`/status`, `/session/ID/url`). Returns
    /// the answer's `value`.
    pub(super) fn raw(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
        timeout: Duration,
    ) -> Result<Value, WdError> {
        let body = match (method, body) {
            (_, Some(b)) => b.to_string(),
            ("POST", None) => "{}".to_string(),
            _ => String::new(),
        };
        let mut raw = format!(
            "{method} {path} HTTP/1.1\r\nHost: {}\r\nConnection: close\r\nAccept: application/json\r\n",
            self.addr
        );
        if method == "POST" || !body.is_empty() {
            raw.push_str("Content-Type: application/json; charset=utf-8\r\n");
            raw.push_str(&format!("Content-Length: {}\r\n", body.len()));
        }
        raw.push_str("\r\n");
        let mut bytes = raw.into_bytes();
        bytes.extend_from_slice(body.as_bytes());
        let response = http::request(self.addr, &bytes, timeout).map_err(|e| WdError {
            status: 0,
            error: "transport".to_string(),
            message: e.to_string(),
        })?;
        let answer: Value = serde_json::from_slice(&response.body).map_err(|e| WdError {
            status: response.status,
            error: "not JSON".to_string(),
            message: format!("{e}: {:?}", response.text()),
        })?;
        let value = answer.get("value").cloned().unwrap_or(Value::Null);
        if response.status != 200 {
            return Err(WdError {
                status: response.status,
                error: value["error"].as_str().unwrap_or("?").to_string(),
                message: value["message"].as_str().unwrap_or("").to_string(),
            });
        }
        Ok(value)
    }
}

impl Drop for WebDriver {
    fn drop(&mut self) {
        if let Some(session) = self.session.take() {
            let _ = self.raw(
                "DELETE",
                &format!("/session/{session}"),
                None,
                Duration::from_secs(20),
            );
        }
        // Ending the session closes the browser; if it did not, end it by its id (only if that
        // process is still the browser of this session's profile).
        if let Some(pid) = self.browser_pid {
            let cmdline = std::fs::read(format!("/proc/{pid}/cmdline")).unwrap_or_default();
            let ours = String::from_utf8_lossy(&cmdline)
                .contains(&format!("--user-data-dir={}", self.user_data_dir.display()));
            if ours {
                let _ = Command::new("kill")
                    .args(["-KILL", &pid.to_string()])
                    .stdout(Stdio::null())
                    .stderr(Stdio::null())
                    .status();
            }
        }
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}
