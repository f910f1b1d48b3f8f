//! `gp-train serve` (docs/EXPLORER.md) against hostile and heavy clients, over raw loopback
//! sockets: the default bind address; over a thousand malformed requests (broken query strings,
//! wrong methods, unknown paths, path traversal, garbage request lines and headers, truncated,
//! oversized and missing bodies, clients that stop midway), each answered with the documented
//! 4xx — never a 5xx, never a hang — after which the server still answers correctly; 200
//! concurrent preview renders, all answered, with the server's peak memory bounded; and SIGTERM,
//! which answers the requests in flight and exits cleanly.
//!
//! Every request is generated deterministically (a SplitMix64 stream with a fixed seed), every
//! socket has read and write timeouts, every loop is bounded, and only 127.0.0.1 is contacted.

mod common;

use std::io::{BufRead, BufReader};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{mpsc, Arc, Barrier, OnceLock};
use std::time::{Duration, Instant};

use serde_json::Value;

use common::http;
use common::{ok, tempdir};
use http::{get, read_from, request, send_partial, Response};

/// Bound on one exchange with the server: generous for a loaded 2-core machine, finite.
const TIMEOUT: Duration = Duration::from_secs(30);
/// How long the server may take to print its first line.
const START_TIMEOUT: Duration = Duration::from_secs(60);
/// The server gives up on a body that stops arriving after this long (docs/EXPLORER.md: 408).
const BODY_TIMEOUT: Duration = Duration::from_secs(10);
/// How long requests in flight may take after SIGTERM (`SHUTDOWN_GRACE` in serve/http.rs).
const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);

// ---------------------------------------------------------------------------------------------
// The model and the server.

/// The test model: 6 synthetic materials at 16 × 16 × 32, d = 2, a short fit (about a second).
struct TestModel {
    path: PathBuf,
    names: Vec<String>,
    latent: Vec<Vec<f64>>,
    dim: usize,
    /// `limits.max_body_bytes`: the size of a MERL file of the model's table shape.
    merl_bytes: u64,
    table_shape: [u64; 3],
}

fn model() -> &'static TestModel {
    static MODEL: OnceLock<TestModel> = OnceLock::new();
    MODEL.get_or_init(|| {
        let dir = tempdir("serve-hostile");
        let tables = dir.join("tables");
        let path = dir.join("model.gpb");
        let t = Instant::now();
        ok(&[
            "--quiet",
            "synth",
            "--out",
            s(&tables),
            "--count",
            "6",
            "--resolution",
            "16x16x32",
        ]);
        ok(&[
            "--quiet",
            "fit",
            s(&tables),
            "--out",
            s(&path),
            "--dim",
            "2",
            "--max-evals",
            "500",
        ]);
        note(&format!(
            "model built in {:.1} s",
            t.elapsed().as_secs_f64()
        ));
        // What the server says about it.
        let server = Server::start(&path, &[]);
        let info = get(server.addr, "/api/model");
        assert_eq!(info.status, 200, "/api/model: {}", info.text());
        let v = info.json();
        let names = v["names"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect();
        let latent = v["latent"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| {
                p.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap())
                    .collect()
            })
            .collect();
        let shape: Vec<u64> = v["table_shape"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .collect();
        TestModel {
            path,
            names,
            latent,
            dim: v["latent_dim"].as_u64().unwrap() as usize,
            merl_bytes: v["limits"]["max_body_bytes"].as_u64().unwrap(),
            table_shape: [shape[0], shape[1], shape[2]],
        }
    })
}

/// `gp-train serve MODEL --port 0 EXTRA...`, killed when dropped.
struct Server {
    child: Child,
    addr: SocketAddr,
    first_line: String,
}

impl Server {
    fn start(model: &Path, extra: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_gp-train"))
            .arg("serve")
            .arg(model)
            .args(["--port", "0"])
            .args(extra)
            .stdin(Stdio::null())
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
            // Drained to the end so the server never blocks on a full pipe.
            for _ in lines {}
        });
        let first_line = match rx.recv_timeout(START_TIMEOUT) {
            Ok(line) => line,
            Err(_) => {
                let _ = child.kill();
                let _ = child.wait();
                panic!("gp-train serve printed no first line within {START_TIMEOUT:?}");
            }
        };
        let addr = first_line
            .strip_prefix(&format!("serving {} at http://", model.display()))
            .and_then(|rest| rest.strip_suffix('/'))
            .and_then(|a| a.parse::<SocketAddr>().ok())
            .unwrap_or_else(|| {
                panic!("first line {first_line:?} is not `serving MODEL at http://HOST:PORT/`")
            });
        assert!(addr.ip().is_loopback(), "{first_line:?}: not loopback");
        Server {
            child,
            addr,
            first_line,
        }
    }

    fn pid(&self) -> u32 {
        self.child.id()
    }

    fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }

    /// A `VmXxx:` line of /proc/PID/status, in KiB.
    fn vm_kib(&self, field: &str) -> u64 {
        let status = std::fs::read_to_string(format!("/proc/{}/status", self.pid()))
            .expect("/proc/PID/status of the server");
        status
            .lines()
            .find_map(|l| l.strip_prefix(field))
            .and_then(|rest| rest.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or_else(|| panic!("no {field} in /proc/{}/status", self.pid()))
    }

    fn sigterm(&self) {
        // kill(1): the workspace forbids `unsafe`, so no libc::kill.
        let status = Command::new("kill")
            .args(["-TERM", &self.pid().to_string()])
            .status()
            .expect("kill(1) runs");
        assert!(status.success(), "kill -TERM {} failed", self.pid());
    }

    /// Waits at most `within` for the exit.
    fn wait_exit(&mut self, within: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + within;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

// ---------------------------------------------------------------------------------------------
// Helpers.

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn note(message: &str) {
    eprintln!("[serve_hostile] {message}");
}

/// SplitMix64: a deterministic stream for the generated requests.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n > 0).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }

    fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next() as u8).collect()
    }

    fn text(&mut self, alphabet: &[u8], n: usize) -> String {
        (0..n).map(|_| *self.pick(alphabet) as char).collect()
    }
}

/// A latent point as the query writes it (`{}` round-trips f64 exactly).
fn latent_text(p: &[f64]) -> String {
    p.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// A random point in the latent points' bounding box, widened by half a unit.
fn random_latent(rng: &mut Rng, m: &TestModel) -> Vec<f64> {
    (0..m.dim)
        .map(|k| {
            let lo = m.latent.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min) - 0.5;
            let hi = m
                .latent
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max)
                + 0.5;
            lo + (hi - lo) * rng.unit()
        })
        .collect()
}

/// `METHOD TARGET HTTP/1.1` with `Host` and `Connection: close`, `extra` header lines and a
/// body (with its `Content-Length` when `length` is true).
fn raw(method: &str, target: &str, addr: SocketAddr, extra: &str, body: Option<&[u8]>) -> Vec<u8> {
    let mut head =
        format!("{method} {target} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n{extra}");
    if let Some(b) = body {
        head.push_str(&format!("Content-Length: {}\r\n", b.len()));
    }
    head.push_str("\r\n");
    let mut out = head.into_bytes();
    if let Some(b) = body {
        out.extend_from_slice(b);
    }
    out
}

/// The `error` sentence of a JSON error body, if it is one.
fn error_sentence(r: &Response) -> Option<String> {
    let v: Value = serde_json::from_slice(&r.body).ok()?;
    v.get("error")?.as_str().map(str::to_string)
}

/// A MERL `.binary` header (three little-endian i32 dimensions: θh, θd, φd/2… as MERL writes
/// them, here the model's own order) followed by `payload` bytes.
fn merl_like(dims: [i32; 3], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(12 + payload.len());
    for d in dims {
        out.extend_from_slice(&d.to_le_bytes());
    }
    out.extend_from_slice(payload);
    out
}

// ---------------------------------------------------------------------------------------------
// The malformed requests.

/// What a malformed request must get.
#[derive(Clone, Debug)]
enum Expect {
    /// This status, with a JSON body whose `error` starts with this text.
    Api(u16, String),
    /// One of these statuses (JSON not checked: HEAD, hyper's own answers).
    Status(&'static [u16]),
    /// Anything but a 2xx, 3xx or 5xx — or the connection closed without an answer (hyper's
    /// way with bytes that are not HTTP).
    Rejected,
    /// Any status but a 5xx, or a closed connection: odd but legal requests hyper may accept.
    Tolerated,
}

/// How a case is sent.
#[derive(Clone, Debug)]
enum Send {
    /// The whole request, then read the answer.
    Whole,
    /// The bytes, then the write side shut (the client gives up): a response or a closed
    /// connection are both fine.
    ThenClose,
}

#[derive(Clone, Debug)]
struct Case {
    kind: &'static str,
    bytes: Vec<u8>,
    send: Send,
    expect: Expect,
}

/// One faulty parameter of a route, the rest valid.
struct Route {
    path: &'static str,
    /// Valid parameters other than `latent` (`latent` is added unless it is the fault).
    base: &'static [(&'static str, &'static str)],
}

const ROUTES: &[Route] = &[
    Route {
        path: "/api/material",
        base: &[],
    },
    Route {
        path: "/api/render.png",
        base: &[("size", "8")],
    },
    Route {
        path: "/api/bake",
        base: &[("capacity", "4")],
    },
    Route {
        path: "/api/lobe",
        base: &[("theta_i", "30")],
    },
    Route {
        path: "/api/field",
        base: &[
            ("axes", "pc1,pc2"),
            ("extent", "-1,1,-1,1"),
            ("n", "2"),
            ("layer", "sigma"),
        ],
    },
];

/// Bad values for a latent point of dimension `d` (each must be rejected naming `latent`).
fn bad_latents(d: usize, rng: &mut Rng) -> Vec<String> {
    let ok_coord = "0.25";
    let with = |bad: &str, at: usize| -> String {
        (0..d)
            .map(|k| {
                if k == at {
                    bad.to_string()
                } else {
                    ok_coord.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut v = Vec::new();
    for bad in [
        "nan",
        "NaN",
        "-nan",
        "inf",
        "-inf",
        "+inf",
        "infinity",
        "-Infinity",
        "1e309",
        "1e400",
        "-1e400",
        "2e6",
        "-1000001",
        "1e308",
        "abc",
        "0x10",
        "1..2",
        "--1",
        "1e",
        "e5",
        ".",
        "-",
        "1_0",
        "%6e%61%6e",
        "%69nf",
        "%",
        "%z",
        "%zz",
        "%g0",
        "%ff",
        "%c3%28",
        "%00",
        "%20",
        "1%2C",
        "",
    ] {
        v.push(with(bad, rng.below(d)));
    }
    v.push(format!("1{}", "0".repeat(400)));
    // Wrong dimension.
    v.push(String::new());
    v.push(vec![ok_coord; d + 1].join(","));
    v.push(vec![ok_coord; d + 7].join(","));
    if d > 1 {
        v.push(vec![ok_coord; d - 1].join(","));
    }
    v.push("0,".repeat(9_999) + "0"); // 10,000 coordinates
    v.push("0.5,".repeat(9_999) + "0.5");
    v.push(format!("{},", vec![ok_coord; d].join(","))); // trailing comma
    v.push(format!(",{}", vec![ok_coord; d].join(",")));
    v.push(vec![ok_coord; d].join(",,"));
    v.push(vec![ok_coord; d].join(";"));
    v.push(vec![ok_coord; d].join("+"));
    // Random soup that cannot be a valid point (it always holds a 'q').
    for _ in 0..40 {
        let n = 1 + rng.below(30);
        let mut t = rng.text(b"0123456789.,-+eE%q", n);
        let at = rng.below(t.len() + 1);
        t.insert(at, 'q');
        v.push(t);
    }
    v
}

/// Bad values of the other parameters, with the parameter they must name.
fn bad_others(path: &str) -> Vec<(&'static str, String)> {
    let mut v: Vec<(&'static str, String)> = Vec::new();
    let list = |key: &'static str, values: &[&str], v: &mut Vec<(&'static str, String)>| {
        for x in values {
            v.push((key, (*x).to_string()));
        }
    };
    match path {
        "/api/render.png" => list(
            "size",
            &[
                "0",
                "1",
                "7",
                "1025",
                "4096",
                "-1",
                "abc",
                "",
                "1e3",
                "64.0",
                "0x40",
                "99999999999999999999999",
                "%zz",
                "%ff",
                "nan",
                "inf",
            ],
            &mut v,
        ),
        "/api/bake" => list(
            "capacity",
            &["0", "257", "-4", "abc", "", "1.5", "%", "1e400"],
            &mut v,
        ),
        "/api/lobe" => list(
            "theta_i",
            &[
                "-1", "90", "89.0001", "-0.5", "180", "nan", "inf", "-inf", "1e400", "1e309",
                "abc", "", "%zz", "30,40",
            ],
            &mut v,
        ),
        "/api/field" => {
            list(
                "extent",
                &[
                    "1,0,-1,1",
                    "0,0,-1,1",
                    "-1,1,1,-1",
                    "-1,1,0,0",
                    "-1,1,-1",
                    "-1,1,-1,1,0",
                    "nan,1,-1,1",
                    "-1,inf,-1,1",
                    "1e400,1,-1,1",
                    "",
                    "a,b,c,d",
                    "-1;1;-1;1",
                ],
                &mut v,
            );
            list(
                "n",
                &["0", "1", "65", "-2", "abc", "", "2.5", "1e9"],
                &mut v,
            );
            list(
                "layer",
                &["foo", "", "SIGMA", "negative-energy", "%zz"],
                &mut v,
            );
            list(
                "axes",
                &[
                    "pc1",
                    "pc1,pc2,pc3",
                    "pc1,x2",
                    "pc0,pc1",
                    "pc1,pc1",
                    "pc1,pc9",
                    "x1,x3",
                    "y1,y2",
                    "pc,pc1",
                    "",
                    "%zz",
                ],
                &mut v,
            );
        }
        _ => {}
    }
    v
}

/// The query `params` in order, `key=value` each.
fn query(params: &[(String, String)]) -> String {
    params
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect::<Vec<_>>()
        .join("&")
}

fn api_case(kind: &'static str, addr: SocketAddr, target: String, key: &str) -> Case {
    Case {
        kind,
        bytes: raw("GET", &target, addr, "", None),
        send: Send::Whole,
        expect: Expect::Api(400, format!("{key}:")),
    }
}

/// Every malformed request, deterministically.
fn malformed_cases(addr: SocketAddr, m: &TestModel, seed: u64) -> Vec<Case> {
    let mut rng = Rng(seed);
    let mut cases = Vec::new();
    let good_latent = latent_text(&m.latent[0]);
    let merl = m.merl_bytes;

    // Broken query strings: one faulty parameter per request, the others valid, in a random
    // order (the fault is then the only one to name).
    for route in ROUTES {
        let base = |rng: &mut Rng, latent: Option<String>| -> Vec<(String, String)> {
            let mut p: Vec<(String, String)> = route
                .base
                .iter()
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect();
            if let Some(l) = latent {
                p.push(("latent".into(), l));
            }
            // A deterministic shuffle.
            for i in (1..p.len()).rev() {
                let j = rng.below(i + 1);
                p.swap(i, j);
            }
            p
        };
        for bad in bad_latents(m.dim, &mut rng) {
            let p = base(&mut rng, Some(bad));
            cases.push(api_case(
                "query: bad latent",
                addr,
                format!("{}?{}", route.path, query(&p)),
                "latent",
            ));
        }
        // latent missing; latent without '='; latent twice.
        let p = base(&mut rng, None);
        cases.push(api_case(
            "query: latent missing",
            addr,
            format!("{}?{}", route.path, query(&p)),
            "latent",
        ));
        let mut q = query(&base(&mut rng, None));
        q.push_str(if q.is_empty() { "latent" } else { "&latent" });
        cases.push(api_case(
            "query: missing '='",
            addr,
            format!("{}?{q}", route.path),
            "latent",
        ));
        let p = base(&mut rng, Some(good_latent.clone()));
        cases.push(api_case(
            "query: duplicated",
            addr,
            format!("{}?{}&latent={good_latent}", route.path, query(&p)),
            "latent",
        ));
        // Bad values of the route's other parameters.
        for (key, bad) in bad_others(route.path) {
            let mut p = base(&mut rng, Some(good_latent.clone()));
            if let Some(slot) = p.iter_mut().find(|(k, _)| k == key) {
                slot.1 = bad;
            } else {
                p.push((key.to_string(), bad));
            }
            cases.push(api_case(
                "query: bad value",
                addr,
                format!("{}?{}", route.path, query(&p)),
                key,
            ));
        }
        // The other parameters without '=' and twice.
        for (key, value) in route.base {
            let p: Vec<(String, String)> = base(&mut rng, Some(good_latent.clone()))
                .into_iter()
                .filter(|(k, _)| k != key)
                .collect();
            let mut q = query(&p);
            q.push('&');
            q.push_str(key);
            // Without '=' the value is empty: not a valid value of any of these.
            cases.push(api_case(
                "query: missing '='",
                addr,
                format!("{}?{q}", route.path),
                key,
            ));
            let p = base(&mut rng, Some(good_latent.clone()));
            cases.push(api_case(
                "query: duplicated",
                addr,
                format!("{}?{}&{key}={value}", route.path, query(&p)),
                key,
            ));
        }
        // Unknown parameters (wherever they stand, they are the only fault).
        for (key, unknown) in [
            ("colour", "colour"),
            ("latent2", "latent2"),
            ("Latent", "Latent"),
            ("size%20", "size "),
            ("x", "x"),
            ("_", "_"),
            ("latent%5B%5D", "latent[]"),
            ("cb", "cb"),
            ("%6Eame", "name"),
        ] {
            let key = key.to_string();
            let mut p = base(&mut rng, Some(good_latent.clone()));
            let at = rng.below(p.len() + 1);
            p.insert(at, (key, "1".into()));
            cases.push(api_case(
                "query: unknown parameter",
                addr,
                format!("{}?{}", route.path, query(&p)),
                unknown,
            ));
        }
        // A key that does not decode.
        for key in ["%zz", "%", "%ff", "%c3%28"] {
            let mut p = base(&mut rng, Some(good_latent.clone()));
            p.insert(0, (key.to_string(), "1".into()));
            cases.push(api_case(
                "query: undecodable key",
                addr,
                format!("{}?{}", route.path, query(&p)),
                "query",
            ));
        }
    }
    // /api/model takes no parameters.
    for key in ["latent", "size", "x", "callback"] {
        cases.push(api_case(
            "query: /api/model param",
            addr,
            format!("/api/model?{key}=1"),
            key,
        ));
    }
    // /api/project's name, and unknown parameters there.
    for (q, key) in [
        ("name=%zz", "name"),
        ("name=%ff", "name"),
        ("latent=0,0", "latent"),
        ("name=a&name=b", "name"),
    ] {
        let body = vec![0u8; 12];
        cases.push(Case {
            kind: "query: /api/project",
            bytes: raw("POST", &format!("/api/project?{q}"), addr, "", Some(&body)),
            send: Send::Whole,
            expect: Expect::Api(400, format!("{key}:")),
        });
    }

    // Wrong methods on GET routes, and GET and others on /api/project.
    let get_paths = [
        "/api/model",
        "/api/material",
        "/api/render.png",
        "/api/bake",
        "/api/lobe",
        "/api/field",
        "/",
        "/index.html",
        "/explorer.js",
        "/map.js",
        "/plots.js",
        "/explorer.css",
    ];
    for path in get_paths {
        for method in [
            "POST", "PUT", "DELETE", "PATCH", "OPTIONS", "TRACE", "PURGE", "FOO",
        ] {
            let with_query = rng.below(2) == 0 && path.starts_with("/api/") && path != "/api/model";
            let target = if with_query {
                format!("{path}?latent={good_latent}")
            } else {
                path.to_string()
            };
            let body: Option<&[u8]> = if rng.below(2) == 0 {
                Some(b"")
            } else {
                Some(b"x=1")
            };
            cases.push(Case {
                kind: "method: not GET",
                bytes: raw(method, &target, addr, "", body),
                send: Send::Whole,
                expect: Expect::Api(405, format!("{method} {path}: use GET")),
            });
        }
    }
    for method in ["GET", "PUT", "DELETE", "PATCH", "OPTIONS"] {
        cases.push(Case {
            kind: "method: not POST",
            bytes: raw(method, "/api/project", addr, "", None),
            send: Send::Whole,
            expect: Expect::Api(405, format!("{method} /api/project: use POST")),
        });
    }
    cases.push(Case {
        kind: "method: HEAD on POST route",
        bytes: raw("HEAD", "/api/project", addr, "", None),
        send: Send::Whole,
        expect: Expect::Status(&[405]),
    });

    // Unknown paths.
    let mut unknown: Vec<String> = [
        "/api/nope",
        "/api",
        "/api/",
        "/api/model/",
        "/API/MODEL",
        "/api/render.PNG",
        "/api/render",
        "/api/Material",
        "/index.htm",
        "/explorer.js/",
        "/favicon.ico",
        "//api/model",
        "/api//model",
        "/api/model%00",
        "/api/material;latent=0",
        "/robots.txt",
        "/page/index.html",
        "/src/serve/page/explorer.js",
        "/explorer.js.map",
        "/%2fapi%2fmodel",
        "/api/model%2F",
        "/~root",
        "/.git/config",
        "/api/project/",
    ]
    .iter()
    .map(|p| p.to_string())
    .collect();
    for _ in 0..60 {
        let n = 1 + rng.below(40);
        let prefix = if rng.below(2) == 0 { "/api/" } else { "/" };
        unknown.push(format!(
            "{prefix}{}",
            rng.text(b"abcdefghijklmnopqrstuvwxyz0123456789._-~", n)
        ));
    }
    for path in unknown {
        let method = if rng.below(4) == 0 { "POST" } else { "GET" };
        cases.push(Case {
            kind: "path: unknown",
            bytes: raw(method, &path, addr, "", Some(b"")),
            send: Send::Whole,
            expect: Expect::Api(404, format!("no such page: {path}")),
        });
    }

    // Path traversal: 404 (or hyper's 400), never a file.
    for path in [
        "/../../etc/passwd",
        "/%2e%2e/%2e%2e/etc/passwd",
        "/..%2f..%2fetc%2fpasswd",
        "/%2e%2e%2f%2e%2e%2fetc%2fpasswd",
        "/explorer.js/../../../etc/passwd",
        "/..\\..\\etc\\passwd",
        "/%252e%252e/etc/passwd",
        "/.%2e/.%2e/etc/passwd",
        "/api/../../../../etc/passwd",
        "/./explorer.css",
        "/../explorer.js",
        "/..;/etc/passwd",
        "/%c0%ae%c0%ae/etc/passwd",
        "/....//....//etc/passwd",
        "/etc/passwd",
        "/proc/self/environ",
        "/api/../Cargo.toml",
        "/%2e%2e/Cargo.toml",
        "/../../../../../../../../../../../../etc/shadow",
    ] {
        cases.push(Case {
            kind: "path: traversal",
            bytes: raw("GET", path, addr, "", None),
            send: Send::Whole,
            expect: Expect::Status(&[400, 404]),
        });
    }

    // Garbage request lines and header fields.
    let host = format!("Host: {addr}\r\n");
    let fixed: Vec<(&'static str, Vec<u8>, Expect)> = vec![
        ("garbage: no CRLF", b"GET / HTTP/1.1".to_vec(), Expect::Rejected),
        ("garbage: unterminated head", format!("GET /api/model HTTP/1.1\r\n{host}").into_bytes(), Expect::Rejected),
        ("garbage: bare LF", b"GET /api/model HTTP/1.1\nHost: x\n\n".to_vec(), Expect::Tolerated),
        ("garbage: double spaces", format!("GET  /api/model  HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: tab", format!("GET\t/api/model\tHTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: lowercase method", format!("get /api/model HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Tolerated),
        ("garbage: lowercase version", format!("GET /api/model http/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: HTTP/9.9", format!("GET /api/model HTTP/9.9\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: HTTP/2.0 line", format!("GET /api/model HTTP/2.0\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: HTTP/0.9", b"GET /api/model\r\n\r\n".to_vec(), Expect::Rejected),
        ("garbage: no target", format!("GET HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: only method", b"GET\r\n\r\n".to_vec(), Expect::Rejected),
        ("garbage: relative target", format!("GET api/model HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: dot target", format!("GET ../../etc/passwd HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: asterisk", format!("GET * HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: CONNECT", format!("CONNECT 127.0.0.1:22 HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: absolute URI", format!("GET http://{addr}/api/nope HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: space in target", format!("GET /api/mo del HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: NUL in target", format!("GET /api/mo\0del HTTP/1.1\r\n{host}\r\n").into_bytes(), Expect::Rejected),
        ("garbage: raw byte in query", [b"GET /api/material?latent=0\xff,0 HTTP/1.1\r\n".as_slice(), host.as_bytes(), b"\r\n"].concat(), Expect::Rejected),
        ("garbage: header without colon", format!("GET /api/model HTTP/1.1\r\n{host}Bad Header\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: space before colon", format!("GET /api/model HTTP/1.1\r\n{host}X-A : b\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: empty header name", format!("GET /api/model HTTP/1.1\r\n{host}: b\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: obs-fold", format!("GET /api/model HTTP/1.1\r\n{host}X-A: b\r\n c\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: NUL in header", format!("GET /api/model HTTP/1.1\r\n{host}X-A: b\0c\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: overlong header line", format!("GET /api/model HTTP/1.1\r\n{host}X-Long: {}\r\n\r\n", "a".repeat(1 << 20)).into_bytes(), Expect::Rejected),
        ("garbage: overlong request line", format!("GET /api/material?latent={} HTTP/1.1\r\n{host}\r\n", "0".repeat(70_000)).into_bytes(), Expect::Rejected),
        ("garbage: 500 header fields", format!("GET /api/model HTTP/1.1\r\n{host}{}\r\n", (0..500).map(|i| format!("X-{i}: v\r\n")).collect::<String>()).into_bytes(), Expect::Rejected),
        ("garbage: Content-Length abc", format!("GET /api/model HTTP/1.1\r\n{host}Content-Length: abc\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: two Content-Lengths", format!("POST /api/project HTTP/1.1\r\n{host}Content-Length: 5\r\nContent-Length: 6\r\n\r\nabcde").into_bytes(), Expect::Rejected),
        ("garbage: Content-Length overflow", format!("POST /api/project HTTP/1.1\r\n{host}Content-Length: 99999999999999999999999\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: Content-Length -1", format!("POST /api/project HTTP/1.1\r\n{host}Content-Length: -1\r\n\r\n").into_bytes(), Expect::Rejected),
        ("garbage: Transfer-Encoding gzip", format!("POST /api/project HTTP/1.1\r\n{host}Transfer-Encoding: gzip\r\n\r\nabc").into_bytes(), Expect::Rejected),
        ("garbage: bad chunk", format!("POST /api/project HTTP/1.1\r\n{host}Transfer-Encoding: chunked\r\n\r\nzz\r\nabc\r\n").into_bytes(), Expect::Rejected),
        ("garbage: HTTP/2 preface", b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n\x00\x00\x00\x04\x00\x00\x00\x00\x00garbage".to_vec(), Expect::Rejected),
        ("garbage: TLS hello", b"\x16\x03\x01\x00\xa5\x01\x00\x00\xa1\x03\x03".to_vec(), Expect::Rejected),
        ("garbage: SSH banner", b"SSH-2.0-OpenSSH_9.6\r\n".to_vec(), Expect::Rejected),
        ("garbage: empty lines", b"\r\n\r\n\r\n\r\n".to_vec(), Expect::Rejected),
        ("garbage: nothing", Vec::new(), Expect::Rejected),
        // Odd but legal (or accepted by hyper): any non-5xx answer.
        ("quirk: missing Host", b"GET /api/model HTTP/1.1\r\nConnection: close\r\n\r\n".to_vec(), Expect::Tolerated),
        ("quirk: foreign Host", b"GET /api/model HTTP/1.1\r\nHost: evil.example\r\nConnection: close\r\n\r\n".to_vec(), Expect::Tolerated),
        ("quirk: two Hosts", format!("GET /api/model HTTP/1.1\r\n{host}{host}Connection: close\r\n\r\n").into_bytes(), Expect::Tolerated),
        ("quirk: HTTP/1.0", b"GET /api/model HTTP/1.0\r\n\r\n".to_vec(), Expect::Tolerated),
        ("quirk: Expect 100-continue GET", format!("GET /api/model HTTP/1.1\r\n{host}Expect: 100-continue\r\nConnection: close\r\n\r\n").into_bytes(), Expect::Tolerated),
        ("quirk: unknown Expect", format!("GET /api/model HTTP/1.1\r\n{host}Expect: teapot\r\nConnection: close\r\n\r\n").into_bytes(), Expect::Tolerated),
        ("quirk: chunked GET", format!("GET /api/model HTTP/1.1\r\n{host}Transfer-Encoding: chunked\r\nConnection: close\r\n\r\n0\r\n\r\n").into_bytes(), Expect::Tolerated),
        ("quirk: TE and CL", format!("GET /api/model HTTP/1.1\r\n{host}Transfer-Encoding: chunked\r\nContent-Length: 3\r\nConnection: close\r\n\r\n0\r\n\r\n").into_bytes(), Expect::Tolerated),
        ("quirk: 100 KB header", format!("GET /api/model HTTP/1.1\r\n{host}X-Big: {}\r\nConnection: close\r\n\r\n", "b".repeat(100_000)).into_bytes(), Expect::Tolerated),
        ("quirk: pipelined garbage", format!("GET /api/model HTTP/1.1\r\n{host}\r\n\x01\x02garbage\r\n\r\n").into_bytes(), Expect::Tolerated),
    ];
    for (kind, bytes, expect) in fixed {
        // Requests cut short are sent then given up on; whole ones wait for the answer (hyper
        // drops a connection whose client shuts its side before the answer is ready).
        // (Blank lines before a request are skipped: the server waits for the request.)
        let whole = (bytes.ends_with(b"\r\n\r\n") && kind != "garbage: empty lines")
            || kind == "garbage: bad chunk";
        let send = if whole { Send::Whole } else { Send::ThenClose };
        cases.push(Case {
            kind,
            bytes,
            send,
            expect,
        });
    }
    // Random bytes, random printable lines, random headers.
    for _ in 0..60 {
        let n = 1 + rng.below(3000);
        cases.push(Case {
            kind: "garbage: random bytes",
            bytes: rng.bytes(n),
            send: Send::ThenClose,
            expect: Expect::Rejected,
        });
    }
    for _ in 0..40 {
        let n = 1 + rng.below(200);
        let mut line = rng
            .text(
                b"ABCDEFGHIJKLMNOPQRSTUVWXYZ abcdefghijklmnopqrstuvwxyz/?=&%:;.,",
                n,
            )
            .into_bytes();
        line.extend_from_slice(b"\r\n\r\n");
        // A random line with no "HTTP/1." version is never a valid request line.
        cases.push(Case {
            kind: "garbage: random line",
            bytes: line,
            send: Send::Whole,
            expect: Expect::Rejected,
        });
    }
    for _ in 0..40 {
        let n = 1 + rng.below(60);
        let name = rng.text(b"abc-XYZ\x01 \"(),/:;<=>?@[\\]{}\x7f", n);
        let n = 1 + rng.below(20);
        let value = rng.text(b"abc \t\x01\x7f", n);
        let bytes = format!(
            "GET /api/model HTTP/1.1\r\n{host}{name}: {value}\r\nConnection: close\r\n\r\n"
        )
        .into_bytes();
        cases.push(Case {
            kind: "garbage: random header",
            bytes,
            send: Send::Whole,
            expect: Expect::Tolerated,
        });
    }

    // Truncated bodies: Content-Length larger than what is sent, then the client closes.
    for _ in 0..50 {
        let length = 1 + rng.below(merl as usize);
        let sent = rng.below(length.min(4096));
        let payload = if rng.below(2) == 0 {
            let dims = m.table_shape.map(|x| x as i32);
            let mut b = merl_like(dims, &rng.bytes(sent.saturating_sub(12)));
            b.truncate(sent);
            b
        } else {
            rng.bytes(sent)
        };
        let mut bytes = format!(
            "POST /api/project?name=cut.binary HTTP/1.1\r\n{host}Connection: close\r\nContent-Length: {length}\r\n\r\n"
        )
        .into_bytes();
        bytes.extend_from_slice(&payload);
        cases.push(Case {
            kind: "body: truncated",
            bytes,
            send: Send::ThenClose,
            expect: Expect::Api(400, "body:".into()),
        });
    }

    // Oversized bodies: refused from the header alone (nothing of the body is sent).
    let mut lengths: Vec<u64> = vec![
        merl + 1,
        merl + 12,
        2 * merl,
        1 << 31,
        1 << 40,
        1_000_000_000_000,
        u64::MAX / 2,
    ];
    for _ in 0..40 {
        lengths.push(merl + 1 + rng.next() % (merl * 100));
    }
    for length in lengths {
        let expect_continue = if rng.below(2) == 0 {
            "Expect: 100-continue\r\n"
        } else {
            ""
        };
        let bytes = format!(
            "POST /api/project HTTP/1.1\r\n{host}Connection: close\r\n{expect_continue}Content-Length: {length}\r\n\r\n"
        )
        .into_bytes();
        cases.push(Case {
            kind: "body: oversized",
            bytes,
            send: Send::Whole,
            expect: Expect::Api(
                413,
                format!("body of {length} bytes; a MERL table of this model is {merl} bytes"),
            ),
        });
    }

    // POST without Content-Length: 411, also when chunked.
    for k in 0..20 {
        let bytes = if k % 2 == 0 {
            format!("POST /api/project HTTP/1.1\r\n{host}Connection: close\r\n\r\n").into_bytes()
        } else {
            let n = 1 + rng.below(100);
            let chunk = rng.bytes(n);
            let mut b = format!(
                "POST /api/project HTTP/1.1\r\n{host}Connection: close\r\nTransfer-Encoding: chunked\r\n\r\n{:x}\r\n",
                chunk.len()
            )
            .into_bytes();
            b.extend_from_slice(&chunk);
            b.extend_from_slice(b"\r\n0\r\n\r\n");
            b
        };
        cases.push(Case {
            kind: "body: no Content-Length",
            bytes,
            send: Send::Whole,
            expect: Expect::Api(411, "body:".into()),
        });
    }

    // Bodies that are not a MERL table of the model's shape: 400 naming the body.
    let dims = m.table_shape.map(|x| x as i32);
    let mut bodies: Vec<Vec<u8>> = vec![
        Vec::new(),
        b"hello".to_vec(),
        b"{\"json\": true}".to_vec(),
        vec![0u8; 12],
        vec![0xffu8; 12],
        merl_like(dims, &[]),
        merl_like(dims, &[0u8; 800]),
        merl_like(
            [dims[0], dims[1], dims[2] - 1],
            &vec![0u8; 3 * 8 * (dims[0] * dims[1] * (dims[2] - 1)) as usize],
        ),
        merl_like([1, 1, 1], &[0u8; 24]),
        merl_like([-1, 16, 32], &[0u8; 64]),
        merl_like([i32::MAX, i32::MAX, i32::MAX], &[0u8; 64]),
        merl_like([0, 0, 0], &[]),
    ];
    // The model's shape with a payload one double short.
    bodies.push(merl_like(dims, &vec![0u8; merl as usize - 12 - 8]));
    for _ in 0..40 {
        let n = rng.below(3000);
        bodies.push(rng.bytes(n));
    }
    for body in bodies {
        assert!(body.len() as u64 <= merl);
        cases.push(Case {
            kind: "body: not MERL",
            bytes: raw(
                "POST",
                "/api/project?name=junk.binary",
                addr,
                "",
                Some(&body),
            ),
            send: Send::Whole,
            expect: Expect::Api(400, "body:".into()),
        });
    }
    cases
}

/// Sends `case` and checks the answer; returns a description of the failure, if any.
fn check(addr: SocketAddr, case: &Case) -> Result<Option<u16>, String> {
    let started = Instant::now();
    let answer: std::io::Result<Response> = match case.send {
        Send::Whole => request(addr, &case.bytes, TIMEOUT),
        Send::ThenClose => send_partial(addr, &case.bytes, TIMEOUT).and_then(|mut stream| {
            let _ = stream.shutdown(Shutdown::Write);
            read_from(&mut stream, TIMEOUT, case.bytes.starts_with(b"HEAD "))
        }),
    };
    let elapsed = started.elapsed();
    let shown = || String::from_utf8_lossy(&case.bytes[..case.bytes.len().min(160)]).into_owned();
    let response = match answer {
        Ok(r) => r,
        Err(e) if e.kind() == std::io::ErrorKind::TimedOut || elapsed >= TIMEOUT => {
            return Err(format!(
                "{}: no answer within {TIMEOUT:?} ({e}) to {:?}",
                case.kind,
                shown()
            ));
        }
        // A closed or reset connection without a response.
        Err(e) => {
            return match case.expect {
                Expect::Rejected | Expect::Tolerated => Ok(None),
                Expect::Api(400, ref p) if p == "body:" && matches!(case.send, Send::ThenClose) => {
                    Ok(None)
                }
                _ => Err(format!("{}: no response ({e}) to {:?}", case.kind, shown())),
            };
        }
    };
    let status = response.status;
    if status >= 500 {
        return Err(format!(
            "{}: HTTP {status} {:?} to {:?}",
            case.kind,
            response.text(),
            shown()
        ));
    }
    match &case.expect {
        Expect::Api(want, prefix) => {
            if status != *want {
                return Err(format!(
                    "{}: HTTP {status} (wanted {want}) {:?} to {:?}",
                    case.kind,
                    response.text(),
                    shown()
                ));
            }
            let sentence = error_sentence(&response).ok_or_else(|| {
                format!(
                    "{}: HTTP {status} body is not {{\"error\": …}}: {:?}",
                    case.kind,
                    response.text()
                )
            })?;
            if !sentence.starts_with(prefix.as_str()) {
                return Err(format!(
                    "{}: error {sentence:?} does not start with {prefix:?} (request {:?})",
                    case.kind,
                    shown()
                ));
            }
            if !response
                .header("content-type")
                .is_some_and(|t| t.starts_with("application/json"))
            {
                return Err(format!(
                    "{}: error body without a JSON content type",
                    case.kind
                ));
            }
            if status == 405 {
                let allow = response.header("allow").unwrap_or("");
                let wanted = if case.bytes.windows(12).any(|w| w == b"/api/project") {
                    "POST"
                } else {
                    "GET"
                };
                if allow != wanted {
                    return Err(format!(
                        "{}: 405 with Allow {allow:?}, not {wanted}",
                        case.kind
                    ));
                }
            }
        }
        Expect::Status(list) => {
            if !list.contains(&status) {
                return Err(format!(
                    "{}: HTTP {status} (wanted one of {list:?}) to {:?}",
                    case.kind,
                    shown()
                ));
            }
            if case.kind == "path: traversal" && response.text().contains("root:") {
                return Err(format!(
                    "{}: a system file was served for {:?}",
                    case.kind,
                    shown()
                ));
            }
        }
        Expect::Rejected => {
            if status < 400 {
                return Err(format!(
                    "{}: HTTP {status} to garbage {:?}",
                    case.kind,
                    shown()
                ));
            }
        }
        Expect::Tolerated => {}
    }
    Ok(Some(status))
}

// ---------------------------------------------------------------------------------------------
// The tests.

/// (a) Without `--host` the server binds 127.0.0.1, says so, and answers there.
#[test]
fn default_bind_address_is_loopback() {
    let m = model();
    let server = Server::start(&m.path, &[]);
    assert_eq!(
        server.first_line,
        format!(
            "serving {} at http://127.0.0.1:{}/",
            m.path.display(),
            server.addr.port()
        )
    );
    assert_eq!(server.addr.ip().to_string(), "127.0.0.1");
    let r = get(server.addr, "/api/model");
    assert_eq!(r.status, 200, "{}", r.text());
    assert_eq!(r.json()["names"].as_array().unwrap().len(), m.names.len());
    // The listening socket in the kernel's table is bound to 127.0.0.1 (0100007F), not to
    // 0.0.0.0 or a public address.
    let port_hex = format!("{:04X}", server.addr.port());
    let table = std::fs::read_to_string("/proc/net/tcp").expect("/proc/net/tcp");
    let listening: Vec<&str> = table
        .lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            // f[1] local address, f[3] state (0A: LISTEN).
            (f.len() > 3 && f[3] == "0A" && f[1].ends_with(&format!(":{port_hex}"))).then_some(f[1])
        })
        .collect();
    assert_eq!(
        listening,
        vec![format!("0100007F:{port_hex}").as_str()],
        "listening sockets on the port"
    );
    let tcp6 = std::fs::read_to_string("/proc/net/tcp6").unwrap_or_default();
    assert!(
        !tcp6.lines().skip(1).any(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            f.len() > 3 && f[3] == "0A" && f[1].ends_with(&format!(":{port_hex}"))
        }),
        "the server also listens on IPv6"
    );
}

/// (b) Over a thousand malformed requests, with clients stalled midway throughout; then a
/// correct answer from the same process.
#[test]
fn malformed_requests_get_4xx_and_the_server_goes_on() {
    let m = model();
    let mut server = Server::start(&m.path, &[]);
    let addr = server.addr;
    let started = Instant::now();

    // Clients that stop sending midway, kept open while everything else goes on: a request
    // head cut off, a body cut off (the server gives up on it after 10 s: 408), and a
    // connection that never sends a byte.
    let stalled_head = send_partial(
        addr,
        format!("GET /api/model HTTP/1.1\r\nHost: {addr}\r\nX-Stalled: ").as_bytes(),
        TIMEOUT,
    )
    .expect("stalled head sent");
    let stalled_body_at = Instant::now();
    let mut stalled_body = send_partial(
        addr,
        &[
            format!(
                "POST /api/project?name=slow.binary HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Length: {}\r\n\r\n",
                m.merl_bytes
            )
            .as_bytes(),
            &merl_like(m.table_shape.map(|x| x as i32), &[0u8; 500]),
        ]
        .concat(),
        TIMEOUT,
    )
    .expect("stalled body sent");
    let silent = http::connect(addr, TIMEOUT).expect("silent connection");

    let cases = malformed_cases(addr, m, 0x5eed_0bad_c0de);
    assert!(
        cases.len() >= 1000,
        "only {} malformed requests",
        cases.len()
    );
    let mut failures = Vec::new();
    let mut tally: std::collections::BTreeMap<String, usize> = std::collections::BTreeMap::new();
    for case in &cases {
        match check(addr, case) {
            Ok(status) => {
                let class = if case.kind.starts_with("quirk") || case.kind.starts_with("garbage") {
                    case.kind
                } else {
                    case.kind.split(':').next().unwrap()
                };
                let key = format!(
                    "{class} → {}",
                    status.map_or("closed".to_string(), |s| s.to_string())
                );
                *tally.entry(key).or_default() += 1;
            }
            Err(e) => failures.push(e),
        }
        if failures.len() >= 20 {
            break;
        }
    }
    note(&format!(
        "{} malformed requests in {:.1} s: {tally:?}",
        cases.len(),
        started.elapsed().as_secs_f64()
    ));
    assert!(
        server.is_running(),
        "the server died during the malformed requests"
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );

    // The stalled clients did not stop the others; the stalled body gets its 408 once 10 s
    // have passed with nothing more.
    let r = read_from(&mut stalled_body, BODY_TIMEOUT + TIMEOUT, false)
        .expect("an answer to the stalled body");
    let waited = stalled_body_at.elapsed();
    assert_eq!(r.status, 408, "stalled body: {}", r.text());
    let sentence = error_sentence(&r).expect("a JSON error");
    assert!(sentence.starts_with("body:"), "{sentence:?}");
    assert!(
        waited >= BODY_TIMEOUT - Duration::from_millis(500),
        "408 after only {waited:?}"
    );
    note(&format!(
        "stalled body answered 408 after {:.1} s",
        waited.as_secs_f64()
    ));

    // A normal request gets the right answer: at each training point the kriging weights are
    // that material's alone, and σ is 0.
    for (k, point) in m.latent.iter().enumerate() {
        let r = get(
            addr,
            &format!("/api/material?latent={}", latent_text(point)),
        );
        assert_eq!(r.status, 200, "{}", r.text());
        let v = r.json();
        let w0 = &v["weights"][0];
        assert_eq!(w0["index"].as_u64(), Some(k as u64), "material {k}: {w0}");
        assert_eq!(w0["name"].as_str(), Some(m.names[k].as_str()));
        let weight = w0["weight"].as_f64().unwrap();
        assert!((weight - 1.0).abs() < 1e-6, "material {k}: weight {weight}");
        let sigma = v["sigma"].as_f64().unwrap();
        assert!(sigma.abs() < 1e-6, "material {k}: sigma {sigma}");
        for w in v["weights"].as_array().unwrap().iter().skip(1) {
            assert!(
                w["weight"].as_f64().unwrap().abs() < 1e-6,
                "material {k}: {w}"
            );
        }
        assert_eq!(v["nearest"][0]["index"].as_u64(), Some(k as u64));
    }
    let r = get(
        addr,
        &format!(
            "/api/render.png?latent={}&size=8",
            latent_text(&m.latent[0])
        ),
    );
    assert_eq!(r.status, 200);
    assert!(r.body.starts_with(b"\x89PNG\r\n\x1a\n"));
    drop(silent);
    drop(stalled_head);
    assert!(server.is_running(), "the server is no longer running");
    note(&format!(
        "malformed test done in {:.1} s",
        started.elapsed().as_secs_f64()
    ));
}

/// (c) 200 preview renders at once, from 200 threads: every one answered with a valid 64 × 64
/// PNG, none refused (the queue holds 256), and the server's peak memory bounded.
#[test]
fn two_hundred_concurrent_previews() {
    const CLIENTS: usize = 200;
    const SIZE: u32 = 64;
    let m = model();
    let server = Server::start(&m.path, &[]);
    let addr = server.addr;
    // Warm: the first render maps the model's pages.
    let r = get(
        addr,
        &format!(
            "/api/render.png?latent={}&size={SIZE}",
            latent_text(&m.latent[0])
        ),
    );
    assert_eq!(r.status, 200);
    let hwm_before = server.vm_kib("VmHWM:");
    let started = Instant::now();
    let barrier = Arc::new(Barrier::new(CLIENTS));
    let mut rng = Rng(0xc0ffee);
    let threads: Vec<_> = (0..CLIENTS)
        .map(|i| {
            let latent = random_latent(&mut rng, m);
            let barrier = barrier.clone();
            std::thread::Builder::new()
                .name(format!("preview-{i}"))
                .stack_size(512 * 1024)
                .spawn(move || {
                    let raw = raw(
                        "GET",
                        &format!(
                            "/api/render.png?latent={}&size={SIZE}",
                            latent_text(&latent)
                        ),
                        addr,
                        "",
                        None,
                    );
                    barrier.wait();
                    let t = Instant::now();
                    let r = request(addr, &raw, Duration::from_secs(180));
                    (latent, r, t.elapsed())
                })
                .unwrap()
        })
        .collect();
    let mut failures = Vec::new();
    let mut statuses: std::collections::BTreeMap<u16, usize> = std::collections::BTreeMap::new();
    let mut slowest = Duration::ZERO;
    for t in threads {
        let (latent, r, took) = t.join().expect("a client thread panicked");
        slowest = slowest.max(took);
        match r {
            Err(e) => failures.push(format!("{latent:?}: {e}")),
            Ok(r) => {
                *statuses.entry(r.status).or_default() += 1;
                if r.status != 200 {
                    failures.push(format!("{latent:?}: HTTP {} {}", r.status, r.text()));
                    continue;
                }
                if r.header("content-type") != Some("image/png") {
                    failures.push(format!(
                        "{latent:?}: content type {:?}",
                        r.header("content-type")
                    ));
                }
                match decode_png(&r.body) {
                    Ok((w, h)) if w == SIZE && h == SIZE => {}
                    Ok((w, h)) => failures.push(format!("{latent:?}: a {w}x{h} PNG")),
                    Err(e) => failures.push(format!("{latent:?}: not a PNG ({e})")),
                }
            }
        }
    }
    let wall = started.elapsed();
    let hwm_after = server.vm_kib("VmHWM:");
    let model_bytes = std::fs::metadata(&m.path).unwrap().len();
    // The bound: the model is memory-mapped (its pages count as resident once touched: at
    // most the file size), plus the runtime, 2 render workers' buffers (a 64 px render is a
    // few hundred KB) and 200 queued requests (a few KB each): 200 MB is an order of magnitude
    // of headroom over that, yet far below what 200 renders held at once or an unbounded queue
    // of full-size renders would take.
    let bound_kib = (model_bytes + 200 * 1024 * 1024) / 1024;
    note(&format!(
        "{CLIENTS} concurrent previews: {statuses:?} in {:.1} s (slowest {:.1} s); VmHWM {} KiB before, {} KiB after (bound {} KiB, model {} KiB)",
        wall.as_secs_f64(),
        slowest.as_secs_f64(),
        hwm_before,
        hwm_after,
        bound_kib,
        model_bytes / 1024
    ));
    assert!(
        failures.is_empty(),
        "{} of {CLIENTS} previews failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(
        hwm_after <= bound_kib,
        "peak RSS {hwm_after} KiB is beyond {bound_kib} KiB"
    );
}

fn decode_png(bytes: &[u8]) -> Result<(u32, u32), String> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().map_err(|e| e.to_string())?;
    let mut buf = vec![0; reader.output_buffer_size().ok_or("no buffer size")?];
    let info = reader.next_frame(&mut buf).map_err(|e| e.to_string())?;
    Ok((info.width, info.height))
}

/// (d) SIGTERM: the requests in flight at that moment are answered, then the process exits
/// with success, promptly.
#[test]
fn sigterm_answers_requests_in_flight_then_exits() {
    let m = model();
    // One worker, so that the requests queue behind each other and are surely in flight when
    // the signal comes.
    let mut server = Server::start(&m.path, &["--workers", "1"]);
    let addr = server.addr;
    let latent = latent_text(&m.latent[1]);
    let targets = [
        format!("/api/render.png?latent={latent}&size=256"),
        format!("/api/render.png?latent={latent}&size=256"),
        format!("/api/render.png?latent={latent}&size=96"),
        format!("/api/material?latent={latent}"),
    ];
    let (tx, rx) = mpsc::channel();
    let mut streams = Vec::new();
    for (i, target) in targets.iter().enumerate() {
        let stream =
            send_partial(addr, &raw("GET", target, addr, "", None), TIMEOUT).expect("request sent");
        streams.push((i, stream));
    }
    let readers: Vec<_> = streams
        .into_iter()
        .map(|(i, mut stream)| {
            let tx = tx.clone();
            std::thread::spawn(move || {
                let r = read_from(&mut stream, Duration::from_secs(120), false);
                let _ = tx.send((i, r, Instant::now()));
            })
        })
        .collect();
    drop(tx);
    // The server has read the requests (they are on its queue) before the signal; the readers
    // note when each answer arrives.
    std::thread::sleep(Duration::from_millis(300));
    let signalled = Instant::now();
    server.sigterm();
    let mut answered_after_signal = 0;
    for _ in 0..targets.len() {
        let (i, r, at) = rx
            .recv_timeout(Duration::from_secs(150))
            .expect("every request is answered");
        let r = r.unwrap_or_else(|e| panic!("{}: no answer after SIGTERM: {e}", targets[i]));
        assert_eq!(r.status, 200, "{}: {}", targets[i], r.text());
        if i < targets.len() - 1 {
            decode_png(&r.body).unwrap_or_else(|e| panic!("{}: {e}", targets[i]));
        } else {
            assert!(r.json()["weights"].is_array());
        }
        if at > signalled {
            answered_after_signal += 1;
        }
    }
    for t in readers {
        t.join().unwrap();
    }
    assert!(
        answered_after_signal > 0,
        "every request finished before the signal: the test proved nothing"
    );
    let status = server
        .wait_exit(SHUTDOWN_GRACE + Duration::from_secs(20))
        .expect("the server exits after SIGTERM");
    let took = signalled.elapsed();
    assert!(status.success(), "exit status after SIGTERM: {status}");
    note(&format!(
        "SIGTERM: {answered_after_signal} of {} requests answered after it; {status} {:.1} s after the signal",
        targets.len(),
        took.as_secs_f64()
    ));
    // Nothing listens any more.
    assert!(
        TcpStream::connect_timeout(&addr, Duration::from_secs(2)).is_err(),
        "the port still accepts connections after the exit"
    );
}

/// (d′) SIGTERM with a client stalled in its request head: the exit still comes, with success,
/// within the shutdown grace.
#[test]
fn sigterm_with_a_stalled_client_exits_within_the_grace() {
    let m = model();
    let mut server = Server::start(&m.path, &[]);
    let addr = server.addr;
    let _stalled = send_partial(
        addr,
        format!("GET /api/model HTTP/1.1\r\nHost: {addr}\r\n").as_bytes(),
        TIMEOUT,
    )
    .expect("stalled head sent");
    let r = get(addr, "/api/model");
    assert_eq!(r.status, 200);
    let signalled = Instant::now();
    server.sigterm();
    let status = server
        .wait_exit(SHUTDOWN_GRACE + Duration::from_secs(20))
        .expect("the server exits after SIGTERM despite the stalled client");
    assert!(status.success(), "exit status after SIGTERM: {status}");
    note(&format!(
        "SIGTERM with a stalled client: {status} after {:.1} s",
        signalled.elapsed().as_secs_f64()
    ));
}
