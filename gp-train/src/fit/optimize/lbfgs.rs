//! L-BFGS on the analytic gradient (maximising L by minimising −L), with a backtracking line
//! search on the Armijo condition. Memory of 10 pairs; updates with non-positive curvature are
//! skipped. Stops when the gradient is tiny relative to |L|, when an iteration improves L by less
//! than 1e-12 relative, when the line search cannot improve, or at the evaluation budget.

use super::{OptimizeOptions, Optimum};
use crate::fit::likelihood::Likelihood;

const MEMORY: usize = 10;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Scales of the start points [`maximize_from_starts`] tries.
pub const START_SCALES: [f64; 3] = [1.0, 2.0, 4.0];

/// L-BFGS from `x0` scaled by each of [`START_SCALES`], keeping the best end point (the first
/// on ties); evaluations are summed over all runs. Each start gets an equal share of the budget
/// (and the share a converged start left unused), so a slow first start cannot starve the others.
///
/// Why: at MERL data scales the likelihood has many local maxima, and a local method ends in the
/// basin of its start. Points inside the unit ball (the PCA start) sit where K is nearly all ones;
/// wider copies of the same configuration reach better maxima (on the 24-material synthetic
/// test database: −7.13e10 from scale 1, −3.98e10 from 2, −3.97e10 from 4; Hooke–Jeeves, whose
/// 0.5-sized first steps spread the points, −4.19e10 in its whole 20,000-evaluation budget).
pub fn maximize_from_starts(
    lik: &Likelihood,
    x0: &[f64],
    opts: OptimizeOptions,
    on_eval: &dyn Fn(usize, f64),
) -> Optimum {
    let mut best: Option<Optimum> = None;
    let mut used = 0usize;
    let mut max_jitter = 0.0f64;
    for (k, scale) in START_SCALES.into_iter().enumerate() {
        if used >= opts.max_evals {
            break;
        }
        let start: Vec<f64> = x0.iter().map(|v| v * scale).collect();
        let left = START_SCALES.len() - k;
        let budget = OptimizeOptions {
            max_evals: (opts.max_evals - used).div_ceil(left),
        };
        let offset = used;
        let run = maximize(lik, &start, budget, &|e, v| on_eval(offset + e, v));
        used += run.evaluations;
        max_jitter = max_jitter.max(run.max_jitter);
        if best.as_ref().is_none_or(|b| run.value > b.value) {
            best = Some(run);
        }
    }
    let mut best = best.expect("at least one start runs");
    best.evaluations = used;
    best.max_jitter = max_jitter;
    best
}

/// Maximises L from `x0`. Each evaluation computes L and its gradient.
pub fn maximize(
    lik: &Likelihood,
    x0: &[f64],
    opts: OptimizeOptions,
    on_eval: &dyn Fn(usize, f64),
) -> Optimum {
    let mut evals = 0usize;
    let mut max_jitter = 0.0f64;
    // f = −L and its gradient; None where L cannot be evaluated.
    let mut evaluate = |x: &[f64], evals: &mut usize| -> Option<(f64, Vec<f64>)> {
        *evals += 1;
        let e = lik.evaluate(x, true).ok()?;
        max_jitter = max_jitter.max(e.jitter);
        let g = e.gradient?;
        if !e.value.is_finite() || g.iter().any(|v| !v.is_finite()) {
            return None;
        }
        Some((-e.value, g.into_iter().map(|v| -v).collect()))
    };
    let mut x = x0.to_vec();
    let Some((mut f, mut g)) = evaluate(&x, &mut evals) else {
        return Optimum {
            x,
            value: f64::NEG_INFINITY,
            evaluations: evals,
            max_jitter,
        };
    };
    on_eval(evals, -f);
    let mut history: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::new();
    let mut first = true;
    while evals < opts.max_evals {
        // Two-loop recursion: d = −H g.
        let mut q = g.clone();
        let mut alphas = Vec::with_capacity(history.len());
        for (s, y, rho) in history.iter().rev() {
            let a = rho * dot(s, &q);
            for (qi, yi) in q.iter_mut().zip(y) {
                *qi -= a * yi;
            }
            alphas.push(a);
        }
        if let Some((s, y, _)) = history.last() {
            let gamma = dot(s, y) / dot(y, y);
            for qi in &mut q {
                *qi *= gamma;
            }
        }
        for ((s, y, rho), a) in history.iter().zip(alphas.iter().rev()) {
            let b = rho * dot(y, &q);
            for (qi, si) in q.iter_mut().zip(s) {
                *qi += (a - b) * si;
            }
        }
        let mut d: Vec<f64> = q.into_iter().map(|v| -v).collect();
        let mut slope = dot(&g, &d);
        if slope >= 0.0 {
            // Not a descent direction: restart from steepest descent.
            history.clear();
            d = g.iter().map(|v| -v).collect();
            slope = dot(&g, &d);
            first = true;
        }
        // The first step moves the points by at most 0.1 (latent units).
        let mut step = if first {
            let dmax = d.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            (0.1 / dmax).min(1.0)
        } else {
            1.0
        };
        let mut accepted = None;
        while evals < opts.max_evals && step > 1e-20 {
            let xn: Vec<f64> = x.iter().zip(&d).map(|(a, b)| a + step * b).collect();
            if let Some((fnew, gnew)) = evaluate(&xn, &mut evals) {
                if fnew <= f + 1e-4 * step * slope {
                    accepted = Some((xn, fnew, gnew));
                    break;
                }
            }
            step *= 0.5;
        }
        let Some((xn, fnew, gnew)) = accepted else {
            break;
        };

        on_eval(evals, -fnew);
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gnew.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sy = dot(&s, &y);
        if sy > 1e-12 * dot(&y, &y).sqrt() * dot(&s, &s).sqrt() {
            if history.len() == MEMORY {
                history.remove(0);
            }
            history.push((s, y, 1.0 / sy));
        }
        let improvement = f - fnew;
        x = xn;
        f = fnew;
        g = gnew;
        first = false;
        let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if improvement <= 1e-12 * f.abs().max(1.0) || gmax <= 1e-10 * f.abs().max(1.0) {
            break;
        }
    }
    Optimum {
        x,
        value: -f,
        evaluations: evals,
        max_jitter,
    }
}
