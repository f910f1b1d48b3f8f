//! The explorer's API against the command line's own outputs (render, bake, project) and against
//! independent truth: a dense f64 recomputation of the GP from the latent points (weights, σ),
//! the input MERL files themselves (albedo, lobe at a training point), and every call's errors.

mod commands;
#[path = "../common/mod.rs"]
mod common;
mod errors;
mod gp;
mod plausibility;
mod table;

use std::path::{Path, PathBuf};

use common::http::{get, request, Response, GET_TIMEOUT};
use common::server::{small_model, Server};
use gp_core::{Interpolation, TableBrdf};
use gp_train::brdf::albedo::directional_albedo;
use gp_train::io::merl::MerlFile;
use gp_train::serve::explorer::ALBEDO_QUADRATURE;
use nalgebra::{DMatrix, DVector};
use serde_json::Value;

pub(crate) struct Fixture {
    pub(crate) dir: PathBuf,
    pub(crate) model: PathBuf,
    pub(crate) tables: PathBuf,
    pub(crate) server: Server,
    pub(crate) summary: Value,
}

pub(crate) fn fixture(tag: &str, dim: usize, space: &str) -> Fixture {
    let dir = common::tempdir(tag);
    let (model, tables) = small_model(&dir, dim, space);
    let server = Server::start(&model, &[]);
    let summary = ok(get(server.addr, "/api/model")).json();
    Fixture {
        dir,
        model,
        tables,
        server,
        summary,
    }
}

pub(crate) fn ok(r: Response) -> Response {
    assert_eq!(r.status, 200, "{}", r.text());
    r
}

pub(crate) fn latents(summary: &Value) -> Vec<Vec<f64>> {
    summary["latent"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            p.as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect()
        })
        .collect()
}

pub(crate) fn names(summary: &Value) -> Vec<String> {
    summary["names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect()
}

/// A latent point as the query and the command line take it (shortest round-trip digits).
pub(crate) fn text(latent: &[f64]) -> String {
    latent
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

pub(crate) fn midpoint(a: &[f64], b: &[f64], t: f64) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x + t * (y - x)).collect()
}

pub(crate) fn pixels(png_bytes: &[u8]) -> (usize, Vec<u8>) {
    let image = common::png::decode_png(png_bytes, "a render");
    assert_eq!(image.channels, 3, "renders are RGB");
    (image.width, image.data)
}

pub(crate) fn input_table(tables: &Path, name: &str) -> MerlFile {
    MerlFile::read(&tables.join(format!("{name}.binary"))).expect("the input table")
}

pub(crate) fn post(server: &Server, path: &str, body: &[u8]) -> Response {
    let mut raw = format!(
        "POST {path} HTTP/1.1\r\nHost: {}\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
        server.addr,
        body.len()
    )
    .into_bytes();
    raw.extend_from_slice(body);
    request(server.addr, &raw, GET_TIMEOUT).expect("POST answered")
}

/// The GP recomputed densely in f64 from the latent points alone: K = C + δI, w = K⁻¹k,
/// σ² = 1 − kᵀK⁻¹k (away from every training point, where the nugget's bump is 0).
pub(crate) fn dense_gp(points: &[Vec<f64>], nugget: f64, x: &[f64]) -> (Vec<f64>, f64) {
    let n = points.len();
    let c = |a: &[f64], b: &[f64]| {
        (-0.5 * a.iter().zip(b).map(|(p, q)| (p - q).powi(2)).sum::<f64>()).exp()
    };
    let k = DMatrix::from_fn(n, n, |i, j| {
        c(&points[i], &points[j]) + if i == j { nugget } else { 0.0 }
    });
    let kx = DVector::from_fn(n, |i, _| c(&points[i], x));
    let w = k.clone().lu().solve(&kx).unwrap();
    (w.iter().copied().collect(), (1.0 - kx.dot(&w)).max(0.0))
}

pub(crate) fn nugget(model: &Path) -> f64 {
    let out = common::ok(&["inspect", model.to_str().unwrap(), "--json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v["jitter"].as_f64(),
        Some(0.0),
        "the dense recomputation assumes no jitter"
    );
    v["nugget"].as_f64().unwrap()
}
