//! Rusinkiewicz half/difference angles, as the MERL reference reader computes them.
//!
//! [`HalfDiff`]'s documentation has the details and the examples.

use crate::error::Error;

/// A 3-vector in the local shading frame (z = surface normal).
pub type Vec3 = [f64; 3];

/// Half/difference angles of a direction pair (Rusinkiewicz 1998), in radians.
///
/// Use [`HalfDiff::from_directions`] to go from a direction pair to angles (what every lookup
/// does), and [`HalfDiff::to_directions`] to go back (what tabulation does: it visits bins and
/// needs the directions they stand for).
///
/// Conventions (docs/DESIGN.md §3): ωi points towards the light, ωo towards the viewer, both away from
/// the surface, in the local frame with z = normal. Directions need not be unit length: they are
/// normalised here, since a renderer's interpolated vectors rarely are exactly. Either direction on
/// or below the horizon (z ≤ 0) gives [`Error::BelowHorizon`].
///
/// The angles are computed with `atan2` of a sine and a cosine rather than the reference's
/// `acos`: mathematically the same, but exact to rounding near the poles where `acos` loses half
/// its digits (θh ≈ 0 is the specular peak, where MERL's θh bins are finest).
///
/// ```
/// use gp_core::HalfDiff;
/// let s = core::f64::consts::FRAC_1_SQRT_2;
/// // Mirror configuration at 45°: the half vector is the normal.
/// let hd = HalfDiff::from_directions([s, 0.0, s], [-s, 0.0, s]).unwrap();
/// assert!(hd.theta_h.abs() < 1e-15);
/// assert!((hd.theta_d - core::f64::consts::FRAC_PI_4).abs() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfDiff {
    /// Polar angle of the half vector, in [0, π/2].
    pub theta_h: f64,
    /// Azimuth of the half vector, in (-π, π].
    pub phi_h: f64,
    /// Polar angle of ωi in the half-vector frame, in [0, π/2] for directions above the horizon.
    pub theta_d: f64,
    /// Azimuth of ωi in the half-vector frame, in (-π, π].
    pub phi_d: f64,
}

/// (θh, θd, φd): what an isotropic table is indexed by, as [`HalfDiff`] has them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct IsotropicAngles {
    /// Polar angle of the half vector, in [0, π/2].
    pub(crate) theta_h: f64,
    /// Polar angle of ωi in the half-vector frame.
    pub(crate) theta_d: f64,
    /// Azimuth of ωi in the half-vector frame, in [-π, π].
    pub(crate) phi_d: f64,
}

impl IsotropicAngles {
    /// The angles of (ωi, ωo) for nearest-bin lookups, cheaper than
    /// [`HalfDiff::from_directions`]: no φh, and its three arc tangents in f32 (the vector
    /// algebra stays in f64, so each argument keeps its relative precision and every angle is
    /// within 1e-6 rad of the f64 one). A lookup's bin then differs from the MERL reference's
    /// only for angles that close to a bin edge (`tests::fast_bins_match_the_reference`
    /// counts them). Same errors as [`HalfDiff::from_directions`].
    pub(crate) fn from_directions(wi: [f32; 3], wo: [f32; 3]) -> Result<Self, Error> {
        let f = HalfFrame::of(wi.map(f64::from), wo.map(f64::from))?;
        let [dx, dy, dz] = f.d;
        let atan2 = |y: f64, x: f64| libm::atan2f(y as f32, x as f32) as f64;
        Ok(IsotropicAngles {
            theta_h: atan2(f.sin_h, f.cos_h),
            theta_d: atan2(libm::sqrt(dx * dx + dy * dy), dz),
            phi_d: atan2(dy, dx),
        })
    }
}

/// The half vector h of a direction pair (its polar sine and cosine) and ωi in h's frame, d:
/// what both angle computations share.
struct HalfFrame {
    h: Vec3,
    sin_h: f64,
    cos_h: f64,
    d: Vec3,
}

impl HalfFrame {
    fn of(wi: Vec3, wo: Vec3) -> Result<Self, Error> {
        let wi = normalize(wi)?;
        let wo = normalize(wo)?;
        if wi[2] <= 0.0 || wo[2] <= 0.0 {
            return Err(Error::BelowHorizon);
        }
        // Both z > 0, so |ωi + ωo| ≥ z-sum > 0 and the half vector is well defined.
        let h = normalize([wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]])?;
        let sin_h = libm::sqrt(h[0] * h[0] + h[1] * h[1]);
        let cos_h = h[2];
        // cos φh, sin φh without trigonometry; at the pole φh = atan2(0, 0) = 0.
        let (cos_p, sin_p) = if sin_h > 0.0 {
            (h[0] / sin_h, h[1] / sin_h)
        } else {
            (1.0, 0.0)
        };
        // d = rot_y(-θh) · rot_z(-φh) · ωi
        let x1 = wi[0] * cos_p + wi[1] * sin_p;
        let y1 = -wi[0] * sin_p + wi[1] * cos_p;
        let d = [x1 * cos_h - wi[2] * sin_h, y1, x1 * sin_h + wi[2] * cos_h];
        Ok(HalfFrame { h, sin_h, cos_h, d })
    }
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Normalises `v`, rejecting non-finite and zero-length vectors.
fn normalize(v: Vec3) -> Result<Vec3, Error> {
    if !(v[0].is_finite() && v[1].is_finite() && v[2].is_finite()) {
        return Err(Error::NonFiniteDirection);
    }
    // Scale first so that huge or tiny (but normal) inputs neither overflow nor underflow.
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if m < f64::MIN_POSITIVE {
        return Err(Error::ZeroDirection);
    }
    let s = [v[0] / m, v[1] / m, v[2] / m];
    let len = libm::sqrt(dot(s, s));
    Ok([s[0] / len, s[1] / len, s[2] / len])
}

impl HalfDiff {
    /// Half/difference angles of (ωi, ωo), both pointing away from the surface. Takes ωi first
    /// (Rusinkiewicz's order, in which θd and φd are ωi's angles), unlike the BRDF lookups,
    /// which take ωo first.
    ///
    /// Errors: [`Error::NonFiniteDirection`], [`Error::ZeroDirection`], [`Error::BelowHorizon`].
    pub fn from_directions(wi: Vec3, wo: Vec3) -> Result<Self, Error> {
        let f = HalfFrame::of(wi, wo)?;
        let [dx, dy, dz] = f.d;
        Ok(HalfDiff {
            theta_h: libm::atan2(f.sin_h, f.cos_h),
            phi_h: libm::atan2(f.h[1], f.h[0]),
            theta_d: libm::atan2(libm::sqrt(dx * dx + dy * dy), dz),
            phi_d: libm::atan2(dy, dx),
        })
    }

    /// The three angles an isotropic table is indexed by.
    pub(crate) fn isotropic(&self) -> IsotropicAngles {
        IsotropicAngles {
            theta_h: self.theta_h,
            theta_d: self.theta_d,
            phi_d: self.phi_d,
        }
    }

    /// The unit directions (ωi, ωo) these angles describe, ωi first: the inverse of
    /// [`from_directions`](Self::from_directions). Either may lie below the horizon (tabulation
    /// checks `z` to mark such bins missing).
    pub fn to_directions(&self) -> (Vec3, Vec3) {
        let (st, ct) = (libm::sin(self.theta_d), libm::cos(self.theta_d));
        let (sp, cp) = (libm::sin(self.phi_d), libm::cos(self.phi_d));
        let d = [st * cp, st * sp, ct];
        // In the half-vector frame ωo is ωi reflected about the half vector (0, 0, 1).
        let e = [-d[0], -d[1], d[2]];
        (self.half_to_local(d), self.half_to_local(e))
    }

    /// rot_z(φh) · rot_y(θh) · v: from the half-vector frame back to the local frame.
    fn half_to_local(&self, v: Vec3) -> Vec3 {
        let (sh, ch) = (libm::sin(self.theta_h), libm::cos(self.theta_h));
        let (sp, cp) = (libm::sin(self.phi_h), libm::cos(self.phi_h));
        let x1 = v[0] * ch + v[2] * sh;
        let y1 = v[1];
        let z1 = -v[0] * sh + v[2] * ch;
        [x1 * cp - y1 * sp, x1 * sp + y1 * cp, z1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        libm::fabs(a - b) <= tol
    }

    fn sph(theta: f64, phi: f64) -> Vec3 {
        [
            libm::sin(theta) * libm::cos(phi),
            libm::sin(theta) * libm::sin(phi),
            libm::cos(theta),
        ]
    }

    #[test]
    fn normal_incidence_is_all_zero() {
        let hd = HalfDiff::from_directions([0.0, 0.0, 1.0], [0.0, 0.0, 1.0]).unwrap();
        assert_eq!((hd.theta_h, hd.theta_d), (0.0, 0.0));
    }

    #[test]
    fn retro_reflection_has_zero_theta_d() {
        // ωi = ωo at 60°: the half vector is ωi itself, θh = 60°, θd = 0.
        let w = sph(PI / 3.0, 0.7);
        let hd = HalfDiff::from_directions(w, w).unwrap();
        assert!(close(hd.theta_h, PI / 3.0, 1e-14));
        assert!(close(hd.phi_h, 0.7, 1e-14));
        assert!(hd.theta_d.abs() < 1e-7, "{}", hd.theta_d);
    }

    #[test]
    fn hand_computed_configuration() {
        // ωi at (θ=60°, φ=0), ωo at (θ=0): half vector at θh = 30°, and ωi is 30° off it in the
        // plane of incidence, on the +x side: θd = 30°, φd = 0.
        let hd = HalfDiff::from_directions(sph(PI / 3.0, 0.0), [0.0, 0.0, 1.0]).unwrap();
        assert!(close(hd.theta_h, PI / 6.0, 1e-14));
        assert!(close(hd.theta_d, PI / 6.0, 1e-14));
        assert!(close(hd.phi_d, 0.0, 1e-14));
        // Swapped: the same θh, θd, and φd moves by π (reciprocity).
        let sw = HalfDiff::from_directions([0.0, 0.0, 1.0], sph(PI / 3.0, 0.0)).unwrap();
        assert!(close(sw.theta_d, PI / 6.0, 1e-14));
        assert!(close(libm::fabs(sw.phi_d), PI, 1e-14));
    }

    #[test]
    fn perpendicular_difference_plane() {
        // ωi and ωo at 45° on either side of the yz plane: h = normal, d = ωi, φd = φi.
        let hd = HalfDiff::from_directions(sph(FRAC_PI_4, FRAC_PI_2), sph(FRAC_PI_4, -FRAC_PI_2))
            .unwrap();
        assert!(hd.theta_h < 1e-15);
        assert!(close(hd.theta_d, FRAC_PI_4, 1e-14));
        assert!(close(hd.phi_d, FRAC_PI_2, 1e-14));
    }

    #[test]
    fn below_horizon_and_bad_vectors() {
        let up = [0.0, 0.0, 1.0];
        assert_eq!(
            HalfDiff::from_directions([0.0, 0.0, -1.0], up),
            Err(Error::BelowHorizon)
        );
        assert_eq!(
            HalfDiff::from_directions(up, [1.0, 0.0, 0.0]),
            Err(Error::BelowHorizon)
        );
        assert_eq!(
            HalfDiff::from_directions([f64::NAN, 0.0, 1.0], up),
            Err(Error::NonFiniteDirection)
        );
        assert_eq!(
            HalfDiff::from_directions(up, [0.0, f64::INFINITY, 1.0]),
            Err(Error::NonFiniteDirection)
        );
        assert_eq!(
            HalfDiff::from_directions([0.0; 3], up),
            Err(Error::ZeroDirection)
        );
    }

    #[test]
    fn non_unit_inputs_are_normalised() {
        let a = HalfDiff::from_directions([0.3, 0.1, 0.8], [-0.2, 0.4, 0.5]).unwrap();
        let b =
            HalfDiff::from_directions([3e200, 1e200, 8e200], [-2e-300, 4e-300, 5e-300]).unwrap();
        assert!(close(a.theta_h, b.theta_h, 1e-14));
        assert!(close(a.theta_d, b.theta_d, 1e-14));
        assert!(close(a.phi_d, b.phi_d, 1e-14));
    }
}
