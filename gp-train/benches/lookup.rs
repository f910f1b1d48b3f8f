//! Point-query benchmarks at full MERL resolution with 100 materials (docs/DESIGN.md §7): a plain
//! nearest-bin MERL lookup (the baseline, same run), then materials with M = 8, 16, 32 and all N
//! rows, in both payload layouts, and a baked material. Also material creation, bake, open, and
//! a likelihood-with-gradient evaluation.
//!
//! The `pareto` group measures every setting `gp-train bench` reports (f32 and f16 payloads,
//! M = 4 … N, nearest and trilinear, baked) on the same direction pairs and latent point it uses
//! (`gp_train::report::probes::direction_pairs`, `latent_points`).
//!
//! The data (100 synthetic materials, models in both layouts, ~6 GB) is made once under
//! `target/gpbrdf-bench/` and reused. `GPBRDF_BENCH_COUNT` changes the material count.

use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use gp_core::host::format::{Layout, Optimizer};
use gp_core::{Brdf, HalfDiff, Interpolation, Material, MaterialOptions, Model, MERL_SHAPE};
use gp_train::cli::progress::terminal;
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::io::merl::MerlFile;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/gpbrdf-bench")
}

fn count() -> usize {
    std::env::var("GPBRDF_BENCH_COUNT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(100)
}

/// The database and one model per layout, made on first use.
fn ensure_data() -> (PathBuf, Vec<(Layout, PathBuf)>) {
    let dir = data_dir().join(format!("n{}", count()));
    let db = dir.join("db");
    if !db.join("materials.json").is_file() {
        gp_train::synth::write_database(&db, count(), 1, MERL_SHAPE, &terminal(false)).unwrap();
    }
    let models = [Layout::RowMajor, Layout::BinMajor]
        .into_iter()
        .map(|layout| {
            let path = dir.join(format!("{layout:?}.gpb"));
            if !path.is_file() {
                let opts = FitOptions {
                    dim: 5,
                    optimizer: Optimizer::None,
                    layout,
                    ..FitOptions::paper()
                };
                fit_to_file(std::slice::from_ref(&db), &path, &opts, &terminal(false)).unwrap();
            }
            (layout, path)
        })
        .collect();
    (db.join(first_table(&db)), models)
}

fn first_table(db: &Path) -> String {
    let mut names: Vec<String> = std::fs::read_dir(db)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".binary"))
        .collect();
    names.sort();
    names.remove(0)
}

/// A fixed set of random direction pairs above the horizon.
fn directions(count: usize) -> Vec<([f32; 3], [f32; 3])> {
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut unit = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let hd = HalfDiff {
            theta_h: unit() * 1.5,
            phi_h: unit() * std::f64::consts::TAU,
            theta_d: unit() * 1.5,
            phi_d: (unit() - 0.5) * std::f64::consts::TAU,
        };
        let (wi, wo) = hd.to_directions();
        if wi[2] > 0.0 && wo[2] > 0.0 {
            out.push((wi.map(|v| v as f32), wo.map(|v| v as f32)));
        }
    }
    out
}

fn latent_between(model: &Model<'_>) -> Vec<f64> {
    let (a, b) = (model.latent_point(0), model.latent_point(1));
    let (a, b) = (a.unwrap_or_default(), b.unwrap_or_default());
    a.iter().zip(&b).map(|(x, y)| 0.5 * (x + y) + 0.1).collect()
}

/// The baseline every group is compared with: a nearest lookup in a plain f64 MERL table.
fn merl_baseline(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    table_path: &Path,
    dirs: &[([f32; 3], [f32; 3])],
) {
    let merl = MerlFile::read(table_path).unwrap();
    let table = merl.table();
    group.bench_function("merl-nearest-baseline", |b| {
        b.iter(|| {
            let mut s = 0.0f64;
            for (wi, wo) in dirs {
                let v = table.eval(
                    wo.map(|x| x as f64),
                    wi.map(|x| x as f64),
                    Interpolation::Nearest,
                );
                s += v[0];
            }
            s
        })
    });
}

fn lookups(c: &mut Criterion) {
    let (table_path, models) = ensure_data();
    let dirs = directions(4096);
    let mut group = c.benchmark_group("lookup");
    group.throughput(Throughput::Elements(dirs.len() as u64));
    group.measurement_time(Duration::from_secs(3));
    merl_baseline(&mut group, &table_path, &dirs);
    for (layout, path) in &models {
        let bytes = std::fs::read(path).unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let q = latent_between(&model);
        for capacity in [8usize, 16, 32, 128] {
            let opts = MaterialOptions {
                capacity,
                threshold: 0.0,
                ..Default::default()
            };
            let m: Material<'_, 128> = Material::new(&model, &q, opts).unwrap();
            let label = if capacity >= model.material_count() {
                "full-N".to_string()
            } else {
                format!("M{capacity}")
            };
            group.bench_with_input(
                BenchmarkId::new(format!("{layout:?}"), label),
                &m,
                |b, m| {
                    b.iter(|| {
                        let mut s = 0.0f32;
                        for (wi, wo) in &dirs {
                            s += m.eval(*wo, *wi)[0];
                        }
                        s
                    })
                },
            );
        }
        if *layout == Layout::RowMajor {
            let m: Material<'_, 32> =
                Material::new(&model, &q, MaterialOptions::default()).unwrap();
            let mut buf = vec![0.0f32; m.baked_len()];
            let baked = m.bake(&mut buf).unwrap();
            group.bench_function("baked", |b| {
                b.iter(|| {
                    let mut s = 0.0f32;
                    for (wi, wo) in &dirs {
                        s += baked.eval(*wo, *wi)[0];
                    }
                    s
                })
            });
        }
    }
    group.finish();
}

/// Importance sampling: `sample` and `pdf` of the full-N material and of its bake, with the
/// MERL baseline in the same group for the ratio.
fn sampling(c: &mut Criterion) {
    let (table_path, models) = ensure_data();
    let dirs = directions(4096);
    let mut group = c.benchmark_group("sampling");
    group.throughput(Throughput::Elements(dirs.len() as u64));
    group.measurement_time(Duration::from_secs(3));
    merl_baseline(&mut group, &table_path, &dirs);
    let bytes = std::fs::read(&models[0].1).unwrap();
    let model = Model::from_bytes(&bytes).unwrap();
    let q = latent_between(&model);
    let opts = MaterialOptions {
        capacity: 128,
        threshold: 0.0,
        ..Default::default()
    };
    let m: Material<'_, 128> = Material::new(&model, &q, opts).unwrap();
    let mut buf = vec![0.0f32; m.baked_len()];
    let baked = m.bake(&mut buf).unwrap();
    let options = gp_core::SamplerOptions::default();
    let us: Vec<[f32; 2]> = dirs
        .iter()
        .map(|(wi, _)| [wi[0].abs(), wi[1].abs()])
        .collect();
    for (name, brdf) in [("full-N", &m as &dyn Brdf), ("baked", &baked as &dyn Brdf)] {
        let mut storage = vec![0.0f32; options.storage_len()];
        let sampler = gp_core::Sampler::build(brdf, options, &mut storage).unwrap();
        group.bench_function(format!("sample-{name}"), |b| {
            b.iter(|| {
                let mut s = 0.0f32;
                for ((_, wo), u) in dirs.iter().zip(&us) {
                    s += sampler.sample(brdf, *wo, *u).weight[0];
                }
                s
            })
        });
        group.bench_function(format!("pdf-{name}"), |b| {
            b.iter(|| {
                let mut s = 0.0f32;
                for (wi, wo) in &dirs {
                    s += sampler.pdf(*wo, *wi);
                }
                s
            })
        });
    }
    group.finish();
}

fn setup_costs(c: &mut Criterion) {
    let (_, models) = ensure_data();
    let bytes = std::fs::read(&models[0].1).unwrap();
    let mut group = c.benchmark_group("setup");
    group.sample_size(10);
    group.bench_function("model-open", |b| {
        b.iter(|| Model::from_bytes(&bytes).unwrap().material_count())
    });
    let model = Model::from_bytes(&bytes).unwrap();
    let q = latent_between(&model);
    group.bench_function("material-new-M32", |b| {
        b.iter(|| {
            Material::<32>::new(&model, &q, MaterialOptions::default())
                .unwrap()
                .rows()
                .len()
        })
    });
    let m: Material<'_, 32> = Material::new(&model, &q, MaterialOptions::default()).unwrap();
    let mut buf = vec![0.0f32; m.baked_len()];
    group.bench_function("bake-M32-full-resolution", |b| {
        b.iter(|| m.bake(&mut buf).map(|_| ()).unwrap())
    });
    group.finish();
}

/// Times `eval(wo, wi)` over the (ωi, ωo) pairs.
fn bench_eval(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    id: BenchmarkId,
    pairs: &[([f32; 3], [f32; 3])],
    eval: impl Fn([f32; 3], [f32; 3]) -> [f32; 3],
) {
    group.bench_function(id, |b| {
        b.iter(|| {
            let mut s = 0.0f32;
            for (wi, wo) in pairs {
                s += eval(*wo, *wi)[0];
            }
            s
        })
    });
}

fn pareto(c: &mut Criterion) {
    let (_, models) = ensure_data();
    let f32_path = &models
        .iter()
        .find(|(l, _)| *l == Layout::BinMajor)
        .unwrap()
        .1;
    let f16_path = f32_path.with_file_name("BinMajor-f16.gpb");
    if !f16_path.is_file() {
        let bytes = std::fs::read(f32_path).unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        gp_train::model_file::convert::write_converted(
            &f16_path,
            &model,
            gp_core::host::format::Precision::F16,
            Layout::BinMajor,
        )
        .unwrap();
    }
    let pairs = gp_train::report::probes::direction_pairs(4096, 1);
    let mut group = c.benchmark_group("pareto");
    group.throughput(Throughput::Elements(pairs.len() as u64));
    group.measurement_time(Duration::from_secs(2));
    group.sample_size(20);
    for (precision, path) in [("f32", f32_path), ("f16", &f16_path)] {
        let bytes = std::fs::read(path).unwrap();
        let model = Model::from_bytes(&bytes).unwrap();
        let q = gp_train::report::probes::latent_points(&model, 1, 1).remove(0);
        for interp in [Interpolation::Nearest, Interpolation::Trilinear] {
            let opts = |capacity: usize| MaterialOptions {
                capacity,
                threshold: 0.0,
                interpolation: interp,
                ..Default::default()
            };
            let id = |what: &str| BenchmarkId::new(format!("{precision}-{interp:?}"), what);
            macro_rules! capacity {
                ($m:literal, $name:expr) => {{
                    let m: Material<'_, $m> = Material::new(&model, &q, opts($m)).unwrap();
                    bench_eval(&mut group, id($name), &pairs, |wo, wi| m.eval(wo, wi));
                }};
            }
            capacity!(4, "M4");
            capacity!(8, "M8");
            capacity!(16, "M16");
            capacity!(32, "M32");
            capacity!(64, "M64");
            capacity!(2048, "full-N");
            let all: Material<'_, 2048> = Material::new(&model, &q, opts(2048)).unwrap();
            let mut buf = vec![0.0f32; all.baked_len()];
            let baked = all.bake(&mut buf).unwrap();
            bench_eval(&mut group, id("baked"), &pairs, |wo, wi| baked.eval(wo, wi));
        }
    }
    group.finish();
}

fn likelihood(c: &mut Criterion) {
    // A Gram matrix of N = 100 with the spectrum of real data is not needed for timing: any
    // symmetric positive semi-definite G costs the same.
    let n = 100;
    let z: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..64)
                .map(|k| ((i * 7 + k * 13) % 17) as f64 - 8.0)
                .collect()
        })
        .collect();
    let g = gp_train::fit::gram::outer_gram(&z);
    let lik = gp_train::fit::likelihood::Likelihood::new(&g, n, 3_334_296, 5, 1e-4);
    let x = gp_train::fit::optimize::pca_init(&g, n, 5, 1);
    let mut group = c.benchmark_group("fit");
    group.bench_function("likelihood-N100-d5", |b| {
        b.iter(|| lik.evaluate(&x, false).unwrap().value)
    });
    group.bench_function("likelihood-gradient-N100-d5", |b| {
        b.iter(|| lik.evaluate(&x, true).unwrap().value)
    });
    group.finish();
}

criterion_group!(benches, lookups, sampling, setup_costs, pareto, likelihood);
criterion_main!(benches);
