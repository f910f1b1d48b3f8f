//! Tabulating a BRDF into a MERL table, and the table resolutions the commands accept.
//!
//! Every bin is evaluated at its sample angles ([`TableShape::bin_angles`]: the lower bin edges
//! of docs/DESIGN.md §3, φh = 0). Bins whose ωi or ωo lies on or below the horizon are written as
//! missing ([`MISSING`]), as a gonioreflectometer would leave them.

use gp_core::{BinIndex, HalfDiff, TableShape, Vec3, MERL_SHAPE};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::io::merl::MerlFile;

pub use gp_core::merl::MISSING;

/// Largest number of bins per channel a table may have (16 × MERL): bounds memory use.
pub const MAX_BINS: usize = 16 * 90 * 90 * 180;

/// What a BRDF is evaluated at when a bin is tabulated.
#[derive(Clone, Copy, Debug)]
pub struct BinSample {
    /// The bin's sample angles.
    pub angles: HalfDiff,
    /// Direction towards the light (unit, z > 0).
    pub wi: Vec3,
    /// Direction towards the viewer (unit, z > 0).
    pub wo: Vec3,
}

/// Tabulates `brdf` (physical RGB, sr⁻¹) into a MERL table with the MERL channel scales.
/// Parallel over θh rows; the result does not depend on the thread count.
pub fn tabulate<F>(shape: TableShape, brdf: F) -> MerlFile
where
    F: Fn(&BinSample) -> [f64; 3] + Sync,
{
    let per_row = (shape.theta_d * shape.phi_d) as usize;
    let rows: Vec<Vec<[f64; 3]>> = (0..shape.theta_h)
        .into_par_iter()
        .map(|ith| {
            let mut row = Vec::with_capacity(per_row);
            for itd in 0..shape.theta_d {
                for ipd in 0..shape.phi_d {
                    let angles = shape.bin_angles(BinIndex {
                        theta_h: ith,
                        theta_d: itd,
                        phi_d: ipd,
                    });
                    let (wi, wo) = angles.to_directions();
                    row.push(if wi[2] <= 0.0 || wo[2] <= 0.0 {
                        [MISSING; 3]
                    } else {
                        let rgb = brdf(&BinSample { angles, wi, wo });
                        let mut stored = [0.0; 3];
                        for c in 0..3 {
                            stored[c] = rgb[c] / gp_core::MERL_SCALES[c];
                        }
                        stored
                    });
                }
            }
            row
        })
        .collect();
    let bins = shape.bins();
    let mut values = vec![0.0; 3 * bins];
    for (b, rgb) in rows.iter().flatten().enumerate() {
        for c in 0..3 {
            values[c * bins + b] = rgb[c];
        }
    }
    MerlFile { shape, values }
}

/// Parses a resolution: `full` (90×90×180), `half` (45×45×90), `quarter` (22×22×45) or
/// `THxTDxPD` (each 1..=1024, at most [`MAX_BINS`] bins).
pub fn parse_resolution(text: &str) -> Result<TableShape> {
    let dims = match text {
        "full" => return Ok(MERL_SHAPE),
        "half" => [45, 45, 90],
        "quarter" => [22, 22, 45],
        _ => {
            let parts: Vec<&str> = text.split('x').collect();
            let bad = || {
                Error::InvalidArgument(format!(
                    "resolution {text:?}: expected full, half, quarter or THxTDxPD (e.g. 16x16x32)"
                ))
            };
            if parts.len() != 3 {
                return Err(bad());
            }
            let mut dims = [0u32; 3];
            for (d, p) in dims.iter_mut().zip(parts) {
                *d = p.trim().parse().map_err(|_| bad())?;
                if !(1..=1024).contains(d) {
                    return Err(Error::InvalidArgument(format!(
                        "resolution {text:?}: each dimension must be in 1..=1024"
                    )));
                }
            }
            dims
        }
    };
    let shape = TableShape::new(dims[0], dims[1], dims[2], 3).map_err(|source| Error::Core {
        context: format!("resolution {text:?}"),
        source,
    })?;
    if shape.bins() > MAX_BINS {
        return Err(Error::InvalidArgument(format!(
            "resolution {text:?} has {} bins; at most {MAX_BINS} are allowed",
            shape.bins()
        )));
    }
    Ok(shape)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolutions() {
        assert_eq!(parse_resolution("full").unwrap(), MERL_SHAPE);
        assert_eq!(parse_resolution("8x4x16").unwrap().bins(), 512);
        for bad in ["", "8x4", "0x4x4", "axbxc", "2000x2x2", "1024x1024x1024"] {
            assert!(parse_resolution(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn horizon_bins_are_missing_and_others_scaled() {
        let shape = parse_resolution("10x10x20").unwrap();
        let t = tabulate(shape, |_| [1.0, 1.0, 1.0]);
        let bins = shape.bins();
        for b in 0..bins {
            let hd = shape.bin_angles(shape.bin_at(b));
            let (wi, wo) = hd.to_directions();
            let below = wi[2] <= 0.0 || wo[2] <= 0.0;
            assert_eq!(t.values[b] < 0.0, below);
            if !below {
                assert!((t.values[2 * bins + b] - 1500.0 / 1.66).abs() < 1e-9);
            }
        }
        assert!(t.missing_bins() > 0 && t.missing_bins() < bins);
    }
}
