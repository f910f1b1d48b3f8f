//! A plain HTTP/1.1 client for tests that talk to a server on this machine: one request per
//! connection, sent as the caller wrote it, the response read whole (by `Content-Length`, chunked
//! or to the end of the stream). Loopback addresses only.

#![allow(dead_code)]

use std::io::{ErrorKind, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpStream};
use std::time::{Duration, Instant};

/// How long [`get`] waits for a whole response.
pub const GET_TIMEOUT: Duration = Duration::from_secs(120);

/// A response as it arrived.
#[derive(Debug, Clone)]
pub struct Response {
    /// The status code.
    pub status: u16,
    /// The header fields in the order sent, names as sent.
    pub headers: Vec<(String, String)>,
    /// The body (de-chunked).
    pub body: Vec<u8>,
}

impl Response {
    /// The first header field named `name` (case-insensitive).
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, v)| v.as_str())
    }

    /// The body as text (invalid UTF-8 replaced).
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    /// The body as JSON; panics naming the body if it is not.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_slice(&self.body).unwrap_or_else(|e| {
            panic!(
                "HTTP {} body is not JSON ({e}): {:?}",
                self.status,
                self.text()
            )
        })
    }
}

/// Sends `raw` (request line, header fields, blank line, body: exactly these bytes) to `addr` and
/// reads the response; the whole exchange must finish within `timeout`, else `TimedOut`.
///
/// A server that answers and closes before the whole request is written (a 413 on a long body,
/// say) still yields its response: a failed write is only reported if no response follows.
pub fn request(addr: SocketAddr, raw: &[u8], timeout: Duration) -> std::io::Result<Response> {
    assert!(
        addr.ip().is_loopback(),
        "the test HTTP client talks to loopback addresses only, not {addr}"
    );
    let deadline = Instant::now() + timeout;
    let mut stream = TcpStream::connect_timeout(&addr, timeout)?;
    stream.set_nodelay(true)?;
    stream.set_write_timeout(Some(timeout))?;
    let write_result = stream.write_all(raw).and_then(|()| stream.flush());
    let read_result = read_response(&mut stream, deadline, is_head(raw));
    let _ = stream.shutdown(Shutdown::Both);
    match (read_result, write_result) {
        (Ok(response), _) => Ok(response),
        (Err(_), Err(write_error)) => Err(write_error),
        (Err(read_error), Ok(())) => Err(read_error),
    }
}

/// `GET path` (with `Host` and `Connection: close`); panics if the exchange fails.
pub fn get(addr: SocketAddr, path: &str) -> Response {
    let raw = format!("GET {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
    request(addr, raw.as_bytes(), GET_TIMEOUT)
        .unwrap_or_else(|e| panic!("GET http://{addr}{path}: {e}"))
}

fn is_head(raw: &[u8]) -> bool {
    raw.starts_with(b"HEAD ")
}

/// Reads from `stream` until `deadline`, one `read` at a time.
struct Reader<'a> {
    stream: &'a mut TcpStream,
    deadline: Instant,
    buf: Vec<u8>,
    eof: bool,
}

impl Reader<'_> {
    /// The error for a response not complete by the deadline, with what arrived.
    fn timed_out(&self) -> std::io::Error {
        std::io::Error::new(
            ErrorKind::TimedOut,
            format!(
                "no complete response before the deadline ({} bytes so far: {:?})",
                self.buf.len(),
                String::from_utf8_lossy(&self.buf[..self.buf.len().min(400)])
            ),
        )
    }

    /// Reads more bytes into `buf`; false at the end of the stream.
    fn fill(&mut self) -> std::io::Result<bool> {
        if self.eof {
            return Ok(false);
        }
        let left = self.deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(self.timed_out());
        }
        self.stream.set_read_timeout(Some(left))?;
        let mut chunk = [0u8; 64 * 1024];
        loop {
            match self.stream.read(&mut chunk) {
                Ok(0) => {
                    self.eof = true;
                    return Ok(false);
                }
                Ok(n) => {
                    self.buf.extend_from_slice(&chunk[..n]);
                    return Ok(true);
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {
                    return Err(self.timed_out())
                }
                // A reset after the server's answer: what arrived is the response.
                Err(e) if e.kind() == ErrorKind::ConnectionReset && !self.buf.is_empty() => {
                    self.eof = true;
                    return Ok(false);
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// Consumes and returns the bytes up to and including the first `\r\n`.
    fn line(&mut self) -> std::io::Result<Vec<u8>> {
        loop {
            if let Some(i) = find(&self.buf, b"\r\n") {
                return Ok(self.buf.drain(..i + 2).collect());
            }
            if !self.fill()? {
                return Err(truncated("a line", &self.buf));
            }
        }
    }

    /// Consumes exactly `n` bytes.
    fn exact(&mut self, n: usize) -> std::io::Result<Vec<u8>> {
        while self.buf.len() < n {
            if !self.fill()? {
                return Err(truncated(&format!("{n} body bytes"), &self.buf));
            }
        }
        Ok(self.buf.drain(..n).collect())
    }
}

fn truncated(what: &str, got: &[u8]) -> std::io::Error {
    std::io::Error::new(
        ErrorKind::UnexpectedEof,
        format!(
            "the connection closed before {what} ({} bytes left over)",
            got.len()
        ),
    )
}

fn find(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).position(|w| w == needle)
}

fn invalid(message: String) -> std::io::Error {
    std::io::Error::new(ErrorKind::InvalidData, message)
}

fn read_response(
    stream: &mut TcpStream,
    deadline: Instant,
    head: bool,
) -> std::io::Result<Response> {
    let mut r = Reader {
        stream,
        deadline,
        buf: Vec::new(),
        eof: false,
    };
    loop {
        // The head: status line and header fields up to the blank line.
        let head_end = loop {
            if let Some(i) = find(&r.buf, b"\r\n\r\n") {
                break i;
            }
            if !r.fill()? {
                return Err(truncated("the end of the response head", &r.buf));
            }
        };
        let head_bytes: Vec<u8> = r.buf.drain(..head_end + 4).collect();
        let head_text = String::from_utf8_lossy(&head_bytes[..head_end]).into_owned();
        let mut lines = head_text.split("\r\n");
        let status_line = lines.next().unwrap_or("");
        let mut parts = status_line.splitn(3, ' ');
        let (version, code) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
        if !version.starts_with("HTTP/1.") {
            return Err(invalid(format!(
                "not an HTTP/1 status line: {status_line:?}"
            )));
        }
        let status: u16 = code
            .parse()
            .map_err(|_| invalid(format!("bad status code in {status_line:?}")))?;
        let mut headers = Vec::new();
        for line in lines {
            let (name, value) = line
                .split_once(':')
                .ok_or_else(|| invalid(format!("bad header line {line:?}")))?;
            headers.push((name.trim().to_string(), value.trim().to_string()));
        }
        // Interim responses (100 Continue) precede the real one.
        if (100..200).contains(&status) && status != 101 {
            continue;
        }
        let mut response = Response {
            status,
            headers,
            body: Vec::new(),
        };
        if head || status == 204 || status == 304 {
            return Ok(response);
        }
        let chunked = response
            .header("transfer-encoding")
            .is_some_and(|v| v.to_ascii_lowercase().contains("chunked"));
        if chunked {
            loop {
                let size_line = r.line()?;
                let size_text = String::from_utf8_lossy(&size_line);
                let size_text = size_text.trim().split(';').next().unwrap_or("").trim();
                let size = usize::from_str_radix(size_text, 16)
                    .map_err(|_| invalid(format!("bad chunk size {size_text:?}")))?;
                if size == 0 {
                    // Trailer fields up to the blank line.
                    while r.line()? != b"\r\n" {}
                    break;
                }
                let data = r.exact(size)?;
                response.body.extend_from_slice(&data);
                if r.exact(2)? != b"\r\n" {
                    return Err(invalid("a chunk not followed by CRLF".to_string()));
                }
            }
        } else if let Some(length) = response.header("content-length") {
            let n: usize = length
                .parse()
                .map_err(|_| invalid(format!("bad Content-Length {length:?}")))?;
            response.body = r.exact(n)?;
        } else {
            while r.fill()? {}
            response.body = std::mem::take(&mut r.buf);
        }
        return Ok(response);
    }
}

/// Connects to `addr` (loopback only) with read and write timeouts of `timeout` and no Nagle
/// delay: a stream for exchanges [`request`] cannot express (a client that stops midway, a
/// body cut short).
pub fn connect(addr: SocketAddr, timeout: Duration) -> std::io::Result<TcpStream> {
    assert!(
        addr.ip().is_loopback(),
        "the test HTTP client talks to loopback addresses only, not {addr}"
    );
    let stream = TcpStream::connect_timeout(&addr, timeout)?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(timeout))?;
    stream.set_write_timeout(Some(timeout))?;
    Ok(stream)
}

/// Opens a connection, writes `raw` (any part of a request) and returns the stream without
/// reading: the caller keeps it open (a client that stalls), shuts its write side (a body cut
/// short), writes more, or reads the answer with [`read_from`].
pub fn send_partial(addr: SocketAddr, raw: &[u8], timeout: Duration) -> std::io::Result<TcpStream> {
    let mut stream = connect(addr, timeout)?;
    stream.write_all(raw)?;
    stream.flush()?;
    Ok(stream)
}

/// Reads one response from `stream` (as [`request`] does) within `timeout`; `head` if the
/// request was a `HEAD` (no body follows).
pub fn read_from(
    stream: &mut TcpStream,
    timeout: Duration,
    head: bool,
) -> std::io::Result<Response> {
    read_response(stream, Instant::now() + timeout, head)
}
