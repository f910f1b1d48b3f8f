//! Importance sampling (`gp_core::Sampler`) as the pbrt and Mitsuba test suites check it: a
//! Pearson χ² test of the sampled directions against the pdf integrated over each histogram
//! cell, ∫ pdf = 1, the weight against eval · cos θi / pdf, and no bad weight for any u.
//!
//! Six analytic materials (near-mirror, glossy, diffuse, retro-reflective, metal, coated) are
//! tabulated at 45 × 45 × 90, fitted into one model, and sampled as the model's material at
//! their training point (unbaked) and as its baked table.

use gp_core::{Brdf, Material, MaterialOptions, Model, TableShape};
use gp_core::{Sampler, SamplerOptions};
use gp_train::brdf::tabulate::tabulate;
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::progress::Progress;
use gp_train::random::SplitMix64;
use gp_train::synth::lobes::Distribution;
use gp_train::synth::material::{Diffuse, Fresnel, MaterialParams, RetroLobe, SpecularLobe};
use gpbrdf_tests::{chi_square_sf, latent_of, scratch_dir};

const SAMPLES: usize = 1_000_000;
const COS_CELLS: usize = 20;
const PHI_CELLS: usize = 40;

fn lobe(alpha: f64, fresnel: Fresnel, tint: [f64; 3]) -> SpecularLobe {
    SpecularLobe {
        distribution: Distribution::Ggx,
        alpha,
        fresnel,
        tint,
    }
}

fn params(family: &str, diffuse: Diffuse, lobes: Vec<SpecularLobe>) -> MaterialParams {
    MaterialParams {
        family: family.into(),
        diffuse,
        lobes,
        retro: None,
        sheen: None,
        energy_scale: 1.0,
    }
}

/// The six cases, in the order the model holds them.
fn materials() -> Vec<(&'static str, MaterialParams)> {
    let dielectric = Fresnel::Schlick { f0: 0.04 };
    let gold = Fresnel::Conductor {
        metal: "gold".into(),
        eta: [0.143, 0.374, 1.442],
        k: [3.983, 2.385, 1.603],
    };
    let lambert = |a: f64| Diffuse::Lambert { albedo: [a; 3] };
    let mut retro = params("retro", lambert(0.2), vec![]);
    retro.retro = Some(RetroLobe {
        weight: [0.6; 3],
        alpha: 0.15,
    });
    vec![
        (
            "near-mirror",
            params(
                "mirror",
                lambert(0.02),
                vec![lobe(0.02, dielectric.clone(), [1.0; 3])],
            ),
        ),
        (
            "glossy",
            params(
                "plastic",
                lambert(0.3),
                vec![lobe(0.2, dielectric.clone(), [1.0; 3])],
            ),
        ),
        ("diffuse", params("matte", lambert(0.8), vec![])),
        ("retro", retro),
        (
            "metal",
            params("metal", Diffuse::None, vec![lobe(0.1, gold, [1.0; 3])]),
        ),
        (
            "coated",
            params(
                "coated",
                Diffuse::Lambert {
                    albedo: [0.5, 0.2, 0.1],
                },
                vec![
                    lobe(0.3, dielectric.clone(), [0.8; 3]),
                    lobe(0.03, dielectric, [1.0; 3]),
                ],
            ),
        ),
    ]
}

/// The model of the six materials, fitted once for every test here.
fn model_bytes() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(fit_model)
}

fn fit_model() -> Vec<u8> {
    let dir = scratch_dir("sampling");
    let db = dir.join("db");
    std::fs::create_dir_all(&db).unwrap();
    let shape = TableShape::new(45, 45, 90, 3).unwrap();
    for (k, (name, p)) in materials().iter().enumerate() {
        tabulate(shape, |s| p.eval(s.wo, s.wi))
            .write(&db.join(format!("{k}-{name}.binary")))
            .unwrap();
    }
    fit_to_file(
        &[db],
        &dir.join("m.gpb"),
        &FitOptions {
            dim: 2,
            max_evals: 200,
            ..FitOptions::paper()
        },
        &Progress::hidden(),
    )
    .unwrap();
    let bytes = std::fs::read(dir.join("m.gpb")).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    bytes
}

/// Uniform f32 in [0, 1) with 24 random bits, from the project's generator.
struct Rng(SplitMix64);

impl Rng {
    fn new(seed: u64) -> Self {
        Rng(SplitMix64::new(seed, 0))
    }

    fn next(&mut self) -> f32 {
        (self.0.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
}

fn direction(theta_deg: f64, phi: f64) -> [f32; 3] {
    let t = theta_deg.to_radians();
    [
        (t.sin() * phi.cos()) as f32,
        (t.sin() * phi.sin()) as f32,
        t.cos() as f32,
    ]
}

/// ∫ pdf over the cell [c0, c1] × [p0, p1] by adaptive Simpson on 2 × 2 splits.
fn integrate(pdf: &dyn Fn(f64, f64) -> f64, c: (f64, f64), p: (f64, f64), depth: u32) -> f64 {
    let rule = |c: (f64, f64), p: (f64, f64)| {
        // 3 × 3 Simpson in each axis.
        let (hc, hp) = ((c.1 - c.0) / 2.0, (p.1 - p.0) / 2.0);
        let w = [1.0, 4.0, 1.0];
        let mut s = 0.0;
        for (i, wi) in w.iter().enumerate() {
            for (j, wj) in w.iter().enumerate() {
                s += wi * wj * pdf(c.0 + i as f64 * hc, p.0 + j as f64 * hp);
            }
        }
        s * (c.1 - c.0) * (p.1 - p.0) / 36.0
    };
    let whole = rule(c, p);
    let (cm, pm) = ((c.0 + c.1) / 2.0, (p.0 + p.1) / 2.0);
    let parts = [
        ((c.0, cm), (p.0, pm)),
        ((cm, c.1), (p.0, pm)),
        ((c.0, cm), (pm, p.1)),
        ((cm, c.1), (pm, p.1)),
    ];
    let split: f64 = parts.iter().map(|&(c, p)| rule(c, p)).sum();
    if depth == 0 || (split - whole).abs() <= 1e-7 + 1e-4 * split.abs() {
        return split;
    }
    parts
        .iter()
        .map(|&(c, p)| integrate(pdf, c, p, depth - 1))
        .sum()
}

/// Pearson's test of `SAMPLES` draws for ωo; returns (p-value, ∫ pdf by adaptive quadrature,
/// whose own error reaches 5e-3 at the narrowest grazing lobe).
fn chi_square(sampler: &Sampler<'_>, wo: [f32; 3], seed: u64) -> (f64, f64) {
    let mut rng = Rng::new(seed);
    let mut observed = vec![0f64; COS_CELLS * PHI_CELLS];
    let tau = std::f64::consts::TAU;
    let mut lost = 0usize;
    for _ in 0..SAMPLES {
        let Some(wi) = sampler.sample_direction(wo, [rng.next(), rng.next()]) else {
            lost += 1;
            continue;
        };
        let w = wi.map(f64::from);
        let c = ((w[2] * COS_CELLS as f64) as usize).min(COS_CELLS - 1);
        let mut phi = w[1].atan2(w[0]);
        if phi < 0.0 {
            phi += tau;
        }
        let p = ((phi / tau * PHI_CELLS as f64) as usize).min(PHI_CELLS - 1);
        observed[c * PHI_CELLS + p] += 1.0;
    }
    // Integrated over (s, φ) with cos θ = 1 − s⁴ (|d cos θ| = 4 s³ ds), which widens the pole
    // where a near-mirror lobe at normal incidence lives.
    let pdf = |s: f64, phi: f64| {
        let c = 1.0 - s.powi(4);
        let r = (1.0 - c * c).max(0.0).sqrt();
        let wi = [(r * phi.cos()) as f32, (r * phi.sin()) as f32, c as f32];
        sampler.pdf(wo, wi) as f64 * 4.0 * s.powi(3)
    };
    let s_of = |c: f64| (1.0 - c).max(0.0).powf(0.25);
    let expected: Vec<f64> = (0..COS_CELLS * PHI_CELLS)
        .map(|k| {
            let (c, p) = (k / PHI_CELLS, k % PHI_CELLS);
            let cr = (
                s_of((c + 1) as f64 / COS_CELLS as f64),
                s_of(c as f64 / COS_CELLS as f64),
            );
            let pr = (
                p as f64 / PHI_CELLS as f64 * tau,
                (p + 1) as f64 / PHI_CELLS as f64 * tau,
            );
            integrate(&pdf, cr, pr, 7)
        })
        .collect();
    let total: f64 = expected.iter().sum();
    // Every draw gives a direction: the density of what is drawn integrates to 1.
    assert_eq!(lost, 0, "ωo {wo:?}: {lost} draws gave no direction");
    // Pool the cells expecting fewer than 5 samples (pbrt's rule), then Pearson's statistic.
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut pooled_e, mut pooled_o, mut stat, mut cells) = (0.0, 0.0, 0.0, 0usize);
    for &k in &order {
        let e = expected[k] * SAMPLES as f64;
        if e == 0.0 {
            assert_eq!(observed[k], 0.0, "samples in a cell of zero pdf ({k})");
            continue;
        }
        if pooled_e + e < 5.0 || pooled_e > 0.0 && pooled_e < 5.0 {
            pooled_e += e;
            pooled_o += observed[k];
            if pooled_e >= 5.0 {
                stat += (pooled_o - pooled_e).powi(2) / pooled_e;
                cells += 1;
                pooled_e = 0.0;
                pooled_o = 0.0;
            }
            continue;
        }
        stat += (observed[k] - e).powi(2) / e;
        cells += 1;
    }
    if pooled_e > 0.0 {
        stat += (pooled_o - pooled_e).powi(2) / pooled_e;
        cells += 1;
    }
    (chi_square_sf(stat, (cells - 1) as f64), total)
}

const OUTGOING: [f64; 5] = [0.0, 30.0, 60.0, 75.0, 85.0];

#[test]
fn samples_follow_their_pdf_which_integrates_to_one() {
    let model = Model::from_bytes(model_bytes()).unwrap();
    let options = SamplerOptions::default();
    let cases: Vec<(usize, bool)> = (0..6).flat_map(|m| [(m, false), (m, true)]).collect();
    let tests = (cases.len() * OUTGOING.len()) as f64;
    // Šidák: each of the tests at this level keeps the whole family at 1 %.
    let level = 1.0 - 0.99f64.powf(1.0 / tests);
    let names: Vec<&str> = materials().iter().map(|m| m.0).collect();
    let results: Vec<String> = std::thread::scope(|scope| {
        let handles: Vec<_> = cases
            .chunks(cases.len().div_ceil(4))
            .map(|chunk| {
                let model = &model;
                let names = &names;
                scope.spawn(move || {
                    let mut failures = Vec::new();
                    for &(m, baked) in chunk {
                        let material: Material<'_, 8> =
                            Material::new(model, &latent_of(model, m), MaterialOptions::default())
                                .unwrap();
                        let mut table = vec![0.0f32; material.baked_len()];
                        let baked_material = material.bake(&mut table).unwrap();
                        let brdf: &dyn Brdf = if baked { &baked_material } else { &material };
                        let mut storage = vec![0.0f32; options.storage_len()];
                        let sampler = Sampler::build(brdf, options, &mut storage).unwrap();
                        for (k, &theta) in OUTGOING.iter().enumerate() {
                            let wo = direction(theta, 0.7 + k as f64);
                            let (p, total) = chi_square(&sampler, wo, (m * 10 + k) as u64 + 1);
                            let tag = format!(
                                "{} {} θo = {theta}°",
                                names[m],
                                if baked { "baked" } else { "unbaked" }
                            );
                            eprintln!("{tag}: p = {p:.3e}, ∫ pdf = {total:.5}");
                            if p < level {
                                failures.push(format!("{tag}: p = {p:e} < {level:e}"));
                            }
                            if (total - 1.0).abs() > 5e-3 {
                                failures.push(format!("{tag}: ∫ pdf = {total}"));
                            }
                        }
                    }
                    failures
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    assert!(results.is_empty(), "{results:#?}");
}

/// The weight is eval · cos θi / pdf (each computed on its own), and no u gives a NaN, infinite
/// or negative weight: 10⁷ samples over the six materials (baked), with u = 0, 1 − 2⁻²⁴, NaN,
/// ±∞ and out-of-range values mixed in, and ωo from normal to grazing.
#[test]
fn weights_are_eval_cos_over_pdf_and_never_bad() {
    let model = Model::from_bytes(model_bytes()).unwrap();
    let options = SamplerOptions::default();
    let per_material = 10_000_000 / 6 + 1;
    let edge = [
        0.0,
        1.0 - 2f32.powi(-24),
        f32::NAN,
        1.0,
        -0.5,
        7.0,
        f32::INFINITY,
    ];
    let checked: Vec<usize> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..6)
            .map(|m| {
                let model = &model;
                scope.spawn(move || {
                    let material: Material<'_, 8> =
                        Material::new(model, &latent_of(model, m), MaterialOptions::default())
                            .unwrap();
                    let mut table = vec![0.0f32; material.baked_len()];
                    let baked = material.bake(&mut table).unwrap();
                    let mut storage = vec![0.0f32; options.storage_len()];
                    let sampler = Sampler::build(&baked, options, &mut storage).unwrap();
                    let mut rng = Rng::new(m as u64 * 7 + 3);
                    let mut compared = 0;
                    for k in 0..per_material {
                        let theta = 89.9 * rng.next() as f64;
                        let wo = direction(theta, 6.3 * rng.next() as f64);
                        let mut u = [rng.next(), rng.next()];
                        if k % 97 == 0 {
                            u = [edge[k % edge.len()], edge[(k / 7) % edge.len()]];
                        }
                        let s = sampler.sample(&baked, wo, u);
                        assert!(
                            s.weight.iter().all(|w| w.is_finite() && *w >= 0.0)
                                && s.pdf.is_finite()
                                && s.pdf >= 0.0,
                            "material {m}, ωo {wo:?}, u {u:?}: {s:?}"
                        );
                        if s.pdf == 0.0 {
                            assert_eq!(s.weight, [0.0; 3]);
                            continue;
                        }
                        assert!(s.wi[2] > 0.0, "{s:?}");
                        if k % 10 == 0 {
                            let f = baked.eval(wo, s.wi);
                            let pdf = sampler.pdf(wo, s.wi) as f64;
                            for c in 0..3 {
                                let want = f[c].max(0.0) as f64 * s.wi[2] as f64 / pdf;
                                assert!(
                                    (s.weight[c] as f64 - want).abs() <= 1e-5 * want + 1e-30,
                                    "material {m}: weight {} vs {want}",
                                    s.weight[c]
                                );
                            }
                            compared += 1;
                        }
                    }
                    compared
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    // Nearly every sample exists: the scheme loses none above the horizon.
    for (m, c) in checked.iter().enumerate() {
        assert!(
            *c * 10 >= per_material * 99 / 100,
            "material {m}: {c} compared"
        );
    }
    // Below the horizon, and for a NaN or zero ωo, there is no sample.
    let material: Material<'_, 8> =
        Material::new(&model, &latent_of(&model, 0), MaterialOptions::default()).unwrap();
    let mut storage = vec![0.0f32; options.storage_len()];
    let sampler = Sampler::build(&material, options, &mut storage).unwrap();
    for wo in [
        [0.0, 0.0, -1.0],
        [f32::NAN, 0.0, 1.0],
        [0.0; 3],
        [1.0, 0.0, 0.0],
    ] {
        let s = sampler.sample(&material, wo, [0.5, 0.5]);
        assert_eq!((s.pdf, s.weight), (0.0, [0.0; 3]), "ωo {wo:?}");
        assert_eq!(sampler.pdf(wo, [0.0, 0.0, 1.0]), 0.0);
    }
    assert_eq!(sampler.pdf([0.0, 0.0, 1.0], [0.0, 0.0, -1.0]), 0.0);
    // Too little storage and bad options are errors, not panics.
    let mut small = vec![0.0f32; 10];
    assert!(matches!(
        Sampler::build(&material, options, &mut small),
        Err(gp_core::Error::BufferTooSmall { .. })
    ));
    let bad = SamplerOptions {
        cosine_fraction: 0.0,
        ..options
    };
    assert_eq!(
        Sampler::build(&material, bad, &mut storage).unwrap_err(),
        gp_core::Error::InvalidOption {
            option: "cosine_fraction"
        }
    );
}

/// A studio environment: a sky gradient, a dim floor and a bright softbox window (radiance 5)
/// 30° × 40° wide, as a 128 × 64 latitude–longitude image.
fn studio() -> gp_train::picture::render::Environment {
    gp_train::picture::render::Environment::from_fn(128, 64, |elevation, azimuth| {
        if elevation < 0.0 {
            [0.05; 3]
        } else if (20.0..50.0).contains(&elevation) && (100.0..140.0).contains(&azimuth) {
            [5.0; 3]
        } else {
            let t = elevation / 90.0;
            [0.3 + 0.2 * t, 0.4 + 0.2 * t, 0.5 + 0.3 * t]
        }
    })
    .unwrap()
}

/// Spheres under [`studio`] at 16 samples per pixel, against a 4,096-sample reference:
/// importance sampling's RMSE is ≥ 5× lower than cosine sampling's for the near-mirror
/// material, ≥ 2× for the glossy one, and no worse (within 5 %) for the diffuse one.
#[test]
fn importance_sampling_lowers_the_variance_of_environment_renders() {
    use gp_train::picture::render::{render_with, EnvironmentSampling, View};
    let model = Model::from_bytes(model_bytes()).unwrap();
    let view = |n: usize| View {
        size: 24,
        samples: 1,
        lights: vec![],
        environment: Some(std::sync::Arc::new(studio())),
        environment_samples: n,
    };
    let rmse = |a: &[[f64; 3]], b: &[[f64; 3]]| {
        let s: f64 = a
            .iter()
            .zip(b)
            .map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>())
            .sum();
        (s / (3 * a.len()) as f64).sqrt()
    };
    for (m, at_least) in [(0, 5.0), (1, 2.0), (2, 1.0 / 1.05)] {
        let material: Material<'_, 8> =
            Material::new(&model, &latent_of(&model, m), MaterialOptions::default()).unwrap();
        let mut table = vec![0.0f32; material.baked_len()];
        let baked = material.bake(&mut table).unwrap();
        let reference = render_with(&view(64), &baked, EnvironmentSampling::Importance);
        let cosine = rmse(
            &render_with(&view(4), &baked, EnvironmentSampling::Cosine),
            &reference,
        );
        let importance = rmse(
            &render_with(&view(4), &baked, EnvironmentSampling::Importance),
            &reference,
        );
        eprintln!(
            "{}: RMSE cosine {cosine:.4e}, importance {importance:.4e}, ratio {:.2}",
            materials()[m].0,
            cosine / importance
        );
        assert!(
            cosine >= at_least * importance,
            "{}: cosine {cosine:e} vs importance {importance:e}",
            materials()[m].0
        );
    }
}
