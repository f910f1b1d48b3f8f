//! The cheaper nearest-bin geometry (`IsotropicAngles::from_directions`, f32 arc tangents)
//! against the MERL reference reader's own formulas, written out here in f64 as BRDFRead.cpp
//! has them: the half vector's θh = acos(hz) and φh = atan2, ωi rotated by −φh about the
//! normal and by −θh about the binormal with cos/sin, then θd = acos, φd = atan2. Bins may
//! differ only where the reference angle lies within 1e-6 rad of a bin edge (φd also where
//! θd is, at θd = 0, where φd is undefined); the test counts those pairs.

use core::f64::consts::{FRAC_PI_2, PI};
use gp_core::MERL_SHAPE;

/// The reference (θh, θd, φd) of a direction pair.
fn reference_angles(wi: [f64; 3], wo: [f64; 3]) -> [f64; 3] {
    let n = |v: [f64; 3]| {
        let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / l, v[1] / l, v[2] / l]
    };
    let (wi, wo) = (n(wi), n(wo));
    let h = n([wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]]);
    let theta_h = h[2].clamp(-1.0, 1.0).acos();
    let phi_h = h[1].atan2(h[0]);
    // rotate_vector(wi, normal, −φh), then rotate_vector(·, binormal, −θh).
    let (c, s) = ((-phi_h).cos(), (-phi_h).sin());
    let t = [wi[0] * c - wi[1] * s, wi[0] * s + wi[1] * c, wi[2]];
    let (c, s) = ((-theta_h).cos(), (-theta_h).sin());
    let d = [t[0] * c + t[2] * s, t[1], -t[0] * s + t[2] * c];
    [theta_h, d[2].clamp(-1.0, 1.0).acos(), d[1].atan2(d[0])]
}

/// The reference index rules (MERL_SHAPE: 90 × 90 × 180).
fn reference_bin([theta_h, theta_d, phi_d]: [f64; 3]) -> [u32; 3] {
    let ith = if theta_h <= 0.0 {
        0
    } else {
        ((theta_h / FRAC_PI_2 * 90.0 * 90.0).sqrt() as i64).clamp(0, 89)
    };
    let itd = ((theta_d / FRAC_PI_2 * 90.0) as i64).clamp(0, 89);
    let phi = if phi_d < 0.0 { phi_d + PI } else { phi_d };
    let ipd = ((phi / PI * 180.0) as i64).clamp(0, 179);
    [ith as u32, itd as u32, ipd as u32]
}

/// Distance in radians from each reference angle to its nearest bin edge.
fn edge_distance([theta_h, theta_d, phi_d]: [f64; 3]) -> [f64; 3] {
    let u = (theta_h.max(0.0) / FRAC_PI_2).sqrt() * 90.0;
    let (lo, hi) = (u.floor(), u.floor() + 1.0);
    let edge = |k: f64| (k / 90.0).powi(2) * FRAC_PI_2;
    let dh = (theta_h - edge(lo)).abs().min((edge(hi) - theta_h).abs());
    let step_d = FRAC_PI_2 / 90.0;
    let dd = {
        let r = theta_d.rem_euclid(step_d);
        r.min(step_d - r)
    };
    let step_p = PI / 180.0;
    let dp = {
        let r = phi_d.rem_euclid(step_p);
        r.min(step_p - r)
    };
    [dh, dd, dp]
}

/// A deterministic generator of f32 directions above the horizon.
struct Directions(u64);

impl Directions {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn hemisphere(&mut self) -> [f64; 3] {
        let z = self.uniform().max(1e-4);
        let phi = 2.0 * PI * self.uniform();
        let r = (1.0 - z * z).max(0.0).sqrt();
        [r * phi.cos(), r * phi.sin(), z]
    }
}

#[test]
fn fast_bins_match_the_reference() {
    let shape = MERL_SHAPE;
    let mut dirs = Directions(7);
    let (mut pairs, mut differing) = (0usize, 0usize);
    for k in 0..400_000 {
        let wi = dirs.hemisphere();
        // A third uniform, a third near the mirror direction (θh ≈ 0, the finest bins), a
        // third near retro-reflection (θd ≈ 0, where φd is ill-conditioned).
        let wo = match k % 3 {
            0 => dirs.hemisphere(),
            1 => {
                let e = 1e-3 * dirs.uniform();
                [-wi[0] + e, -wi[1] - e, wi[2] + e]
            }
            _ => {
                let e = 1e-3 * dirs.uniform();
                [wi[0] + e, wi[1] - e, wi[2] + e]
            }
        };
        let (wi, wo) = (wi.map(|v| v as f32), wo.map(|v| v as f32));
        if wo[2] <= 0.0 {
            continue;
        }
        let angles = reference_angles(wi.map(f64::from), wo.map(f64::from));
        let want = reference_bin(angles);
        let got = shape.bin_at(shape.nearest_offset(wi, wo).expect("above the horizon"));
        pairs += 1;
        let got = [got.theta_h, got.theta_d, got.phi_d];
        if got != want {
            differing += 1;
            let mut near = edge_distance(angles);
            // At θd = 0 every φd is the same configuration (ωi = ωo): its φd is undefined, and
            // θd is at its lower edge.
            if angles[1] <= 1e-6 {
                near[2] = 0.0;
            }
            for c in 0..3 {
                assert!(
                    got[c] == want[c] || near[c] <= 1e-6,
                    "pair {k}: bin {got:?} against the reference's {want:?}, angles {angles:?}, \
                     {:.2e} rad from an edge",
                    near[c]
                );
            }
        }
    }
    eprintln!("{differing} of {pairs} pairs in another bin than the reference's, each within 1e-6 rad of an edge");
    assert!(differing * 10_000 <= pairs, "{differing} of {pairs}");
}

#[test]
fn fast_angles_reject_what_the_f64_path_rejects() {
    let shape = MERL_SHAPE;
    for (wi, wo) in [
        ([0.0, 0.0, -1.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([f32::NAN, 0.0, 1.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 1.0], [f32::INFINITY, 0.0, 1.0]),
        ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
    ] {
        assert_eq!(shape.nearest_offset(wi, wo), None, "{wi:?} {wo:?}");
    }
    // Huge and tiny (normal) vectors are normalised first.
    let a = shape.nearest_offset([3e30, 0.0, 4e30], [0.0, 1e-30, 1e-30]);
    let b = shape.nearest_offset([0.6, 0.0, 0.8], [0.0, 0.6, 0.6]);
    assert_eq!(a, b);
}
