//! NBRDF import against the networks themselves (`../shared/data/merl-nbrdf`, skipped cleanly
//! when absent): tabulated values equal a direct, independently written evaluation of each
//! network at the bin angles, and a known material looks as it should.

use std::path::Path;

use gp_core::{BinIndex, TableShape, MERL_SCALES};
use gp_train::brdf::nbrdf::{discover, NbrdfNetwork};
use gp_train::io::merl::MerlFile;
use gp_train::io::npy::read_npy;
use gp_train::progress::Progress;
use gpbrdf_tests::{nbrdf_dir, scratch_dir};

/// The network written out longhand, output-major loops (the importer's are input-major).
fn reference_eval(dir: &Path, name: &str, th: f64, td: f64, pd: f64) -> [f64; 3] {
    let load = |p: &str| read_npy(&dir.join(format!("{name}_{p}.npy"))).unwrap();
    let (fc1, b1, fc2, b2, fc3, b3) = (
        load("fc1"),
        load("b1"),
        load("fc2"),
        load("b2"),
        load("fc3"),
        load("b3"),
    );
    let h = b1.data.len();
    let x = [
        th.sin(),
        0.0,
        th.cos(),
        td.sin() * pd.cos(),
        td.sin() * pd.sin(),
        td.cos(),
    ];
    let layer = |input: &[f64], w: &[f64], b: &[f64], relu: bool| -> Vec<f64> {
        let n = b.len();
        (0..n)
            .map(|j| {
                let s: f64 = b[j]
                    + (0..input.len())
                        .map(|i| input[i] * w[i * n + j])
                        .sum::<f64>();
                if relu {
                    s.max(0.0)
                } else {
                    s
                }
            })
            .collect()
    };
    let a = layer(&x, &fc1.data, &b1.data, true);
    assert_eq!(a.len(), h);
    let a = layer(&a, &fc2.data, &b2.data, true);
    let y = layer(&a, &fc3.data, &b3.data, false);
    [0, 1, 2].map(|c| (y[c].exp() - 1.0).max(0.0))
}

#[test]
fn tabulation_matches_direct_network_evaluation() {
    let Some(dir) = nbrdf_dir() else { return };
    let names = discover(&dir).unwrap();
    assert_eq!(names.len(), 100, "expected the 100 MERL materials");
    let shape = TableShape::new(18, 18, 36, 3).unwrap();
    for name in names.iter().step_by(9) {
        let table = NbrdfNetwork::load(&dir, name).unwrap().tabulate(shape);
        let bins = shape.bins();
        let mut compared = 0;
        for b in 0..bins {
            if table.values[b] < 0.0 {
                continue; // below the horizon
            }
            let hd = shape.bin_angles(shape.bin_at(b));
            let want = reference_eval(&dir, name, hd.theta_h, hd.theta_d, hd.phi_d);
            for c in 0..3 {
                let got = table.values[c * bins + b] * MERL_SCALES[c];
                let tol = 1e-6 * want[c].abs() + 1e-12;
                assert!(
                    (got - want[c]).abs() <= tol,
                    "{name} bin {b} ch {c}: {got} vs {}",
                    want[c]
                );
            }
            compared += 1;
        }
        assert!(compared > bins / 2, "{name}: only {compared} valid bins");
    }
}

/// max/min of the green value over θh ∈ [0°, 45°] (bins 0..=63) at θd bin `itd`, φd = 90°.
fn theta_h_spread(table: &MerlFile, itd: u32) -> f64 {
    let t = table.table();
    let values: Vec<f64> = (0..64)
        .map(|ith| {
            t.bin_value(BinIndex {
                theta_h: ith,
                theta_d: itd,
                phi_d: 90,
            })[1]
        })
        .collect();
    let lo = values.iter().cloned().fold(f64::MAX, f64::min);
    let hi = values.iter().cloned().fold(0.0, f64::max);
    assert!(lo > 0.0, "itd {itd}: zero value");
    hi / lo
}

#[test]
fn white_diffuse_bball_is_flat_in_theta_h_at_small_theta_d() {
    let Some(dir) = nbrdf_dir() else { return };
    let shape = gp_core::MERL_SHAPE;
    let diffuse = NbrdfNetwork::load(&dir, "white-diffuse-bball")
        .unwrap()
        .tabulate(shape);
    let chrome = NbrdfNetwork::load(&dir, "chrome").unwrap().tabulate(shape);
    for itd in [1u32, 3, 5] {
        let d = theta_h_spread(&diffuse, itd);
        let c = theta_h_spread(&chrome, itd);
        eprintln!(
            "θd bin {itd}: max/min over θh 0–45°: white-diffuse-bball {d:.3}, chrome {c:.3e}"
        );
        // Near-Lambertian: within 1.6x (the network falls ~30 % towards 45°); a mirror-like
        // material spans orders of magnitude over the same bins.
        assert!(d < 1.6, "white-diffuse-bball varies {d}x");
        assert!(c > 100.0, "chrome varies only {c}x");
    }
    // Albedo-like level: a white diffuse reflects ρ/π with ρ of a few tenths.
    let v = diffuse.table().bin_value(BinIndex {
        theta_h: 10,
        theta_d: 2,
        phi_d: 90,
    });
    assert!(v.iter().all(|&x| (0.05..0.35).contains(&x)), "{v:?}");
}

#[test]
fn import_dir_writes_readable_tables() {
    let Some(dir) = nbrdf_dir() else { return };
    let out = scratch_dir("nbrdf-import");
    let shape = TableShape::new(6, 6, 12, 3).unwrap();
    let paths = gp_train::brdf::nbrdf::import_dir(&dir, &out, shape, &Progress::hidden()).unwrap();
    assert_eq!(paths.len(), 100);
    let m = MerlFile::read(&paths[0]).unwrap();
    assert_eq!(m.shape, shape);
    assert!(m.missing_bins() > 0);
    std::fs::remove_dir_all(&out).unwrap();
}
