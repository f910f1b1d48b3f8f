//! `gp-train serve` (docs/EXPLORER.md) against hostile and heavy clients, over raw loopback
//! sockets: the default bind address and the `Host` check that guards it; over a thousand
//! malformed requests (broken query strings, wrong methods, unknown paths, path traversal,
//! foreign or missing `Host`, garbage request lines and headers, truncated, oversized and missing
//! bodies, clients that stop midway), each answered with the documented 4xx — never a 5xx, never
//! a hang — after which the server still answers correctly; clients stalled in their request
//! head, closed by the server; 200 concurrent preview renders, all answered, with the server's
//! peak memory bounded; and SIGTERM, which answers the requests in flight and exits cleanly.
//!
//! Every request is generated deterministically (a SplitMix64 stream with a fixed seed), every
//! socket has read and write timeouts, every loop is bounded, and only 127.0.0.1 is contacted.

#[path = "../common/mod.rs"]
mod common;

mod bind;
mod body_cases;
mod cases;
mod load;
mod malformed;
mod query_cases;
mod query_values;
mod request_cases;
mod rng;
mod shutdown;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde_json::Value;

use common::http::{get, Response};
use common::server::{small_model, Server};

/// Bound on one exchange with the server: generous for a loaded 2-core machine, finite.
const TIMEOUT: Duration = Duration::from_secs(30);
/// A request body must be complete within this long, else 408 (docs/EXPLORER.md).
const BODY_TIMEOUT: Duration = Duration::from_secs(10);
/// The server closes a connection whose request head has not arrived within 10 s; the tests
/// allow it this long.
const HEADER_CLOSE_BOUND: Duration = Duration::from_secs(15);
/// How long requests in flight may take after SIGTERM (`SHUTDOWN_GRACE` in serve/http.rs).
const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);

/// The test model (the explorer tests' small model, d = 2) and what the server says about it.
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
        let dir = common::tempdir("serve-hostile");
        let t = Instant::now();
        let (path, _tables) = small_model(&dir, 2, "softplus");
        note(&format!(
            "model built in {:.1} s",
            t.elapsed().as_secs_f64()
        ));
        let server = Server::start(&path, &[]);
        let info = get(server.addr, "/api/model");
        assert_eq!(info.status, 200, "/api/model: {}", info.text());
        let v = info.json();
        let numbers = |x: &Value| -> Vec<f64> {
            x.as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_f64().unwrap())
                .collect()
        };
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
            .map(numbers)
            .collect();
        let shape = numbers(&v["table_shape"]);
        TestModel {
            path,
            names,
            latent,
            dim: v["latent_dim"].as_u64().unwrap() as usize,
            merl_bytes: v["limits"]["max_body_bytes"].as_u64().unwrap(),
            table_shape: [shape[0] as u64, shape[1] as u64, shape[2] as u64],
        }
    })
}

fn note(message: &str) {
    eprintln!("[serve_hostile] {message}");
}

/// A latent point as the query writes it (`{}` round-trips f64 exactly).
fn latent_text(p: &[f64]) -> String {
    p.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// `METHOD TARGET HTTP/1.1` with `Host` and `Connection: close`, `extra` header lines and, if
/// given, a body with its `Content-Length`.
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

/// A MERL `.binary` header (three little-endian i32 dimensions, here in the model's own order)
/// followed by `payload` bytes.
fn merl_like(dims: [i32; 3], payload: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(12 + payload.len());
    for d in dims {
        out.extend_from_slice(&d.to_le_bytes());
    }
    out.extend_from_slice(payload);
    out
}

/// One IPv4 TCP socket of this machine, from /proc/net/tcp.
struct TcpSocket {
    /// `0100007F:1F90` (address and port in hex, as the kernel writes them).
    local: String,
    remote: String,
    /// `0A` is LISTEN, `01` ESTABLISHED.
    state: String,
    /// Bytes received and not yet read by the socket's owner.
    rx_queue: u64,
}

/// The IPv4 (`/proc/net/tcp`) or IPv6 (`/proc/net/tcp6`) socket table.
fn tcp_sockets(table: &str) -> Vec<TcpSocket> {
    let text = std::fs::read_to_string(format!("/proc/net/{table}")).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            // f[1] local, f[2] remote, f[3] state, f[4] tx_queue:rx_queue.
            let rx = f.get(4)?.split_once(':')?.1;
            Some(TcpSocket {
                local: f[1].to_string(),
                remote: f[2].to_string(),
                state: f[3].to_string(),
                rx_queue: u64::from_str_radix(rx, 16).ok()?,
            })
        })
        .collect()
}

/// `PORT` as the socket tables write it after the address (`:1F90`).
fn port_hex(port: u16) -> String {
    format!(":{port:04X}")
}
