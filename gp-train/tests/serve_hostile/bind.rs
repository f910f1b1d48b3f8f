//! Without `--host` the server binds 127.0.0.1, says so, and answers there under the names of
//! the loopback address (a foreign or missing `Host` is refused: see `request_cases`).

use crate::common::http::{request, Response};
use crate::common::server::Server;
use crate::{model, port_hex, tcp_sockets, TIMEOUT};

#[test]
fn default_bind_address_is_loopback() {
    let m = model();
    let server = Server::start(&m.path, &[]);
    let addr = server.addr;
    assert_eq!(
        server.first_line,
        format!(
            "serving {} at http://127.0.0.1:{}/",
            m.path.display(),
            addr.port()
        )
    );
    assert_eq!(addr.ip().to_string(), "127.0.0.1");
    // The bound address and the loopback names with its port are all accepted as `Host`.
    let port = addr.port();
    for host in [
        addr.to_string(),
        format!("localhost:{port}"),
        format!("127.0.0.1:{port}"),
        format!("[::1]:{port}"),
    ] {
        for path in ["/api/model", "/"] {
            let raw = format!("GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n");
            let r: Response = request(addr, raw.as_bytes(), TIMEOUT)
                .unwrap_or_else(|e| panic!("GET {path} with Host {host}: {e}"));
            assert_eq!(r.status, 200, "GET {path} with Host {host}: {}", r.text());
            if path == "/api/model" {
                assert_eq!(r.json()["names"].as_array().unwrap().len(), m.names.len());
            }
        }
    }
    // The listening socket in the kernel's table is bound to 127.0.0.1 (0100007F), not to
    // 0.0.0.0 or a public address, and there is none on IPv6.
    let port = port_hex(port);
    let listening = |table: &str| -> Vec<String> {
        tcp_sockets(table)
            .into_iter()
            .filter(|s| s.state == "0A" && s.local.ends_with(&port))
            .map(|s| s.local)
            .collect()
    };
    assert_eq!(
        listening("tcp"),
        vec![format!("0100007F{port}")],
        "listening sockets on the port"
    );
    assert!(
        listening("tcp6").is_empty(),
        "the server also listens on IPv6"
    );
}
