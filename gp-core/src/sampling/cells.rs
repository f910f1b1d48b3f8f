//! The table's cells: their solid angles and points, the CDF searches that pick one, and the
//! cells (and densities) a half vector falls in.

use core::f64::consts::{FRAC_PI_2, TAU};

use super::{dot, unit, Sampler};
use crate::geometry::Vec3;

impl Sampler<'_> {
    /// The solid angle of a cell of θh row `a`, from the stored edges (`1 − cos θh`), for
    /// `phi_cells` cells a row.
    pub(super) fn cell_solid_angle(edges: &[f32], phi_cells: usize, a: usize) -> f64 {
        (edges[a + 1] as f64 - edges[a] as f64) * TAU / phi_cells as f64
    }

    /// The half vector at fractions (u, v) of cell (a, b): uniform in solid angle within it.
    pub(super) fn cell_point(
        edges: &[f32],
        phi_cells: usize,
        a: usize,
        b: usize,
        u: f64,
        v: f64,
    ) -> Vec3 {
        let (o0, o1) = (edges[a] as f64, edges[a + 1] as f64);
        // o = 1 − cos θh, uniform between the edges; sin θh = √(o (2 − o)), exact near the pole.
        let o = o0 + u * (o1 - o0);
        let s = libm::sqrt(libm::fmax(o * (2.0 - o), 0.0));
        let phi = (b as f64 + v) / phi_cells as f64 * TAU;
        [s * libm::cos(phi), s * libm::sin(phi), 1.0 - o]
    }

    /// The CDF entry before index `i` of a CDF stored at `cdf[k·stride]` (0 before the first).
    pub(super) fn before(cdf: &[f32], stride: usize, i: usize) -> f64 {
        if i == 0 {
            0.0
        } else {
            cdf[(i - 1) * stride] as f64
        }
    }

    /// The first index whose CDF entry exceeds u, and u's position within it.
    /// Branch-free (the comparisons are random, so a branch would mispredict half of them):
    /// the answer stays in `lo .. lo + size`, and is `len − 1` when no entry exceeds u.
    pub(super) fn search(cdf: &[f32], stride: usize, len: usize, u: f64) -> (usize, f64) {
        let (mut lo, mut size) = (0usize, len);
        while size > 1 {
            let half = size / 2;
            let mid = lo + half;
            lo = if (cdf[(mid - 1) * stride] as f64) <= u {
                mid
            } else {
                lo
            };
            size -= half;
        }
        let (a, b) = (Self::before(cdf, stride, lo), cdf[lo * stride] as f64);
        let f = if b > a { (u - a) / (b - a) } else { 0.5 };
        (lo, f.clamp(0.0, 1.0))
    }

    /// The table cell (a, b) of half vector h and the factor that turns the cell's probability
    /// in a slice into a density of ωi: 1 / (4 |ωo·h| · the cell's solid angle). The cell is
    /// found with f32 arc tangents: a direction within 1e-6 rad of a cell edge may land in
    /// the neighbour, which changes no density by more than that cell's share.
    pub(super) fn half_cell(&self, wo: Vec3, h: Vec3) -> Option<(usize, usize, f64)> {
        let (t, p) = (
            self.options.theta_cells as usize,
            self.options.phi_cells as usize,
        );
        let atan2 = |y: f64, x: f64| libm::atan2f(y as f32, x as f32) as f64;
        let theta = atan2(libm::sqrt(h[0] * h[0] + h[1] * h[1]), h[2]);
        let a = ((libm::sqrt(theta / FRAC_PI_2) * t as f64) as usize).min(t - 1);
        let mut phi = atan2(h[1], h[0]);
        if phi < 0.0 {
            phi += TAU;
        }
        let b = ((phi / TAU * p as f64) as usize).min(p - 1);
        let j = 4.0 * libm::fabs(dot(wo, h)) * Self::cell_solid_angle(self.edges(), p, a);
        (j > 0.0).then(|| (a, b, 1.0 / j))
    }

    /// Probability of cell (a, b) in slice s.
    pub(super) fn cell_probability(&self, s: usize, a: usize, b: usize) -> f64 {
        let row = self.options.phi_cells as usize + 1;
        let slice = &self.table[self.options.slice_range(s)];
        let marginal = slice[a * row] as f64 - Self::before(slice, row, a);
        let cond = &slice[a * row + 1..a * row + row];
        marginal * (cond[b] as f64 - Self::before(cond, 1, b))
    }

    /// The cells of the table part for local ωo (φo = 0) and local ωi: ωi comes from h or, being
    /// folded into the upper hemisphere, from the h of its mirror image below it.
    pub(super) fn table_cells(&self, wo: Vec3, wi: Vec3) -> [Option<(usize, usize, f64)>; 2] {
        [wi, [wi[0], wi[1], -wi[2]]].map(|v| {
            let mut h = unit([v[0] + wo[0], v[1] + wo[1], v[2] + wo[2]])?;
            if h[2] < 0.0 {
                h = [-h[0], -h[1], -h[2]];
            }
            self.half_cell(wo, h)
        })
    }
}
