//! SIGTERM: the requests in flight are answered, then the process exits with success, within
//! the shutdown grace even when a client is stalled.

use std::net::{SocketAddr, TcpStream};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::common::http::{get, read_from, send_partial};
use crate::common::png::decode_png;
use crate::common::server::Server;
use crate::{latent_text, model, note, port_hex, raw, tcp_sockets, SHUTDOWN_GRACE, TIMEOUT};

/// Waits (bounded) until the server at `addr` has read everything the clients at `clients`
/// sent: their connections are accepted and its side of each has nothing left unread. A request
/// read is a request in flight, which the shutdown must answer.
fn wait_until_read(addr: SocketAddr, clients: &[SocketAddr]) {
    let server_port = port_hex(addr.port());
    let deadline = Instant::now() + TIMEOUT;
    loop {
        let sockets = tcp_sockets("tcp");
        let unread: Vec<u16> = clients
            .iter()
            .filter(|c| {
                let client_port = port_hex(c.port());
                !sockets.iter().any(|s| {
                    s.local.ends_with(&server_port)
                        && s.remote.ends_with(&client_port)
                        && s.rx_queue == 0
                })
            })
            .map(|c| c.port())
            .collect();
        if unread.is_empty() {
            return;
        }
        assert!(
            Instant::now() < deadline,
            "the server has not read the requests from ports {unread:?} within {TIMEOUT:?}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The requests in flight when SIGTERM comes are answered, then the process exits with success,
/// promptly.
#[test]
fn sigterm_answers_requests_in_flight_then_exits() {
    let m = model();
    // One worker, so that the requests queue behind each other and are surely in flight when
    // the signal comes (the server has read them all first); renders small enough to finish
    // within the grace on a loaded machine.
    let server = Server::start(&m.path, &["--workers", "1"]);
    let addr = server.addr;
    let latent = latent_text(&m.latent[1]);
    let targets = [
        format!("/api/render.png?latent={latent}&size=128"),
        format!("/api/render.png?latent={latent}&size=96"),
        format!("/api/render.png?latent={latent}&size=64"),
        format!("/api/material?latent={latent}"),
    ];
    let (tx, rx) = mpsc::channel();
    let mut streams = Vec::new();
    let mut clients = Vec::new();
    for (i, target) in targets.iter().enumerate() {
        let stream =
            send_partial(addr, &raw("GET", target, addr, "", None), TIMEOUT).expect("request sent");
        clients.push(stream.local_addr().unwrap());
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
    wait_until_read(addr, &clients);
    std::thread::sleep(Duration::from_millis(50));
    let signalled = Instant::now();
    let status = server.terminate(SHUTDOWN_GRACE + Duration::from_secs(20));
    let took = signalled.elapsed();
    let mut answered_after_signal = 0;
    for _ in 0..targets.len() {
        let (i, r, at) = rx
            .recv_timeout(Duration::from_secs(150))
            .expect("every request is answered");
        let r = r.unwrap_or_else(|e| panic!("{}: no answer after SIGTERM: {e}", targets[i]));
        assert_eq!(r.status, 200, "{}: {}", targets[i], r.text());
        if i < targets.len() - 1 {
            decode_png(&r.body, &targets[i]);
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

/// With a client stalled in its request head, the exit still comes, with success, within the
/// shutdown grace.
#[test]
fn sigterm_with_a_stalled_client_exits_within_the_grace() {
    let m = model();
    let server = Server::start(&m.path, &[]);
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
    let status = server.terminate(SHUTDOWN_GRACE + Duration::from_secs(20));
    assert!(status.success(), "exit status after SIGTERM: {status}");
    note(&format!(
        "SIGTERM with a stalled client: {status} after {:.1} s",
        signalled.elapsed().as_secs_f64()
    ));
}
