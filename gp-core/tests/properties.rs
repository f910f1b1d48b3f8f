//! Property tests on random directions: the geometry and lookups never produce NaN or infinity,
//! indices stay in range, and angles survive a round trip through directions.

use std::f64::consts::{FRAC_PI_2, PI};

use gp_core::{HalfDiff, Interpolation, MerlTable, TableShape, MERL_SCALES};
use proptest::prelude::*;

/// Any finite vector, including tiny, huge, axis-aligned and grazing ones.
fn direction() -> impl Strategy<Value = [f64; 3]> {
    let component = prop_oneof![
        4 => -1.0f64..1.0,
        1 => Just(0.0),
        1 => -1e-300f64..1e-300,
        1 => -1e300f64..1e300,
        1 => prop::num::f64::ANY,
    ];
    [component.clone(), component.clone(), component]
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(2.0 * PI);
    d.min(2.0 * PI - d)
}

proptest! {
    // About half of random half/diff configurations put a direction below the horizon.
    #![proptest_config(ProptestConfig {
        cases: 4000,
        max_global_rejects: 100_000,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn geometry_never_yields_non_finite(wi in direction(), wo in direction()) {
        if let Ok(hd) = HalfDiff::from_directions(wi, wo) {
            prop_assert!(hd.theta_h.is_finite() && hd.phi_h.is_finite());
            prop_assert!(hd.theta_d.is_finite() && hd.phi_d.is_finite());
            prop_assert!((0.0..=FRAC_PI_2).contains(&hd.theta_h));
            prop_assert!((0.0..=FRAC_PI_2 + 1e-12).contains(&hd.theta_d));
            prop_assert!((-PI..=PI).contains(&hd.phi_d));
        }
    }

    #[test]
    fn indices_in_range_and_values_finite(
        wi in direction(), wo in direction(),
        th in 1u32..20, td in 1u32..20, pd in 1u32..40,
    ) {
        let shape = TableShape::new(th, td, pd, 3).unwrap();
        let data: Vec<f64> = (0..shape.values()).map(|i| (i % 7) as f64 - 1.0).collect();
        let table = MerlTable::new(shape, MERL_SCALES, &data).unwrap();
        if let Ok(hd) = HalfDiff::from_directions(wi, wo) {
            let b = shape.bin_of(&hd);
            prop_assert!(b.theta_h < th && b.theta_d < td && b.phi_d < pd);
        }
        for interp in [Interpolation::Nearest, Interpolation::Trilinear] {
            let v = table.eval(wo, wi, interp);
            prop_assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{v:?}");
        }
    }

    #[test]
    fn half_diff_round_trip(
        theta_h in 0.0f64..FRAC_PI_2, phi_h in -PI..PI,
        theta_d in 0.0f64..FRAC_PI_2, phi_d in -PI..PI,
    ) {
        let hd = HalfDiff { theta_h, phi_h, theta_d, phi_d };
        let (wi, wo) = hd.to_directions();
        prop_assert!(((wi[0]*wi[0] + wi[1]*wi[1] + wi[2]*wi[2]) - 1.0).abs() < 1e-12);
        // Only configurations with both directions above the horizon can be looked up.
        prop_assume!(wi[2] > 1e-9 && wo[2] > 1e-9);
        let back = HalfDiff::from_directions(wi, wo).unwrap();
        prop_assert!((back.theta_h - theta_h).abs() < 1e-5);
        prop_assert!((back.theta_d - theta_d).abs() < 1e-5);
        // Azimuths are defined only away from their poles.
        if theta_h > 1e-4 {
            prop_assert!(angle_diff(back.phi_h, phi_h) < 1e-5, "{back:?}");
        }
        if theta_d > 1e-4 {
            prop_assert!(angle_diff(back.phi_d, phi_d) < 1e-5, "{back:?}");
        }
    }
}
