//! Hooke–Jeeves pattern search, as in Soler et al. 2018: exploratory moves of ±step along each
//! coordinate, pattern moves along the last improvement, the step halved when nothing improves,
//! stopping once it falls below 5e-4 (or at the evaluation budget).

use super::{value_or_neg_inf, OptimizeOptions, Optimum};
use crate::fit::likelihood::Likelihood;

/// Starting step.
pub const START_STEP: f64 = 0.5;
/// The search stops when the step falls below this.
pub const MIN_STEP: f64 = 5e-4;

/// Maximises L from `x0`.
pub fn maximize(
    lik: &Likelihood,
    x0: &[f64],
    opts: OptimizeOptions,
    on_eval: &dyn Fn(usize, f64),
) -> Optimum {
    let mut max_jitter = 0.0f64;
    let mut evals = 0usize;
    let mut best = f64::NEG_INFINITY;
    let (x, value, evaluations) = maximize_fn(
        &mut |x| {
            evals += 1;
            let v = value_or_neg_inf(lik, x, &mut max_jitter);
            best = best.max(v);
            on_eval(evals, best);
            v
        },
        x0,
        START_STEP,
        opts,
    );
    Optimum {
        x,
        value,
        evaluations,
        max_jitter,
    }
}

/// Maximises any `f` from `x0` with first step `start_step`: (best point, its value,
/// evaluations used).
pub fn maximize_fn(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    start_step: f64,
    opts: OptimizeOptions,
) -> (Vec<f64>, f64, usize) {
    maximize_fn_to(f, x0, start_step, MIN_STEP, opts)
}

/// As [`maximize_fn`], stopping once the step falls below `min_step` instead of [`MIN_STEP`].
pub fn maximize_fn_to(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    start_step: f64,
    min_step: f64,
    opts: OptimizeOptions,
) -> (Vec<f64>, f64, usize) {
    let mut evals = 0usize;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        f(x)
    };
    let mut x = x0.to_vec();
    let mut fx = eval(&x, &mut evals);
    let mut step = start_step;

    // Exploratory moves around `base`: each coordinate tries +step, then −step.
    let explore = |base: &[f64],
                   fbase: f64,
                   step: f64,
                   evals: &mut usize,
                   eval: &mut dyn FnMut(&[f64], &mut usize) -> f64| {
        let mut y = base.to_vec();
        let mut fy = fbase;
        for k in 0..y.len() {
            if *evals >= opts.max_evals {
                break;
            }
            let old = y[k];
            y[k] = old + step;
            let up = eval(&y, evals);
            if up > fy {
                fy = up;
                continue;
            }
            if *evals >= opts.max_evals {
                y[k] = old;
                break;
            }
            y[k] = old - step;
            let down = eval(&y, evals);
            if down > fy {
                fy = down;
            } else {
                y[k] = old;
            }
        }
        (y, fy)
    };

    while step >= min_step && evals < opts.max_evals {
        let (mut y, mut fy) = explore(&x, fx, step, &mut evals, &mut eval);
        if fy > fx {
            // Pattern moves: keep going in the direction that worked while it keeps working.
            loop {
                let previous = std::mem::replace(&mut x, y);
                fx = fy;
                if evals >= opts.max_evals {
                    break;
                }
                let p: Vec<f64> = x.iter().zip(&previous).map(|(a, b)| 2.0 * a - b).collect();
                let fp = eval(&p, &mut evals);
                let (z, fz) = explore(&p, fp, step, &mut evals, &mut eval);
                if fz > fx {
                    y = z;
                    fy = fz;
                } else {
                    break;
                }
            }
        } else {
            step *= 0.5;
        }
    }
    (x, fx, evals)
}
