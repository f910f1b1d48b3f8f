//! Building a sampling table from a BRDF's own values: per θo slice, the cells' masses above the
//! floor that cosine samples take over, as cumulative sums.

use core::f64::consts::FRAC_PI_2;

use super::{dot, reflect_folded, Sampler, SamplerOptions};
use crate::brdf::Brdf;
use crate::error::Error;
use crate::geometry::Vec3;

fn luminance(f: [f64; 3]) -> f64 {
    let f = f.map(|v| if v.is_finite() && v > 0.0 { v } else { 0.0 });
    0.2126 * f[0] + 0.7152 * f[1] + 0.0722 * f[2]
}

impl<'a> Sampler<'a> {
    /// Builds the table for `brdf` in `storage` (at least [`SamplerOptions::storage_len`]).
    pub fn build<B: Brdf + ?Sized>(
        brdf: &B,
        options: SamplerOptions,
        storage: &'a mut [f32],
    ) -> Result<Self, Error> {
        let needed = options.check_storage(storage.len())?;
        let (table, edges) = storage[..needed].split_at_mut(options.edges_start());
        for (a, e) in edges.iter_mut().enumerate() {
            // 1 − cos x = 2 sin²(x/2), exact where x is small.
            let sin_half = libm::sin(FRAC_PI_2 * Self::edge_fraction(options, a) / 2.0);
            *e = (2.0 * sin_half * sin_half) as f32;
        }
        let edges: &[f32] = edges;
        let (t, p) = (options.theta_cells as usize, options.phi_cells as usize);
        let row = p + 1;
        let slices = options.slices as usize;
        const SUB: [(f64, f64); 4] = [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)];
        for s in 0..slices {
            let theta_o = (s as f64 + 0.5) / slices as f64 * FRAC_PI_2;
            let wo = [libm::sin(theta_o), 0.0, libm::cos(theta_o)];
            // The geometric weight of a sub-cell of θh row a at h, ωi = reflect_folded(ωo, h):
            // cos θi · 4|ωo·h| · its solid angle.
            let weight = |a: usize, h: Vec3, wi: Vec3| {
                wi[2] * 4.0 * libm::fabs(dot(wo, h)) * 0.25 * Self::cell_solid_angle(edges, p, a)
            };
            let slice = &mut table[options.slice_range(s)];
            // Pass 1: Σ luminance × weight per cell, and the smallest luminance (the floor that
            // cosine samples take over).
            let mut floor = f64::INFINITY;
            for a in 0..t {
                for b in 0..p {
                    let mut mass = 0.0;
                    for (su, sv) in SUB {
                        let h = Self::cell_point(edges, p, a, b, su, sv);
                        let wi = reflect_folded(wo, h);
                        let y = luminance(brdf.eval_f64(wo, wi));
                        floor = libm::fmin(floor, y);
                        mass += y * weight(a, h, wi);
                    }
                    slice[a * row + 1 + b] = if mass.is_finite() { mass as f32 } else { 0.0 };
                }
            }
            let floor = if floor.is_finite() { floor } else { 0.0 };
            // Pass 2: what lies above the floor, as cumulative sums.
            let mut total = 0.0f64;
            for a in 0..t {
                let mut row_total = 0.0f64;
                for b in 0..p {
                    let geometric: f64 = SUB
                        .iter()
                        .map(|&(su, sv)| {
                            let h = Self::cell_point(edges, p, a, b, su, sv);
                            weight(a, h, reflect_folded(wo, h))
                        })
                        .sum();
                    let mass = slice[a * row + 1 + b] as f64 - floor * geometric;
                    row_total += libm::fmax(mass, 0.0);
                    slice[a * row + 1 + b] = row_total as f32;
                }
                total += row_total;
                slice[a * row] = total as f32;
            }
            // The table's mass counts each ωi twice (h covers the sphere of ωi, folded), so the
            // part above the floor has albedo total / 2; the floor's is π · floor.
            let share = if total > 0.0 && total.is_finite() {
                let f = core::f64::consts::PI * floor;
                libm::fmax(options.cosine_fraction, f / (f + total / 2.0))
            } else {
                1.0
            };
            table[options.share_index(s)] = share as f32;
            let slice = &mut table[options.slice_range(s)];
            if share >= 1.0 {
                // Cosine samples only: a uniform table that is never drawn from.
                for a in 0..t {
                    for b in 0..p {
                        slice[a * row + 1 + b] = (b + 1) as f32 / p as f32;
                    }
                    slice[a * row] = (a + 1) as f32 / t as f32;
                }
                slice[(t - 1) * row] = 1.0;
            } else {
                for a in 0..t {
                    let row_total = slice[a * row + p];
                    for b in 0..p {
                        slice[a * row + 1 + b] = if row_total > 0.0 {
                            slice[a * row + 1 + b] / row_total
                        } else {
                            (b + 1) as f32 / p as f32
                        };
                    }
                    slice[a * row + p] = 1.0;
                }
                Self::normalize_marginal(slice, t, row, total);
            }
        }
        Ok(Sampler {
            options,
            table: &storage[..needed],
        })
    }

    /// A sampler over a table [`build`](Self::build) filled earlier with the same `options`
    /// (for callers that keep the storage themselves). Checks the options and the length; a
    /// table not made by `build` gives directions and densities of no particular distribution
    /// (possibly none, or NaN densities), never a panic.
    pub fn from_table(options: SamplerOptions, table: &'a [f32]) -> Result<Self, Error> {
        let needed = options.check_storage(table.len())?;
        Ok(Sampler {
            options,
            table: &table[..needed],
        })
    }

    pub(super) fn normalize_marginal(slice: &mut [f32], t: usize, row: usize, total: f64) {
        for a in 0..t {
            slice[a * row] = (slice[a * row] as f64 / total) as f32;
        }
        slice[(t - 1) * row] = 1.0;
    }

    /// θh / 90° at cell edge `a`: (a / cells)².
    pub(super) fn edge_fraction(options: SamplerOptions, a: usize) -> f64 {
        let t = a as f64 / options.theta_cells as f64;
        t * t
    }
}
