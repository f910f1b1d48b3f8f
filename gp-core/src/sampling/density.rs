//! The density of the sampling scheme: ωo's local frame and slices, and the pdf of ωi (both
//! preimages of the fold, both slices around θo, cosine and table parts).

use core::f64::consts::{FRAC_PI_2, PI};

use super::{unit, Frame, Sampler};
use crate::geometry::Vec3;

impl Sampler<'_> {
    /// The slices around θo and the weight of the second: `(s0, s1, t)`.
    pub(super) fn slices_at(&self, cos_theta_o: f64) -> (usize, usize, f64) {
        let n = self.options.slices as usize;
        let theta = libm::acos(cos_theta_o.clamp(0.0, 1.0));
        let x = theta / FRAC_PI_2 * n as f64 - 0.5;
        if x <= 0.0 {
            return (0, 0, 0.0);
        }
        let s0 = libm::floor(x) as usize;
        if s0 + 1 >= n {
            return (n - 1, n - 1, 0.0);
        }
        (s0, s0 + 1, x - s0 as f64)
    }

    /// ωo in its local frame (rotated to φo = 0) and the rotation (cos φo, sin φo).
    pub(super) fn local(wo: Vec3) -> Option<(Vec3, f64, f64)> {
        let wo = unit(wo)?;
        if wo[2] <= 0.0 {
            return None;
        }
        let r = libm::sqrt(wo[0] * wo[0] + wo[1] * wo[1]);
        let (c, s) = if r > 0.0 {
            (wo[0] / r, wo[1] / r)
        } else {
            (1.0, 0.0)
        };
        Some(([r, 0.0, wo[2]], c, s))
    }

    /// ωo's local frame and slices, which `sample` computes once for the direction and its pdf.
    pub(super) fn frame(&self, wo: Vec3) -> Option<Frame> {
        let (wo_l, c, s) = Self::local(wo)?;
        Some(Frame {
            wo_l,
            c,
            s,
            slices: self.slices_at(wo_l[2]),
        })
    }

    pub(super) fn pdf_f64(&self, wo: Vec3, wi: Vec3) -> f64 {
        match self.frame(wo) {
            Some(frame) => self.pdf_in(&frame, wi),
            None => 0.0,
        }
    }

    pub(super) fn pdf_in(&self, frame: &Frame, wi: Vec3) -> f64 {
        let Some(wi) = unit(wi) else {
            return 0.0;
        };
        if wi[2] <= 0.0 {
            return 0.0;
        }
        let Frame {
            wo_l,
            c,
            s,
            slices: (s0, s1, t),
        } = *frame;
        // Rotate ωi by −φo.
        let wi_l = [c * wi[0] + s * wi[1], -s * wi[0] + c * wi[1], wi[2]];
        let cells = self.table_cells(wo_l, wi_l);
        let slice_pdf = |s: usize| {
            let k = self.cosine_share(s);
            let mut table = 0.0;
            if k < 1.0 {
                for &(a, b, factor) in cells.iter().flatten() {
                    table += self.cell_probability(s, a, b) * factor;
                }
            }
            k * wi[2] / PI + (1.0 - k) * table
        };
        let mut pdf = (1.0 - t) * slice_pdf(s0);
        if t > 0.0 {
            pdf += t * slice_pdf(s1);
        }
        pdf
    }

    /// The share of cosine samples in slice s.
    pub(super) fn cosine_share(&self, s: usize) -> f64 {
        let k = self.table[self.options.share_index(s)] as f64;
        k.clamp(self.options.cosine_fraction, 1.0)
    }

    /// The density over solid angle with which [`sample`](Self::sample) draws ωi for ωo (0 for
    /// directions on or below the horizon, zero-length or non-finite).
    pub fn pdf(&self, wo: [f32; 3], wi: [f32; 3]) -> f32 {
        self.pdf_f64(wo.map(f64::from), wi.map(f64::from)) as f32
    }
}
