//! Basis models against independent truth: every lookup of a material reading K basis vectors
//! against the GP's mean recomputed in f64 from the exact model's stored rows with a dense
//! kriging solve, in the linear and the default space, for every K from 1 to N − 1 at 10,000
//! direction pairs × 16 latent points: within the bound the material reports (plus the f32
//! rounding of the sums), and exact to f32 rounding at K = N − 1. Also: the RMS bound is the
//! RMS itself, attachments are the exact model's, `use_rows`, `fit --basis` against
//! `convert --basis`, thread-count independence and bad requests.

use std::path::{Path, PathBuf};

use gp_core::host::format::{Layout, Precision};
use gp_core::host::ModelExt;
use gp_core::{DataSpace, Error, ExactMaterial, MaterialOptions, Model};
use gp_train::cli::convert::convert;
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::progress::Progress;
use gp_train::random::SplitMix64;
use gpbrdf_tests::dense::{kernel_matrix, kernel_vector, lu_logdet_solve};
use gpbrdf_tests::{fitted, latent_of};

const MATERIALS: usize = 12;
const PAIRS: usize = 10_000;
const LATENTS: usize = 16;

/// The exact model of 12 synthetic materials in `space`'s construction, in `dir`.
fn exact_model(tag: &str, opts: FitOptions) -> (PathBuf, Vec<u8>) {
    let (dir, _, bytes) = fitted(
        tag,
        MATERIALS,
        "16x16x32",
        FitOptions {
            dim: 3,
            max_evals: 2000,
            ..opts
        },
    );
    (dir, bytes)
}

/// `model` written again with a basis of `k` vectors (rows kept when `keep_rows`).
fn with_basis(model: &Path, k: usize, keep_rows: bool, precision: Precision) -> Vec<u8> {
    let out = model.with_file_name(format!("basis-{k}-{keep_rows}-{precision:?}.gpb"));
    let mut sink = Vec::new();
    convert(
        model,
        &out,
        Some(precision),
        Layout::BinMajor,
        Some((k, keep_rows)),
        &mut sink,
    )
    .unwrap();
    std::fs::read(out).unwrap()
}

/// 4 training points and 12 random points in the training points' bounding box.
fn latents(model: &Model<'_>) -> Vec<Vec<f64>> {
    let n = model.material_count();
    let d = model.latent_dim();
    let points: Vec<Vec<f64>> = (0..n).map(|i| latent_of(model, i)).collect();
    let lo: Vec<f64> = (0..d)
        .map(|k| points.iter().map(|p| p[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (0..d)
        .map(|k| {
            points
                .iter()
                .map(|p| p[k])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let mut r = SplitMix64::new(7, 0xBA5E);
    let mut out: Vec<Vec<f64>> = (0..4).map(|q| points[q * n / 4].clone()).collect();
    while out.len() < LATENTS {
        out.push((0..d).map(|k| lo[k] + r.unit() * (hi[k] - lo[k])).collect());
    }
    out
}

/// The bins of 10,000 random direction pairs (over the upper hemisphere, both directions).
fn pair_bins(model: &Model<'_>) -> Vec<usize> {
    let shape = model.table_shape();
    let mut r = SplitMix64::new(3, 0x9A1B);
    let mut dir = || {
        let z = r.unit().max(1e-3);
        let phi = r.unit() * std::f64::consts::TAU;
        let s = (1.0 - z * z).sqrt();
        [(s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32]
    };
    let mut bins = Vec::new();
    while bins.len() < PAIRS {
        let (wi, wo) = (dir(), dir());
        if let Some(b) = shape.nearest_offset(wi, wo) {
            if model.is_valid_bin(b) {
                bins.push(b);
            }
        }
    }
    bins
}

/// The GP's mean at `x` in the data space, from the exact model's stored rows with kriging
/// weights from a dense solve: per bin of `bins`, the value and the sum of the terms'
/// magnitudes (what f32 sums round against).
struct Reference {
    values: Vec<[f64; 3]>,
    magnitudes: Vec<[f64; 3]>,
}

fn reference(model: &Model<'_>, x: &[f64], bins: &[usize]) -> Reference {
    let n = model.material_count();
    let points: Vec<Vec<f64>> = (0..n).map(|i| latent_of(model, i)).collect();
    let diag = model.header().nugget + model.header().fit.jitter;
    let k = kernel_vector(&points, x, diag);
    let (_, w) = lu_logdet_solve(&kernel_matrix(&points, diag), &k, n, 1);
    let mean_weight = 1.0 - w.iter().sum::<f64>();
    let mut values = Vec::with_capacity(bins.len());
    let mut magnitudes = Vec::with_capacity(bins.len());
    for &b in bins {
        let mut v = [0.0; 3];
        let mut m = [0.0; 3];
        for c in 0..3 {
            let mean = model.mean_value(c, b) as f64 * model.row_scale(n);
            v[c] = mean_weight * mean;
            m[c] = (mean_weight * mean).abs();
            for (i, wi) in w.iter().enumerate() {
                let z = wi * model.row_value(i, c, b) as f64 * model.row_scale(i);
                v[c] += z;
                m[c] += z.abs();
            }
        }
        values.push(v);
        magnitudes.push(m);
    }
    Reference { values, magnitudes }
}

/// The physical value of data-space value `y` at channel `c`, bin `b`, as a lookup returns it
/// (clamped at 0). Linear: y; softplus: τ ln(1 + e^{y/τ}), written out here.
fn physical(model: &Model<'_>, y: f64, c: usize, b: usize) -> f64 {
    let rho = match model.space() {
        DataSpace::Linear => y,
        DataSpace::Softplus { .. } => {
            let tau = model.space_scale(c, b);
            let t = y / tau;
            tau * if t > 30.0 { t } else { t.exp().ln_1p() }
        }
        other => panic!("the test covers the linear and the softplus space, not {other:?}"),
    };
    rho.max(0.0)
}

/// The magnitudes the basis material's f32 sum rounds against at bin `b`: the mean's and
/// every read component's terms.
fn basis_magnitude(model: &Model<'_>, m: &ExactMaterial<'_>, c: usize, b: usize) -> f64 {
    let n = model.material_count();
    let mut s = (model.mean_value(c, b) as f64 * model.row_scale(n)).abs();
    for r in m.components() {
        let k = r.index as usize;
        s += (r.weight * model.basis_value(k, c, b) as f64 * model.basis_scale(k)).abs();
    }
    s
}

/// Every lookup of every K within the reported bound, in one construction.
fn bound_holds_for_every_k(tag: &str, opts: FitOptions) {
    let (dir, exact_bytes) = exact_model(tag, opts);
    let exact = Model::from_bytes(&exact_bytes).unwrap();
    let n = exact.material_count();
    let bins = pair_bins(&exact);
    let points = latents(&exact);
    let references: Vec<Reference> = points.iter().map(|x| reference(&exact, x, &bins)).collect();
    let options = MaterialOptions {
        threshold: 0.0,
        ..MaterialOptions::default()
    };
    let mut previous_bounds = vec![f64::INFINITY; points.len()];
    let mut worst_at_full = 0.0f64;
    for k in 1..n {
        let bytes = with_basis(&dir.join("m.gpb"), k, false, Precision::F32);
        let model = Model::from_bytes(&bytes).unwrap();
        assert!(model.basis_len() == k && !model.has_rows());
        for (l, (x, truth)) in points.iter().zip(&references).enumerate() {
            let m = ExactMaterial::new(&model, x, options).unwrap();
            assert!(m.uses_basis() && m.components().len() <= k);
            let bound = m.error_bound_max();
            // Reading more components never loosens the bound.
            assert!(
                bound <= previous_bounds[l] * (1.0 + 1e-12) + 1e-300,
                "K = {k}, point {l}: bound {bound} above K − 1's {}",
                previous_bounds[l]
            );
            previous_bounds[l] = bound;
            for (q, &b) in bins.iter().enumerate() {
                let got = m.bin_value(b).unwrap();
                for c in 0..3 {
                    let want = physical(&exact, truth.values[q][c], c, b);
                    let got = got[c].max(0.0);
                    let rounding =
                        2e-6 * (truth.magnitudes[q][c] + basis_magnitude(&model, &m, c, b));
                    let gap = (got - want).abs();
                    assert!(
                        gap <= bound + rounding,
                        "{tag}: K = {k}, point {l}, bin {b}, channel {c}: {got} against {want}, \
                         gap {gap:e} above the bound {bound:e} + rounding {rounding:e}"
                    );
                    if k == n - 1 {
                        // Relative to what the sums round against: the terms' magnitudes.
                        let terms = truth.magnitudes[q][c] + basis_magnitude(&model, &m, c, b);
                        worst_at_full = worst_at_full.max(gap / terms.max(f64::MIN_POSITIVE));
                    }
                }
            }
        }
    }
    // Exact in the limit: K = N − 1 reads every component of the centred rows.
    assert!(
        worst_at_full <= 4e-6,
        "{tag}: K = N − 1 differs from the exact model by {worst_at_full:e} of its terms"
    );
    // The bound is not vacuous: at K = 1 some lookup differs from the exact model.
    let bytes = with_basis(&dir.join("m.gpb"), 1, false, Precision::F32);
    let model = Model::from_bytes(&bytes).unwrap();
    let m = ExactMaterial::new(&model, &points[LATENTS - 1], options).unwrap();
    let largest = bins
        .iter()
        .zip(&references[LATENTS - 1].values)
        .map(|(&b, v)| {
            (0..3)
                .map(|c| (m.bin_value(b).unwrap()[c].max(0.0) - physical(&exact, v[c], c, b)).abs())
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max);
    assert!(
        largest > 1e-3 * m.error_bound_max() && m.error_bound_max() > 0.0,
        "{tag}: K = 1 differs by {largest:e} at most, its bound is {:e}",
        m.error_bound_max()
    );
}

#[test]
fn the_reported_bound_holds_for_every_k_in_the_linear_space() {
    bound_holds_for_every_k("basis-bound-linear", FitOptions::paper());
}

#[test]
fn the_reported_bound_holds_for_every_k_in_the_default_space() {
    bound_holds_for_every_k("basis-bound-default", FitOptions::default());
}

/// In the linear space the RMS bound of a basis material is the RMS of its difference from
/// the exact model over every valid value (the components are orthogonal), not only a bound.
#[test]
fn the_rms_bound_is_the_rms_itself() {
    let (dir, exact_bytes) = exact_model("basis-rms", FitOptions::paper());
    let exact = Model::from_bytes(&exact_bytes).unwrap();
    let bins: Vec<usize> = (0..exact.table_shape().bins())
        .filter(|&b| exact.is_valid_bin(b))
        .collect();
    let x = latents(&exact)[LATENTS - 1].clone();
    let truth = reference(&exact, &x, &bins);
    for k in [1, 3, 6] {
        let bytes = with_basis(&dir.join("m.gpb"), k, false, Precision::F32);
        let model = Model::from_bytes(&bytes).unwrap();
        let options = MaterialOptions {
            threshold: 0.0,
            clamp_negative: false,
            ..MaterialOptions::default()
        };
        let m = ExactMaterial::new(&model, &x, options).unwrap();
        let mut square = 0.0;
        for (q, &b) in bins.iter().enumerate() {
            let got = m.bin_value(b).unwrap();
            for c in 0..3 {
                square += (got[c] - truth.values[q][c]).powi(2);
            }
        }
        let rms = (square / (3 * bins.len()) as f64).sqrt();
        let bound = m.error_bound_rms();
        assert!(
            (rms - bound).abs() <= 1e-3 * bound,
            "K = {k}: RMS {rms:e} against the reported {bound:e}"
        );
    }
}

/// Half floats: the N − 1 basis within f16's rounding of the exact model, and the bound plus
/// that rounding holds.
#[test]
fn an_f16_basis_is_exact_to_half_float_rounding() {
    let (dir, exact_bytes) = exact_model("basis-f16", FitOptions::default());
    let exact = Model::from_bytes(&exact_bytes).unwrap();
    let bins = pair_bins(&exact);
    let n = exact.material_count();
    for k in [3, n - 1] {
        let bytes = with_basis(&dir.join("m.gpb"), k, false, Precision::F16);
        let model = Model::from_bytes(&bytes).unwrap();
        for x in latents(&exact) {
            let truth = reference(&exact, &x, &bins);
            let m = ExactMaterial::new(&model, &x, MaterialOptions::default()).unwrap();
            for (q, &b) in bins.iter().enumerate() {
                let got = m.bin_value(b).unwrap();
                for c in 0..3 {
                    let want = physical(&exact, truth.values[q][c], c, b);
                    let rounding =
                        2e-3 * (truth.magnitudes[q][c] + basis_magnitude(&model, &m, c, b));
                    let gap = (got[c].max(0.0) - want).abs();
                    assert!(
                        gap <= m.error_bound_max() + rounding,
                        "f16 K = {k}, bin {b}: {} against {want}",
                        got[c]
                    );
                }
            }
        }
    }
}

/// Attachments read the kriging weights whatever the lookups read: a basis material's are the
/// exact model's, bit for bit. With the rows kept, `use_rows` reads them (the exact model's
/// lookups, bit for bit); without, it is an error.
#[test]
fn attachments_and_kept_rows_are_the_exact_models() {
    let (dir, exact_bytes) = exact_model("basis-rows", FitOptions::default());
    let exact = Model::from_bytes(&exact_bytes).unwrap();
    let albedo = exact
        .attachment_index("albedo")
        .expect("a fit attaches its albedo");
    let len = exact.attachment_len(albedo);
    let bins = pair_bins(&exact);
    let kept = with_basis(&dir.join("m.gpb"), 4, true, Precision::F32);
    let kept = Model::from_bytes(&kept).unwrap();
    let bare = with_basis(&dir.join("m.gpb"), 4, false, Precision::F32);
    let bare = Model::from_bytes(&bare).unwrap();
    assert!(kept.has_rows() && !bare.has_rows());
    let rows = MaterialOptions {
        use_rows: true,
        ..MaterialOptions::default()
    };
    for x in latents(&exact) {
        let e = ExactMaterial::new(&exact, &x, MaterialOptions::default()).unwrap();
        let mut want = vec![0.0f32; len];
        e.attachment(albedo, &mut want).unwrap();
        for model in [&kept, &bare] {
            let m = ExactMaterial::new(model, &x, MaterialOptions::default()).unwrap();
            let mut got = vec![0.0f32; len];
            m.attachment(model.attachment_index("albedo").unwrap(), &mut got)
                .unwrap();
            assert_eq!(got, want, "the attachment at {x:?}");
        }
        let r = ExactMaterial::new(&kept, &x, rows).unwrap();
        assert!(!r.uses_basis() && r.components().is_empty());
        for &b in &bins {
            assert_eq!(r.bin_value(b), e.bin_value(b), "use_rows at bin {b}");
        }
        assert!(matches!(
            ExactMaterial::new(&bare, &x, rows),
            Err(Error::NoRows)
        ));
    }
}

/// `fit --basis K` writes the bytes `convert --basis K` writes from the exact fit, on one
/// thread and on two.
#[test]
fn fit_with_a_basis_equals_converting_and_is_thread_count_independent() {
    let (dir, _) = exact_model("basis-fit", FitOptions::default());
    let converted = with_basis(&dir.join("m.gpb"), 5, false, Precision::F32);
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let out = dir.join(format!("fit-basis-{threads}.gpb"));
        pool.install(|| {
            fit_to_file(
                &[dir.join("db")],
                &out,
                &FitOptions {
                    dim: 3,
                    max_evals: 2000,
                    basis: Some(5),
                    ..FitOptions::default()
                },
                &Progress::hidden(),
            )
        })
        .unwrap();
        assert!(
            std::fs::read(&out).unwrap() == converted,
            "{threads} thread(s): fit --basis 5 differs from convert --basis 5"
        );
    }
}

/// Bad requests name what is wrong.
#[test]
fn bad_basis_requests_are_errors() {
    let (dir, _) = exact_model("basis-bad", FitOptions::default());
    let m = dir.join("m.gpb");
    let mut sink = Vec::new();
    let mut message = |k: usize, keep: bool, model: &Path| {
        convert(
            model,
            &dir.join("bad.gpb"),
            None,
            Layout::BinMajor,
            Some((k, keep)),
            &mut sink,
        )
        .unwrap_err()
        .to_string()
    };
    assert!(message(0, false, &m).contains("--basis 0"));
    assert!(message(MATERIALS + 1, false, &m).contains("--basis 13"));
    // A model without rows cannot be factored again, nor projected onto.
    let bare = dir.join("bare.gpb");
    std::fs::write(&bare, with_basis(&m, 3, false, Precision::F32)).unwrap();
    assert!(message(2, false, &bare).contains("without its rows"));
    let bytes = std::fs::read(&bare).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let inputs = gp_train::io::inputs::InputSet::open(&[dir.join("db")]).unwrap();
    let err = gp_train::project::project(&model, &inputs, 10, &Progress::hidden()).unwrap_err();
    assert!(err.to_string().contains("--keep-rows"), "{err}");
    let err = fit_to_file(
        &[dir.join("db")],
        &dir.join("zero.gpb"),
        &FitOptions {
            basis: Some(0),
            ..FitOptions::default()
        },
        &Progress::hidden(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("--basis"), "{err}");
}
