//! Over a thousand malformed requests (the list assembled here from the query, request and body
//! cases) with clients stalled midway throughout; the stalled ones are dealt with (a body cut
//! off gets its 408, a head cut off or never sent is closed), and the same process then answers
//! correctly.

use std::collections::BTreeMap;
use std::io::{ErrorKind, Read};
use std::net::{SocketAddr, TcpStream};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::cases::{check, Case};
use crate::common::http::{connect, get, read_from, send_partial};
use crate::common::png::decode_png;
use crate::common::server::Server;
use crate::rng::Rng;
use crate::{error_sentence, latent_text, merl_like, model, note, TestModel, BODY_TIMEOUT};
use crate::{HEADER_CLOSE_BOUND, TIMEOUT};

/// Every malformed request, deterministically from `seed` (over a thousand).
fn malformed_cases(addr: SocketAddr, m: &TestModel, seed: u64) -> Vec<Case> {
    let mut rng = Rng(seed);
    let mut cases = Vec::new();
    crate::query_cases::push(addr, m, &mut rng, &mut cases);
    crate::request_cases::push(addr, m, &mut rng, &mut cases);
    crate::body_cases::push(addr, m, &mut rng, &mut cases);
    cases
}

/// Reads `stream` on a thread of its own until the server closes it; the thread returns how
/// long after `since` that was and what arrived before (nothing, or a 4xx), or a failure if the
/// connection is still open [`HEADER_CLOSE_BOUND`] after `since`.
fn await_close(
    what: &'static str,
    mut stream: TcpStream,
    since: Instant,
) -> JoinHandle<Result<Duration, String>> {
    std::thread::spawn(move || {
        let deadline = since + HEADER_CLOSE_BOUND;
        let mut got = Vec::new();
        let mut chunk = [0u8; 4096];
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(format!("{what}: still open after {HEADER_CLOSE_BOUND:?}"));
            }
            stream.set_read_timeout(Some(left)).unwrap();
            match stream.read(&mut chunk) {
                Ok(0) => break,
                Ok(n) => got.extend_from_slice(&chunk[..n]),
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
                // Reset or aborted: closed.
                Err(_) => break,
            }
        }
        let head = String::from_utf8_lossy(&got[..got.len().min(12)]).into_owned();
        if !(got.is_empty() || head.starts_with("HTTP/1.1 4") || head.starts_with("HTTP/1.0 4")) {
            return Err(format!(
                "{what}: closed after {head:?}…, not nothing or a 4xx"
            ));
        }
        let after = since.elapsed();
        note(&format!(
            "{what}: closed after {:.1} s",
            after.as_secs_f64()
        ));
        Ok(after)
    })
}

#[test]
fn malformed_requests_get_4xx_and_the_server_goes_on() {
    let m = model();
    let mut server = Server::start(&m.path, &[]);
    let addr = server.addr;
    let started = Instant::now();

    // Clients that stop sending midway, kept open while everything else goes on: a request
    // head cut off and a connection that never sends a byte (the server closes both once their
    // head has not arrived for 10 s), and a body cut off (408 once 10 s have passed).
    let stalled_head = send_partial(
        addr,
        format!("GET /api/model HTTP/1.1\r\nHost: {addr}\r\nX-Stalled: ").as_bytes(),
        TIMEOUT,
    )
    .expect("stalled head sent");
    let stalled_head = await_close("a request head cut off", stalled_head, Instant::now());
    let silent = connect(addr, TIMEOUT).expect("silent connection");
    let silent = await_close("a connection that sends nothing", silent, Instant::now());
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

    let cases = malformed_cases(addr, m, 0x5eed_0bad_c0de);
    assert!(
        cases.len() >= 1000,
        "only {} malformed requests",
        cases.len()
    );
    let mut failures = Vec::new();
    let mut tally: BTreeMap<String, usize> = BTreeMap::new();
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
    // have passed with the body incomplete.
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
    // The stalled heads were closed meanwhile, within the bound.
    for watcher in [stalled_head, silent] {
        if let Err(e) = watcher.join().expect("the watcher runs") {
            panic!("{e}");
        }
    }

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
    let image = decode_png(&r.body, "an 8 px render after the malformed requests");
    assert_eq!((image.width, image.height), (8, 8));
    assert!(server.is_running(), "the server is no longer running");
    note(&format!(
        "malformed test done in {:.1} s",
        started.elapsed().as_secs_f64()
    ));
}
