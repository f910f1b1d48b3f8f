//! Directional albedo `ρ(ωo) = ∫ f(ωo, ωi) cos θi dωi`, the energy a BRDF reflects.
//!
//! The integral is taken over half vectors h rather than over ωi: `ωi = 2(ωo·h)h − ωo` and
//! `dωi = 4 (ωo·h) dωh`. With θh square-root spaced (the MERL mapping), a narrow specular peak at
//! θh ≈ 0 gets as many quadrature points as a matte lobe, so near-mirror materials integrate as
//! accurately as rough ones. ωo lies in the xz plane; isotropy makes the integrand symmetric in
//! φh, so only φh ∈ [0, π] is visited (and doubled).

use std::f64::consts::{FRAC_PI_2, PI};

use gp_core::Brdf;
#[cfg(test)]
use gp_core::{FnBrdf, Vec3};

/// Quadrature resolution: midpoint rule in `u = sqrt(θh / (π/2))` and in φh.
#[derive(Clone, Copy, Debug)]
pub struct Quadrature {
    /// Steps in u over [0, 1).
    pub theta_steps: usize,
    /// Steps in φh over [0, π].
    pub phi_steps: usize,
}

impl Quadrature {
    /// A resolution fine enough for lobes down to GGX α ≈ 0.02 (errors below 1e-3).
    pub const STANDARD: Quadrature = Quadrature {
        theta_steps: 192,
        phi_steps: 96,
    };
}

/// Directional albedo per channel for ωo at polar angle `theta_o` (radians, below π/2).
/// `brdf` is evaluated (in f64) at unit (ωo, ωi), both above the horizon.
pub fn directional_albedo(brdf: &(impl Brdf + ?Sized), theta_o: f64, q: Quadrature) -> [f64; 3] {
    let wo = [theta_o.sin(), 0.0, theta_o.cos()];
    let du = 1.0 / q.theta_steps as f64;
    let dphi = PI / q.phi_steps as f64;
    let mut sum = [0.0; 3];
    for iu in 0..q.theta_steps {
        let u = (iu as f64 + 0.5) * du;
        let theta_h = u * u * FRAC_PI_2;
        // dθh = π u du
        let jacobian = PI * u * du * theta_h.sin() * dphi;
        let (sh, ch) = theta_h.sin_cos();
        for ip in 0..q.phi_steps {
            let (sp, cp) = ((ip as f64 + 0.5) * dphi).sin_cos();
            let h = [sh * cp, sh * sp, ch];
            let o_h = wo[0] * h[0] + wo[2] * h[2];
            if o_h <= 0.0 {
                continue;
            }
            let wi = [
                2.0 * o_h * h[0] - wo[0],
                2.0 * o_h * h[1],
                2.0 * o_h * h[2] - wo[2],
            ];
            if wi[2] <= 0.0 {
                continue;
            }
            let f = brdf.eval_f64(wo, wi);
            let w = 2.0 * jacobian * 4.0 * o_h * wi[2];
            for c in 0..3 {
                sum[c] += w * f[c];
            }
        }
    }
    sum
}

/// The largest directional albedo (over channels and the given outgoing angles).
pub fn max_albedo(brdf: &(impl Brdf + ?Sized), thetas_o: &[f64], q: Quadrature) -> f64 {
    thetas_o
        .iter()
        .map(|&t| {
            directional_albedo(brdf, t, q)
                .into_iter()
                .fold(0.0f64, f64::max)
        })
        .fold(0.0, f64::max)
}

/// Outgoing angles used for energy checks: 0° to 88° in 8° steps, and 89.5°.
pub fn check_angles() -> Vec<f64> {
    (0..12)
        .map(|k| (8.0 * k as f64).to_radians())
        .chain([89.5f64.to_radians()])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_albedo_is_its_reflectance() {
        // f = ρ/π integrates to ρ at every angle.
        for t in [0.0, 0.5, 1.2, 1.5] {
            let lambert = FnBrdf::new(|_, _| [0.8 / PI, 0.5 / PI, 0.1 / PI]);
            let a = directional_albedo(&lambert, t, Quadrature::STANDARD);
            assert!((a[0] - 0.8).abs() < 2e-3, "{t}: {a:?}");
            assert!((a[2] - 0.1).abs() < 1e-3, "{t}: {a:?}");
        }
    }

    #[test]
    fn ggx_normal_distribution_integrates_to_one() {
        // At normal incidence ∫ D/(4 cos i cos o) cos i dωi = ∫ D cos θh dωh = 1 (all of a narrow
        // lobe maps above the horizon).
        let alpha: f64 = 0.03;
        let d = FnBrdf::new(move |wo: Vec3, wi: Vec3| {
            let h = [wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]];
            let n = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
            let c = h[2] / n;
            let a2 = alpha * alpha;
            let t = (a2 - 1.0) * c * c + 1.0;
            let v = a2 / (PI * t * t) / (4.0 * wi[2] * wo[2]);
            [v; 3]
        });
        let a = directional_albedo(&d, 0.0, Quadrature::STANDARD);
        assert!((a[0] - 1.0).abs() < 1e-3, "{a:?}");
    }
}
