//! Where reports look: latent points between training materials and direction pairs over the
//! upper hemisphere, both seeded, shared by `bench` and `evaluate`.

use gp_core::Model;

use crate::random::SplitMix64;

/// (ωi, ωo) in the local frame, f32 as renderers pass them.
pub type DirectionPair = ([f32; 3], [f32; 3]);

/// A fixed set of `count` direction pairs, both uniform over the upper hemisphere (f32, since
/// that is what renderers pass).
pub fn direction_pairs(count: usize, seed: u64) -> Vec<DirectionPair> {
    let mut r = SplitMix64::new(seed, 0x9A1B);
    let mut dir = || {
        let z = r.unit().max(1e-3);
        let phi = r.unit() * std::f64::consts::TAU;
        let s = (1.0 - z * z).sqrt();
        [(s * phi.cos()) as f32, (s * phi.sin()) as f32, z as f32]
    };
    (0..count).map(|_| (dir(), dir())).collect()
}

/// `count` latent points between materials: each is `x_i + t (x_j − x_i)` for a random pair of
/// distinct training points and t uniform in [0.25, 0.75]. A bounding box is mostly empty space
/// in d ≥ 3 (where the GP returns the mean material); segments between materials are where a
/// designer browses, and they lie inside the data's convex hull.
pub fn latent_points(model: &Model<'_>, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let (n, d) = (model.material_count(), model.latent_dim());
    let latent: Vec<f64> = (0..n)
        .flat_map(|i| model.latent_point(i).unwrap_or_default())
        .collect();
    points_between(&latent, n, d, count, seed)
}

/// [`latent_points`] for latent points given as an N × d row-major array.
pub fn points_between(
    latent: &[f64],
    n: usize,
    dim: usize,
    count: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    pairs_between(n, count, seed)
        .into_iter()
        .map(|(i, j, t)| point_between(latent, dim, i, j, t))
        .collect()
}

/// The (i, j, t) behind [`points_between`]: a random pair of distinct materials and t uniform in
/// [0.25, 0.75], `count` times.
pub fn pairs_between(n: usize, count: usize, seed: u64) -> Vec<(usize, usize, f64)> {
    let mut r = SplitMix64::new(seed, 0x1A7E);
    (0..count)
        .map(|_| {
            let i = r.index(n);
            let j = if n > 1 {
                (i + 1 + r.index(n - 1)) % n
            } else {
                i
            };
            (i, j, r.uniform(0.25, 0.75))
        })
        .collect()
}

/// `x_i + t (x_j − x_i)` for latent points given as an N × d row-major array.
pub fn point_between(latent: &[f64], dim: usize, i: usize, j: usize, t: f64) -> Vec<f64> {
    (0..dim)
        .map(|k| latent[i * dim + k] + t * (latent[j * dim + k] - latent[i * dim + k]))
        .collect()
}
