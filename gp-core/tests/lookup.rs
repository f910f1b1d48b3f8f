//! Lookups against independent truth: hand-computed bins, closed-form interpolation, and the
//! symmetries every isotropic BRDF has (reciprocity, rotation about the normal).

use std::f64::consts::{FRAC_PI_2, PI};

use gp_core::{BinIndex, HalfDiff, Interpolation, MerlTable, TableShape, MERL_SCALES, MERL_SHAPE};

fn sph(theta: f64, phi: f64) -> [f64; 3] {
    [
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    ]
}

/// A table whose stored value is (bin offset + 1) in every channel: a lookup tells its bin.
fn index_table(shape: TableShape) -> Vec<f64> {
    let bins = shape.bins();
    (0..3 * bins).map(|i| (i % bins) as f64 + 1.0).collect()
}

/// The bin of the lookup at (ωi, ωo), taken in the order the geometry states them (the lookup
/// itself takes ωo first).
fn bin_of_lookup(table: &MerlTable<'_>, wi: [f64; 3], wo: [f64; 3]) -> BinIndex {
    let red = table.eval(wo, wi, Interpolation::Nearest)[0];
    let offset = (red / MERL_SCALES[0]).round() as usize - 1;
    table.shape().bin_at(offset)
}

#[test]
fn hand_computed_bins() {
    let data = index_table(MERL_SHAPE);
    let table = MerlTable::new(MERL_SHAPE, MERL_SCALES, &data).unwrap();
    let up = [0.0, 0.0, 1.0];
    assert_eq!(
        bin_of_lookup(&table, up, up),
        BinIndex {
            theta_h: 0,
            theta_d: 0,
            phi_d: 0
        }
    );
    // ωi at θ = 51°, φ = 0 and ωo = normal: θh = θd = 25.5°, φd = 0.
    // ith = floor(sqrt(25.5/90) · 90) = floor(47.906) = 47, itd = floor(25.5) = 25, ipd = 0.
    let b = bin_of_lookup(&table, sph(51f64.to_radians(), 0.0), up);
    assert_eq!((b.theta_h, b.theta_d, b.phi_d), (47, 25, 0));
    // From chosen angles θh = 0.3, θd = 0.5, φd = 1.0 (φh = 0.4):
    // ith = floor(sqrt(0.3/(π/2))·90) = 39, itd = floor(0.5/(π/2)·90) = 28, ipd = floor(180/π) = 57.
    let hd = HalfDiff {
        theta_h: 0.3,
        phi_h: 0.4,
        theta_d: 0.5,
        phi_d: 1.0,
    };
    let (wi, wo) = hd.to_directions();
    let b = bin_of_lookup(&table, wi, wo);
    assert_eq!((b.theta_h, b.theta_d, b.phi_d), (39, 28, 57));
    // φd = −1 folds to π − 1: ipd = floor((π − 1)/π · 180) = 122.
    let (wi, wo) = HalfDiff { phi_d: -1.0, ..hd }.to_directions();
    assert_eq!(bin_of_lookup(&table, wi, wo).phi_d, 122);
}

#[test]
fn below_horizon_and_invalid_directions_are_zero() {
    let data = vec![1000.0; MERL_SHAPE.values()];
    let table = MerlTable::new(MERL_SHAPE, MERL_SCALES, &data).unwrap();
    let up = [0.0, 0.0, 1.0];
    for interp in [Interpolation::Nearest, Interpolation::Trilinear] {
        // (ωo, ωi): ωi below, ωo grazing, ωi not finite, ωi zero; and the same with ωo.
        assert_eq!(table.eval(up, [0.5, 0.0, -0.1], interp), [0.0; 3]);
        assert_eq!(table.eval([1.0, 0.0, 0.0], up, interp), [0.0; 3]);
        assert_eq!(table.eval(up, [f64::NAN; 3], interp), [0.0; 3]);
        assert_eq!(table.eval(up, [0.0; 3], interp), [0.0; 3]);
        assert_eq!(table.eval([0.5, 0.0, -0.1], up, interp), [0.0; 3]);
        assert_eq!(table.eval(up, [1.0, 0.0, 0.0], interp), [0.0; 3]);
        assert_eq!(table.eval([f64::NAN; 3], up, interp), [0.0; 3]);
        assert_eq!(table.eval([0.0; 3], up, interp), [0.0; 3]);
        assert!(table.eval(up, up, interp)[0] > 0.0);
    }
}

#[test]
fn missing_bins_are_never_returned_negative() {
    let shape = TableShape::new(4, 4, 8, 3).unwrap();
    let mut data = vec![-1.0; shape.values()];
    data[0] = 300.0; // red of bin (0,0,0) only
    let table = MerlTable::new(shape, MERL_SCALES, &data).unwrap();
    let up = [0.0, 0.0, 1.0];
    assert_eq!(
        table.eval(up, up, Interpolation::Nearest),
        [300.0 * MERL_SCALES[0], 0.0, 0.0]
    );
    // Trilinear next to bin (0,0,0): the only valid sample takes all the weight.
    let w = sph(0.05, 0.0);
    let v = table.eval(up, w, Interpolation::Trilinear);
    assert!(
        (v[0] - 0.2).abs() < 1e-12 && v[1] == 0.0 && v[2] == 0.0,
        "{v:?}"
    );
}

#[test]
fn trilinear_reproduces_samples_and_linear_functions() {
    let shape = TableShape::new(9, 7, 12, 3).unwrap();
    // Stored value linear in the sample coordinates (u, v) and constant in φd: trilinear must
    // reproduce a + b·u + c·v exactly at any interior point.
    let f = |u: f64, v: f64| 5.0 + 2.0 * u + 3.0 * v;
    let bins = shape.bins();
    let mut data = vec![0.0; 3 * bins];
    for b in 0..bins {
        let bi = shape.bin_at(b);
        for c in 0..3 {
            data[c * bins + b] = f(bi.theta_h as f64, bi.theta_d as f64);
        }
    }
    let table = MerlTable::new(shape, [1.0; 3], &data).unwrap();
    for &(u, v, w) in &[
        (0.0, 0.0, 0.0),
        (3.25, 2.5, 4.75),
        (7.9, 5.01, 11.6),
        (1.0, 6.0, 3.0),
    ] {
        let hd = HalfDiff {
            theta_h: (u / 9.0f64).powi(2) * FRAC_PI_2,
            phi_h: 0.0,
            theta_d: v / 7.0 * FRAC_PI_2,
            phi_d: w / 12.0 * PI,
        };
        let got = table.trilinear(&hd)[1];
        assert!(
            (got - f(u, v)).abs() < 1e-9,
            "({u},{v},{w}): {got} vs {}",
            f(u, v)
        );
    }
    // Beyond the last θ sample the value clamps; φd wraps from the last sample to the first.
    let mut data = vec![0.0; 3 * bins];
    for b in 0..bins {
        data[b] = if shape.bin_at(b).phi_d == 0 {
            12.0
        } else {
            0.0
        };
    }
    let table = MerlTable::new(shape, [1.0; 3], &data).unwrap();
    let hd = HalfDiff {
        theta_h: 0.2,
        phi_h: 0.0,
        theta_d: 0.3,
        phi_d: 11.5 / 12.0 * PI,
    };
    assert!((table.trilinear(&hd)[0] - 6.0).abs() < 1e-9);
}

fn lcg_table(shape: TableShape) -> Vec<f64> {
    let mut state = 0x1234_5678_9abc_def0u64;
    (0..shape.values())
        .map(|_| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 * 1000.0
        })
        .collect()
}

#[test]
fn reciprocity_and_rotation_invariance() {
    let data = lcg_table(MERL_SHAPE);
    let table = MerlTable::new(MERL_SHAPE, MERL_SCALES, &data).unwrap();
    let mut informative = 0;
    for i in 0..2000 {
        let t = i as f64;
        let wi = sph((t * 0.618).fract() * 1.5, (t * 0.414).fract() * 2.0 * PI);
        let wo = sph((t * 0.732).fract() * 1.5, (t * 0.236).fract() * 2.0 * PI);
        let rot = (t * 0.577).fract() * 2.0 * PI;
        let r = |w: [f64; 3]| {
            [
                w[0] * rot.cos() - w[1] * rot.sin(),
                w[0] * rot.sin() + w[1] * rot.cos(),
                w[2],
            ]
        };
        for interp in [Interpolation::Nearest, Interpolation::Trilinear] {
            let a = table.eval(wo, wi, interp);
            let b = table.eval(wi, wo, interp);
            let c = table.eval(r(wo), r(wi), interp);
            for ch in 0..3 {
                let tol = 1e-9 * a[ch].abs().max(1e-3);
                assert!(
                    (a[ch] - b[ch]).abs() <= tol,
                    "reciprocity {interp:?} {wi:?} {wo:?}"
                );
                assert!(
                    (a[ch] - c[ch]).abs() <= tol,
                    "rotation {interp:?} {wi:?} {wo:?}"
                );
            }
        }
        // A pair where both lookups are 0 (a missing bin) checks nothing.
        if table.eval(wo, wi, Interpolation::Nearest)[0] > 0.0 {
            informative += 1;
        }
    }
    assert!(
        informative >= 1900,
        "only {informative} of 2,000 pairs had a value"
    );
}
