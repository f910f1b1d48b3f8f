//! One analytic material: its parameters (what `materials.json` records) and its BRDF.

use std::f64::consts::PI;

use gp_core::{Brdf, Vec3};
use serde::{Deserialize, Serialize};

use super::lobes::{conductor, oren_nayar, schlick, Distribution};
use crate::brdf::albedo::{check_angles, max_albedo, Quadrature};
use crate::random::SplitMix64;

/// The largest directional albedo a generated material may have; materials whose lobes reflect
/// more are scaled down to it (recorded as `energy_scale`).
pub const MAX_ALBEDO: f64 = 0.97;

/// Diffuse base.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum Diffuse {
    /// No diffuse term (bare metals).
    None,
    /// Lambertian ρ/π.
    Lambert {
        /// Reflectance per channel.
        albedo: [f64; 3],
    },
    /// Oren–Nayar rough diffuse.
    OrenNayar {
        /// Reflectance per channel.
        albedo: [f64; 3],
        /// Facet slope deviation, radians.
        sigma: f64,
    },
}

/// Fresnel term of a specular lobe.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case")]
pub enum Fresnel {
    /// Dielectric, Schlick's approximation.
    Schlick {
        /// Reflectance at normal incidence.
        f0: f64,
    },
    /// Conductor with complex index of refraction per channel.
    Conductor {
        /// The metal the constants are for.
        metal: String,
        /// Real part η per channel.
        eta: [f64; 3],
        /// Extinction k per channel.
        k: [f64; 3],
    },
}

/// A microfacet specular lobe: tint · F(θd) · D(θh) · G1(θi) G1(θo) / (4 cos θi cos θo).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpecularLobe {
    /// Normal distribution.
    pub distribution: Distribution,
    /// Roughness α.
    pub alpha: f64,
    /// Fresnel term.
    pub fresnel: Fresnel,
    /// Colour multiplier (≤ 1 per channel).
    pub tint: [f64; 3],
}

/// A retro-reflective lobe peaked at ωi = ωo (θd = 0).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RetroLobe {
    /// Strength per channel.
    pub weight: [f64; 3],
    /// Width (Beckmann-like in tan θd).
    pub alpha: f64,
}

/// Everything that defines a synthetic material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MaterialParams {
    /// Family it was drawn from.
    pub family: String,
    /// Diffuse base.
    pub diffuse: Diffuse,
    /// Specular lobes (base first, clear coat last).
    pub lobes: Vec<SpecularLobe>,
    /// Optional retro-reflection.
    pub retro: Option<RetroLobe>,
    /// Optional sheen colour: sheen/π · (1 − cos θd)⁵.
    pub sheen: Option<[f64; 3]>,
    /// Factor applied to everything so that the largest albedo is at most [`MAX_ALBEDO`].
    pub energy_scale: f64,
}

const METALS: [(&str, [f64; 3], [f64; 3]); 6] = [
    ("gold", [0.143, 0.374, 1.442], [3.983, 2.385, 1.603]),
    ("copper", [0.200, 0.924, 1.102], [3.912, 2.452, 2.142]),
    ("aluminium", [1.657, 0.880, 0.521], [9.224, 6.270, 4.837]),
    ("silver", [0.155, 0.117, 0.138], [4.828, 3.122, 2.147]),
    ("chromium", [3.100, 3.180, 2.400], [3.300, 3.330, 3.100]),
    ("iron", [2.870, 2.950, 2.650], [3.080, 2.930, 2.810]),
];

/// The families, drawn in turn so that even a small database has each.
pub const FAMILIES: [&str; 6] = ["plastic", "metal", "matte", "coated", "fabric", "retro"];

fn colour(rng: &mut SplitMix64, lo: f64, hi: f64) -> [f64; 3] {
    // A base brightness and a hue tilt per channel: saturated and grey colours both occur.
    let base = rng.uniform(lo, hi);
    let mut c = [0.0; 3];
    for v in &mut c {
        *v = (base * rng.uniform(0.25, 1.0)).clamp(0.005, hi);
    }
    c
}

fn dielectric_f0(rng: &mut SplitMix64) -> f64 {
    let eta = rng.uniform(1.35, 1.75);
    ((eta - 1.0) / (eta + 1.0)).powi(2)
}

fn distribution(rng: &mut SplitMix64) -> Distribution {
    if rng.coin() {
        Distribution::Ggx
    } else {
        Distribution::Beckmann
    }
}

fn dielectric_lobe(
    rng: &mut SplitMix64,
    alpha_lo: f64,
    alpha_hi: f64,
    tinted: bool,
) -> SpecularLobe {
    SpecularLobe {
        distribution: distribution(rng),
        alpha: rng.log_uniform(alpha_lo, alpha_hi),
        fresnel: Fresnel::Schlick {
            f0: dielectric_f0(rng),
        },
        tint: if tinted {
            colour(rng, 0.7, 1.0)
        } else {
            [1.0; 3]
        },
    }
}

fn metal_lobe(rng: &mut SplitMix64, alpha_lo: f64, alpha_hi: f64) -> SpecularLobe {
    let (metal, eta, k) = METALS[rng.index(METALS.len())];
    SpecularLobe {
        distribution: distribution(rng),
        alpha: rng.log_uniform(alpha_lo, alpha_hi),
        fresnel: Fresnel::Conductor {
            metal: metal.to_string(),
            eta,
            k,
        },
        tint: [1.0; 3],
    }
}

/// An analytic material is a BRDF: its f64 [`MaterialParams::eval`], rounded for `eval`.
impl Brdf for MaterialParams {
    fn eval(&self, wo: [f32; 3], wi: [f32; 3]) -> [f32; 3] {
        self.eval_f64(wo.map(f64::from), wi.map(f64::from))
            .map(|v| v as f32)
    }

    fn eval_f64(&self, wo: Vec3, wi: Vec3) -> [f64; 3] {
        MaterialParams::eval(self, wo, wi)
    }
}

impl MaterialParams {
    /// Draws the material `index` of the database with seed `seed`, energy-normalised.
    /// Materials depend only on (seed, index), never on how many are drawn or in what order.
    pub fn draw(seed: u64, index: u64) -> Self {
        let mut rng = SplitMix64::new(seed, index);
        let family = FAMILIES[(index % FAMILIES.len() as u64) as usize];
        let mut p = MaterialParams {
            family: family.to_string(),
            diffuse: Diffuse::None,
            lobes: Vec::new(),
            retro: None,
            sheen: None,
            energy_scale: 1.0,
        };
        match family {
            "plastic" => {
                p.diffuse = Diffuse::Lambert {
                    albedo: colour(&mut rng, 0.05, 0.85),
                };
                let tinted = rng.unit() < 0.25;
                p.lobes.push(dielectric_lobe(&mut rng, 0.02, 0.5, tinted));
            }
            "metal" => p.lobes.push(metal_lobe(&mut rng, 0.02, 0.6)),
            "matte" => {
                p.diffuse = Diffuse::OrenNayar {
                    albedo: colour(&mut rng, 0.1, 0.9),
                    sigma: rng.uniform(0.1, 0.5),
                };
                p.lobes.push(dielectric_lobe(&mut rng, 0.3, 0.8, false));
            }
            "coated" => {
                if rng.coin() {
                    p.lobes.push(metal_lobe(&mut rng, 0.15, 0.5));
                } else {
                    p.diffuse = Diffuse::Lambert {
                        albedo: colour(&mut rng, 0.05, 0.7),
                    };
                    p.lobes.push(dielectric_lobe(&mut rng, 0.15, 0.5, true));
                }
                p.lobes.push(dielectric_lobe(&mut rng, 0.02, 0.06, false));
            }
            "fabric" => {
                p.diffuse = Diffuse::OrenNayar {
                    albedo: colour(&mut rng, 0.1, 0.8),
                    sigma: rng.uniform(0.2, 0.5),
                };
                p.sheen = Some(colour(&mut rng, 0.2, 0.8));
                p.lobes.push(dielectric_lobe(&mut rng, 0.4, 0.8, false));
            }
            _ => {
                p.diffuse = Diffuse::Lambert {
                    albedo: colour(&mut rng, 0.05, 0.6),
                };
                p.retro = Some(RetroLobe {
                    weight: colour(&mut rng, 0.1, 0.4),
                    alpha: rng.uniform(0.05, 0.2),
                });
                p.lobes.push(dielectric_lobe(&mut rng, 0.05, 0.4, false));
            }
        }
        let max = max_albedo(&p, &check_angles(), Quadrature::STANDARD);
        if max > MAX_ALBEDO {
            p.energy_scale = MAX_ALBEDO / max;
        }
        p
    }

    /// A short name for the material: family plus its most telling parameter.
    pub fn label(&self) -> String {
        let metal = self.lobes.iter().find_map(|l| match &l.fresnel {
            Fresnel::Conductor { metal, .. } => Some(metal.as_str()),
            Fresnel::Schlick { .. } => None,
        });
        let dist = match self.lobes.first().map(|l| l.distribution) {
            Some(Distribution::Beckmann) => "beckmann",
            _ => "ggx",
        };
        match metal {
            Some(m) => format!("{}-{m}-{dist}", self.family),
            None => format!("{}-{dist}", self.family),
        }
    }

    /// The BRDF (sr⁻¹, per channel) for unit directions above the horizon, ωo (towards the
    /// viewer) first, as [`Brdf::eval`].
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> [f64; 3] {
        let (ci, co) = (wi[2], wo[2]);
        if ci <= 0.0 || co <= 0.0 {
            return [0.0; 3];
        }
        let h = [wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]];
        let hn = (h[0] * h[0] + h[1] * h[1] + h[2] * h[2]).sqrt();
        let ch = h[2] / hn;
        let cd = ((wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]) / hn).clamp(0.0, 1.0);
        let mut f = [0.0; 3];

        // Light that the dielectric interfaces reflect does not reach the diffuse base.
        let coat = |cos: f64| {
            self.lobes
                .iter()
                .filter_map(|l| match l.fresnel {
                    Fresnel::Schlick { f0 } => {
                        Some(schlick(f0, cos) * l.tint.iter().cloned().fold(0.0, f64::max))
                    }
                    Fresnel::Conductor { .. } => None,
                })
                .fold(0.0f64, f64::max)
        };
        let transmission = (1.0 - coat(ci)) * (1.0 - coat(co));
        let tangent_dot = wi[0] * wo[0] + wi[1] * wo[1];
        let (albedo, shape) = match &self.diffuse {
            Diffuse::None => ([0.0; 3], 0.0),
            Diffuse::Lambert { albedo } => (*albedo, 1.0),
            Diffuse::OrenNayar { albedo, sigma } => {
                (*albedo, oren_nayar(*sigma, ci, co, tangent_dot))
            }
        };
        for c in 0..3 {
            f[c] += albedo[c] / PI * shape * transmission;
        }

        for lobe in &self.lobes {
            let d = lobe.distribution.d(ch, lobe.alpha);
            let g = lobe.distribution.g1(ci, lobe.alpha) * lobe.distribution.g1(co, lobe.alpha);
            let common = d * g / (4.0 * ci * co);
            for c in 0..3 {
                let fr = match &lobe.fresnel {
                    Fresnel::Schlick { f0 } => schlick(*f0, cd),
                    Fresnel::Conductor { eta, k, .. } => conductor(eta[c], k[c], cd),
                };
                f[c] += lobe.tint[c] * fr * common;
            }
        }

        if let Some(r) = &self.retro {
            let tan2 = (1.0 - cd * cd) / (cd * cd).max(1e-300);
            let lobe = (-tan2 / (r.alpha * r.alpha)).exp() / (4.0 * PI * r.alpha * r.alpha);
            for c in 0..3 {
                f[c] += r.weight[c] * lobe;
            }
        }
        if let Some(s) = &self.sheen {
            let m = 1.0 - cd;
            let m5 = m * m * m * m * m;
            for c in 0..3 {
                f[c] += s[c] / PI * m5;
            }
        }
        for v in &mut f {
            *v *= self.energy_scale;
        }
        f
    }
}
