//! The two distances between materials: CIELAB ΔE of their displayed sphere renders, and the
//! cube-root BRDF metric of Forés, Ferwerda & Gu (2012).
//!
//! - [`delta_e`]: the mean CIELAB ΔE*ab (1976) over the sphere's pixels of two renders as the
//!   screen shows them: Reinhard `x / (1 + x)` as [`tone_map`](crate::picture::render::tone_map)
//!   applies it (its 1/2.2 encoding undone by a 2.2 display), read as linear sRGB, then CIE XYZ
//!   and L*a*b* under D65. ΔE*ab rather than SSIM: it is per pixel, symmetric, 0 only for equal
//!   images and in units of just-noticeable colour difference (about 2.3), while SSIM on a small
//!   sphere is dominated by its rim and barely moves under a uniform change of brightness.
//! - [`cube_root_distance`]: `sqrt(mean over bins and channels of ((ρ₁ cos θi)^⅓ − (ρ₂ cos θi)^⅓)²)`
//!   over the valid bins, at each bin's sample angles: the cube root compresses the specular peak
//!   roughly as lightness does, which is why Lavoué et al. (2021) found it among the BRDF-space
//!   metrics closest to human judgments.

/// D65 reference white of CIE XYZ (Y = 1).
const WHITE: [f64; 3] = [0.950_47, 1.0, 1.088_83];

/// Linear sRGB (D65) to CIE XYZ.
const SRGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.412_456_4, 0.357_576_1, 0.180_437_5],
    [0.212_672_9, 0.715_152_2, 0.072_175_0],
    [0.019_333_9, 0.119_192_0, 0.950_304_1],
];

/// The linear light a display shows for a radiance channel: Reinhard, as `tone_map` applies it.
pub fn displayed(radiance: f64) -> f64 {
    if radiance.is_finite() && radiance > 0.0 {
        radiance / (1.0 + radiance)
    } else {
        0.0
    }
}

/// CIE L*a*b* (D65) of a linear sRGB colour.
pub fn lab(rgb: [f64; 3]) -> [f64; 3] {
    let f = |t: f64| {
        const E: f64 = 216.0 / 24_389.0;
        const K: f64 = 24_389.0 / 27.0;
        if t > E {
            t.cbrt()
        } else {
            (K * t + 16.0) / 116.0
        }
    };
    let xyz = SRGB_TO_XYZ.map(|row| row[0] * rgb[0] + row[1] * rgb[1] + row[2] * rgb[2]);
    let [fx, fy, fz] = [0, 1, 2].map(|c| f(xyz[c] / WHITE[c]));
    [116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)]
}

/// Pixels whose centre lies on the sphere of a `size × size` render (row-major).
pub fn sphere_pixels(size: usize) -> Vec<usize> {
    let s = size as f64;
    (0..size * size)
        .filter(|k| {
            let u = ((k % size) as f64 + 0.5) / s * 2.0 - 1.0;
            let v = 1.0 - ((k / size) as f64 + 0.5) / s * 2.0;
            u * u + v * v < 1.0
        })
        .collect()
}

/// Mean ΔE*ab over `pixels` between two linear-radiance renders of the same size.
pub fn delta_e(a: &[[f64; 3]], b: &[[f64; 3]], pixels: &[usize]) -> f64 {
    let sum: f64 = pixels
        .iter()
        .map(|&k| {
            let la = lab(a[k].map(displayed));
            let lb = lab(b[k].map(displayed));
            (0..3).map(|c| (la[c] - lb[c]).powi(2)).sum::<f64>().sqrt()
        })
        .sum();
    sum / pixels.len().max(1) as f64
}

/// One bin's term of [`cube_root_distance`]: Σ over channels of
/// `((ρ₁ cos θi)^⅓ − (ρ₂ cos θi)^⅓)²`, negative values read as 0 (as renderers clamp them).
pub fn cube_root_term(a: [f64; 3], b: [f64; 3], cos_i: f64) -> f64 {
    let c = cos_i.max(0.0);
    (0..3)
        .map(|k| ((a[k].max(0.0) * c).cbrt() - (b[k].max(0.0) * c).cbrt()).powi(2))
        .sum()
}

/// The cube-root metric from a sum of [`cube_root_term`]s over `bins` bins.
pub fn cube_root_distance(sum: f64, bins: usize) -> f64 {
    (sum / (3 * bins.max(1)) as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_is_l100_and_grey_has_no_chroma() {
        let w = lab([1.0; 3]);
        assert!((w[0] - 100.0).abs() < 1e-4 && w[1].abs() < 1e-3 && w[2].abs() < 1e-3);
        let g = lab([0.18; 3]);
        assert!(g[1].abs() < 1e-3 && g[2].abs() < 1e-3);
        // L* of Y = 0.18 (the textbook mid-grey): 116 · 0.18^⅓ − 16.
        assert!((g[0] - (116.0 * 0.18f64.cbrt() - 16.0)).abs() < 1e-3);
        // The sRGB primaries' published L*a*b* (D65).
        for (rgb, want) in [
            ([1.0, 0.0, 0.0], [53.24, 80.09, 67.20]),
            ([0.0, 1.0, 0.0], [87.73, -86.18, 83.18]),
            ([0.0, 0.0, 1.0], [32.30, 79.19, -107.86]),
        ] {
            let got = lab(rgb);
            assert!(
                (0..3).all(|c| (got[c] - want[c]).abs() < 0.02),
                "{got:?} vs {want:?}"
            );
        }
    }
}
