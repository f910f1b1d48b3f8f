//! [`Brdf`]: the one lookup interface of everything that has a BRDF, so that renderers, reports
//! and tests are written once for tables, materials, baked materials and analytic functions.
//!
//! [`Brdf`]'s documentation has the details and the examples.

use crate::geometry::Vec3;
use crate::table::{Interpolation, MerlTable, Sample};

/// Something with a BRDF: linear RGB in sr⁻¹ for ωo towards the viewer and ωi towards the
/// light, both in the local frame (z = normal), always in that order: `eval(wo, wi)`, as
/// [`Sampler::sample`](crate::Sampler::sample)`(wo, u)` and [`Sampler::pdf`](crate::Sampler::pdf)`(wo, wi)`
/// (pbrt-v4's convention). Below the horizon, and for zero-length or non-finite directions,
/// the value is 0.
///
/// When to use what:
/// - [`Brdf::eval`] (single precision, what renderers pass) for point queries and timing;
/// - [`Brdf::eval_f64`] where a reference needs double precision (an f64 table, an analytic
///   function); its default widens `eval`, so it is never *less* exact than `eval`.
/// - [`TableBrdf`] gives a [`MerlTable`] its lookup mode, [`FnBrdf`] makes a closure a BRDF.
///
/// Implemented by [`crate::Material`], [`crate::LazyBake`], [`TableBrdf`] (and so
/// [`crate::BakedMaterial`]) and [`FnBrdf`]. [`Sampler`](crate::Sampler) samples any of them.
///
/// ```
/// use gp_core::{Brdf, FnBrdf, Interpolation, MerlTable, TableBrdf, TableShape, MERL_SCALES};
///
/// fn albedo_at_normal(b: &impl Brdf) -> f64 {
///     b.eval_f64([0.0, 0.0, 1.0], [0.0, 0.0, 1.0])[0] * core::f64::consts::PI
/// }
/// let lambert = FnBrdf(|_wo, _wi| [0.5 / core::f64::consts::PI; 3]);
/// assert!((albedo_at_normal(&lambert) - 0.5).abs() < 1e-12);
/// let shape = TableShape::new(2, 2, 2, 3).unwrap();
/// let data = [750.0f64; 24];
/// let table = TableBrdf::new(MerlTable::new(shape, MERL_SCALES, &data).unwrap(), Interpolation::Nearest);
/// assert!((table.eval_f64([0.0, 0.0, 1.0], [0.0, 0.0, 1.0])[0] - 0.5).abs() < 1e-12);
/// assert_eq!(table.eval([0.0, 0.0, 1.0], [0.0, 0.0, 1.0])[0], 0.5);
/// ```
pub trait Brdf {
    /// The BRDF in single precision at ωo (towards the viewer) and ωi (towards the light).
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3];

    /// The BRDF in double precision (the default evaluates [`eval`](Self::eval) at the
    /// directions rounded to f32).
    fn eval_f64(&self, wo: Vec3, wi: Vec3) -> [f64; 3] {
        self.eval(wo.map(|v| v as f32), wi.map(|v| v as f32))
            .map(f64::from)
    }
}

/// A table with its lookup mode: a BRDF. [`crate::BakedMaterial`] is the f32 case.
#[derive(Clone, Copy, Debug)]
pub struct TableBrdf<'a, S: Sample = f64> {
    table: MerlTable<'a, S>,
    interpolation: Interpolation,
}

impl<'a, S: Sample> TableBrdf<'a, S> {
    /// `table` looked up with `interpolation`.
    pub fn new(table: MerlTable<'a, S>, interpolation: Interpolation) -> Self {
        TableBrdf {
            table,
            interpolation,
        }
    }

    /// The table.
    pub fn table(&self) -> &MerlTable<'a, S> {
        &self.table
    }

    /// The lookup mode.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }
}

impl<S: Sample> Brdf for TableBrdf<'_, S> {
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        if self.interpolation == Interpolation::Nearest {
            let shape = self.table.shape();
            // `nearest_offset` is a geometric conversion and takes (ωi, ωo).
            return match shape.nearest_offset(wi, wo) {
                Some(b) => self.table.offset_value(b).map(|v| v as f32),
                None => [0.0; 3],
            };
        }
        self.eval_f64(wo.map(f64::from), wi.map(f64::from))
            .map(|v| v as f32)
    }

    fn eval_f64(&self, wo: Vec3, wi: Vec3) -> [f64; 3] {
        self.table.eval(wo, wi, self.interpolation)
    }
}

/// A closure `(ωo, ωi) → RGB` (f64) as a BRDF: analytic materials, constants in tests. The
/// closure takes ωo (towards the viewer) first, as [`Brdf::eval`] does: `FnBrdf(|wo, wi| ...)`.
///
/// ```
/// use gp_core::{Brdf, FnBrdf};
/// // Not reciprocal: the value depends on ωo only, so the order matters.
/// let f = FnBrdf::new(|wo, _wi| [wo[2]; 3]);
/// let (wo, wi) = ([0.0, 0.6, 0.8], [0.0, 0.0, 1.0]);
/// assert_eq!(f.eval_f64(wo, wi), [0.8; 3]);
/// assert_eq!(f.eval_f64(wi, wo), [1.0; 3]);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct FnBrdf<F>(pub F);

impl<F: Fn(Vec3, Vec3) -> [f64; 3]> FnBrdf<F> {
    /// `f` as a BRDF (the bound lets a closure's argument types be inferred).
    pub fn new(f: F) -> Self {
        FnBrdf(f)
    }
}

impl<F: Fn(Vec3, Vec3) -> [f64; 3]> Brdf for FnBrdf<F> {
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        (self.0)(wo.map(f64::from), wi.map(f64::from)).map(|v| v as f32)
    }

    fn eval_f64(&self, wo: Vec3, wi: Vec3) -> [f64; 3] {
        (self.0)(wo, wi)
    }
}
