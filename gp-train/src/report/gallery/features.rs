//! What the classifier sees of a material: a few numbers a designer would name, each computed
//! from lookups of the material's BRDF (any [`Brdf`]), so that a measured material, a manifold
//! point and an analytic BRDF are described alike.
//!
//! - **Directional albedo** (luminance) at θo = 0°, 30°, 60° and 75° ([`directional_albedo`]).
//! - **Lobe width**: along θh at θd = 0 (ωi = ωo = h in the plane of incidence), the luminance
//!   ρ(θh) above its floor (its mean over θh ∈ [60°, 80°]), `s(θh) = max(ρ − floor, 0)`; the
//!   width is `sqrt(∫ s θh² sin θh dθh / ∫ s sin θh dθh)`, and π/2 where there is no lobe above
//!   the floor (a matte material).
//! - **Specular strength**: `(ρ(0) + ε) / (floor + ε)`, the peak over the floor.
//! - **Fresnel rise**: `(ρ(θh = 0, θd = 75°) + ε) / (ρ(θh = 0, θd = 0) + ε)`.
//! - **Colour**: the chromaticity `r / (r + g + b)`, `b / (r + g + b)` of the summed albedos.
//!
//! ε = [`EPSILON`] sr⁻¹ keeps the ratios of black materials finite. Albedos, width and ratios
//! enter the classifier as logarithms (they are positive and multiplicative); the
//! chromaticities as they are.

use std::f64::consts::{FRAC_PI_2, PI};

use gp_core::Brdf;
use rayon::prelude::*;
use serde::Serialize;

use crate::brdf::albedo::{directional_albedo, Quadrature};

/// Outgoing polar angles of the albedo features, in degrees.
pub const ALBEDO_ANGLES: [f64; 4] = [0.0, 30.0, 60.0, 75.0];

/// sr⁻¹ added to both sides of the ratios.
pub const EPSILON: f64 = 1e-4;

/// θd of the Fresnel rise's grazing lookup, in degrees.
pub const GRAZING_THETA_D: f64 = 75.0;

/// Steps in `u = sqrt(θh / (π/2))` of the lobe-width integral.
const LOBE_STEPS: usize = 256;

/// The floor's range of θh, in degrees.
const FLOOR_RANGE: (f64, f64) = (60.0, 80.0);

/// The names of [`Features::vector`]'s entries, in order.
pub const FEATURE_NAMES: [&str; 9] = [
    "ln albedo 0",
    "ln albedo 30",
    "ln albedo 60",
    "ln albedo 75",
    "ln lobe width",
    "ln specular strength",
    "ln fresnel rise",
    "chromaticity r",
    "chromaticity b",
];

/// A material's features, in their own units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Features {
    /// Directional albedo (luminance) at each of [`ALBEDO_ANGLES`].
    pub albedo: [f64; 4],
    /// Second moment width of the specular lobe in θh, radians.
    pub lobe_width: f64,
    /// Peak over floor of ρ(θh) at θd = 0.
    pub specular_strength: f64,
    /// ρ(θh = 0, θd = 75°) over ρ(θh = 0, θd = 0).
    pub fresnel_rise: f64,
    /// Albedo chromaticity (r, b) over r + g + b.
    pub chromaticity: [f64; 2],
}

/// Rec. 709 luminance of linear RGB.
pub fn luminance(rgb: [f64; 3]) -> f64 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

/// ωo and ωi (local frame) at half-vector angle `theta_h` and difference angle `theta_d`, both
/// in the plane of incidence (φh = 0, φd = 0 about h's frame: ωi tilted towards +x).
fn in_plane(theta_h: f64, theta_d: f64) -> ([f64; 3], [f64; 3]) {
    let at = |a: f64| [a.sin(), 0.0, a.cos()];
    (at(theta_h - theta_d), at(theta_h + theta_d))
}

impl Features {
    /// The features of `brdf`.
    pub fn of<B: Brdf + Sync + ?Sized>(brdf: &B) -> Features {
        let albedos: Vec<[f64; 3]> = ALBEDO_ANGLES
            .par_iter()
            .map(|deg| directional_albedo(brdf, deg.to_radians(), Quadrature::STANDARD))
            .collect();
        let rho = |theta_h: f64, theta_d: f64| {
            let (wo, wi) = in_plane(theta_h, theta_d);
            luminance(brdf.eval_f64(wo, wi))
        };
        let floor_steps = 9;
        let floor = (0..floor_steps)
            .map(|k| {
                let deg = FLOOR_RANGE.0
                    + (FLOOR_RANGE.1 - FLOOR_RANGE.0) * k as f64 / (floor_steps - 1) as f64;
                rho(deg.to_radians(), 0.0)
            })
            .sum::<f64>()
            / floor_steps as f64;
        let peak = rho(0.0, 0.0);
        let du = 1.0 / LOBE_STEPS as f64;
        let (mut moment, mut mass) = (0.0, 0.0);
        for k in 0..LOBE_STEPS {
            let u = (k as f64 + 0.5) * du;
            let theta_h = u * u * FRAC_PI_2;
            // dθh = π u du
            let w = (rho(theta_h, 0.0) - floor).max(0.0) * theta_h.sin() * PI * u * du;
            moment += w * theta_h * theta_h;
            mass += w;
        }
        let lobe_width = if mass > 1e-12 * (floor.abs() + EPSILON) {
            (moment / mass).sqrt()
        } else {
            FRAC_PI_2
        };
        let grazing = rho(0.0, GRAZING_THETA_D.to_radians());
        let total: [f64; 3] =
            std::array::from_fn(|c| albedos.iter().map(|a| a[c].max(0.0)).sum::<f64>());
        let sum = (total[0] + total[1] + total[2]).max(f64::MIN_POSITIVE);
        Features {
            albedo: std::array::from_fn(|k| luminance(albedos[k])),
            lobe_width,
            specular_strength: (peak.max(0.0) + EPSILON) / (floor.max(0.0) + EPSILON),
            fresnel_rise: (grazing.max(0.0) + EPSILON) / (peak.max(0.0) + EPSILON),
            chromaticity: [total[0] / sum, total[2] / sum],
        }
    }

    /// The classifier's inputs, named by [`FEATURE_NAMES`]: logarithms of the positive figures
    /// (albedos floored at 1e-6), the chromaticities as they are.
    pub fn vector(&self) -> Vec<f64> {
        let ln = |v: f64| v.max(1e-6).ln();
        let mut v: Vec<f64> = self.albedo.iter().map(|&a| ln(a)).collect();
        v.extend([
            ln(self.lobe_width),
            ln(self.specular_strength),
            ln(self.fresnel_rise),
            self.chromaticity[0],
            self.chromaticity[1],
        ]);
        v
    }
}
