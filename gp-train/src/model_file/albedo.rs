//! The attachment every fitted model carries: each material's directional albedo
//! `ρ(θo) = ∫ f(ωo, ωi) cos θi dωi` per channel at [`ALBEDO_ANGLES`] outgoing angles, bin
//! centres of [0°, 90°), stored as `[t · 3 + c]` under the name [`ALBEDO`].
//!
//! It is integrated ([`crate::brdf::albedo`], `Quadrature::STANDARD`) over the input table as
//! the model sees it: nearest-bin lookups (a material's default), zero at bins the model has no
//! data for. In the linear space the interpolated albedo is then the albedo of the
//! interpolated, unclamped material, to rounding, because the integral is linear in the table;
//! in other spaces the two differ, and `evaluate` reports by how much.

use gp_core::{Interpolation, TableBrdf};
use rayon::prelude::*;

use crate::brdf::albedo::{directional_albedo, Quadrature};
use crate::error::Result;
use crate::io::inputs::InputSet;
use crate::io::merl::MerlFile;
use crate::model_file::contents::Attachment;
use crate::progress::Progress;

/// The albedo attachment's name.
pub const ALBEDO: &str = "albedo";

/// Outgoing angles the albedo is integrated at.
pub const ALBEDO_ANGLES: usize = 16;

/// Outgoing angle `t` of the albedo attachment, radians: the centre of bin t of [0, π/2).
pub fn albedo_angle(t: usize) -> f64 {
    (t as f64 + 0.5) * std::f64::consts::FRAC_PI_2 / ALBEDO_ANGLES as f64
}

/// The albedo of `brdf` at every angle of the attachment, `[t · 3 + c]`.
pub fn albedo_row(brdf: &(impl gp_core::Brdf + Sync + ?Sized)) -> Vec<f64> {
    (0..ALBEDO_ANGLES)
        .flat_map(|t| directional_albedo(brdf, albedo_angle(t), Quadrature::STANDARD))
        .collect()
}

/// The albedo attachment of the inputs, zero outside `valid` (per bin).
pub fn albedo_attachment(
    inputs: &InputSet,
    valid: &[bool],
    progress: &Progress,
) -> Result<Attachment> {
    let bar = progress.bar(inputs.len() as u64, "albedo");
    let rows: Vec<Vec<f64>> = inputs
        .paths
        .par_iter()
        .map(|p| {
            let row = attachment_row(MerlFile::read(p)?, valid);
            bar.inc(1);
            Ok(row)
        })
        .collect::<Result<_>>()?;
    bar.finish_and_clear();
    Ok(attachment_of(rows))
}

/// One input's row of the albedo attachment: its table as the model sees it, zero outside
/// `valid` (per bin), looked up nearest.
pub fn attachment_row(mut table: MerlFile, valid: &[bool]) -> Vec<f64> {
    let bins = table.shape.bins();
    for (k, v) in table.values.iter_mut().enumerate() {
        if !valid[k % bins] {
            *v = 0.0;
        }
    }
    albedo_row(&TableBrdf::new(table.table(), Interpolation::Nearest))
}

/// The albedo attachment of `rows` ([`attachment_row`]), one per material in model order.
pub fn attachment_of(rows: Vec<Vec<f64>>) -> Attachment {
    Attachment::new(ALBEDO, 3 * ALBEDO_ANGLES, rows.concat())
}
