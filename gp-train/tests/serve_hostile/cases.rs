//! A malformed request: what it must get, how it is sent, and the check of its answer.

use std::net::{Shutdown, SocketAddr};
use std::time::Instant;

use crate::common::http::{read_from, request, send_partial, Response};
use crate::{error_sentence, TIMEOUT};

/// What a malformed request must get.
#[derive(Clone, Debug)]
pub(crate) enum Expect {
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
pub(crate) enum Send {
    /// The whole request, then read the answer.
    Whole,
    /// The bytes, then the write side shut (the client gives up): a response or a closed
    /// connection are both fine.
    ThenClose,
}

/// One malformed request.
#[derive(Clone, Debug)]
pub(crate) struct Case {
    pub(crate) kind: &'static str,
    pub(crate) bytes: Vec<u8>,
    pub(crate) send: Send,
    pub(crate) expect: Expect,
}

/// Sends `case` and checks the answer; returns a description of the failure, if any.
pub(crate) fn check(addr: SocketAddr, case: &Case) -> Result<Option<u16>, String> {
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
