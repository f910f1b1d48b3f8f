//! Statistics the reports share: medians, summaries and the cosine-weighted relative RMSE of docs/DESIGN.md's
//! accuracy section.

use serde::Serialize;

use crate::fit::gram::median_in_place;

/// The median (NaN for no values).
pub fn median(mut v: Vec<f64>) -> f64 {
    median_in_place(&mut v)
}

/// `sqrt(Σ (ρ−ρ*)² cosθi cosθo) / sqrt(Σ ρ*² cosθi cosθo)` over pairs and channels.
pub fn cosine_weighted_error(
    pairs: &[([f32; 3], [f32; 3])],
    got: &[[f32; 3]],
    reference: &[[f64; 3]],
) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for ((&(wi, wo), g), r) in pairs.iter().zip(got).zip(reference) {
        let li = (wi.iter().map(|x| (*x as f64).powi(2)).sum::<f64>()).sqrt();
        let lo = (wo.iter().map(|x| (*x as f64).powi(2)).sum::<f64>()).sqrt();
        let w = (wi[2] as f64 / li * wo[2] as f64 / lo).max(0.0);
        for c in 0..3 {
            num += w * (g[c] as f64 - r[c]).powi(2);
            den += w * r[c] * r[c];
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        num.sqrt()
    }
}

/// Mean, median and largest of a list of figures.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct Summary {
    /// Arithmetic mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// Largest.
    pub max: f64,
}

impl Summary {
    /// The summary of `v` (NaN for an empty list).
    pub fn of(v: &[f64]) -> Summary {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        let k = s.len();
        Summary {
            mean: s.iter().sum::<f64>() / k.max(1) as f64,
            median: median(s.clone()),
            max: s.last().copied().unwrap_or(f64::NAN),
        }
    }
}
