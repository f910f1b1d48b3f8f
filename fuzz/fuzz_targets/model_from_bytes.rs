//! `Model::from_bytes` on arbitrary bytes: it must return an error or a model whose every
//! accessor and lookup is safe and finite. Run with `fuzz/run.sh` (nightly + cargo-fuzz).
#![no_main]

use gp_core::{Material, MaterialOptions, Model};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(model) = Model::from_bytes(data) else {
        return;
    };
    let _ = model.verify_payload();
    for i in 0..model.material_count().min(4) {
        let _ = model.material_name(i);
        let _ = model.deviation_norm(i);
    }
    let Some(mut latent) = model.latent_point(0) else {
        return;
    };
    if let Some(x) = latent.first_mut() {
        *x += 0.25;
    }
    let options = MaterialOptions::default();
    if let Ok(m) = Material::<8>::new(&model, &latent, options) {
        for (wi, wo) in [
            ([0.0, 0.0, 1.0], [0.3, 0.1, 0.9]),
            ([0.5, -0.2, 0.6], [-0.4, 0.3, 0.7]),
        ] {
            let v = m.eval(wo, wi);
            assert!(v.iter().all(|x| x.is_finite() && *x >= 0.0), "{v:?}");
        }
    }
});
