//! The basis twins `bench` measures: the model's rows factored once at the largest K, then for
//! each K an f32 and an f16 model holding K basis vectors and no rows, made in memory, measured
//! and dropped one at a time.

use std::time::Instant;

use gp_core::host::format::Precision;
use gp_core::host::ModelExt;
use gp_core::Model;

use super::settings::{bake_all, basis_settings};
use super::{measure_group, Probes, SettingResult};
use crate::error::{Error, Result};
use crate::fit::basis::factor_basis;
use crate::model_file::contents::{Basis, RowSource};
use crate::model_file::convert::{bytes_with_basis, with_contents};

/// The basis sizes to measure for a model of `n` materials, ascending and without repeats:
/// `listed`, or by default 8, 16, 32, 64 and N − 1, each clipped to N − 1. Every listed K
/// must be in 1..=N.
pub(super) fn sizes(listed: Option<&[usize]>, n: usize) -> Result<Vec<usize>> {
    let mut ks = match listed {
        Some(ks) => {
            if let Some(k) = ks.iter().find(|&&k| k == 0 || k > n) {
                return Err(Error::InvalidArgument(format!(
                    "--basis {k}: a basis keeps 1 to N = {n} vectors (N − 1 = {} is exact)",
                    n.saturating_sub(1)
                )));
            }
            ks.to_vec()
        }
        None => [8, 16, 32, 64, n.saturating_sub(1)]
            .iter()
            .map(|&k| k.min(n.saturating_sub(1)))
            .filter(|&k| k > 0)
            .collect(),
    };
    ks.sort_unstable();
    ks.dedup();
    Ok(ks)
}

/// The first `k` vectors of `basis` (and all of what bounds the rest).
fn truncated(basis: &Basis, k: usize) -> Basis {
    Basis {
        projection: basis.projection.clone(),
        singular_values: basis.singular_values.clone(),
        component_max: basis.component_max.clone(),
        vectors: basis.vectors[..k].to_vec(),
    }
}

/// Factors `model`'s rows once at the largest of `ks` (ascending) and measures the f32 and f16
/// basis twins of every K on `probes`; returns the seconds the factoring took and the results,
/// by K, f32 before f16. The twins are made one at a time (f16 first, so that the largest
/// f32 twin can take the factored basis itself rather than a copy): at most the basis, one
/// copy of its vectors and one twin are held at once.
pub(super) fn measure_twins(
    model: &Model<'_>,
    ks: &[usize],
    probes: &Probes<'_>,
    source: &str,
    scratch: &mut [f64],
    progress: &mut dyn FnMut(&str),
) -> Result<(f64, Vec<SettingResult>)> {
    let Some(&largest) = ks.last() else {
        return Ok((0.0, Vec::new()));
    };
    progress(&format!("factoring the basis (K = {largest})"));
    let start = Instant::now();
    let factored = with_contents(model, |contents| {
        factor_basis(contents, &RowSource::Model(model), largest, Precision::F32)
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let mut factored = Some(factored);
    let mut results = Vec::new();
    for &k in ks {
        let mut by_precision = Vec::new();
        for precision in [Precision::F16, Precision::F32] {
            let basis = match factored.take() {
                Some(b) if k == largest && precision == Precision::F32 => b,
                Some(b) => {
                    let t = truncated(&b, k);
                    factored = Some(b);
                    t
                }
                None => {
                    return Err(Error::Internal(
                        "bench: the factored basis was moved before its last twin".into(),
                    ))
                }
            };
            let name = format!("basis K={k} {precision:?} twin");
            progress(&name);
            let bytes = bytes_with_basis(model, precision, model.layout(), basis, false)?;
            let twin = Model::from_bytes(&bytes)
                .map_err(|e| Error::core(format!("{source} ({name})"), e))?;
            let core = |e| Error::core(format!("{source} ({name})"), e);
            progress("baking");
            let baked = bake_all(&twin, probes.points, false, scratch).map_err(core)?;
            let candidates = basis_settings(&twin, &baked, probes.points, scratch).map_err(core)?;
            by_precision.push(measure_group(probes, &candidates, progress).0);
        }
        // Measured f16 first; reported f32 first.
        results.extend(by_precision.into_iter().rev().flatten());
    }
    Ok((seconds, results))
}
