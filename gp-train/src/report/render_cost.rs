//! What a renderer pays beyond lookups, for `gp-train bench`: importance sampling and its pdf,
//! a full bake against a lazy one (to the first sphere image), and the memory bandwidth that
//! bounds a bake, all measured in the same run as a plain MERL lookup.
//!
//! Every time is a median over rounds. The bandwidth is that of summing the model file's bytes
//! once (its rows, `N × D × 4` bytes for f32, are nearly all of it), the least a bake must
//! read; `bake_over_bandwidth` is the full bake's time over that bound.

use std::hint::black_box;
use std::sync::atomic::{AtomicU32, AtomicU8};
use std::time::Instant;

use gp_core::{lazy_blocks_len, lazy_values_len, LazyBake};
// Every row of any model a material on the stack can hold.
use gp_core::STACK_SCRATCH as ALL_ROWS;
use gp_core::{Brdf, Material, MaterialOptions, Model, Sampler, SamplerOptions, TableBrdf};
use serde::Serialize;

use crate::picture::render::{render, View};
use crate::report::probes::DirectionPair;
use crate::report::statistics::median;

/// The costs, in the units their names give.
#[derive(Clone, Debug, Default, Serialize)]
pub struct RendererCosts {
    /// Building the sampling table from the unbaked material (every row).
    pub sampler_build_ms: f64,
    /// The same from the baked table.
    pub sampler_build_baked_ms: f64,
    /// One `sample` (direction, pdf and weight) of the unbaked material.
    pub sample_ns: f64,
    /// `sample_ns` over that material's own eval, timed in the same rounds.
    pub sample_over_eval: f64,
    /// One `sample` of the baked material.
    pub sample_baked_ns: f64,
    /// `sample_baked_ns` over the baked material's eval.
    pub sample_baked_over_eval: f64,
    /// One `pdf`.
    pub pdf_ns: f64,
    /// The baked (f32) table's nearest eval over a nearest eval of the same values as an f64
    /// MERL table, one material each, timed in the same rounds: what `GPB_BAKE_FULL` costs
    /// against a renderer's own MERL lookup.
    pub baked_over_merl: f64,
    /// A full bake, then a 256² sphere image of the baked table.
    pub full_bake_and_image_ms: f64,
    /// A 256² sphere image of a lazily baked material, from empty.
    pub lazy_image_ms: f64,
    /// Blocks the lazy image filled, of all.
    pub lazy_blocks_filled: [usize; 2],
    /// Reading the model file's bytes once: GB/s.
    pub bandwidth_gb_s: f64,
    /// The full bake's time over `N × D × bytes per value / bandwidth`.
    pub bake_over_bandwidth: f64,
}

fn time<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let start = Instant::now();
    let v = f();
    (start.elapsed().as_secs_f64(), v)
}

/// Measures the costs of the material at `latent` with every row, over `pairs`. `baked` is that
/// material's bake (nearest lookups) and `merl` the same values as an f64 MERL table, both made
/// by the bench that calls this.
pub fn measure(
    model: &Model<'_>,
    latent: &[f64],
    baked: &TableBrdf<'_, f32>,
    merl: &TableBrdf<'_, f64>,
    pairs: &[DirectionPair],
    rounds: usize,
) -> Result<RendererCosts, gp_core::Error> {
    let options = MaterialOptions {
        capacity: ALL_ROWS,
        threshold: 0.0,
        ..Default::default()
    };
    let mut scratch = vec![0.0; model.material_count()];
    let material: Material<'_, ALL_ROWS> =
        Material::new_with_scratch(model, latent, options, &mut scratch)?;
    let rounds = rounds.max(1);
    let mut c = RendererCosts::default();
    sampling_costs(&material, baked, merl, pairs, rounds, &mut c)?;
    let bake = bake_costs(model, &material, &mut c)?;
    // Bandwidth: summing the row bytes, the least a bake reads.
    // The rows are nearly all of the file.
    c.bandwidth_gb_s = bandwidth_gb_s(model.bytes(), rounds);
    c.bake_over_bandwidth = bake / (model.bytes().len() as f64 / (c.bandwidth_gb_s * 1e9));
    Ok(c)
}

/// Sampling: building the table (unbaked and baked), `sample` and `pdf` against `eval`, and
/// the baked material's lookups against `merl`'s, over `rounds` rounds, into `c`.
fn sampling_costs(
    material: &Material<'_, ALL_ROWS>,
    baked: &TableBrdf<'_, f32>,
    merl: &TableBrdf<'_, f64>,
    pairs: &[DirectionPair],
    rounds: usize,
    c: &mut RendererCosts,
) -> Result<(), gp_core::Error> {
    let so = SamplerOptions::default();
    let mut storage = vec![0.0f32; so.storage_len()];
    let mut storage_baked = vec![0.0f32; so.storage_len()];
    let us: Vec<[f32; 2]> = pairs.iter().map(|p| [p.0[0].abs(), p.1[1].abs()]).collect();
    let (mut build, mut build_baked) = (Vec::new(), Vec::new());
    let (mut sample, mut sample_baked, mut pdf) = (Vec::new(), Vec::new(), Vec::new());
    let (mut over, mut over_baked) = (Vec::new(), Vec::new());
    let mut baked_ratio = Vec::new();
    let n = pairs.len().max(1) as f64;
    let eval_all = |b: &dyn Brdf| {
        time(|| {
            for p in pairs {
                // A pair is (ωi, ωo); eval takes ωo first.
                black_box(b.eval(black_box(p.1), black_box(p.0)));
            }
        })
        .0
    };
    for _ in 0..rounds {
        let (t, s) = time(|| Sampler::build(material, so, &mut storage));
        s?;
        build.push(t * 1e3);
        let (t, s) = time(|| Sampler::build(baked, so, &mut storage_baked));
        s?;
        build_baked.push(t * 1e3);
        let sampler = Sampler::from_table(so, &storage)?;
        let sampler_baked = Sampler::from_table(so, &storage_baked)?;
        let mut evals = [0.0; 2];
        for ((brdf, sampler, times, ratios), te) in [
            (material as &dyn Brdf, &sampler, &mut sample, &mut over),
            (
                baked as &dyn Brdf,
                &sampler_baked,
                &mut sample_baked,
                &mut over_baked,
            ),
        ]
        .into_iter()
        .zip(&mut evals)
        {
            *te = eval_all(brdf);
            let (ts, _) = time(|| {
                for (p, u) in pairs.iter().zip(&us) {
                    black_box(sampler.sample(brdf, black_box(p.1), black_box(*u)));
                }
            });
            times.push(ts / n * 1e9);
            ratios.push(ts / *te);
        }
        let (t, _) = time(|| {
            for p in pairs {
                black_box(sampler.pdf(black_box(p.1), black_box(p.0)));
            }
        });
        pdf.push(t / n * 1e9);
        baked_ratio.push(evals[1] / eval_all(merl));
    }
    c.sampler_build_ms = median(build);
    c.sampler_build_baked_ms = median(build_baked);
    c.sample_ns = median(sample);
    c.sample_over_eval = median(over);
    c.sample_baked_ns = median(sample_baked);
    c.sample_baked_over_eval = median(over_baked);
    c.pdf_ns = median(pdf);
    c.baked_over_merl = median(baked_ratio);
    Ok(())
}

/// A full bake and a sphere image of it against a lazy image from empty (one round each: they
/// are long), into `c`; returns the full bake's seconds.
fn bake_costs(
    model: &Model<'_>,
    material: &Material<'_, ALL_ROWS>,
    c: &mut RendererCosts,
) -> Result<f64, gp_core::Error> {
    let view = View {
        size: 256,
        samples: 1,
        ..View::default()
    };
    let mut values = vec![0.0f32; material.baked_len()];
    let (bake, table) = time(|| material.bake(&mut values));
    let table = table?;
    let (image, _) = time(|| black_box(render(&view, &table)));
    c.full_bake_and_image_ms = (bake + image) * 1e3;
    let bins = model.table_shape().bins();
    let (lazy, filled) = time(|| -> Result<usize, gp_core::Error> {
        let v: Vec<AtomicU32> = (0..lazy_values_len(bins))
            .map(|_| AtomicU32::new(0))
            .collect();
        let b: Vec<AtomicU8> = (0..lazy_blocks_len(bins))
            .map(|_| AtomicU8::new(0))
            .collect();
        let lazy = LazyBake::new(material, &v, &b)?;
        black_box(render(&view, &lazy));
        Ok(lazy.ready_blocks())
    });
    c.lazy_image_ms = lazy * 1e3;
    c.lazy_blocks_filled = [filled?, lazy_blocks_len(bins)];
    Ok(bake)
}

/// GB/s of summing `bytes` as u64 words, the median of up to 3 of `rounds`.
fn bandwidth_gb_s(bytes: &[u8], rounds: usize) -> f64 {
    let mut rates = Vec::new();
    for _ in 0..rounds.min(3) {
        let (t, s) = time(|| {
            let mut acc = 0u64;
            for chunk in bytes.chunks_exact(8) {
                acc = acc.wrapping_add(u64::from_le_bytes([
                    chunk[0], chunk[1], chunk[2], chunk[3], chunk[4], chunk[5], chunk[6], chunk[7],
                ]));
            }
            acc
        });
        black_box(s);
        rates.push(bytes.len() as f64 / t / 1e9);
    }
    median(rates)
}
