//! 200 concurrent preview renders: every one answered, and the server's peak memory bounded.

use std::collections::BTreeMap;
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use crate::common::http::{get, request};
use crate::common::png::decode_png;
use crate::common::server::Server;
use crate::rng::Rng;
use crate::{latent_text, model, note, raw};

/// 200 preview renders at once, from 200 threads: every one answered with a valid 64 × 64
/// PNG, none refused (the queue holds 256), and the server's peak memory bounded.
#[test]
fn two_hundred_concurrent_previews() {
    const CLIENTS: usize = 200;
    const SIZE: usize = 64;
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
    let hwm_before = server.peak_rss_kib();
    let started = Instant::now();
    let barrier = Arc::new(Barrier::new(CLIENTS));
    let mut rng = Rng(0xc0ffee);
    let threads: Vec<_> = (0..CLIENTS)
        .map(|i| {
            let latent = rng.latent(m);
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
    let mut statuses: BTreeMap<u16, usize> = BTreeMap::new();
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
                let image = decode_png(&r.body, &format!("the preview at {latent:?}"));
                if (image.width, image.height) != (SIZE, SIZE) {
                    let (w, h) = (image.width, image.height);
                    failures.push(format!("{latent:?}: a {w}x{h} PNG"));
                }
            }
        }
    }
    let wall = started.elapsed();
    let hwm_after = server.peak_rss_kib();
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
