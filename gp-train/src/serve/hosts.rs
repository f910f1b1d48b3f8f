//! The `Host` check: with a loopback bind, only the names of that address are accepted, so that
//! a web page whose domain rebinds to 127.0.0.1 cannot read the model.

use std::net::SocketAddr;

use axum::extract::{Request, State};
use axum::http::{header, HeaderValue};
use axum::response::{IntoResponse, Response};

use crate::serve::ApiError;

/// The `Host` values a request may carry: with a loopback bind, only the names of that address
/// (so that a web page whose domain rebinds to 127.0.0.1 cannot read the model); any when the
/// user bound another address.
#[derive(Clone, Debug)]
pub(super) struct AllowedHosts(Option<Vec<String>>);

impl AllowedHosts {
    pub(super) fn for_address(bound: SocketAddr) -> Self {
        if !bound.ip().is_loopback() {
            return AllowedHosts(None);
        }
        let port = bound.port();
        AllowedHosts(Some(vec![
            bound.to_string(),
            format!("localhost:{port}"),
            format!("127.0.0.1:{port}"),
            format!("[::1]:{port}"),
        ]))
    }

    fn check(&self, host: Option<&HeaderValue>) -> std::result::Result<(), ApiError> {
        let Some(host) = host else {
            return Err(ApiError::bad_request(
                "host: the Host header is missing".into(),
            ));
        };
        let Some(allowed) = &self.0 else {
            return Ok(());
        };
        let host = host.to_str().unwrap_or("");
        if allowed.iter().any(|a| a.eq_ignore_ascii_case(host)) {
            Ok(())
        } else {
            Err(ApiError::bad_request(format!(
                "host: {host:?} is not this server's address ({})",
                allowed[0]
            )))
        }
    }
}

pub(super) async fn check_host(
    State(allowed): State<AllowedHosts>,
    request: Request,
    next: axum::middleware::Next,
) -> Response {
    match allowed.check(request.headers().get(header::HOST)) {
        Ok(()) => next.run(request).await,
        Err(e) => e.into_response(),
    }
}
