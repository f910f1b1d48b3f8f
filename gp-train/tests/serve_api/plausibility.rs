//! Negative energy and albedo excess against recomputations from the input files.

use crate::*;

#[test]
fn negative_energy_is_the_linear_models_own_negative_share_and_zero_in_softplus() {
    let f = fixture("serve-api-energy", 2, "linear");
    let points = latents(&f.summary);
    let names = names(&f.summary);
    let tables: Vec<MerlFile> = names.iter().map(|n| input_table(&f.tables, n)).collect();
    let shape = tables[0].shape;
    let delta = nugget(&f.model);
    // Between two unlike materials, and beyond one (extrapolation goes negative sooner).
    let mut some_negative = false;
    for (i, j, t) in [(0, 3, 0.5), (1, 2, 1.4), (4, 6, -0.6)] {
        let x = midpoint(&points[i], &points[j], t);
        let (w, _) = dense_gp(&points, delta, &x);
        // m(x) = μ + Σ wᵢ (zᵢ − μ) over the bins every input measured, from the files.
        let (mut negative, mut total) = (0.0, 0.0);
        for b in 0..shape.bins() {
            let cc = gp_train::fit::gram::cosine_weight(shape, b);
            let physical =
                |m: &MerlFile, c: usize| m.values[c * shape.bins() + b] * gp_core::MERL_SCALES[c];
            if (0..3).any(|c| tables.iter().any(|m| physical(m, c) < 0.0)) {
                continue;
            }
            for c in 0..3 {
                let mean = tables.iter().map(|m| physical(m, c)).sum::<f64>() / tables.len() as f64;
                let rho = mean
                    + tables
                        .iter()
                        .zip(&w)
                        .map(|(m, wi)| wi * (physical(m, c) - mean))
                        .sum::<f64>();
                total += rho * rho * cc;
                negative += rho.min(0.0).powi(2) * cc;
            }
        }
        let expected = negative / total;
        let got = ok(get(
            f.server.addr,
            &format!("/api/material?latent={}", text(&x)),
        ))
        .json()["negative_energy"]
            .as_f64()
            .unwrap();
        assert!(
            (got - expected).abs() <= 1e-4 * expected + 1e-9,
            "at {x:?}: {got} vs {expected}"
        );
        some_negative |= expected > 1e-6;
    }
    assert!(
        some_negative,
        "no probe point had negative energy: the test shows nothing"
    );
    // The albedo layer: the interpolated albedo recomputed from the files (linear space: the
    // albedo of m(x) is μ_A + Σ wᵢ (Aᵢ − μ_A)) over the brightest contributor's, minus 1.
    let albedo: Vec<Vec<f64>> = tables
        .iter()
        .map(|m| {
            let brdf = TableBrdf::new(m.table(), Interpolation::Nearest);
            (0..16)
                .flat_map(|t| {
                    let theta = (t as f64 + 0.5) * std::f64::consts::FRAC_PI_2 / 16.0;
                    directional_albedo(&brdf, theta, gp_train::brdf::albedo::Quadrature::STANDARD)
                })
                .collect()
        })
        .collect();
    let brightest = |a: &[f64]| a.iter().copied().fold(0.0f64, f64::max);
    let mut some_excess = false;
    let probes = (0..8).flat_map(|i| {
        [
            (i, (i + 3) % 8, 0.5),
            (i, (i + 1) % 8, 1.3),
            (i, (i + 5) % 8, -0.4),
        ]
    });
    for (i, j, t) in probes {
        let x = midpoint(&points[i], &points[j], t);
        let (w, _) = dense_gp(&points, delta, &x);
        let here: Vec<f64> = (0..48)
            .map(|k| {
                let mean = albedo.iter().map(|a| a[k]).sum::<f64>() / albedo.len() as f64;
                mean + albedo
                    .iter()
                    .zip(&w)
                    .map(|(a, wi)| wi * (a[k] - mean))
                    .sum::<f64>()
            })
            .collect();
        let contributors = (0..w.len())
            .filter(|&k| w[k].abs() >= 0.05)
            .map(|k| brightest(&albedo[k]))
            .fold(0.0f64, f64::max);
        let expected = (brightest(&here) / contributors - 1.0).max(0.0);
        // On a 2 × 2 grid over [x₀ − ½, x₀ + 3/2] × [x₁ − 3/2, x₁ + ½], cell (0, 0) is at x.
        let field = ok(get(
            f.server.addr,
            &format!(
                "/api/field?latent={}&axes=x1,x2&extent={},{},{},{}&n=2&layer=albedo_excess",
                text(&x),
                x[0] - 0.5,
                x[0] + 1.5,
                x[1] - 1.5,
                x[1] + 0.5
            ),
        ))
        .json();
        let got = field["values"][0].as_f64().unwrap();
        assert!(
            (got - expected).abs() <= 1e-4 * (1.0 + expected),
            "albedo excess at {x:?}: {got} vs {expected}"
        );
        some_excess |= expected > 1e-3;
    }
    assert!(
        some_excess,
        "no probe point rose above its contributors: the test shows nothing"
    );
    let soft = fixture("serve-api-energy-soft", 2, "softplus");
    let p = latents(&soft.summary);
    let x = midpoint(&p[1], &p[2], 1.4);
    let m = ok(get(
        soft.server.addr,
        &format!("/api/material?latent={}", text(&x)),
    ))
    .json();
    assert_eq!(m["negative_energy"].as_f64(), Some(0.0));
}
