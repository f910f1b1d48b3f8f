//! Every BRDF lookup takes ωo (towards the viewer) first and ωi (towards the light) second.
//!
//! Measured tables are reciprocal, so swapped arguments give the same value nearly everywhere;
//! these tests use analytic BRDFs that are not reciprocal ([`FnBrdf`] closures that read one
//! direction only), so that a swap anywhere (the trait, the closure call, the sampler's build or
//! draw) changes the result.

use std::f64::consts::PI;

use gp_core::{Brdf, FnBrdf, Sampler, SamplerOptions};

/// Reads the view direction only: f = (ωo.z, 2 ωo.z, 3 ωo.z).
fn view_only() -> FnBrdf<impl Fn([f64; 3], [f64; 3]) -> [f64; 3]> {
    FnBrdf::new(|wo: [f64; 3], _wi: [f64; 3]| [wo[2], 2.0 * wo[2], 3.0 * wo[2]])
}

/// Through the trait, as generic code (a renderer, a report) calls it.
fn through_trait(b: &impl Brdf, wo: [f32; 3], wi: [f32; 3]) -> ([f32; 3], [f64; 3]) {
    (
        b.eval(wo, wi),
        b.eval_f64(wo.map(f64::from), wi.map(f64::from)),
    )
}

fn unit(v: [f32; 3]) -> [f32; 3] {
    let l = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    v.map(|x| x / l)
}

#[test]
fn eval_takes_the_view_direction_first() {
    let f = view_only();
    let wo = unit([0.0, 0.6, 0.8]);
    let wi = unit([0.5, 0.0, 0.3]);
    let (v32, v64) = through_trait(&f, wo, wi);
    let z = wo[2] as f64;
    for (c, k) in [1.0, 2.0, 3.0].into_iter().enumerate() {
        assert!(((v32[c] as f64) - k * z).abs() < 1e-6, "{v32:?}");
        assert!((v64[c] - k * z).abs() < 1e-6, "{v64:?}");
    }
    // The swap is a different value: the test can tell the orders apart.
    let (swapped, _) = through_trait(&f, wi, wo);
    assert!((swapped[0] - wo[2]).abs() > 0.1, "{swapped:?}");
    // A dyn Brdf as well.
    let dynamic: &dyn Brdf = &f;
    assert_eq!(dynamic.eval(wo, wi), v32);
}

/// The sampler builds from `f(ωo, ωi)` and weights by `f(ωo, ωi) cos θi / pdf`. A BRDF of ωo
/// only is, for each ωo, constant in ωi: its `f cos θi` is cosine-proportional, so the table is
/// the cosine density (pdf = cos θi / π) and every weight is π f(ωo) exactly. Read the other way
/// round (f of ωi), the table would follow cos² θi and the weights would vary with ωi.
#[test]
fn sampling_reads_the_brdf_with_the_view_direction_first() {
    let albedo = 0.8;
    let f = FnBrdf::new(|wo: [f64; 3], _wi: [f64; 3]| [albedo / PI * wo[2]; 3]);
    let options = SamplerOptions::default();
    let mut storage = vec![0.0f32; options.storage_len()];
    let sampler = Sampler::build(&f, options, &mut storage).unwrap();
    let mut checked = 0;
    for (k, theta_o) in [0.2f32, 0.7, 1.2, 1.45].into_iter().enumerate() {
        let wo = [theta_o.sin(), 0.0, theta_o.cos()];
        for j in 0..64 {
            let u = [
                ((j as f32 + 0.5) / 64.0 + 0.37 * k as f32).fract(),
                ((j as f32 * 0.618_034) + 0.1).fract(),
            ];
            let s = sampler.sample(&f, wo, u);
            assert!(s.pdf > 0.0 && s.wi[2] > 0.0, "{s:?}");
            let cos_i = s.wi[2] as f64;
            // The density is the cosine one (the table was built from f(ωo, ωi)).
            let cosine_pdf = cos_i / PI;
            assert!(
                (s.pdf as f64 - cosine_pdf).abs() <= 1e-3 * cosine_pdf,
                "θo {theta_o}: pdf {} vs cos θi / π {cosine_pdf}",
                s.pdf
            );
            assert_eq!(sampler.pdf(wo, s.wi), s.pdf);
            // The weight is f(ωo, ωi) cos θi / pdf = albedo · cos θo, whatever ωi was drawn.
            let expected = albedo * wo[2] as f64;
            for w in s.weight {
                assert!(
                    (w as f64 - expected).abs() <= 1e-3 * expected,
                    "θo {theta_o}, ωi {:?}: weight {w} vs {expected}",
                    s.wi
                );
            }
            checked += 1;
        }
    }
    assert_eq!(checked, 256);
}

/// A BRDF of the light direction only, sampled: the weight follows f(ωi) of the drawn ωi.
#[test]
fn sampling_weight_reads_the_drawn_light_direction() {
    let f = FnBrdf::new(|_wo: [f64; 3], wi: [f64; 3]| [0.3 + wi[0].max(0.0); 3]);
    let options = SamplerOptions::default();
    let mut storage = vec![0.0f32; options.storage_len()];
    let sampler = Sampler::build(&f, options, &mut storage).unwrap();
    let wo = [-0.6f32, 0.0, 0.8];
    for j in 0..64 {
        let u = [(j as f32 + 0.5) / 64.0, (j as f32 * 0.618_034).fract()];
        let s = sampler.sample(&f, wo, u);
        assert!(s.pdf > 0.0, "{s:?}");
        let fi = 0.3 + (s.wi[0] as f64).max(0.0);
        let expected = fi * s.wi[2] as f64 / s.pdf as f64;
        assert!(
            (s.weight[0] as f64 - expected).abs() <= 1e-4 * expected,
            "ωi {:?}: weight {} vs f(ωi) cos θi / pdf {expected}",
            s.wi,
            s.weight[0]
        );
    }
}
