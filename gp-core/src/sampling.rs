//! Importance sampling of any [`Brdf`]: directions ωi drawn in proportion to the luminance of
//! `f(ωi, ωo) cos θi`, from a table built from the BRDF's own values, with no allocation.
//!
//! When to use what:
//! - [`SamplerOptions::storage_len`] says how many `f32` the table needs (the caller owns them);
//! - [`Sampler::build`] fills the table from a material, baked or not, once;
//! - [`Sampler::sample`] draws ωi for ωo from two uniform numbers and returns the BRDF weight
//!   `f cos θi / pdf` a path tracer multiplies by; [`Sampler::pdf`] is the density of the same
//!   scheme (for multiple importance sampling).
//!
//! # The scheme
//! Isotropic BRDFs depend on ωo only through θo, so the table holds `slices` distributions, one
//! per θo at the slice centres `(s + ½)/slices · 90°`. Each is a piecewise-constant density of the
//! half vector h over `theta_cells × phi_cells` cells: θh = 90° · t², t uniform per cell (fine
//! near the specular peak, where MERL's θh bins are too), φh uniform over 360°. A cell's
//! probability is the luminance of `f(ωi, ωo) cos θi · 4 |ωo·h|` (the Jacobian of ωi = reflect(ωo,
//! h)) times its solid angle, summed over 2 × 2 sub-cells; within a cell, h is uniform in solid
//! angle. A sample reflects ωo about h and folds ωi into the upper hemisphere when it falls
//! below (mirroring z), so no sample is lost and the density integrates to exactly 1: the pdf of
//! ωi sums both preimages, `p(h⁺(ωi + ωo)) / 4|ωo·h|` and the same for ωi mirrored. Between slice
//! centres the two neighbours are mixed linearly (stochastically when sampling). A fraction
//! `cosine_fraction` of the samples is cosine-distributed, which keeps the pdf positive wherever
//! `cos θi > 0` and bounds the weight by `π f / cosine_fraction`.
//!
//! Memory: `slices × (theta_cells × (phi_cells + 1) + 1) + theta_cells + 1` f32 (the defaults,
//! 32 × (64 × 33 + 1) + 65: 270 KB); building evaluates the BRDF `4 × slices × theta_cells ×
//! phi_cells` times.
//!
//! ```
//! use gp_core::brdf::FnBrdf;
//! use gp_core::sampling::{Sampler, SamplerOptions};
//! let lambert = FnBrdf::new(|_wi, _wo| [0.5 / core::f64::consts::PI; 3]);
//! let options = SamplerOptions::default();
//! let mut storage = vec![0.0f32; options.storage_len()];
//! let sampler = Sampler::build(&lambert, options, &mut storage).unwrap();
//! let s = sampler.sample(&lambert, [0.0, 0.6, 0.8], [0.3, 0.7]);
//! assert!(s.wi[2] > 0.0 && s.pdf > 0.0);
//! // f cos θi / pdf: the albedo, 0.5, for a cosine-proportional density.
//! assert!((s.weight[0] - 0.5).abs() < 0.05);
//! ```

use core::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::brdf::Brdf;
use crate::error::Error;
use crate::geometry::Vec3;

/// The size of a sampling table and the share of cosine samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SamplerOptions {
    /// θo slices (1 ..= 256).
    pub slices: u32,
    /// θh cells per slice (1 ..= 1024).
    pub theta_cells: u32,
    /// φh cells per θh row (1 ..= 1024).
    pub phi_cells: u32,
    /// Share of cosine-distributed samples, in (0, 1].
    pub cosine_fraction: f64,
}

impl Default for SamplerOptions {
    fn default() -> Self {
        SamplerOptions::DEFAULT
    }
}

impl SamplerOptions {
    /// The defaults: 32 slices × 64 × 32 cells (270 KB), at least 5 % cosine samples.
    pub const DEFAULT: SamplerOptions = SamplerOptions {
        slices: 32,
        theta_cells: 64,
        phi_cells: 32,
        cosine_fraction: 0.05,
    };

    /// The `f32` a table needs: `slices × (theta_cells × (phi_cells + 1) + 1) + theta_cells + 1`
    /// (0 when invalid).
    pub const fn storage_len(&self) -> usize {
        if !self.sizes_valid() {
            return 0;
        }
        self.edges_start() + self.theta_cells as usize + 1
    }

    /// Where the θh cells' edges lie in the storage: `1 − cos θh` at each of the
    /// `theta_cells + 1` edges, after the slices and their shares. Stored once, so that a
    /// sample and a pdf read them instead of computing six cosines, and as `1 − cos`, so that
    /// f32 keeps the solid angle of the smallest cells (7e-8 sr at the pole).
    const fn edges_start(&self) -> usize {
        self.slices as usize * (self.slice_len() + 1)
    }

    /// The `f32` of one slice's table: `theta_cells × (phi_cells + 1)` (each θh row's marginal
    /// CDF entry, then its conditional CDF). The slices come first, then one cosine share each.
    const fn slice_len(&self) -> usize {
        self.theta_cells as usize * (self.phi_cells as usize + 1)
    }

    /// Where slice s's table lies in the storage.
    const fn slice_range(&self, s: usize) -> core::ops::Range<usize> {
        s * self.slice_len()..(s + 1) * self.slice_len()
    }

    /// Where slice s's cosine share lies in the storage.
    const fn share_index(&self, s: usize) -> usize {
        self.slices as usize * self.slice_len() + s
    }

    /// Valid options and storage of `len` f32: the length the table uses.
    fn check_storage(&self, len: usize) -> Result<usize, Error> {
        self.validate()?;
        let needed = self.storage_len();
        if len < needed {
            return Err(Error::BufferTooSmall {
                needed,
                actual: len,
            });
        }
        Ok(needed)
    }

    const fn sizes_valid(&self) -> bool {
        self.slices >= 1
            && self.slices <= 256
            && self.theta_cells >= 1
            && self.theta_cells <= 1024
            && self.phi_cells >= 1
            && self.phi_cells <= 1024
    }

    fn validate(&self) -> Result<(), Error> {
        if !self.sizes_valid() {
            return Err(Error::InvalidOption {
                option: "sampler cells",
            });
        }
        if !(self.cosine_fraction > 0.0 && self.cosine_fraction <= 1.0) {
            return Err(Error::InvalidOption {
                option: "cosine_fraction",
            });
        }
        Ok(())
    }
}

/// One sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfSample {
    /// ωi, unit length, above the horizon (zero when there is no sample).
    pub wi: [f32; 3],
    /// Its density over solid angle (0 when there is no sample).
    pub pdf: f32,
    /// `f(ωi, ωo) cos θi / pdf` per channel, negative BRDF values read as 0 (0 when no sample).
    pub weight: [f32; 3],
}

impl BrdfSample {
    const NONE: BrdfSample = BrdfSample {
        wi: [0.0; 3],
        pdf: 0.0,
        weight: [0.0; 3],
    };
}

/// ωo rotated to φo = 0, the rotation (cos φo, sin φo), and the slices around θo with the
/// second's weight.
#[derive(Clone, Copy)]
struct Frame {
    wo_l: Vec3,
    c: f64,
    s: f64,
    slices: (usize, usize, f64),
}

/// A built sampling table over caller-provided storage.
#[derive(Clone, Copy, Debug)]
pub struct Sampler<'a> {
    options: SamplerOptions,
    /// Per slice, per θh row: the marginal CDF entry, then the row's conditional CDF.
    table: &'a [f32],
}

fn luminance(f: [f64; 3]) -> f64 {
    let f = f.map(|v| if v.is_finite() && v > 0.0 { v } else { 0.0 });
    0.2126 * f[0] + 0.7152 * f[1] + 0.0722 * f[2]
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `v / |v|`, or None for non-finite or (nearly) zero vectors.
fn unit(v: Vec3) -> Option<Vec3> {
    let l = libm::sqrt(dot(v, v));
    if !(l.is_finite() && l > 1e-12) {
        return None;
    }
    Some([v[0] / l, v[1] / l, v[2] / l])
}

/// ωi = reflect(ωo, h), folded into the upper hemisphere.
fn reflect_folded(wo: Vec3, h: Vec3) -> Vec3 {
    let d = 2.0 * dot(wo, h);
    let wi = [d * h[0] - wo[0], d * h[1] - wo[1], d * h[2] - wo[2]];
    [wi[0], wi[1], libm::fabs(wi[2])]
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
                        let y = luminance(brdf.eval_f64(wi, wo));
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

    fn normalize_marginal(slice: &mut [f32], t: usize, row: usize, total: f64) {
        for a in 0..t {
            slice[a * row] = (slice[a * row] as f64 / total) as f32;
        }
        slice[(t - 1) * row] = 1.0;
    }

    /// θh / 90° at cell edge `a`: (a / cells)².
    fn edge_fraction(options: SamplerOptions, a: usize) -> f64 {
        let t = a as f64 / options.theta_cells as f64;
        t * t
    }

    /// The solid angle of a cell of θh row `a`, from the stored edges (`1 − cos θh`), for
    /// `phi_cells` cells a row.
    fn cell_solid_angle(edges: &[f32], phi_cells: usize, a: usize) -> f64 {
        (edges[a + 1] as f64 - edges[a] as f64) * TAU / phi_cells as f64
    }

    /// The half vector at fractions (u, v) of cell (a, b): uniform in solid angle within it.
    fn cell_point(edges: &[f32], phi_cells: usize, a: usize, b: usize, u: f64, v: f64) -> Vec3 {
        let (o0, o1) = (edges[a] as f64, edges[a + 1] as f64);
        // o = 1 − cos θh, uniform between the edges; sin θh = √(o (2 − o)), exact near the pole.
        let o = o0 + u * (o1 - o0);
        let s = libm::sqrt(libm::fmax(o * (2.0 - o), 0.0));
        let phi = (b as f64 + v) / phi_cells as f64 * TAU;
        [s * libm::cos(phi), s * libm::sin(phi), 1.0 - o]
    }

    /// The stored cell edges.
    fn edges(&self) -> &[f32] {
        &self.table[self.options.edges_start()..]
    }

    /// The options the table was built with.
    pub fn options(&self) -> SamplerOptions {
        self.options
    }

    /// The slices around θo and the weight of the second: `(s0, s1, t)`.
    fn slices_at(&self, cos_theta_o: f64) -> (usize, usize, f64) {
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

    /// The CDF entry before index `i` of a CDF stored at `cdf[k·stride]` (0 before the first).
    fn before(cdf: &[f32], stride: usize, i: usize) -> f64 {
        if i == 0 {
            0.0
        } else {
            cdf[(i - 1) * stride] as f64
        }
    }

    /// The first index whose CDF entry exceeds u, and u's position within it.
    /// Branch-free (the comparisons are random, so a branch would mispredict half of them):
    /// the answer stays in `lo .. lo + size`, and is `len − 1` when no entry exceeds u.
    fn search(cdf: &[f32], stride: usize, len: usize, u: f64) -> (usize, f64) {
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
    fn half_cell(&self, wo: Vec3, h: Vec3) -> Option<(usize, usize, f64)> {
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
    fn cell_probability(&self, s: usize, a: usize, b: usize) -> f64 {
        let row = self.options.phi_cells as usize + 1;
        let slice = &self.table[self.options.slice_range(s)];
        let marginal = slice[a * row] as f64 - Self::before(slice, row, a);
        let cond = &slice[a * row + 1..a * row + row];
        marginal * (cond[b] as f64 - Self::before(cond, 1, b))
    }

    /// The cells of the table part for local ωo (φo = 0) and local ωi: ωi comes from h or, being
    /// folded into the upper hemisphere, from the h of its mirror image below it.
    fn table_cells(&self, wo: Vec3, wi: Vec3) -> [Option<(usize, usize, f64)>; 2] {
        [wi, [wi[0], wi[1], -wi[2]]].map(|v| {
            let mut h = unit([v[0] + wo[0], v[1] + wo[1], v[2] + wo[2]])?;
            if h[2] < 0.0 {
                h = [-h[0], -h[1], -h[2]];
            }
            self.half_cell(wo, h)
        })
    }

    /// ωo in its local frame (rotated to φo = 0) and the rotation (cos φo, sin φo).
    fn local(wo: Vec3) -> Option<(Vec3, f64, f64)> {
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
    fn frame(&self, wo: Vec3) -> Option<Frame> {
        let (wo_l, c, s) = Self::local(wo)?;
        Some(Frame {
            wo_l,
            c,
            s,
            slices: self.slices_at(wo_l[2]),
        })
    }

    fn pdf_f64(&self, wo: Vec3, wi: Vec3) -> f64 {
        match self.frame(wo) {
            Some(frame) => self.pdf_in(&frame, wi),
            None => 0.0,
        }
    }

    fn pdf_in(&self, frame: &Frame, wi: Vec3) -> f64 {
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
    fn cosine_share(&self, s: usize) -> f64 {
        let k = self.table[self.options.share_index(s)] as f64;
        k.clamp(self.options.cosine_fraction, 1.0)
    }

    /// The density over solid angle with which [`sample`](Self::sample) draws ωi for ωo (0 for
    /// directions on or below the horizon, zero-length or non-finite).
    pub fn pdf(&self, wo: [f32; 3], wi: [f32; 3]) -> f32 {
        self.pdf_f64(wo.map(f64::from), wi.map(f64::from)) as f32
    }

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
        // `pdf(wo, wi)` and `eval(wi, wo)` agree with them.
        let wi32 = wi.map(|v| v as f32);
        let wi = wi32.map(f64::from);
        if wi[2] <= 0.0 {
            return BrdfSample::NONE;
        }
        // The BRDF first: its table read (a likely cache miss) then overlaps the pdf's work.
        let f = brdf.eval(wi32, wo);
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

    fn direction_in(&self, frame: &Frame, u: [f32; 2]) -> Option<Vec3> {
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
