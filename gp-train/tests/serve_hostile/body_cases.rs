//! Malformed bodies of `POST /api/project`: truncated, oversized, without `Content-Length`, and
//! not a MERL table of the model's shape.

use std::net::SocketAddr;

use crate::cases::{Case, Expect, Send};
use crate::rng::Rng;
use crate::{merl_like, raw, TestModel};

/// Pushes the body cases onto `cases`.
pub(crate) fn push(addr: SocketAddr, m: &TestModel, rng: &mut Rng, cases: &mut Vec<Case>) {
    let merl = m.merl_bytes;
    let host = format!("Host: {addr}\r\n");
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
}
