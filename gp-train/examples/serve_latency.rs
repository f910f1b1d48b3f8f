//! Latency of `gp-train serve` as the explorer page uses it (docs/EXPLORER.md), against a
//! release build of the server:
//!
//! ```sh
//! cargo build --release -p gp-train
//! cargo run --release -p gp-train --example serve_latency -- MODEL.gpb [--rounds 100] \
//!     [--seconds 10] [--burst 200] [--workers N] [--bin target/release/gp-train]
//! ```
//!
//! Starts `gp-train serve MODEL --port 0`, then measures, one connection per request (as a
//! browser's fetch without keep-alive; loopback connection setup is tens of µs):
//!
//! - **baseline**: `GET /api/model`, a trivial request, one at a time;
//! - **drag**: `/api/render.png` size 64 at points along latent segments between training
//!   materials, one at a time (the page throttles previews to one in flight);
//! - **release**: a size-256 render and `/api/material` at once (what the page asks for when the
//!   pointer stops), timed until both have answered;
//! - **material throughput**: `/api/material` at random points from 1 and from 4 clients, each
//!   sending its next request as soon as the last is answered, for `--seconds` each;
//! - **burst** (with `--burst N`): N size-64 previews at once, and the server's peak resident
//!   memory (VmHWM) before and after.
//!
//! Prints markdown tables.

#[path = "../tests/common/http.rs"]
mod http;

use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::sync::{mpsc, Arc, Barrier};
use std::time::{Duration, Instant};

use http::{request, Response};

const TIMEOUT: Duration = Duration::from_secs(300);

struct Options {
    model: PathBuf,
    bin: PathBuf,
    rounds: usize,
    seconds: f64,
    burst: Option<usize>,
    workers: Option<usize>,
}

fn usage() -> ! {
    eprintln!(
        "usage: serve_latency MODEL.gpb [--rounds R] [--seconds S] [--burst N] [--workers N] [--bin PATH]"
    );
    std::process::exit(2)
}

fn options() -> Options {
    let mut args = std::env::args().skip(1);
    let mut model = None;
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let workspace = manifest
        .parent()
        .map_or_else(|| manifest.clone(), PathBuf::from);
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| workspace.join("target"), PathBuf::from);
    let mut o = Options {
        model: PathBuf::new(),
        bin: target.join("release").join("gp-train"),
        rounds: 100,
        seconds: 10.0,
        burst: None,
        workers: None,
    };
    while let Some(a) = args.next() {
        let mut value = || args.next().unwrap_or_else(|| usage());
        match a.as_str() {
            "--rounds" => o.rounds = value().parse().unwrap_or_else(|_| usage()),
            "--seconds" => o.seconds = value().parse().unwrap_or_else(|_| usage()),
            "--burst" => o.burst = Some(value().parse().unwrap_or_else(|_| usage())),
            "--workers" => o.workers = Some(value().parse().unwrap_or_else(|_| usage())),
            "--bin" => o.bin = PathBuf::from(value()),
            "-h" | "--help" => usage(),
            _ if a.starts_with('-') => usage(),
            _ if model.is_none() => model = Some(PathBuf::from(a)),
            _ => usage(),
        }
    }
    o.model = model.unwrap_or_else(|| usage());
    if o.rounds == 0 {
        usage();
    }
    o
}

/// The server, killed when dropped.
struct Server {
    child: Child,
    addr: SocketAddr,
}

impl Server {
    fn start(o: &Options) -> (Server, Duration) {
        let t = Instant::now();
        let mut cmd = Command::new(&o.bin);
        cmd.arg("serve").arg(&o.model).args(["--port", "0"]);
        if let Some(w) = o.workers {
            cmd.args(["--workers", &w.to_string()]);
        }
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap_or_else(|e| {
                panic!(
                    "{}: {e} (build it: cargo build --release -p gp-train)",
                    o.bin.display()
                )
            });
        let stdout = child.stdout.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut lines = BufReader::new(stdout).lines();
            if let Some(Ok(line)) = lines.next() {
                let _ = tx.send(line);
            }
            for _ in lines {}
        });
        let Ok(line) = rx.recv_timeout(Duration::from_secs(300)) else {
            let _ = child.kill();
            panic!("the server printed nothing within 300 s");
        };
        let addr: SocketAddr = line
            .rsplit("http://")
            .next()
            .and_then(|a| a.trim_end_matches('/').parse().ok())
            .unwrap_or_else(|| panic!("first line {line:?} names no address"));
        (Server { child, addr }, t.elapsed())
    }

    fn vm_kib(&self, field: &str) -> u64 {
        std::fs::read_to_string(format!("/proc/{}/status", self.child.id()))
            .ok()
            .and_then(|s| {
                s.lines()
                    .find_map(|l| l.strip_prefix(field))
                    .and_then(|r| r.trim().trim_end_matches("kB").trim().parse().ok())
            })
            .unwrap_or(0)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn get(addr: SocketAddr, target: &str) -> Response {
    let raw = format!("GET {target} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
    let r = request(addr, raw.as_bytes(), TIMEOUT).unwrap_or_else(|e| panic!("GET {target}: {e}"));
    assert_eq!(r.status, 200, "GET {target}: {}", r.text());
    r
}

/// Times `GET target`, which must answer 200.
fn timed(addr: SocketAddr, target: &str) -> Duration {
    let t = Instant::now();
    get(addr, target);
    t.elapsed()
}

fn latent_text(p: &[f64]) -> String {
    p.iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// SplitMix64.
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct Stats {
    n: usize,
    p50: f64,
    p95: f64,
    mean: f64,
}

fn stats(samples: &[Duration]) -> Stats {
    let mut ms: Vec<f64> = samples.iter().map(|d| d.as_secs_f64() * 1e3).collect();
    ms.sort_by(f64::total_cmp);
    let rank = |q: f64| ms[((q * ms.len() as f64).ceil() as usize).clamp(1, ms.len()) - 1];
    Stats {
        n: ms.len(),
        p50: rank(0.5),
        p95: rank(0.95),
        mean: ms.iter().sum::<f64>() / ms.len() as f64,
    }
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

/// Points along the segments material 0 → 1 → 2 → … (cyclic), `n` in all, evenly spaced in
/// the segment parameter.
fn drag_path(latent: &[Vec<f64>], n: usize) -> Vec<Vec<f64>> {
    let m = latent.len();
    let segments = m.clamp(1, 8);
    let per = n.div_ceil(segments).max(1);
    let mut out = Vec::with_capacity(n);
    'outer: for s in 0..segments {
        let (a, b) = (&latent[s % m], &latent[(s + 1) % m]);
        for k in 0..per {
            if out.len() == n {
                break 'outer;
            }
            let t = (k as f64 + 0.5) / per as f64;
            out.push(a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect());
        }
    }
    out
}

/// Requests per second of `/api/material` at random points from `clients` clients, each
/// sending its next request when the last is answered, for `seconds`.
fn throughput(addr: SocketAddr, latent: &[Vec<f64>], clients: usize, seconds: f64) -> (f64, Stats) {
    let dim = latent[0].len();
    let lo: Vec<f64> = (0..dim)
        .map(|k| latent.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..dim)
        .map(|k| {
            latent
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let barrier = Arc::new(Barrier::new(clients));
    let started = Instant::now() + Duration::from_millis(50);
    let end = started + Duration::from_secs_f64(seconds);
    let threads: Vec<_> = (0..clients)
        .map(|c| {
            let (lo, hi, barrier) = (lo.clone(), hi.clone(), barrier.clone());
            std::thread::spawn(move || {
                let mut rng = Rng(0x7e57 + c as u64);
                let mut samples = Vec::new();
                barrier.wait();
                while Instant::now() < end {
                    let p: Vec<f64> = lo
                        .iter()
                        .zip(&hi)
                        .map(|(a, b)| a + (b - a) * rng.unit())
                        .collect();
                    samples.push(timed(
                        addr,
                        &format!("/api/material?latent={}", latent_text(&p)),
                    ));
                }
                samples
            })
        })
        .collect();
    let mut all = Vec::new();
    for t in threads {
        all.extend(t.join().unwrap());
    }
    let wall = started.elapsed().as_secs_f64();
    (all.len() as f64 / wall, stats(&all))
}

fn main() {
    let o = options();
    let model_bytes = std::fs::metadata(&o.model).map(|m| m.len()).unwrap_or(0);
    println!(
        "model {} ({:.1} MB), server {}, load average at start {}",
        o.model.display(),
        model_bytes as f64 / 1e6,
        o.bin.display(),
        loadavg()
    );
    let (server, startup) = Server::start(&o);
    let addr = server.addr;
    let info: serde_json::Value = serde_json::from_slice(&get(addr, "/api/model").body).unwrap();
    let latent: Vec<Vec<f64>> = info["latent"]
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
    println!(
        "{} materials, d = {}, table {}, {} s to the first line, RSS after it {} KiB",
        latent.len(),
        info["latent_dim"],
        info["table_shape"],
        format_args!("{:.2}", startup.as_secs_f64()),
        server.vm_kib("VmRSS:")
    );

    // Warm: the first requests touch the model's pages.
    let path = drag_path(&latent, o.rounds);
    for p in path.iter().take(3) {
        timed(
            addr,
            &format!("/api/render.png?latent={}&size=64", latent_text(p)),
        );
        timed(addr, &format!("/api/material?latent={}", latent_text(p)));
    }

    // (d) Baseline.
    let baseline: Vec<Duration> = (0..o.rounds.max(50))
        .map(|_| timed(addr, "/api/model"))
        .collect();
    // (a) Drag.
    let drag: Vec<Duration> = path
        .iter()
        .map(|p| {
            timed(
                addr,
                &format!("/api/render.png?latent={}&size=64", latent_text(p)),
            )
        })
        .collect();
    // (b) Release: render 256 and material at once, at a quarter as many points.
    let release_points: Vec<&Vec<f64>> = path.iter().step_by(4).collect();
    let mut release = Vec::new();
    let mut release_render = Vec::new();
    let mut release_material = Vec::new();
    for p in &release_points {
        let text = latent_text(p);
        let t = Instant::now();
        let render = {
            let text = text.clone();
            std::thread::spawn(move || {
                timed(addr, &format!("/api/render.png?latent={text}&size=256"))
            })
        };
        let material = timed(addr, &format!("/api/material?latent={text}"));
        let render = render.join().unwrap();
        release.push(t.elapsed());
        release_render.push(render);
        release_material.push(material);
    }
    // (c) Throughput.
    let (rps1, lat1) = throughput(addr, &latent, 1, o.seconds);
    let (rps4, lat4) = throughput(addr, &latent, 4, o.seconds);

    let base = stats(&baseline);
    println!("\nload average after the latency runs {}\n", loadavg());
    println!("| request | n | p50 ms | p95 ms | mean ms | p50 / baseline p50 |");
    println!("| --- | --- | --- | --- | --- | --- |");
    let row = |name: &str, s: &Stats| {
        println!(
            "| {name} | {} | {:.2} | {:.2} | {:.2} | {:.0} |",
            s.n,
            s.p50,
            s.p95,
            s.mean,
            s.p50 / base.p50
        );
    };
    row("baseline: `GET /api/model`", &base);
    row(
        "drag: `/api/render.png` size 64, one at a time",
        &stats(&drag),
    );
    row(
        "release: size-256 render + `/api/material` at once (both answered)",
        &stats(&release),
    );
    row("… of which the size-256 render", &stats(&release_render));
    row("… of which `/api/material`", &stats(&release_material));
    row("`/api/material`, 1 client", &lat1);
    row("`/api/material`, 4 clients", &lat4);
    println!("\n| `/api/material` throughput | requests/s |");
    println!("| --- | --- |");
    println!("| 1 client | {rps1:.1} |");
    println!("| 4 clients | {rps4:.1} |");

    if let Some(n) = o.burst {
        let before = server.vm_kib("VmHWM:");
        let barrier = Arc::new(Barrier::new(n));
        let mut rng = Rng(0xb0057);
        let t = Instant::now();
        let threads: Vec<_> = (0..n)
            .map(|_| {
                let dim = latent[0].len();
                let (a, b) = (&latent[(rng.unit() * latent.len() as f64) as usize], &latent[(rng.unit() * latent.len() as f64) as usize]);
                let s = rng.unit();
                let p: Vec<f64> = (0..dim).map(|k| a[k] + s * (b[k] - a[k])).collect();
                let barrier = barrier.clone();
                std::thread::Builder::new()
                    .stack_size(512 * 1024)
                    .spawn(move || {
                        let raw = format!(
                            "GET /api/render.png?latent={}&size=64 HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n",
                            latent_text(&p)
                        );
                        barrier.wait();
                        request(addr, raw.as_bytes(), TIMEOUT).map(|r| r.status).unwrap_or(0)
                    })
                    .unwrap()
            })
            .collect();
        let mut statuses = std::collections::BTreeMap::new();
        for th in threads {
            *statuses.entry(th.join().unwrap()).or_insert(0usize) += 1;
        }
        let wall = t.elapsed();
        let after = server.vm_kib("VmHWM:");
        println!("\n| burst of {n} size-64 previews at once | value |");
        println!("| --- | --- |");
        println!("| statuses (0: no answer) | {statuses:?} |");
        println!(
            "| wall time until all answered | {:.2} s |",
            wall.as_secs_f64()
        );
        println!(
            "| server VmHWM before the burst | {:.1} MiB |",
            before as f64 / 1024.0
        );
        println!(
            "| server VmHWM after the burst | {:.1} MiB |",
            after as f64 / 1024.0
        );
        println!("| model file | {:.1} MiB |", model_bytes as f64 / 1048576.0);
    }
    println!("\nload average at the end {}", loadavg());
}
