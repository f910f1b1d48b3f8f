//! The synthetic database against physics: every material is reciprocal, non-negative and
//! energy-conserving, checked independently of the generator (its own energy normalisation uses
//! a coarser quadrature of the analytic BRDF; here the written tables are integrated), and the
//! files are deterministic for a seed.

use gp_core::{Interpolation, TableBrdf, TableShape};
use gp_train::brdf::albedo::{directional_albedo, Quadrature};
use gp_train::io::merl::MerlFile;
use gp_train::progress::Progress;
use gp_train::synth::{generate, material, MaterialParams, MAX_ALBEDO};

fn sph(theta: f64, phi: f64) -> [f64; 3] {
    [
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    ]
}

#[test]
fn every_family_is_reciprocal_and_non_negative() {
    for index in 0..36 {
        let p = MaterialParams::draw(3, index);
        for k in 0..500 {
            let t = k as f64;
            let wi = sph(
                (t * 0.618).fract() * 1.56,
                (t * 0.414).fract() * std::f64::consts::TAU,
            );
            let wo = sph(
                (t * 0.732).fract() * 1.56,
                (t * 0.236).fract() * std::f64::consts::TAU,
            );
            let a = p.eval(wo, wi);
            let b = p.eval(wi, wo);
            for c in 0..3 {
                assert!(a[c].is_finite() && a[c] >= 0.0, "{}: {a:?}", p.family);
                assert!(
                    (a[c] - b[c]).abs() <= 1e-12 * a[c].abs(),
                    "{} not reciprocal",
                    p.family
                );
            }
        }
    }
}

/// Albedo of a written table (nearest lookups), integrated over half vectors at 4x the
/// generator's resolution, for ωo from 0° to 85°.
fn table_max_albedo(m: &MerlFile) -> f64 {
    let t = TableBrdf::new(m.table(), Interpolation::Trilinear);
    let q = Quadrature {
        theta_steps: 4 * Quadrature::STANDARD.theta_steps,
        phi_steps: 2 * Quadrature::STANDARD.phi_steps,
    };
    (0..18)
        .map(|k| {
            let a = directional_albedo(&t, (5.0 * k as f64).to_radians(), q);
            a.into_iter().fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn tables_are_energy_conserving_non_negative_and_reciprocal() {
    let shape = gp_core::MERL_SHAPE;
    let db = generate(12, 5, shape);
    for m in &db {
        let bins = shape.bins();
        for b in 0..bins {
            let missing = m.table.values[b] < 0.0;
            for c in 1..3 {
                // A bin is missing in every channel or in none; present values are ≥ 0.
                assert_eq!(m.table.values[c * bins + b] < 0.0, missing, "{}", m.name);
            }
        }
        let albedo = table_max_albedo(&m.table);
        eprintln!("{}: max directional albedo {albedo:.4}", m.name);
        assert!(albedo <= 1.0, "{}: albedo {albedo}", m.name);
        assert!(albedo > 0.01, "{}: reflects nothing", m.name);
        // Reciprocity of the tabulated table through lookups.
        let t = m.table.table();
        for hd in gpbrdf_tests::spread_half_diffs(200, 1.2) {
            let (wi, wo) = hd.to_directions();
            let a = t.eval(wo, wi, Interpolation::Trilinear);
            let b = t.eval(wi, wo, Interpolation::Trilinear);
            for c in 0..3 {
                assert!(
                    (a[c] - b[c]).abs() <= 1e-9 * a[c].abs().max(1e-9),
                    "{}",
                    m.name
                );
            }
        }
    }
}

#[test]
fn analytic_albedo_is_bounded_and_normalised_materials_sit_at_the_bound() {
    // 4x finer quadrature than the generator's, over more outgoing angles.
    let q = Quadrature {
        theta_steps: 4 * Quadrature::STANDARD.theta_steps,
        phi_steps: 2 * Quadrature::STANDARD.phi_steps,
    };
    let angles: Vec<f64> = (0..30)
        .map(|k| (3.0 * k as f64).to_radians())
        .chain([89.5f64.to_radians()])
        .collect();
    let mut scaled = 0;
    for index in 0..30 {
        let p = MaterialParams::draw(11, index);
        let albedo = angles
            .iter()
            .map(|&t| directional_albedo(&p, t, q).into_iter().fold(0.0, f64::max))
            .fold(0.0, f64::max);
        assert!(albedo <= 1.0, "{}: albedo {albedo}", p.label());
        assert!(p.energy_scale > 0.0 && p.energy_scale <= 1.0);
        if p.energy_scale < 1.0 {
            scaled += 1;
            // Scaled exactly onto the bound (up to the two quadratures' difference).
            assert!(
                (albedo - MAX_ALBEDO).abs() < 0.01,
                "{}: {albedo}",
                p.label()
            );
        }
    }
    // Some families (coated metals, bright plastics) do exceed the bound before scaling.
    assert!(scaled > 0, "normalisation never exercised");
}

#[test]
fn same_seed_same_bytes_other_seed_other_materials() {
    let shape = TableShape::new(8, 8, 16, 3).unwrap();
    let dir = gpbrdf_tests::scratch_dir("synth");
    let a = dir.join("a");
    let b = dir.join("b");
    let pa = gp_train::synth::write_database(&a, 7, 42, shape, &Progress::hidden()).unwrap();
    let pb = gp_train::synth::write_database(&b, 7, 42, shape, &Progress::hidden()).unwrap();
    for (x, y) in pa.iter().zip(&pb) {
        assert_eq!(std::fs::read(x).unwrap(), std::fs::read(y).unwrap());
    }
    let ja = std::fs::read_to_string(a.join("materials.json")).unwrap();
    assert_eq!(
        ja,
        std::fs::read_to_string(b.join("materials.json")).unwrap()
    );
    let json: serde_json::Value = serde_json::from_str(&ja).unwrap();
    let names: Vec<&String> = json["materials"].as_object().unwrap().keys().collect();
    assert_eq!(names.len(), 7);
    for p in &pa {
        let stem = p.file_stem().unwrap().to_str().unwrap();
        assert!(
            json["materials"][stem]["family"].is_string(),
            "{stem} not in materials.json"
        );
    }
    assert_ne!(material(42, 3, shape).table, material(43, 3, shape).table);
    std::fs::remove_dir_all(&dir).unwrap();
}
