//! Drawing a direction: the slice, then cosine or table, then the cell and the point in it,
//! reflected about the half vector and folded above the horizon.

use core::f64::consts::TAU;

use super::{dot, reflect_folded, unit, BrdfSample, Frame, Sampler};
use crate::brdf::Brdf;
use crate::geometry::Vec3;

impl Sampler<'_> {
    /// Draws ωi for ωo from `u` ∈ [0, 1)² (values outside are clamped, NaN read as 0).
    /// Returns the direction, its pdf and `f cos θi / pdf` for `brdf`, which should be the BRDF the
    /// table was built from. Without a sample (ωo below the horizon, not finite or zero) every
    /// field is 0.
    pub fn sample<B: Brdf + ?Sized>(&self, brdf: &B, wo: [f32; 3], u: [f32; 2]) -> BrdfSample {
        let Some(frame) = self.frame(wo.map(f64::from)) else {
            return BrdfSample::NONE;
        };
        let Some(wi) = self.direction_in(&frame, u) else {
            return BrdfSample::NONE;
        };
        // The pdf and weight of the direction as returned (f32), so that a caller's own
        // `pdf(wo, wi)` and `eval(wo, wi)` agree with them.
        let wi32 = wi.map(|v| v as f32);
        let wi = wi32.map(f64::from);
        if wi[2] <= 0.0 {
            return BrdfSample::NONE;
        }
        // The BRDF first: its table read (a likely cache miss) then overlaps the pdf's work.
        let f = brdf.eval(wo, wi32);
        let pdf = self.pdf_in(&frame, wi);
        if !(pdf > 0.0 && pdf.is_finite()) {
            return BrdfSample::NONE;
        }
        // cos θi of the unit direction (wi is within f32 rounding of unit length).
        let cos = wi[2] / libm::sqrt(dot(wi, wi));
        let weight = f.map(|v| {
            let v = if v.is_finite() && v > 0.0 {
                v as f64
            } else {
                0.0
            };
            (v * cos / pdf) as f32
        });
        BrdfSample {
            wi: wi32,
            pdf: pdf as f32,
            weight,
        }
    }

    /// Only the direction [`sample`](Self::sample) draws for ωo and `u` (None without one):
    /// for a caller that needs neither the pdf nor the BRDF value.
    pub fn sample_direction(&self, wo: [f32; 3], u: [f32; 2]) -> Option<[f32; 3]> {
        let frame = self.frame(wo.map(f64::from))?;
        self.direction_in(&frame, u).map(|wi| wi.map(|v| v as f32))
    }

    pub(super) fn direction_in(&self, frame: &Frame, u: [f32; 2]) -> Option<Vec3> {
        let Frame {
            wo_l,
            c,
            s,
            slices: (s0, s1, t),
        } = *frame;
        let clamp = |x: f32| {
            if x.is_nan() {
                0.0
            } else {
                (x as f64).clamp(0.0, 1.0 - f64::EPSILON)
            }
        };
        let (mut u0, u1) = (clamp(u[0]), clamp(u[1]));
        // The slice (between the two around θo), then cosine or table within it.
        let slice_index = if u0 < 1.0 - t {
            u0 /= 1.0 - t;
            s0
        } else {
            u0 = (u0 - (1.0 - t)) / t;
            s1
        };
        let u0 = u0.min(1.0 - f64::EPSILON);
        let k = self.cosine_share(slice_index);
        let wi_l = if u0 < k {
            let u0 = u0 / k;
            let r = libm::sqrt(u0);
            let phi = TAU * u1;
            [
                r * libm::cos(phi),
                r * libm::sin(phi),
                libm::sqrt(libm::fmax(1.0 - u0, 0.0)),
            ]
        } else {
            let u0 = ((u0 - k) / (1.0 - k)).min(1.0 - f64::EPSILON);
            let (tc, p) = (
                self.options.theta_cells as usize,
                self.options.phi_cells as usize,
            );
            let row = p + 1;
            let slice = &self.table[self.options.slice_range(slice_index)];
            let (a, fa) = Self::search(slice, row, tc, u0);
            let (b, fb) = Self::search(&slice[a * row + 1..a * row + row], 1, p, u1);
            let h = Self::cell_point(self.edges(), p, a, b, fa, fb);
            reflect_folded(wo_l, h)
        };
        // Back to the caller's frame: rotate by φo.
        let wi = [
            c * wi_l[0] - s * wi_l[1],
            s * wi_l[0] + c * wi_l[1],
            wi_l[2],
        ];
        let wi = unit(wi)?;
        if wi[2] <= 0.0 {
            return None;
        }
        Some(wi)
    }
}
