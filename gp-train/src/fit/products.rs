//! The blocked dot products of the Gram pass and of the projection: `M Mᵀ` of a chunk's rows,
//! and one row with a target in the same summation order (so that the two round alike).

/// Columns per cache block: N rows × 512 f64 = 400 KB for N = 100, resident in L2 while every
/// pair of rows is multiplied.
const COLUMN_BLOCK: usize = 512;

/// Adds the 2 × 2 tile of dot products of rows (a0, a1) with rows (b0, b1) over one column block
/// to `acc` (a 4-lane accumulator per product, so it vectorises without reassociation).
#[inline(always)]
fn tile(a0: &[f64], a1: &[f64], b0: &[f64], b1: &[f64], acc: &mut [[f64; 4]; 4]) {
    let quads = a0
        .chunks_exact(4)
        .zip(a1.chunks_exact(4))
        .zip(b0.chunks_exact(4).zip(b1.chunks_exact(4)));
    for ((x0, x1), (y0, y1)) in quads {
        for l in 0..4 {
            acc[0][l] += x0[l] * y0[l];
            acc[1][l] += x0[l] * y1[l];
            acc[2][l] += x1[l] * y0[l];
            acc[3][l] += x1[l] * y1[l];
        }
    }
    for k in a0.len() / 4 * 4..a0.len() {
        acc[0][0] += a0[k] * b0[k];
        acc[1][0] += a0[k] * b1[k];
        acc[2][0] += a1[k] * b0[k];
        acc[3][0] += a1[k] * b1[k];
    }
}

/// `M Mᵀ` of the rows of `m` (all the same length), N × N row-major: blocked over columns for
/// cache reuse and over 2 × 2 row pairs for register reuse. The summation order depends only on
/// N and the row length, so results are reproducible.
pub fn outer_gram(m: &[Vec<f64>]) -> Vec<f64> {
    let n = m.len();
    let len = m.first().map_or(0, |r| r.len());
    let mut g = vec![0.0; n * n];
    // Odd N: a zero row pads the last tile.
    let zero = vec![0.0; len];
    let row = |i: usize| if i < n { &m[i][..] } else { &zero[..] };
    for k0 in (0..len).step_by(COLUMN_BLOCK) {
        let k1 = (k0 + COLUMN_BLOCK).min(len);
        for i in (0..n).step_by(2) {
            for j in (i..n).step_by(2) {
                let mut acc = [[0.0f64; 4]; 4];
                tile(
                    &row(i)[k0..k1],
                    &row(i + 1)[k0..k1],
                    &row(j)[k0..k1],
                    &row(j + 1)[k0..k1],
                    &mut acc,
                );
                for (t, (a, b)) in [(i, j), (i, j + 1), (i + 1, j), (i + 1, j + 1)]
                    .into_iter()
                    .enumerate()
                {
                    if a < n && b < n && a <= b {
                        let v = (acc[t][0] + acc[t][2]) + (acc[t][1] + acc[t][3]);
                        g[a * n + b] += v;
                    }
                }
            }
        }
    }
    for a in 0..n {
        for b in 0..a {
            g[a * n + b] = g[b * n + a];
        }
    }
    g
}

/// The dot product of `a` and `b` (the same length) in [`outer_gram`]'s summation order: a
/// product of a row with a target that [`outer_gram`] rounds exactly as it rounds the rows' own
/// products, so that a residual `‖Yᵢ‖² − 2⟨Yᵢ, z⟩ + ‖z‖²` cancels to rounding when z ≈ Yᵢ.
pub fn gram_product(a: &[f64], b: &[f64]) -> f64 {
    let len = a.len().min(b.len());
    let mut sum = 0.0;
    for k0 in (0..len).step_by(COLUMN_BLOCK) {
        let k1 = (k0 + COLUMN_BLOCK).min(len);
        let (x, y) = (&a[k0..k1], &b[k0..k1]);
        let mut acc = [0.0f64; 4];
        for (p, q) in x.chunks_exact(4).zip(y.chunks_exact(4)) {
            for l in 0..4 {
                acc[l] += p[l] * q[l];
            }
        }
        for k in x.len() / 4 * 4..x.len() {
            acc[0] += x[k] * y[k];
        }
        sum += (acc[0] + acc[2]) + (acc[1] + acc[3]);
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `gram_product` rounds as `outer_gram` does: the same bits for every pair, at lengths
    /// that leave partial column blocks and partial lanes.
    #[test]
    fn gram_product_is_outer_grams_product_bit_for_bit() {
        for len in [3, 512, 1029, 1537] {
            let rows: Vec<Vec<f64>> = (0..3)
                .map(|i| {
                    (0..len)
                        .map(|k| ((k * 7919 + i * 104_729) % 1000) as f64 / 997.0 - 0.37)
                        .collect()
                })
                .collect();
            let g = outer_gram(&rows);
            for a in 0..3 {
                for b in 0..3 {
                    assert_eq!(
                        gram_product(&rows[a], &rows[b]).to_bits(),
                        g[a * 3 + b].to_bits(),
                        "len {len}, pair ({a}, {b})"
                    );
                }
            }
        }
    }
}
