//! The material explorer (feature `serve`): an HTTP server on loopback with an embedded page
//! for browsing a model's material space, as `gp-train serve` runs it (docs/EXPLORER.md has the
//! page and the API).
//!
//! - [`explorer`]: what each API call computes, without HTTP — the model opened once, the
//!   material at a point, renders, bakes, projections, map layers.
//! - [`layers`]: the map's slice and its background layers (σ, negative energy, albedo excess).
//! - [`query`]: strict query-string parsing; every error names its parameter.
//! - [`table`]: the material as a compact table for the page's shader (`/api/table`).
//! - `http`: the routes, the bounded worker pool, body limits and timeouts, errors as JSON;
//!   `hosts`: the `Host` check.
//! - `page`: the page, script and style, compiled in.
//!
//! [`serve`] binds, reports the address it got, and serves until SIGINT or SIGTERM.

pub mod explorer;
mod hosts;
mod http;
pub mod layers;
mod page;
mod pool;
pub mod query;
pub mod table;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};

pub use http::serve;

/// The default port.
pub const DEFAULT_PORT: u16 = 8421;

/// How the server runs.
#[derive(Clone, Debug)]
pub struct ServeOptions {
    /// The address to bind (loopback unless the user says otherwise).
    pub host: IpAddr,
    /// The port (0: any free one).
    pub port: u16,
    /// Heavy requests (renders, bakes, projections, layers) running at once.
    pub workers: usize,
    /// Heavy requests that may wait for a worker; beyond them the answer is 503.
    pub queue: usize,
    /// Serve the page's files from this folder, read at each request, instead of the copies
    /// compiled in (for working on the page).
    pub page_dir: Option<PathBuf>,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions {
            host: IpAddr::V4(Ipv4Addr::LOCALHOST),
            port: DEFAULT_PORT,
            workers: std::thread::available_parallelism().map_or(2, |n| n.get()),
            queue: 256,
            page_dir: None,
        }
    }
}

impl ServeOptions {
    /// The socket address to bind.
    pub fn address(&self) -> SocketAddr {
        SocketAddr::new(self.host, self.port)
    }
}

/// The line `gp-train serve` prints first: `serving MODEL at http://HOST:PORT/`.
pub fn serving_line(model: &Path, address: SocketAddr) -> String {
    format!("serving {} at http://{address}/", model.display())
}

/// An API error: its HTTP status and the sentence for `{"error": …}`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ApiError {
    /// The HTTP status code.
    pub status: u16,
    /// What went wrong, naming the parameter or part of the request.
    pub message: String,
}

impl ApiError {
    /// 400: the request's parameters or body are wrong.
    pub fn bad_request(message: String) -> Self {
        ApiError {
            status: 400,
            message,
        }
    }

    /// 500: the server failed (never the client's input).
    pub fn internal(message: String) -> Self {
        ApiError {
            status: 500,
            message,
        }
    }
}
