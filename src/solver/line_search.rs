//! The backtracking line search of Newton's method. Orifice flows grow like sqrt(dp): plain
//! Newton on a square root overshoots and oscillates. Across the kink of an orifice law
//! near zero drop a full step can land as far on the other side, lowering the residual a
//! little at each of many cycling iterations; a shorter step lands near the root.

/// Smallest fraction of a Newton correction the line search tries.
const MIN_DAMPING: f64 = 1.0 / 64.0;
/// A step of lambda times the Newton correction is good enough when it lowers the residual
/// norm by at least this fraction of lambda (a full step: by a tenth).
const SUFFICIENT_DECREASE: f64 = 0.1;

/// The longest step lambda (1, 1/2, ... down to [`MIN_DAMPING`]) that lowers the residual
/// norm from `norm` by a fair share of what the linearisation promises (Armijo), with the
/// norm `trial(lambda)` reached: (lambda, norm at lambda). If no step achieves that, the one
/// that lowered the norm most, evaluated again so that its residual is the caller's last;
/// if none lowered it, the smallest. `trial` evaluates the iterate u + lambda*delta.
pub fn backtrack(norm: f64, mut trial: impl FnMut(f64) -> f64) -> (f64, f64) {
    let mut lambda = 1.0;
    let mut lowest: Option<(f64, f64)> = None; // (residual norm, lambda)
    loop {
        let trial_norm = trial(lambda);
        if trial_norm <= (1.0 - SUFFICIENT_DECREASE * lambda) * norm {
            return (lambda, trial_norm);
        }
        if trial_norm < lowest.map_or(norm, |(lowest, _)| lowest) {
            lowest = Some((trial_norm, lambda));
        }
        if lambda <= MIN_DAMPING {
            return match lowest {
                Some((_, best)) if best != lambda => (best, trial(best)),
                _ => (lambda, trial_norm),
            };
        }
        lambda *= 0.5;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The line search on a residual norm given as a function of lambda, with the lambdas
    /// it tried.
    fn search(norm: f64, at: impl Fn(f64) -> f64) -> ((f64, f64), Vec<f64>) {
        let mut tried = Vec::new();
        let result = backtrack(norm, |lambda| {
            tried.push(lambda);
            at(lambda)
        });
        (result, tried)
    }

    #[test]
    fn a_full_step_that_lowers_the_residual_enough_is_taken() {
        assert_eq!(search(1.0, |lambda| 1.0 - 0.5 * lambda), ((1.0, 0.5), vec![1.0]));
    }

    #[test]
    fn an_overshooting_step_is_halved_until_it_lowers_the_residual_enough() {
        // |1 - 8*lambda|: the full step lands seven times as far on the other side.
        let ((lambda, norm), tried) = search(1.0, |lambda: f64| (1.0 - 8.0 * lambda).abs());
        assert_eq!((lambda, norm), (0.125, 0.0));
        assert_eq!(tried, [1.0, 0.5, 0.25, 0.125]);
    }

    #[test]
    fn without_enough_decrease_the_best_step_is_evaluated_again_or_the_smallest_kept() {
        // Lowest at lambda = 1/4, never by the share required: re-evaluated last.
        let ((lambda, norm), tried) = search(1.0, |lambda: f64| 0.999 + 1e-4 * (lambda - 0.25).abs());
        assert_eq!((lambda, norm), (0.25, 0.999));
        assert_eq!(tried, [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125, 0.015625, 0.25]);
        // Rising everywhere: the smallest step, with its norm.
        let ((lambda, norm), tried) = search(1.0, |lambda| 1.0 + lambda);
        assert_eq!((lambda, norm), (MIN_DAMPING, 1.0 + MIN_DAMPING));
        assert_eq!(tried.len(), 7);
    }
}
