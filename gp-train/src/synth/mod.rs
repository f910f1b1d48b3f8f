//! The built-in synthetic database (docs/DESIGN.md §3): physically based analytic materials written
//! straight into MERL tables, seeded and deterministic at any resolution.
//!
//! Materials come in six families drawn in turn (plastic, metal, matte, coated, fabric, retro):
//! Lambert or Oren–Nayar diffuse, GGX or Beckmann lobes with Smith masking, Schlick (dielectric)
//! or exact conductor Fresnel, coloured diffuse and tinted specular, roughness α from 0.02
//! (near-mirror) to 0.8 (matte), clear coats, sheen and retro-reflection. Every lobe is a
//! function of cosines only, so every material is reciprocal; each is non-negative; and each is
//! scaled, if needed, so that its directional albedo is at most [`MAX_ALBEDO`].
//!
//! ```
//! use gp_train::synth::generate;
//! use gp_train::brdf::tabulate::parse_resolution;
//! let shape = parse_resolution("8x8x16").unwrap();
//! let db = generate(3, 7, shape);
//! assert_eq!(db.len(), 3);
//! assert_eq!(db[1].name, generate(3, 7, shape)[1].name);
//! ```

pub mod lobes;
pub mod material;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use gp_core::TableShape;
use rayon::prelude::*;
use serde::Serialize;

pub use material::{MaterialParams, MAX_ALBEDO};

use crate::brdf::tabulate::tabulate;
use crate::error::{Error, Result};
use crate::io::atomic::{create_dir, write_bytes_atomically};
use crate::io::merl::MerlFile;
use crate::progress::Progress;

/// A generated material: its name, parameters and table.
#[derive(Clone, Debug)]
pub struct SynthMaterial {
    /// `synth-<index>-<family>-…`.
    pub name: String,
    /// Generating parameters.
    pub params: MaterialParams,
    /// The tabulated BRDF.
    pub table: MerlFile,
}

/// Draws and tabulates material `index` of seed `seed`.
pub fn material(seed: u64, index: u64, shape: TableShape) -> SynthMaterial {
    let params = MaterialParams::draw(seed, index);
    let table = tabulate(shape, |s| params.eval(s.wo, s.wi));
    SynthMaterial {
        name: format!("synth-{index:03}-{}", params.label()),
        params,
        table,
    }
}

/// `count` materials of seed `seed`, in memory (parallel over materials).
pub fn generate(count: usize, seed: u64, shape: TableShape) -> Vec<SynthMaterial> {
    (0..count as u64)
        .into_par_iter()
        .map(|i| material(seed, i, shape))
        .collect()
}

#[derive(Serialize)]
struct Manifest<'a> {
    seed: u64,
    resolution: [u32; 3],
    materials: BTreeMap<&'a str, &'a MaterialParams>,
}

/// Writes `count` materials as `<out>/<name>.binary` plus `<out>/materials.json` (name →
/// generating parameters). Tables are written as they are made, so memory stays at about one
/// table per thread. Returns the paths of the tables, in index order.
pub fn write_database(
    out: &Path,
    count: usize,
    seed: u64,
    shape: TableShape,
    progress: &Progress,
) -> Result<Vec<PathBuf>> {
    if count == 0 {
        return Err(Error::InvalidArgument("--count must be at least 1".into()));
    }
    create_dir(out)?;
    let bar = progress.bar(count as u64, "synthesising");
    let written: Vec<(String, MaterialParams, PathBuf)> = (0..count as u64)
        .into_par_iter()
        .map(|i| {
            let m = material(seed, i, shape);
            let path = out.join(format!("{}.binary", m.name));
            m.table.write(&path)?;
            bar.inc(1);
            Ok((m.name, m.params, path))
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    let manifest = Manifest {
        seed,
        resolution: [shape.theta_h, shape.theta_d, shape.phi_d],
        materials: written.iter().map(|(n, p, _)| (n.as_str(), p)).collect(),
    };
    let json = serde_json::to_vec_pretty(&manifest).expect("parameters always serialise");
    write_bytes_atomically(&out.join("materials.json"), &json)?;
    Ok(written.into_iter().map(|(_, _, p)| p).collect())
}
