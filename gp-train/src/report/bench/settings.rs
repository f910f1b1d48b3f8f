//! The lookup settings `bench` measures (payload precision, capacity M, nearest/trilinear,
//! baked, basis twins), and each setting's BRDFs at every latent point behind one timing
//! interface.

use gp_core::host::ModelExt;
use std::hint::black_box;
use std::time::Instant;

use gp_core::host::format::Precision;
use gp_core::{Brdf, Interpolation, Material, MaterialOptions, Model, TableBrdf};
use serde::Serialize;

use super::Probes;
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
    /// Rows (basis components, for a basis twin) kept; None: a baked table.
    pub capacity: Option<usize>,
    /// Lookup mode.
    pub interpolation: Interpolation,
    /// Basis vectors K of the model read (a basis twin, stored without rows); None: the rows of
    /// the model given or of its f16 twin.
    pub basis: Option<usize>,
}

impl Setting {
    /// A short label: "f32 M=8 nearest", "f16 baked trilinear", "f32 basis K=16 nearest",
    /// "f16 basis K=16 baked nearest".
    pub fn label(&self, n: usize) -> String {
        let p = match self.precision {
            Precision::F32 => "f32",
            Precision::F16 => "f16",
        };
        let i = match self.interpolation {
            Interpolation::Nearest => "nearest",
            Interpolation::Trilinear => "trilinear",
        };
        match (self.basis, self.capacity) {
            (Some(k), None) => format!("{p} basis K={k} baked {i}"),
            (Some(k), Some(_)) => format!("{p} basis K={k} {i}"),
            (None, None) => format!("{p} baked {i}"),
            (None, Some(m)) if m >= n => format!("{p} M=N({n}) {i}"),
            (None, Some(m)) => format!("{p} M={m} {i}"),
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
    /// Rows (basis components) each latent point's BRDF reads.
    pub(super) rows: Vec<usize>,
    /// Each latent point's material's [`Material::error_bound_rms`] (of the material baked,
    /// for a baked table).
    pub(super) bounds: Vec<f64>,
}

impl<'a> Lookups<'a> {
    fn new<B: Brdf + 'a>(brdfs: Vec<B>, rows: Vec<usize>, bounds: Vec<f64>) -> Self {
        Lookups {
            eval_all: Box::new(move |l, pairs, out| run(&brdfs[l], pairs, out)),
            rows,
            bounds,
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

/// A setting to measure: its lookups and what the report says of the model behind it.
pub(super) struct Candidate<'a> {
    /// The setting.
    pub(super) setting: Setting,
    /// Its lookups at every latent point.
    pub(super) lookups: Lookups<'a>,
    /// Size of the model it reads (or was baked from), bytes.
    pub(super) model_bytes: u64,
    /// For a baked table: ms per material to bake it.
    pub(super) bake_ms: Option<f64>,
}

/// Rows a material's lookups read: its basis components, or its rows.
fn terms_read<const M: usize>(m: &Material<'_, M>) -> usize {
    if m.uses_basis() {
        m.components().len()
    } else {
        m.rows().len()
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
    let rows = m.iter().map(terms_read).collect();
    let bounds = m.iter().map(|m| m.error_bound_rms()).collect();
    Ok(Lookups::new(m, rows, bounds))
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

/// The baked tables of one model at every latent point.
pub(super) struct Baked {
    /// f32 values, one table per point.
    pub(super) tables: Vec<Vec<f32>>,
    /// Rows (basis components) each baked material read.
    pub(super) rows: Vec<usize>,
    /// Each baked material's [`Material::error_bound_rms`].
    pub(super) bounds: Vec<f64>,
    /// ms per material: making it and baking it.
    pub(super) ms: f64,
}

/// Bakes the material at every latent point of `model`, every row (`use_rows`: its rows even if
/// it has a basis) or every basis component.
pub(super) fn bake_all(
    model: &Model<'_>,
    latents: &[Vec<f64>],
    use_rows: bool,
    scratch: &mut [f64],
) -> Result<Baked, gp_core::Error> {
    let options = MaterialOptions {
        capacity: ALL_ROWS,
        threshold: 0.0,
        use_rows,
        ..Default::default()
    };
    let start = Instant::now();
    let mut baked = Baked {
        tables: Vec::new(),
        rows: Vec::new(),
        bounds: Vec::new(),
        ms: 0.0,
    };
    for x in latents {
        let m: Material<'_, ALL_ROWS> = Material::new_with_scratch(model, x, options, scratch)?;
        let mut values = vec![0.0f32; m.baked_len()];
        m.bake(&mut values)?;
        baked.tables.push(values);
        baked.rows.push(terms_read(&m));
        baked.bounds.push(m.error_bound_rms());
    }
    baked.ms = start.elapsed().as_secs_f64() * 1e3 / latents.len().max(1) as f64;
    Ok(baked)
}

/// The baked tables of `model` as one setting in `interpolation` (`basis`: the model's K).
fn baked_setting<'a>(
    model: &Model<'_>,
    baked: &'a Baked,
    interpolation: Interpolation,
    basis: Option<usize>,
) -> Result<Candidate<'a>, gp_core::Error> {
    let tables = baked
        .tables
        .iter()
        .map(|t| {
            Ok(TableBrdf::new(
                gp_core::MerlTable::new(model.table_shape(), [1.0; 3], t)?,
                interpolation,
            ))
        })
        .collect::<Result<Vec<_>, gp_core::Error>>()?;
    Ok(Candidate {
        setting: Setting {
            precision: model.precision(),
            capacity: None,
            interpolation,
            basis,
        },
        lookups: Lookups::new(tables, baked.rows.clone(), baked.bounds.clone()),
        model_bytes: model.bytes().len() as u64,
        bake_ms: Some(baked.ms),
    })
}

/// Every setting of one model read through its rows (`use_rows`: even if it has a basis), with
/// its lookups at every latent point: for each interpolation, each capacity below N and "all
/// rows", then the baked tables `baked`.
pub(super) fn row_settings<'a>(
    model: &Model<'a>,
    baked: &'a Baked,
    latents: &[Vec<f64>],
    use_rows: bool,
    scratch: &mut [f64],
) -> Result<Vec<Candidate<'a>>, gp_core::Error> {
    let n = model.material_count();
    let mut settings = Vec::new();
    for &interpolation in &INTERPOLATIONS {
        // Capacities at or above N all keep every row: measure them once, as "N".
        let capacities = CAPACITIES.iter().filter(|&&m| m == 0 || m < n);
        for &capacity in capacities {
            // Threshold 0: the capacity alone decides which rows are kept.
            let options = MaterialOptions {
                capacity: if capacity == 0 { ALL_ROWS } else { capacity },
                interpolation,
                threshold: 0.0,
                use_rows,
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
            settings.push(Candidate {
                setting: Setting {
                    precision: model.precision(),
                    capacity: Some(capacity),
                    interpolation,
                    basis: None,
                },
                lookups,
                model_bytes: model.bytes().len() as u64,
                bake_ms: None,
            });
        }
        settings.push(baked_setting(model, baked, interpolation, None)?);
    }
    Ok(settings)
}

/// The settings of a basis twin (K vectors, no rows): every component in nearest and trilinear
/// mode, then its baked tables `baked` in nearest mode.
pub(super) fn basis_settings<'a>(
    model: &Model<'a>,
    baked: &'a Baked,
    latents: &[Vec<f64>],
    scratch: &mut [f64],
) -> Result<Vec<Candidate<'a>>, gp_core::Error> {
    let k = model.basis_len();
    let mut settings = Vec::new();
    for &interpolation in &INTERPOLATIONS {
        let options = MaterialOptions {
            capacity: ALL_ROWS,
            interpolation,
            threshold: 0.0,
            ..Default::default()
        };
        settings.push(Candidate {
            setting: Setting {
                precision: model.precision(),
                capacity: Some(k),
                interpolation,
                basis: Some(k),
            },
            lookups: materials::<ALL_ROWS>(model, latents, options, scratch)?,
            model_bytes: model.bytes().len() as u64,
            bake_ms: None,
        });
    }
    settings.push(baked_setting(
        model,
        baked,
        Interpolation::Nearest,
        Some(k),
    )?);
    Ok(settings)
}

/// What the timing rounds measured: ns per lookup, per round.
pub(super) struct Rounds {
    /// The baseline's.
    pub(super) baseline: Vec<f64>,
    /// Each setting's.
    pub(super) times: Vec<Vec<f64>>,
    /// Each setting's over the baseline's of the same round.
    pub(super) ratios: Vec<Vec<f64>>,
}

/// The timing rounds: the baseline, then every setting, each over all pairs and the latent
/// points (not the training points).
pub(super) fn time_rounds(probes: &Probes<'_>, candidates: &[Candidate<'_>]) -> Rounds {
    let (pairs, latents) = (probes.pairs, probes.interior);
    let mut out = vec![[0.0f32; 3]; pairs.len()];
    let lookups = (pairs.len() * latents) as f64;
    let mut baseline = Vec::new();
    let mut times = vec![Vec::new(); candidates.len()];
    let mut ratios = vec![Vec::new(); candidates.len()];
    for _ in 0..probes.rounds {
        let mut t0 = 0.0;
        for _ in 0..latents {
            t0 += run(probes.merl, pairs, &mut out);
        }
        baseline.push(t0 / lookups * 1e9);
        for (k, c) in candidates.iter().enumerate() {
            let t: f64 = (0..latents)
                .map(|l| c.lookups.eval_all(l, pairs, &mut out))
                .sum();
            times[k].push(t / lookups * 1e9);
            ratios[k].push(t / t0);
        }
    }
    Rounds {
        baseline,
        times,
        ratios,
    }
}
