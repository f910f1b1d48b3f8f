//! A `gp-train serve` child process for the explorer's tests, and the small model they serve:
//! started on a free loopback port, its address read from its first line, killed when dropped.

#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

/// How long the server may take to print its first line.
const START_TIMEOUT: Duration = Duration::from_secs(60);

/// A running `gp-train serve`.
pub struct Server {
    child: Child,
    /// Where it listens.
    pub addr: SocketAddr,
    /// Its first line, as printed.
    pub first_line: String,
}

impl Server {
    /// Starts `gp-train serve MODEL --port 0 EXTRA...` and waits for its first line.
    pub fn start(model: &Path, extra: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gp-train"))
            .arg("serve")
            .arg(model)
            .args(["--port", "0"])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("gp-train serve starts");
        let stdout = child.stdout.take().expect("stdout is piped");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut lines = BufReader::new(stdout).lines();
            if let Some(Ok(line)) = lines.next() {
                let _ = tx.send(line);
            }
            // Keep draining so the server never blocks on a full pipe.
            for _ in lines {}
        });
        let first_line = match rx.recv_timeout(START_TIMEOUT) {
            Ok(line) => line,
            Err(_) => {
                let _ = child.kill();
                panic!("gp-train serve printed nothing within {START_TIMEOUT:?}");
            }
        };
        let url = first_line
            .rsplit(" at ")
            .next()
            .unwrap_or_default()
            .trim_start_matches("http://")
            .trim_end_matches('/');
        let addr: SocketAddr = url
            .parse()
            .unwrap_or_else(|_| panic!("first line {first_line:?} names no address"));
        Server {
            child,
            addr,
            first_line,
        }
    }

    /// The server's process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// `http://HOST:PORT` (no trailing slash).
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// The process's peak resident memory so far, in KiB (`VmHWM` of /proc/PID/status).
    pub fn peak_rss_kib(&self) -> u64 {
        let path = format!("/proc/{}/status", self.pid());
        let status = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
        status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or_else(|| panic!("no VmHWM in {path}"))
    }

    /// Whether the process is still running.
    pub fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// Sends SIGTERM and waits (bounded) for the exit.
    pub fn terminate(mut self, within: Duration) -> ExitStatus {
        let _ = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let deadline = Instant::now() + within;
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status;
            }
            assert!(
                Instant::now() < deadline,
                "gp-train serve did not stop within {within:?} of SIGTERM"
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A small model for the explorer's tests in `dir`: 8 synthetic materials at 16 × 16 × 32,
/// fitted at dimension `dim` in `space` (`softplus` or `linear`). Returns the model and the
/// folder of its input tables.
pub fn small_model(dir: &Path, dim: usize, space: &str) -> (PathBuf, PathBuf) {
    let tables = dir.join("tables");
    if !tables.exists() {
        super::ok(&[
            "--quiet",
            "synth",
            "--out",
            tables.to_str().unwrap(),
            "--count",
            "8",
            "--resolution",
            "16x16x32",
        ]);
    }
    let model = dir.join(format!("model-d{dim}-{space}.gpb"));
    super::ok(&[
        "--quiet",
        "fit",
        tables.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
        "--dim",
        &dim.to_string(),
        "--space",
        space,
    ]);
    (model, tables)
}
