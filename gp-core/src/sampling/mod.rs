//! Importance sampling of any [`Brdf`]: directions ωi drawn in proportion to the luminance of
//! `f(ωo, ωi) cos θi`, from a table built from the BRDF's own values, with no allocation.
//!
//! [`Sampler`]'s documentation has the details and the examples.

use crate::geometry::Vec3;

mod build;
mod cells;
mod density;
mod draw;
mod options;

pub use options::SamplerOptions;

/// One sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrdfSample {
    /// ωi, unit length, above the horizon (zero when there is no sample).
    pub wi: [f32; 3],
    /// Its density over solid angle (0 when there is no sample).
    pub pdf: f32,
    /// `f(ωo, ωi) cos θi / pdf` per channel, negative BRDF values read as 0 (0 when no sample).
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
///
/// Importance sampling of any [`Brdf`](crate::Brdf): directions ωi drawn in proportion to the
/// luminance of `f(ωo, ωi) cos θi`, from a table built from the BRDF's own values, with no allocation.
///
/// When to use what:
/// - [`SamplerOptions::storage_len`] says how many `f32` the table needs (the caller owns them);
/// - [`Sampler::build`] fills the table from a material, baked or not, once;
/// - [`Sampler::sample`] draws ωi for ωo from two uniform numbers and returns the BRDF weight
///   `f cos θi / pdf` a path tracer multiplies by; [`Sampler::pdf`] is the density of the same
///   scheme (for multiple importance sampling).
///
/// # The scheme
/// Isotropic BRDFs depend on ωo only through θo, so the table holds `slices` distributions, one
/// per θo at the slice centres `(s + ½)/slices · 90°`. Each is a piecewise-constant density of the
/// half vector h over `theta_cells × phi_cells` cells: θh = 90° · t², t uniform per cell (fine
/// near the specular peak, where MERL's θh bins are too), φh uniform over 360°. A cell's
/// probability is the luminance of `f(ωo, ωi) cos θi · 4 |ωo·h|` (the Jacobian of ωi = reflect(ωo,
/// h)) times its solid angle, summed over 2 × 2 sub-cells; within a cell, h is uniform in solid
/// angle. A sample reflects ωo about h and folds ωi into the upper hemisphere when it falls
/// below (mirroring z), so no sample is lost and the density integrates to exactly 1: the pdf of
/// ωi sums both preimages, `p(h⁺(ωi + ωo)) / 4|ωo·h|` and the same for ωi mirrored. Between slice
/// centres the two neighbours are mixed linearly (stochastically when sampling). A fraction
/// `cosine_fraction` of the samples is cosine-distributed, which keeps the pdf positive wherever
/// `cos θi > 0` and bounds the weight by `π f / cosine_fraction`.
///
/// Memory: `slices × (theta_cells × (phi_cells + 1) + 1) + theta_cells + 1` f32 (the defaults,
/// 32 × (64 × 33 + 1) + 65: 270 KB); building evaluates the BRDF `4 × slices × theta_cells ×
/// phi_cells` times.
///
/// ```
/// use gp_core::{FnBrdf, Sampler, SamplerOptions};
/// let lambert = FnBrdf::new(|_wo, _wi| [0.5 / core::f64::consts::PI; 3]);
/// let options = SamplerOptions::default();
/// let mut storage = vec![0.0f32; options.storage_len()];
/// let sampler = Sampler::build(&lambert, options, &mut storage).unwrap();
/// let s = sampler.sample(&lambert, [0.0, 0.6, 0.8], [0.3, 0.7]);
/// assert!(s.wi[2] > 0.0 && s.pdf > 0.0);
/// // f cos θi / pdf: the albedo, 0.5, for a cosine-proportional density.
/// assert!((s.weight[0] - 0.5).abs() < 0.05);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Sampler<'a> {
    options: SamplerOptions,
    /// Per slice, per θh row: the marginal CDF entry, then the row's conditional CDF.
    table: &'a [f32],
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

impl Sampler<'_> {
    /// The stored cell edges.
    fn edges(&self) -> &[f32] {
        &self.table[self.options.edges_start()..]
    }

    /// The options the table was built with.
    pub fn options(&self) -> SamplerOptions {
        self.options
    }
}
