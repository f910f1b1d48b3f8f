//! Malformed requests beyond the query: wrong methods, unknown paths, path traversal, a foreign
//! or missing `Host`, garbage request lines and header fields, random bytes.

use std::net::SocketAddr;

use crate::cases::{Case, Expect, Send};
use crate::rng::Rng;
use crate::{latent_text, raw, TestModel};

/// Pushes the method, path, `Host` and garbage cases onto `cases`.
pub(crate) fn push(addr: SocketAddr, m: &TestModel, rng: &mut Rng, cases: &mut Vec<Case>) {
    let good_latent = latent_text(&m.latent[0]);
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

    // A foreign or missing `Host` (DNS rebinding: a page elsewhere reaching the loopback
    // server under its own name): 400 naming `host`, on every kind of route.
    let port = addr.port();
    let other = if port == u16::MAX { port - 1 } else { port + 1 };
    let mut hosts: Vec<Option<String>> = vec![Some(String::new()), Some("evil.example".into())];
    for h in [
        format!("evil.example:{port}"),
        format!("localhost:{other}"),
        format!("127.0.0.1:{other}"),
        format!("[::1]:{other}"),
        format!("127.0.0.2:{port}"),
        format!("0.0.0.0:{port}"),
        format!("localhost.evil.example:{port}"),
        format!("127.0.0.1:{port}.evil.example"),
    ] {
        hosts.push(Some(h));
    }
    hosts.push(None);
    let targets = [
        ("GET", "/api/model".to_string()),
        ("GET", "/".to_string()),
        ("GET", format!("/api/material?latent={good_latent}")),
        (
            "GET",
            format!("/api/render.png?latent={good_latent}&size=8"),
        ),
        ("POST", "/api/project?name=x.binary".to_string()),
    ];
    for host in &hosts {
        for (method, target) in &targets {
            let host_line = host
                .as_ref()
                .map_or(String::new(), |h| format!("Host: {h}\r\n"));
            let body = if *method == "POST" {
                "Content-Length: 12\r\n\r\n\0\0\0\0\0\0\0\0\0\0\0\0"
            } else {
                "\r\n"
            };
            cases.push(Case {
                kind: if host.is_some() {
                    "host: foreign"
                } else {
                    "host: missing"
                },
                bytes: format!(
                    "{method} {target} HTTP/1.1\r\n{host_line}Connection: close\r\n{body}"
                )
                .into_bytes(),
                send: Send::Whole,
                expect: Expect::Api(400, "host:".into()),
            });
        }
    }
    cases.push(Case {
        kind: "host: missing",
        bytes: b"GET /api/model HTTP/1.0\r\n\r\n".to_vec(),
        send: Send::Whole,
        expect: Expect::Api(400, "host:".into()),
    });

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
        ("quirk: two Hosts", format!("GET /api/model HTTP/1.1\r\n{host}{host}Connection: close\r\n\r\n").into_bytes(), Expect::Tolerated),
        ("quirk: HTTP/1.0", format!("GET /api/model HTTP/1.0\r\n{host}\r\n").into_bytes(), Expect::Tolerated),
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
}
