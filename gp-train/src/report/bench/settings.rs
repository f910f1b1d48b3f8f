//! The lookup settings `bench` measures (payload precision, capacity M, nearest/trilinear,
//! baked), and each setting's BRDFs at every latent point behind one timing interface.

use gp_core::host::ModelExt;
use std::hint::black_box;
use std::time::Instant;

use gp_core::host::format::Precision;
use gp_core::{Brdf, Interpolation, Material, MaterialOptions, Model, TableBrdf};
use serde::Serialize;

use crate::report::probes::DirectionPair;

/// The lookup modes measured, in measurement order.
pub(super) const INTERPOLATIONS: [Interpolation; 2] =
    [Interpolation::Nearest, Interpolation::Trilinear];

/// The capacities measured; 0 stands for "all N rows".
pub const CAPACITIES: [usize; 6] = [4, 8, 16, 32, 64, 0];

/// Largest N measured as "all rows" (the stack scratch of [`gp_core::Material::new`]).
pub(super) const ALL_ROWS: usize = gp_core::STACK_SCRATCH;

/// One lookup setting.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Setting {
    /// Payload precision of the model used.
    pub precision: Precision,
    /// Rows kept (None: a baked table).
    pub capacity: Option<usize>,
    /// Lookup mode.
    pub interpolation: Interpolation,
}

impl Setting {
    /// A short label: "f32 M=8 nearest", "f16 baked trilinear".
    pub fn label(&self, n: usize) -> String {
        let p = match self.precision {
            Precision::F32 => "f32",
            Precision::F16 => "f16",
        };
        let i = match self.interpolation {
            Interpolation::Nearest => "nearest",
            Interpolation::Trilinear => "trilinear",
        };
        match self.capacity {
            None => format!("{p} baked {i}"),
            Some(m) if m >= n => format!("{p} M=N({n}) {i}"),
            Some(m) => format!("{p} M={m} {i}"),
        }
    }
}

/// Runs every pair through the BRDF at latent point `l` into `out`; returns the seconds.
type EvalAll<'a> = Box<dyn Fn(usize, &[DirectionPair], &mut [[f32; 3]]) -> f64 + 'a>;

/// The lookups of one setting at every latent point, behind one interface: `eval_all(l, …)`
/// runs every pair through the BRDF at latent point `l` and returns the seconds it took. The
/// loop inside is monomorphised for each BRDF type, so the indirection costs one call per
/// 4,096 lookups, not one per lookup.
pub(super) struct Lookups<'a> {
    eval_all: EvalAll<'a>,
    /// Rows each latent point's BRDF keeps.
    pub(super) rows: Vec<usize>,
}

impl<'a> Lookups<'a> {
    fn new<B: Brdf + 'a>(brdfs: Vec<B>, rows: Vec<usize>) -> Self {
        Lookups {
            eval_all: Box::new(move |l, pairs, out| run(&brdfs[l], pairs, out)),
            rows,
        }
    }

    pub(super) fn eval_all(
        &self,
        l: usize,
        pairs: &[([f32; 3], [f32; 3])],
        out: &mut [[f32; 3]],
    ) -> f64 {
        (self.eval_all)(l, pairs, out)
    }
}

/// Materials with capacity M (and `options`) at every latent point.
fn materials<'a, const M: usize>(
    model: &Model<'a>,
    latents: &[Vec<f64>],
    options: MaterialOptions,
    scratch: &mut [f64],
) -> Result<Lookups<'a>, gp_core::Error> {
    let m: Vec<Material<'a, M>> = latents
        .iter()
        .map(|x| Material::new_with_scratch(model, x, options, scratch))
        .collect::<Result<_, _>>()?;
    let rows = m.iter().map(|m| m.rows().len()).collect();
    Ok(Lookups::new(m, rows))
}

/// Runs every lookup of one BRDF over the pairs into `out`; returns the elapsed seconds.
pub(super) fn run(brdf: &impl Brdf, pairs: &[([f32; 3], [f32; 3])], out: &mut [[f32; 3]]) -> f64 {
    let start = Instant::now();
    for (o, &(wi, wo)) in out.iter_mut().zip(pairs) {
        *o = brdf.eval(black_box(wo), black_box(wi));
    }
    black_box(&out);
    start.elapsed().as_secs_f64()
}

/// Baked tables of one model at every latent point (f32 values, one Vec per point).
pub(super) fn bake_all(
    model: &Model<'_>,
    latents: &[Vec<f64>],
    scratch: &mut [f64],
) -> Result<Vec<Vec<f32>>, gp_core::Error> {
    let options = MaterialOptions {
        capacity: ALL_ROWS,
        threshold: 0.0,
        ..Default::default()
    };
    latents
        .iter()
        .map(|x| {
            let m: Material<'_, ALL_ROWS> = Material::new_with_scratch(model, x, options, scratch)?;
            let mut values = vec![0.0f32; m.baked_len()];
            m.bake(&mut values)?;
            Ok(values)
        })
        .collect()
}

/// Every setting of every model, with its lookups at every latent point: for each model (with
/// its baked tables `baked`, one per latent point) and interpolation, each capacity below N and
/// "all rows", then the baked tables.
pub(super) fn lookup_settings<'a>(
    models: &[&Model<'a>],
    baked: &'a [Vec<Vec<f32>>],
    latents: &[Vec<f64>],
    scratch: &mut [f64],
) -> Result<Vec<(Setting, Lookups<'a>)>, gp_core::Error> {
    let n = models[0].material_count();
    let shape = models[0].table_shape();
    let mut settings: Vec<(Setting, Lookups<'_>)> = Vec::new();
    for (model, tables) in models.iter().zip(baked) {
        let precision = model.precision();
        for &interpolation in &INTERPOLATIONS {
            // Capacities at or above N all keep every row: measure them once, as "N".
            let capacities = CAPACITIES.iter().filter(|&&m| m == 0 || m < n);
            for &capacity in capacities {
                // Threshold 0: the capacity alone decides which rows are kept.
                let options = MaterialOptions {
                    capacity: if capacity == 0 { ALL_ROWS } else { capacity },
                    interpolation,
                    threshold: 0.0,
                    ..Default::default()
                };
                let s = &mut *scratch;
                let lookups = match capacity {
                    4 => materials::<4>(model, latents, options, s)?,
                    8 => materials::<8>(model, latents, options, s)?,
                    16 => materials::<16>(model, latents, options, s)?,
                    32 => materials::<32>(model, latents, options, s)?,
                    64 => materials::<64>(model, latents, options, s)?,
                    _ => materials::<ALL_ROWS>(model, latents, options, s)?,
                };
                let capacity = if capacity == 0 {
                    n.min(ALL_ROWS)
                } else {
                    capacity
                };
                settings.push((
                    Setting {
                        precision,
                        capacity: Some(capacity),
                        interpolation,
                    },
                    lookups,
                ));
            }
            let tables = tables
                .iter()
                .map(|t| {
                    Ok(TableBrdf::new(
                        gp_core::MerlTable::new(shape, [1.0; 3], t)?,
                        interpolation,
                    ))
                })
                .collect::<Result<Vec<_>, gp_core::Error>>()?;
            let rows = vec![n; tables.len()];
            settings.push((
                Setting {
                    precision,
                    capacity: None,
                    interpolation,
                },
                Lookups::new(tables, rows),
            ));
        }
    }
    Ok(settings)
}
