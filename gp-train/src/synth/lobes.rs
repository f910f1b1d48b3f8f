//! The analytic building blocks: microfacet distributions with Smith masking, Fresnel terms and
//! diffuse models. All are functions of cosines only, so any sum of them is reciprocal.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

/// A microfacet normal distribution (normalised: ∫ D cos θh dωh = 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Trowbridge–Reitz / GGX.
    Ggx,
    /// Beckmann.
    Beckmann,
}

impl Distribution {
    /// D(θh) for roughness α, given cos θh > 0.
    pub fn d(self, cos_h: f64, alpha: f64) -> f64 {
        let c2 = cos_h * cos_h;
        let a2 = alpha * alpha;
        match self {
            Distribution::Ggx => {
                let t = (a2 - 1.0) * c2 + 1.0;
                a2 / (PI * t * t)
            }
            Distribution::Beckmann => {
                let tan2 = (1.0 - c2) / c2;
                (-tan2 / a2).exp() / (PI * a2 * c2 * c2)
            }
        }
    }

    /// Smith masking G1 for a direction at cos θ > 0.
    pub fn g1(self, cos: f64, alpha: f64) -> f64 {
        let tan2 = ((1.0 - cos * cos) / (cos * cos)).max(0.0);
        match self {
            Distribution::Ggx => 2.0 / (1.0 + (1.0 + alpha * alpha * tan2).sqrt()),
            Distribution::Beckmann => {
                // Walter et al. 2007's rational fit of the Smith integral.
                if tan2 == 0.0 {
                    return 1.0;
                }
                let a = 1.0 / (alpha * tan2.sqrt());
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
                }
            }
        }
    }
}

/// Schlick's approximation: F0 + (1 − F0)(1 − cos)⁵.
pub fn schlick(f0: f64, cos: f64) -> f64 {
    let m = (1.0 - cos).clamp(0.0, 1.0);
    let m2 = m * m;
    f0 + (1.0 - f0) * m2 * m2 * m
}

/// Exact unpolarised Fresnel reflectance of a conductor with complex index η + ik.
pub fn conductor(eta: f64, k: f64, cos: f64) -> f64 {
    let c2 = cos * cos;
    let s2 = 1.0 - c2;
    let t0 = eta * eta - k * k - s2;
    let a2b2 = (t0 * t0 + 4.0 * eta * eta * k * k).sqrt();
    let t1 = a2b2 + c2;
    let a = (0.5 * (a2b2 + t0)).max(0.0).sqrt();
    let t2 = 2.0 * cos * a;
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = c2 * a2b2 + s2 * s2;
    let t4 = t2 * s2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    0.5 * (rs + rp)
}

/// Oren–Nayar's qualitative model as a factor on ρ/π. `s = sin θi sin θo cos(φi − φo)`, i.e. the
/// dot product of the directions' tangent parts; σ is the facet slope deviation in radians.
pub fn oren_nayar(sigma: f64, cos_i: f64, cos_o: f64, s: f64) -> f64 {
    let s2 = sigma * sigma;
    let a = 1.0 - 0.5 * s2 / (s2 + 0.33);
    let b = 0.45 * s2 / (s2 + 0.09);
    // sin α tan β cos Δφ = s / cos β with β = min(θi, θo).
    a + b * s.max(0.0) / cos_i.max(cos_o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_limits() {
        // Normal incidence: ((η−1)² + k²)/((η+1)² + k²); grazing: 1.
        let (eta, k) = (0.2, 3.9);
        let f0 = ((eta - 1.0f64).powi(2) + k * k) / ((eta + 1.0f64).powi(2) + k * k);
        assert!((conductor(eta, k, 1.0) - f0).abs() < 1e-12);
        assert!((conductor(eta, k, 1e-9) - 1.0).abs() < 1e-6);
        // A conductor with k = 0 is a dielectric: compare with Schlick's exact endpoints.
        let d = conductor(1.5, 0.0, 1.0);
        assert!((d - 0.04).abs() < 1e-12);
        assert_eq!(schlick(0.04, 1.0), 0.04);
        assert_eq!(schlick(0.04, 0.0), 1.0);
    }

    #[test]
    fn masking_limits() {
        for d in [Distribution::Ggx, Distribution::Beckmann] {
            assert!((d.g1(1.0, 0.3) - 1.0).abs() < 1e-12);
            assert!(d.g1(0.05, 0.5) < 0.5);
            assert!(d.g1(0.5, 0.3) <= 1.0);
        }
    }
}
