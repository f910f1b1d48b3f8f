//! What every step shares: the browser on the page with the server, the page-script prelude,
//! waiting for the page to settle, screenshots and the browser log, and small helpers.

use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::common::http;
use crate::common::server::Server;
use crate::common::webdriver::{wait_until, WebDriver};

/// The model: `small_model`'s 8 synthetic materials at d = 3 (so the map is a slice, with a
/// slider for the third coordinate).
pub const MATERIALS: usize = 8;
pub const DIM: usize = 3;

/// How long the page's state must stay the same (and settled) before a step reads it.
pub const SETTLE: Duration = Duration::from_millis(600);
/// Bound on one settle (a render, a projection) on a slow, busy machine.
pub const SETTLE_TIMEOUT: Duration = Duration::from_secs(120);
pub const POLL: Duration = Duration::from_millis(100);

/// Helpers every page script starts with.
pub const PRELUDE: &str = r#"
const st = () => {
  const e = window.explorer;
  return e && typeof e.state === 'function' ? e.state() : null;
};
const arr = (v) => (v === null || v === undefined) ? null : Array.from(v, Number);
const same = (a, b) => {
  a = arr(a); b = arr(b);
  return a !== null && b !== null && a.length === b.length && a.every((x, i) => x === b[i]);
};
const axesText = (a) => (a === null || a === undefined) ? null
  : (typeof a === 'string' ? a : Array.from(a).join(','));
"#;

pub fn script(body: &str) -> String {
    format!("{PRELUDE}\n{body}")
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

pub fn note(message: &str) {
    eprintln!("[explorer_browser] {message}");
}

/// `target/explorer-screenshots/`, emptied of the PNGs of an earlier run.
pub fn screenshot_dir() -> PathBuf {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let workspace = manifest.parent().unwrap().to_path_buf();
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(t) if Path::new(&t).is_absolute() => PathBuf::from(t),
        Some(t) => workspace.join(t),
        None => workspace.join("target"),
    };
    let dir = target.join("explorer-screenshots");
    std::fs::create_dir_all(&dir).unwrap();
    for entry in std::fs::read_dir(&dir).unwrap().flatten() {
        if entry.path().extension().is_some_and(|e| e == "png") {
            let _ = std::fs::remove_file(entry.path());
        }
    }
    dir
}

/// What `/api/model` says.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    pub names: Vec<String>,
    pub latent: Vec<Vec<f64>>,
    pub dim: usize,
}

/// What `/api/model` says.
pub fn model_info(addr: SocketAddr) -> ModelInfo {
    let m = get_json(addr, "/api/model");
    let names: Vec<String> = m["names"]
        .as_array()
        .unwrap_or_else(|| panic!("/api/model names: {m}"))
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    let latent: Vec<Vec<f64>> = m["latent"]
        .as_array()
        .unwrap_or_else(|| panic!("/api/model latent: {m}"))
        .iter()
        .map(floats)
        .collect();
    let dim = m["latent_dim"].as_u64().unwrap_or(0) as usize;
    assert_eq!(latent.len(), names.len(), "/api/model: {m}");
    ModelInfo { names, latent, dim }
}

pub fn get_json(addr: SocketAddr, path: &str) -> Value {
    let r = http::get(addr, path);
    assert_eq!(r.status, 200, "GET {path}: {}", r.text());
    r.json()
}

/// The browser on the explorer page, with the server and what the steps share.
pub struct Explorer {
    // Dropped in this order: the browser first, then the server (killed if still running).
    pub wd: WebDriver,
    pub server: Option<Server>,
    pub addr: SocketAddr,
    /// The page: `http://127.0.0.1:PORT/`.
    pub url: String,
    pub shots: PathBuf,
    pub dir: PathBuf,
    pub model: PathBuf,
    pub info: ModelInfo,
    pub step: usize,
    /// Browser log entries with the step they appeared in.
    pub log: Vec<(String, Value)>,
    /// Each training material's latent point as the browser formats it (`String(x)`, joined by
    /// commas): the exact numbers, for requests and comparisons.
    pub material_latent_text: Vec<String>,
}

impl Explorer {
    /// The page of `server` (serving `model`) in `wd`, scratch files in `dir`, screenshots in
    /// `shots`.
    pub fn new(
        wd: WebDriver,
        server: Server,
        dirs: [PathBuf; 2],
        model: PathBuf,
        info: ModelInfo,
    ) -> Explorer {
        let [dir, shots] = dirs;
        Explorer {
            wd,
            addr: server.addr,
            url: format!("{}/", server.url()),
            server: Some(server),
            shots,
            dir,
            model,
            info,
            step: 0,
            log: Vec::new(),
            material_latent_text: Vec::new(),
        }
    }
}

impl Drop for Explorer {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            return;
        }
        let path = self.shots.join("failure.png");
        match self.wd.try_screenshot() {
            Ok(png) => {
                let _ = std::fs::write(&path, png);
                eprintln!(
                    "[explorer_browser] screenshot at failure: {}",
                    path.display()
                );
            }
            Err(e) => eprintln!("[explorer_browser] no screenshot at failure: {e}"),
        }
        if let Ok(state) = self
            .wd
            .try_execute(&script("return {state: st(), url: location.href};"), &[])
        {
            eprintln!("[explorer_browser] page at failure: {state}");
        }
        if let Ok(entries) =
            self.wd
                .try_command("POST", "/se/log", Some(json!({"type": "browser"})))
        {
            for e in entries.as_array().into_iter().flatten() {
                eprintln!("[explorer_browser] browser log: {}", log_line(e));
            }
        }
    }
}

pub fn log_line(e: &Value) -> String {
    format!(
        "{} [{}] {}",
        e["level"].as_str().unwrap_or("?"),
        e["source"].as_str().unwrap_or("?"),
        e["message"].as_str().unwrap_or("")
    )
}

/// The page's state once settled.
pub struct Settled {
    pub state: Value,
}

impl Settled {
    pub fn latent(&self) -> Vec<f64> {
        floats(&self.state["latent"])
    }
    pub fn preview_size(&self) -> u64 {
        self.state["previewSize"]
            .as_u64()
            .unwrap_or_else(|| panic!("previewSize is not a whole number: {}", self.state))
    }
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not a list of numbers: {v}"))
        .iter()
        .map(|x| {
            x.as_f64()
                .unwrap_or_else(|| panic!("not a number: {x} in {v}"))
        })
        .collect()
}

/// `%XX` escapes decoded (a query value as the page may have written it).
pub fn percent_decode(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(b)) => {
                out.push(b);
                i += 3;
            }
            (b'+', _) => {
                out.push(b' ');
                i += 1;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

pub fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

impl Explorer {
    /// Saves the viewport as `NN-name.png` and collects the browser log of the step.
    pub fn shot(&mut self, name: &str) -> PathBuf {
        self.step += 1;
        let path = self.shots.join(format!("{:02}-{name}.png", self.step));
        self.wd.save_screenshot(&path);
        self.collect_log(name);
        note(&format!("step {name}: screenshot {}", path.display()));
        path
    }

    pub fn collect_log(&mut self, step: &str) {
        for e in self.wd.browser_log() {
            note(&format!("browser log ({step}): {}", log_line(&e)));
            self.log.push((step.to_string(), e));
        }
    }

    pub fn js(&self, body: &str, args: &[Value]) -> Value {
        self.wd.execute(&script(body), args)
    }

    /// Waits until `explorer.state()` exists, `busy` is false and `previewLatent` equals
    /// `latent`, and all of that has stayed unchanged for [`SETTLE`].
    pub fn settle(&self, what: &str) -> Settled {
        let body = r#"
            const s = st();
            if (!s) return {ok: false, key: null, seen: window.explorer
                ? 'window.explorer.state is ' + typeof window.explorer.state
                : 'no window.explorer (page: ' + document.readyState + ')'};
            const ok = s.busy === false && same(s.previewLatent, s.latent);
            const key = JSON.stringify([arr(s.latent), arr(s.previewLatent), s.previewSize,
                                        s.busy, axesText(s.axes),
                                        (s.imported || []).length]);
            return {ok, key, state: s, seen: JSON.stringify(s)};
        "#;
        let mut stable_since: Option<(Instant, String)> = None;
        wait_until(
            &format!("the page to settle ({what}): explorer.state() with busy false and previewLatent equal to latent, unchanged for {} ms", SETTLE.as_millis()),
            SETTLE_TIMEOUT,
            POLL,
            || {
                let v = self
                    .wd
                    .try_execute(&script(body), &[])
                    .map_err(|e| format!("script error: {e}"))?;
                let seen = v["seen"].as_str().unwrap_or("").to_string();
                if v["ok"] != json!(true) {
                    stable_since = None;
                    return Err(seen);
                }
                let key = v["key"].as_str().unwrap_or("").to_string();
                match &stable_since {
                    Some((since, k)) if *k == key => {
                        if since.elapsed() >= SETTLE {
                            return Ok(Some(Settled {
                                state: v["state"].clone(),
                            }));
                        }
                    }
                    _ => stable_since = Some((Instant::now(), key)),
                }
                Err(format!("settled but not yet for {} ms: {seen}", SETTLE.as_millis()))
            },
        )
    }
}
