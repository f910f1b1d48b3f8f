//! Projection: the latent point whose material best reproduces a target material, from Gram
//! quantities alone.
//!
//! A GP over M materials at latent points X reproduces `m(q) = μ + Σ wᵢ(q) (Zᵢ − μ)`, μ their
//! mean. Its squared error against a target z, in whatever weighted norm the Gram matrix was
//! accumulated in, is `wᵀ B w − 2 wᵀ b + c` with `B = Yᵀ Y`, `b = Yᵀ y`, `c = yᵀ y`, Y the
//! members centred on their mean and y the target centred on it: a few N × N products per
//! evaluation, whatever the table size. [`Target::from_gram`] forms B, b and c from any Gram
//! matrix that holds the members and the target (centred or not: centring on the members'
//! mean removes any common offset).
//!
//! [`Projector::project`] is the one search every caller uses: `gp-train project` (a model's
//! rows against a user's file), `evaluate`'s leave-one-out (the N − 1 fit against the held-out
//! material) and `fit --init` (an old model's points against a new input). It ranks every
//! member's latent point and the origin by their error, then runs Hooke–Jeeves from the best
//! [`STARTS`] of them and keeps the lowest end.

use nalgebra::{DMatrix, DVector};

use crate::error::Result;
use crate::fit::likelihood::{factor_with_ladder, weights_with};
use crate::fit::optimize::{hooke_jeeves, OptimizeOptions};

/// Starts the search refines: the best-ranked of every member's point and the origin.
pub const STARTS: usize = 4;

/// Hooke–Jeeves evaluations per start, by default.
pub const EVALS: usize = 400;

/// Hooke–Jeeves's first step, in latent units (the kernel's length scale is 1).
const FIRST_STEP: f64 = 0.25;

/// Hooke–Jeeves stops below this step: well inside the 1e-4 a training material's own file
/// must come back to.
const LAST_STEP: f64 = 1e-6;

/// A target against members, in one weighted norm: `B`, `b` and `c` of the module docs.
#[derive(Clone, Debug)]
pub struct Target {
    b: DMatrix<f64>,
    by: DVector<f64>,
    yy: f64,
}

impl Target {
    /// From the Gram matrix `g` (n × n, row-major) of a set of materials: the model is made of
    /// `members` (in that order) about their mean, the target is material `j`.
    pub fn from_gram(g: &[f64], n: usize, members: &[usize], j: usize) -> Self {
        let m = members.len() as f64;
        let r = |a: usize| members.iter().map(|&k| g[a * n + k]).sum::<f64>() / m;
        let s = members.iter().map(|&a| r(a)).sum::<f64>() / m;
        Self::centred(g, n, members, j, r, s)
    }

    /// As [`from_gram`](Self::from_gram), from the Gram matrix of materials already centred on
    /// the model's centre (a model file's stored mean, which its materials are made from): no
    /// centring, so no cancellation against the mean's norm.
    pub fn centred_already(g: &[f64], n: usize, members: &[usize], j: usize) -> Self {
        Self::centred(g, n, members, j, |_| 0.0, 0.0)
    }

    /// With `r(a) = ⟨Z_a, c⟩` and `s = ⟨c, c⟩` for the centre c.
    fn centred(
        g: &[f64],
        n: usize,
        members: &[usize],
        j: usize,
        r: impl Fn(usize) -> f64,
        s: f64,
    ) -> Self {
        let at = |a: usize, b: usize| g[a * n + b];
        let rm: Vec<f64> = members.iter().map(|&a| r(a)).collect();
        let t = r(j);
        let b = DMatrix::from_fn(members.len(), members.len(), |p, q| {
            at(members[p], members[q]) - rm[p] - rm[q] + s
        });
        let by = DVector::from_fn(members.len(), |p, _| at(members[p], j) - rm[p] - t + s);
        Target {
            b,
            by,
            yy: at(j, j) - 2.0 * t + s,
        }
    }

    /// `B` over the members.
    pub fn members_gram(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// `b`: the members' products with the target.
    pub fn products(&self) -> &DVector<f64> {
        &self.by
    }

    /// `c`: the target's squared norm about the members' mean.
    pub fn target_norm2(&self) -> f64 {
        self.yy
    }

    /// The squared error of the reconstruction with weights `w`.
    pub fn residual(&self, w: &DVector<f64>) -> f64 {
        ((w.transpose() * &self.b * w)[(0, 0)] - 2.0 * w.dot(&self.by) + self.yy).max(0.0)
    }
}

/// A target and the GP it is projected into.
pub struct Projector<'x> {
    target: Target,
    latent: &'x [f64],
    dim: usize,
    chol: nalgebra::Cholesky<f64, nalgebra::Dyn>,
    diagonal: f64,
}

/// Where a search ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Projection {
    /// The best point.
    pub latent: Vec<f64>,
    /// Its squared error.
    pub residual: f64,
    /// The end of every refined start with its squared error, best first (`latent` is the
    /// first): what a further refinement on another error starts from.
    pub ends: Vec<(f64, Vec<f64>)>,
    /// The member whose own point reproduces the target best, and that squared error.
    pub nearest: (usize, f64),
}

impl<'x> Projector<'x> {
    /// The GP of the members at `latent` (M × `dim`, in `Target`'s member order) with `nugget`
    /// on the diagonal, plus the jitter its factor needs.
    pub fn new(target: Target, latent: &'x [f64], dim: usize, nugget: f64) -> Result<Self> {
        let (chol, jitter) = factor_with_ladder(latent, dim, nugget)?;
        Ok(Projector {
            target,
            latent,
            dim,
            chol,
            diagonal: nugget + jitter,
        })
    }

    /// The target.
    pub fn target(&self) -> &Target {
        &self.target
    }

    /// The factor of K + diagonal·I and the diagonal.
    pub fn factor(&self) -> (&nalgebra::Cholesky<f64, nalgebra::Dyn>, f64) {
        (&self.chol, self.diagonal)
    }

    /// The kriging weights over the members at latent `q`.
    pub fn weights(&self, q: &[f64]) -> DVector<f64> {
        weights_with(&self.chol, self.latent, self.dim, self.diagonal, q)
    }

    /// The squared error at latent `q`.
    pub fn residual(&self, q: &[f64]) -> f64 {
        self.target.residual(&self.weights(q))
    }

    /// The search of the module docs, with `evals` Hooke–Jeeves evaluations per start.
    pub fn project(&self, evals: usize) -> Projection {
        let m = self.latent.len() / self.dim;
        let mut starts: Vec<(f64, Vec<f64>)> = (0..m)
            .map(|i| self.latent[i * self.dim..(i + 1) * self.dim].to_vec())
            .chain(std::iter::once(vec![0.0; self.dim]))
            .map(|p| (self.residual(&p), p))
            .collect();
        let nearest = (0..m)
            .min_by(|&a, &b| starts[a].0.total_cmp(&starts[b].0))
            .map_or((0, f64::INFINITY), |i| (i, starts[i].0));
        // A stable sort: ties keep member order, the origin last.
        starts.sort_by(|a, b| a.0.total_cmp(&b.0));
        starts.truncate(STARTS);
        let budget = OptimizeOptions {
            max_evals: evals.max(1),
        };
        let mut ends: Vec<(f64, Vec<f64>)> = starts
            .iter()
            .map(|(_, s)| {
                let (q, v, _) = hooke_jeeves::maximize_fn_to(
                    &mut |q| -self.residual(q),
                    s,
                    FIRST_STEP,
                    LAST_STEP,
                    budget,
                );
                (-v, q)
            })
            .collect();
        ends.sort_by(|a, b| a.0.total_cmp(&b.0));
        Projection {
            latent: ends[0].1.clone(),
            residual: ends[0].0,
            ends,
            nearest,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random rows: the Gram quantities against a direct reconstruction in f64.
    #[test]
    fn residual_matches_a_direct_reconstruction() {
        let (n, d) = (6, 30);
        let z: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..d)
                    .map(|k| (((i * 31 + k * 17) % 23) as f64 - 11.0) * 0.1 + i as f64)
                    .collect()
            })
            .collect();
        let g: Vec<f64> = (0..n * n)
            .map(|ij| (0..d).map(|k| z[ij / n][k] * z[ij % n][k]).sum())
            .collect();
        let members = [0, 2, 3, 5];
        let target = Target::from_gram(&g, n, &members, 4);
        let w = DVector::from_vec(vec![0.3, -0.2, 0.7, 0.1]);
        let mean: Vec<f64> = (0..d)
            .map(|k| members.iter().map(|&i| z[i][k]).sum::<f64>() / 4.0)
            .collect();
        let direct: f64 = (0..d)
            .map(|k| {
                let m = mean[k]
                    + members
                        .iter()
                        .zip(w.iter())
                        .map(|(&i, wi)| wi * (z[i][k] - mean[k]))
                        .sum::<f64>();
                (m - z[4][k]).powi(2)
            })
            .sum();
        let got = target.residual(&w);
        assert!((got - direct).abs() <= 1e-9 * direct, "{got} vs {direct}");
    }

    /// A target that is a member is found at that member's point.
    #[test]
    fn a_member_projects_to_its_own_point() {
        let (n, d, dim) = (5, 20, 2);
        let g: Vec<f64> = (0..n * n)
            .map(|ij| {
                (0..d)
                    .map(|k| ((ij / n * 7 + k) as f64).sin() * ((ij % n * 7 + k) as f64).sin())
                    .sum()
            })
            .collect();
        let latent = [0.0, 0.0, 1.0, 0.2, -0.5, 1.1, 0.7, -0.9, -1.2, -0.4];
        let members: Vec<usize> = (0..n).collect();
        let p = Projector::new(Target::from_gram(&g, n, &members, 3), &latent, dim, 1e-6).unwrap();
        let r = p.project(EVALS);
        assert_eq!(r.nearest.0, 3);
        for (a, b) in r.latent.iter().zip(&latent[6..8]) {
            assert!((a - b).abs() <= 1e-4, "{:?}", r.latent);
        }
        assert!(r.residual <= 1e-12 * p.target().target_norm2().max(1.0));
    }
}
