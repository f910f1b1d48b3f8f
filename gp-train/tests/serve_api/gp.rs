//! Weights and σ against a dense GP; albedo and the lobe against the input tables.

use crate::*;

#[test]
fn weights_and_sigma_match_a_dense_recomputation_and_sigma_grows_away_from_the_data() {
    let f = fixture("serve-api-gp", 2, "softplus");
    let points = latents(&f.summary);
    let names = names(&f.summary);
    let delta = nugget(&f.model);
    let material = |x: &[f64]| {
        ok(get(
            f.server.addr,
            &format!("/api/material?latent={}", text(x)),
        ))
        .json()
    };
    // At a training point: weights e_i, σ = 0.
    for i in [0, 5] {
        let m = material(&points[i]);
        assert_eq!(m["weights"][0]["name"], Value::from(names[i].as_str()));
        assert_eq!(m["weights"][0]["weight"].as_f64(), Some(1.0));
        assert_eq!(m["weights"][1]["weight"].as_f64(), Some(0.0));
        assert!(m["sigma"].as_f64().unwrap() < 1e-6, "{}", m["sigma"]);
        assert_eq!(m["nearest"][0]["distance"].as_f64(), Some(0.0));
    }
    // Away from them: the dense GP's weights and σ.
    // Outside every nugget bump: |x − xᵢ| ≥ ½ minⱼ |xᵢ − xⱼ| for every i.
    let dist = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(p, q)| (p - q).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    let far_from_all = |x: &[f64]| {
        points.iter().all(|p| {
            let nearest = points
                .iter()
                .filter(|q| *q != p)
                .map(|q| dist(p, q))
                .fold(f64::INFINITY, f64::min);
            dist(p, x) >= 0.5 * nearest
        })
    };
    let mut checked = 0;
    for (i, j, t) in [
        (0, 3, 0.5),
        (1, 6, 0.3),
        (2, 7, 0.6),
        (4, 5, 0.5),
        (0, 7, 1.6),
    ] {
        let x = midpoint(&points[i], &points[j], t);
        if !far_from_all(&x) {
            continue;
        }
        let (w, sigma2) = dense_gp(&points, delta, &x);
        let m = material(&x);
        assert!(
            (m["sigma"].as_f64().unwrap() - sigma2.sqrt()).abs() < 1e-6,
            "σ at {x:?}"
        );
        for listed in m["weights"].as_array().unwrap() {
            let k = listed["index"].as_u64().unwrap() as usize;
            let got = listed["weight"].as_f64().unwrap();
            assert!(
                (got - w[k]).abs() < 1e-6 * (1.0 + w[k].abs()),
                "w[{k}] {got} vs {}",
                w[k]
            );
        }
        checked += 1;
    }
    assert!(
        checked >= 2,
        "too few probe points away from the training points"
    );
    // σ grows along a ray leaving the data, and tends to 1.
    let centre: Vec<f64> = f.summary["center"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let outward: Vec<f64> = points[0].iter().zip(&centre).map(|(p, c)| p - c).collect();
    let norm = outward.iter().map(|v| v * v).sum::<f64>().sqrt();
    let sigmas: Vec<f64> = [0.0, 0.5, 1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|s| {
            let x: Vec<f64> = points[0]
                .iter()
                .zip(&outward)
                .map(|(p, o)| p + s * o / norm)
                .collect();
            material(&x)["sigma"].as_f64().unwrap()
        })
        .collect();
    assert!(sigmas.windows(2).all(|w| w[1] > w[0]), "{sigmas:?}");
    assert!(sigmas[5] > 0.999, "{sigmas:?}");
    // The map layer gives the same σ on its grid.
    let (u0, u1, v0, v1) = (-1.0, 1.0, -0.5, 0.5);
    let field = ok(get(
        f.server.addr,
        &format!(
            "/api/field?latent={}&axes=x1,x2&extent={u0},{u1},{v0},{v1}&n=4",
            text(&points[0])
        ),
    ))
    .json();
    let values = field["values"].as_array().unwrap();
    assert_eq!(values.len(), 16);
    for (c, value) in values.iter().enumerate() {
        let (i, j) = (c % 4, c / 4);
        let x = [u0 + (i as f64 + 0.5) * 0.5, v1 - (j as f64 + 0.5) * 0.25];
        let expected = material(&x)["sigma"].as_f64().unwrap();
        assert!(
            (value.as_f64().unwrap() - expected).abs() < 1e-12,
            "cell {c}"
        );
    }
}

#[test]
fn albedo_and_lobe_at_a_training_point_are_its_input_table_s() {
    let f = fixture("serve-api-albedo", 2, "softplus");
    let points = latents(&f.summary);
    let names = names(&f.summary);
    for i in [0, 3] {
        let table = input_table(&f.tables, &names[i]);
        let brdf = TableBrdf::new(table.table(), Interpolation::Trilinear);
        let m = ok(get(
            f.server.addr,
            &format!("/api/material?latent={}", text(&points[i])),
        ))
        .json();
        let angles = m["albedo_theta_o"].as_array().unwrap();
        assert_eq!(angles.len(), 16);
        for (k, theta) in angles.iter().enumerate() {
            let theta = theta.as_f64().unwrap();
            assert!((theta - (k as f64 + 0.5) * 90.0 / 16.0).abs() < 1e-12);
            let expected = directional_albedo(&brdf, theta.to_radians(), ALBEDO_QUADRATURE);
            for c in 0..3 {
                let got = m["albedo"][k][c].as_f64().unwrap();
                assert!(
                    (got - expected[c]).abs() <= 1e-4 * expected[c].abs() + 1e-7,
                    "{}: albedo at θo {theta}, channel {c}: {got} vs {}",
                    names[i],
                    expected[c]
                );
            }
        }
        let lobe = ok(get(
            f.server.addr,
            &format!("/api/lobe?latent={}&theta_i=35", text(&points[i])),
        ))
        .json();
        let thetas = lobe["theta_o"].as_array().unwrap();
        assert_eq!(thetas.len(), 179);
        let wi = [-(35f64.to_radians().sin()), 0.0, 35f64.to_radians().cos()];
        for (k, t) in thetas.iter().enumerate() {
            let t = t.as_f64().unwrap().to_radians();
            let expected = gp_core::Brdf::eval_f64(&brdf, [t.sin(), 0.0, t.cos()], wi);
            for c in 0..3 {
                let got = lobe["rgb"][k][c].as_f64().unwrap();
                assert!(
                    (got - expected[c]).abs() <= 1e-4 * expected[c].abs() + 1e-7,
                    "lobe at θo {t}: {got} vs {}",
                    expected[c]
                );
            }
        }
    }
}
