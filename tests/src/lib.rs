//! Helpers shared by the end-to-end tests in `tests/tests/`.

use std::path::{Path, PathBuf};

use gp_core::{HalfDiff, Model};
use gp_train::fit::{fit_to_file, FitOptions};
use gp_train::progress::Progress;

pub mod layout;

/// A fresh scratch folder for one test (removed and recreated), unique per process and tag.
pub fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gpbrdf-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary folder is writable");
    dir
}

/// The repository's root folder (the tests crate sits in it).
pub fn repository_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the tests crate sits in the repository")
        .to_path_buf()
}

/// The NBRDF networks: `$GPBRDF_NBRDF_DIR`, else `shared/data/merl-nbrdf` beside the
/// repository (`../shared`) or beside a folder above it. `None`, with a SKIPPED message, when the folder is absent; under `CI=true`
/// (where the data is always present) a missing folder fails the test instead.
pub fn nbrdf_dir() -> Option<PathBuf> {
    // `shared/` beside the repository, or beside any folder above it (a clone made deeper).
    let beside = Path::new(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .skip(2)
        .map(|a| a.join("shared/data/merl-nbrdf"))
        .find(|d| d.is_dir());
    let dir = std::env::var_os("GPBRDF_NBRDF_DIR")
        .map(PathBuf::from)
        .or(beside)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/merl-nbrdf")
        });
    if dir.is_dir() {
        Some(dir)
    } else if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "CI=true, but the NBRDF networks are not at {} (set GPBRDF_NBRDF_DIR)",
            dir.display()
        );
    } else {
        eprintln!(
            "SKIPPED: NBRDF networks not found at {} (set GPBRDF_NBRDF_DIR)",
            dir.display()
        );
        None
    }
}

/// A synthetic database of `count` materials (seed 7) in a fresh scratch folder: (folder, files).
pub fn database(tag: &str, count: usize, resolution: &str) -> (PathBuf, Vec<PathBuf>) {
    let dir = scratch_dir(tag);
    let shape = gp_train::brdf::tabulate::parse_resolution(resolution).unwrap();
    let paths =
        gp_train::synth::write_database(&dir.join("db"), count, 7, shape, &Progress::hidden())
            .unwrap();
    (dir, paths)
}

/// The inputs in `db` and their streaming pass in the paper's construction (linear space, raw
/// placement), rows not kept.
pub fn raw_pass(
    db: &Path,
) -> (
    gp_train::io::inputs::InputSet,
    gp_train::fit::gram::GramPass,
) {
    let set = gp_train::io::inputs::InputSet::open(&[db.to_path_buf()]).unwrap();
    let pass = gp_train::fit::gram::gram_pass(
        &set,
        gp_core::host::format::PlacementWeight::None,
        gp_core::DataSpace::Linear,
        false,
        &Progress::hidden(),
    )
    .unwrap();
    (set, pass)
}

/// Dense f64 recomputations straight from the files, independent of gp-train's streaming code.
pub mod dense {
    use std::path::PathBuf;

    /// The MERL channel scales, written out independently of gp-core.
    pub const SCALES: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

    /// Z (physical, valid bins × channels, in the files' order) read with nothing but from_le_bytes.
    pub fn dense_z(paths: &[PathBuf]) -> Vec<Vec<f64>> {
        dense_z_and_bins(paths).0
    }

    /// [`dense_z`] and the valid bins its columns come from (channel c, valid bin k is column
    /// `c · bins.len() + k`).
    pub fn dense_z_and_bins(paths: &[PathBuf]) -> (Vec<Vec<f64>>, Vec<usize>) {
        let tables: Vec<Vec<f64>> = paths
            .iter()
            .map(|p| {
                let b = std::fs::read(p).unwrap();
                b[12..]
                    .chunks(8)
                    .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
                    .collect()
            })
            .collect();
        let bins = tables[0].len() / 3;
        let valid: Vec<usize> = (0..bins)
            .filter(|&b| {
                tables
                    .iter()
                    .all(|t| (0..3).all(|c| t[c * bins + b] >= 0.0))
            })
            .collect();
        let z = tables
            .iter()
            .map(|t| {
                (0..3)
                    .flat_map(|c| valid.iter().map(move |&b| t[c * bins + b] * SCALES[c]))
                    .collect()
            })
            .collect();
        (z, valid)
    }

    fn distance(a: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q) * (p - q))
            .sum::<f64>()
            .sqrt()
    }

    /// K + diagonal·I over latent `points`, row-major, by the definition.
    pub fn kernel_matrix(points: &[Vec<f64>], diagonal: f64) -> Vec<f64> {
        let n = points.len();
        (0..n * n)
            .map(|ij| {
                let (i, j) = (ij / n, ij % n);
                (-distance(&points[i], &points[j]).powi(2) / 2.0).exp()
                    + if i == j { diagonal } else { 0.0 }
            })
            .collect()
    }

    /// The kernel vector at `q` as docs/DESIGN.md §2 defines it: `exp(−|q − xᵢ|²/2)` plus
    /// `diagonal · (1 − (|q − xᵢ|/rᵢ)²)³` where `|q − xᵢ| < rᵢ = ½ minⱼ≠ᵢ |xᵢ − xⱼ|`.
    pub fn kernel_vector(points: &[Vec<f64>], q: &[f64], diagonal: f64) -> Vec<f64> {
        (0..points.len())
            .map(|i| {
                let r = distance(&points[i], q);
                let radius = 0.5
                    * (0..points.len())
                        .filter(|&j| j != i)
                        .map(|j| distance(&points[i], &points[j]))
                        .fold(f64::INFINITY, f64::min);
                let bump = if r < radius {
                    (1.0 - (r / radius).powi(2)).powi(3)
                } else {
                    0.0
                };
                (-r * r / 2.0).exp() + diagonal * bump
            })
            .collect()
    }

    /// The softplus data space written out from docs/DESIGN.md §2, independently of gp-core.
    pub mod softplus {
        /// τ per value of Z (physical rows): `fraction` × the median over the materials, as the
        /// f32 a model stores.
        pub fn scales(z: &[Vec<f64>], fraction: f64) -> Vec<f64> {
            let n = z.len();
            (0..z[0].len())
                .map(|k| {
                    let mut col: Vec<f64> = z.iter().map(|r| r[k]).collect();
                    col.sort_by(f64::total_cmp);
                    let median = if n % 2 == 1 {
                        col[n / 2]
                    } else {
                        0.5 * (col[n / 2 - 1] + col[n / 2])
                    };
                    (fraction * median).max(1e-9) as f32 as f64
                })
                .collect()
        }

        fn floor(t: f64) -> f64 {
            t / (1u64 << 20) as f64
        }

        /// ρ → y = τ ln(e^{ρ/τ} − 1), ρ floored at τ·2⁻²⁰.
        pub fn forward(r: f64, t: f64) -> f64 {
            let r = r.max(floor(t));
            if r / t > 30.0 {
                r
            } else {
                t * ((r / t).exp() - 1.0).ln()
            }
        }

        /// y → ρ = τ ln(1 + e^{y/τ}), snapped to 0 at the floor.
        pub fn inverse(y: f64, t: f64) -> f64 {
            let r = if y / t > 30.0 {
                y
            } else {
                t * (1.0 + (y / t).exp()).ln()
            };
            if r <= floor(t) * (1.0 + 1.0 / 1024.0) {
                0.0
            } else {
                r
            }
        }
    }

    /// G = Zc Zcᵀ by the definition.
    pub fn dense_gram(z: &[Vec<f64>]) -> Vec<f64> {
        let n = z.len();
        let d = z[0].len();
        let mu: Vec<f64> = (0..d)
            .map(|k| z.iter().map(|r| r[k]).sum::<f64>() / n as f64)
            .collect();
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                g[i * n + j] = (0..d).map(|k| (z[i][k] - mu[k]) * (z[j][k] - mu[k])).sum();
            }
        }
        g
    }

    /// LU with partial pivoting: (log |det A|, A⁻¹ B) for square A (n × n) and B (n × m), row-major.
    pub fn lu_logdet_solve(a: &[f64], b: &[f64], n: usize, m: usize) -> (f64, Vec<f64>) {
        let mut a = a.to_vec();
        let mut b = b.to_vec();
        let mut logdet = 0.0;
        for col in 0..n {
            let p = (col..n)
                .max_by(|&x, &y| a[x * n + col].abs().total_cmp(&a[y * n + col].abs()))
                .unwrap();
            for k in 0..n {
                a.swap(col * n + k, p * n + k);
            }
            for k in 0..m {
                b.swap(col * m + k, p * m + k);
            }
            let piv = a[col * n + col];
            logdet += piv.abs().ln();
            for r in col + 1..n {
                let f = a[r * n + col] / piv;
                for k in col..n {
                    a[r * n + k] -= f * a[col * n + k];
                }
                for k in 0..m {
                    b[r * m + k] -= f * b[col * m + k];
                }
            }
        }
        for col in (0..n).rev() {
            for k in 0..m {
                let s: f64 = (col + 1..n).map(|j| a[col * n + j] * b[j * m + k]).sum();
                b[col * m + k] = (b[col * m + k] - s) / a[col * n + col];
            }
        }
        (logdet, b)
    }

    /// L(X) by the definition, with LU for log|K| and K⁻¹G.
    pub fn dense_log_likelihood(
        g: &[f64],
        n: usize,
        d: usize,
        x: &[f64],
        dim: usize,
        diagonal: f64,
    ) -> f64 {
        let mut k = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let r2: f64 = (0..dim)
                    .map(|c| (x[i * dim + c] - x[j * dim + c]).powi(2))
                    .sum();
                k[i * n + j] = (-r2 / 2.0).exp() + if i == j { diagonal } else { 0.0 };
            }
        }
        let (logdet, kinv_g) = lu_logdet_solve(&k, g, n, n);
        let trace: f64 = (0..n).map(|i| kinv_g[i * n + i]).sum();
        let d = d as f64;
        -d / 2.0 * logdet - trace / 2.0 - n as f64 * d / 2.0 * (2.0 * std::f64::consts::PI).ln()
    }
}

/// `count` half/difference configurations spread over θh, θd ∈ [0, max_theta) and all azimuths
/// (a fixed low-discrepancy sequence: deterministic, no RNG).
pub fn spread_half_diffs(count: usize, max_theta: f64) -> Vec<HalfDiff> {
    (0..count)
        .map(|k| {
            let k = k as f64;
            HalfDiff {
                theta_h: (k * 0.618).fract() * max_theta,
                phi_h: (k * 0.414).fract() * 6.0,
                theta_d: (k * 0.732).fract() * max_theta,
                phi_d: (k * 0.236).fract() * 6.0 - 3.0,
            }
        })
        .collect()
}

/// [`spread_half_diffs`] as f32 direction pairs (ωi, ωo), in the order `to_directions` gives
/// them (a lookup takes them the other way round: `eval(wo, wi)`).
pub fn spread_pairs(count: usize, max_theta: f64) -> Vec<([f32; 3], [f32; 3])> {
    spread_half_diffs(count, max_theta)
        .into_iter()
        .map(|hd| {
            let (wi, wo) = hd.to_directions();
            (wi.map(|v| v as f32), wo.map(|v| v as f32))
        })
        .collect()
}

/// A synthetic database (as [`database`]) fitted with `opts` into `<folder>/m.gpb`:
/// (folder, tables, model bytes).
pub fn fitted(
    tag: &str,
    count: usize,
    resolution: &str,
    opts: FitOptions,
) -> (PathBuf, Vec<PathBuf>, Vec<u8>) {
    let (dir, paths) = database(tag, count, resolution);
    let model = dir.join("m.gpb");
    fit_to_file(&[dir.join("db")], &model, &opts, &Progress::hidden()).expect("fit succeeds");
    let bytes = std::fs::read(&model).expect("model was written");
    (dir, paths, bytes)
}

/// Material `i`'s latent point.
pub fn latent_of(model: &Model<'_>, i: usize) -> Vec<f64> {
    model.latent_point(i).expect("index in range").to_vec()
}

/// `ln Γ(x)` for x > 0 (Lanczos, g = 7, 9 terms: about 15 digits).
pub fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection.
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The χ² distribution's survival function `P(X ≥ stat)` with `dof` degrees of freedom: the
/// regularised upper incomplete gamma `Q(dof/2, stat/2)`, by its series below `a + 1` and its
/// continued fraction above (Numerical Recipes §6.2).
pub fn chi_square_sf(stat: f64, dof: f64) -> f64 {
    let (a, x) = (dof / 2.0, stat / 2.0);
    if x <= 0.0 {
        return 1.0;
    }
    let front = (-x + a * x.ln() - ln_gamma(a)).exp();
    if x < a + 1.0 {
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        for _ in 0..10_000 {
            n += 1.0;
            term *= x / n;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        (1.0 - sum * front).max(0.0)
    } else {
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < tiny {
                d = tiny;
            }
            c = b + an / c;
            if c.abs() < tiny {
                c = tiny;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        front * h
    }
}

#[cfg(test)]
mod tests {
    /// Against printed χ² tables (upper 5 % and 1 % points).
    #[test]
    fn chi_square_sf_matches_the_tables() {
        for (stat, dof, p) in [
            (3.841_459, 1.0, 0.05),
            (6.634_897, 1.0, 0.01),
            (18.307_04, 10.0, 0.05),
            (124.342_1, 100.0, 0.05),
            (135.806_7, 100.0, 0.01),
        ] {
            let got = super::chi_square_sf(stat, dof);
            assert!((got - p).abs() < 1e-5, "{stat} {dof}: {got}");
        }
        // A large statistic is improbable, a small one certain.
        assert!(super::chi_square_sf(2000.0, 799.0) < 1e-60);
        assert!(super::chi_square_sf(100.0, 799.0) > 1.0 - 1e-12);
    }
}
