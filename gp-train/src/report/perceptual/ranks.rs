//! The statistics of a distance against the latent distance: Spearman's rank correlation (ties
//! take their average rank) and the R² of a line through the origin.

/// Ranks from 1, ties sharing their average rank.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]).then(a.cmp(&b)));
    let mut r = vec![0.0; v.len()];
    let mut k = 0;
    while k < order.len() {
        let mut end = k + 1;
        while end < order.len() && v[order[end]] == v[order[k]] {
            end += 1;
        }
        let average = (k + end + 1) as f64 / 2.0;
        for &i in &order[k..end] {
            r[i] = average;
        }
        k = end;
    }
    r
}

/// Pearson's correlation of two equally long lists (NaN when either is constant).
fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (a, b) in x.iter().zip(y) {
        sxy += (a - mx) * (b - my);
        sxx += (a - mx) * (a - mx);
        syy += (b - my) * (b - my);
    }
    sxy / (sxx * syy).sqrt()
}

/// Spearman's rank correlation of `y` with `x`: 1 when y grows with x, −1 when it falls.
pub fn spearman(x: &[f64], y: &[f64]) -> f64 {
    pearson(&ranks(x), &ranks(y))
}

/// The slope of the least-squares line through the origin, `y ≈ a x`, and its R²,
/// `1 − Σ (y − a x)² / Σ (y − ȳ)²` (it can be negative when a line through 0 fits worse than
/// the mean).
pub fn proportional_fit(x: &[f64], y: &[f64]) -> (f64, f64) {
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
    let sxx: f64 = x.iter().map(|a| a * a).sum();
    let a = sxy / sxx;
    let my = y.iter().sum::<f64>() / y.len() as f64;
    let residual: f64 = x.iter().zip(y).map(|(u, v)| (v - a * u).powi(2)).sum();
    let total: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    (a, 1.0 - residual / total)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_of_monotone_maps_and_ties() {
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(spearman(&x, &x.map(|v: f64| v.exp())), 1.0);
        assert_eq!(spearman(&x, &x.map(|v| -v * v * v)), -1.0);
        // Ranks of [1, 2, 2, 3] are [1, 2.5, 2.5, 4]; against [1, 2, 3, 4]: 0.9486833 (by hand).
        let r = spearman(&[1.0, 2.0, 3.0, 4.0], &[1.0, 2.0, 2.0, 3.0]);
        assert!((r - 0.948_683_3).abs() < 1e-6, "{r}");
    }

    #[test]
    fn proportional_fit_of_a_line_through_zero_and_of_an_offset() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let (a, r2) = proportional_fit(&x, &x.map(|v| 2.5 * v));
        assert!((a - 2.5).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
        // y = 1 + x: a = Σxy/Σx² = 20/14, Σ residual² = 10/7, Σ (y − ȳ)² = 5: R² = 1 − 2/7.
        let (a, r2) = proportional_fit(&x, &x.map(|v| 1.0 + v));
        assert!((a - 20.0 / 14.0).abs() < 1e-12);
        assert!((r2 - (1.0 - 2.0 / 7.0)).abs() < 1e-12, "{r2}");
    }
}
