//! The map's background layers: the slice through the current point along two axes, and a
//! layer (σ, negative energy, albedo excess) sampled on a grid over it.

use rayon::prelude::*;
use serde::Serialize;

use crate::serve::explorer::{Explorer, FIELD_ENERGY_BINS};
use crate::serve::ApiError;

/// A map layer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    /// σ(x).
    Sigma,
    /// The negative share of the energy.
    NegativeEnergy,
    /// How far the largest directional albedo rises above the brightest contributing training
    /// material's (`max(0, ratio − 1)`), from the `albedo` attachment.
    AlbedoExcess,
}

/// `/api/field`'s answer.
#[derive(Clone, Debug, Serialize)]
pub struct Field {
    /// Which layer.
    pub layer: Layer,
    /// Cells per side.
    pub n: usize,
    /// U0, U1, V0, V1.
    pub extent: [f64; 4],
    /// n × n values, top row first.
    pub values: Vec<f64>,
}

/// The slice a map shows: its two axes, and the basis the other coordinates are given in.
#[derive(Clone, Debug)]
pub struct Slice {
    origin: Vec<f64>,
    axes: [Vec<f64>; 2],
}

impl Explorer {
    /// The slice through `latent` along `axes` (`pc1`…, `x1`…; both of one kind).
    pub fn slice(&self, axes: &str) -> Result<Slice, ApiError> {
        let d = self.latent_dim();
        let bad = |what: String| ApiError::bad_request(format!("axes: {what}"));
        let parts: Vec<&str> = axes.split(',').map(str::trim).collect();
        if parts.len() != 2 {
            return Err(bad(format!("{axes:?}: expected two axes, such as pc1,pc2")));
        }
        let parse = |p: &str| -> Result<(bool, usize), ApiError> {
            let (principal, digits) = if let Some(k) = p.strip_prefix("pc") {
                (true, k)
            } else if let Some(k) = p.strip_prefix('x') {
                (false, k)
            } else {
                return Err(bad(format!("{p:?} is neither pcK nor xK")));
            };
            let k: usize = digits
                .parse()
                .map_err(|_| bad(format!("{p:?}: no axis number")))?;
            if !(1..=d).contains(&k) {
                return Err(bad(format!("{p:?}: the model has axes 1 to {d}")));
            }
            Ok((principal, k - 1))
        };
        let (a, b) = (parse(parts[0])?, parse(parts[1])?);
        if a.0 != b.0 {
            return Err(bad(format!("{axes:?} mixes principal and coordinate axes")));
        }
        if a.1 == b.1 {
            return Err(bad(format!("{axes:?} names one axis twice")));
        }
        let unit = |k: usize| {
            (0..d)
                .map(|j| f64::from(u8::from(j == k)))
                .collect::<Vec<f64>>()
        };
        Ok(if a.0 {
            Slice {
                origin: self.principal_axes().center.clone(),
                axes: [
                    self.principal_axes().axes[a.1].clone(),
                    self.principal_axes().axes[b.1].clone(),
                ],
            }
        } else {
            Slice {
                origin: vec![0.0; d],
                axes: [unit(a.1), unit(b.1)],
            }
        })
    }

    /// `/api/field`.
    pub fn field(
        &self,
        latent: &[f64],
        slice: &Slice,
        extent: [f64; 4],
        n: usize,
        layer: Layer,
    ) -> Result<Field, ApiError> {
        let model = self.model()?;
        let [u0, u1, v0, v1] = extent;
        let along = |x: &[f64], a: &[f64]| -> f64 {
            x.iter()
                .zip(&slice.origin)
                .zip(a)
                .map(|((x, o), a)| (x - o) * a)
                .sum()
        };
        let (u_here, v_here) = (along(latent, &slice.axes[0]), along(latent, &slice.axes[1]));
        let cells: Vec<Vec<f64>> = (0..n * n)
            .map(|c| {
                let (i, j) = (c % n, c / n);
                let u = u0 + (i as f64 + 0.5) * (u1 - u0) / n as f64;
                let v = v1 - (j as f64 + 0.5) * (v1 - v0) / n as f64;
                latent
                    .iter()
                    .enumerate()
                    .map(|(k, x)| {
                        x + (u - u_here) * slice.axes[0][k] + (v - v_here) * slice.axes[1][k]
                    })
                    .collect()
            })
            .collect();
        let values = cells
            .par_iter()
            .map(|x| match layer {
                Layer::Sigma => self.sigma(&model, x),
                Layer::NegativeEnergy => self.negative_energy(x, FIELD_ENERGY_BINS),
                Layer::AlbedoExcess => self.albedo_excess(x),
            })
            .collect::<Result<Vec<f64>, ApiError>>()?;
        Ok(Field {
            layer,
            n,
            extent,
            values,
        })
    }
}
