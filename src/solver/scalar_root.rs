//! The root of one scalar stage equation, for the systems that solve some states alone
//! ([`super::OdeSystem::solve_locals`]).

/// The root of g(u) = u - c*f(u) - rhs, for an `f` that does not increase with u (g then
/// increases), from `start`: Newton's steps kept inside a bracket of the root; the secant
/// through the bracket's ends (false position, Illinois variant: the residual of an end
/// kept twice in a row is halved; kept off the ends, where false position stalls) where
/// Newton leaves the bracket or cycles (the residual changes sign without halving), and
/// bisection if even that falls outside; an outward search of growing reach until the root
/// is bracketed. On the sign-square-root shape of an orifice law about its root Newton
/// cycles between the two sides, each step landing nearly where the last one started,
/// mirrored; the secant through the two lands near the root.
/// `rate` returns f(u) and df/du. Converges whatever the start; stops at a change below
/// `tolerance` or after 60 iterations.
pub fn solve_increasing(rate: impl FnMut(f64) -> (f64, f64), c: f64, rhs: f64, start: f64, tolerance: f64) -> f64 {
    root_increasing(rate, c, rhs, start, tolerance).unwrap_or_else(|last| last)
}

/// [`solve_increasing`], telling a converged root (`Ok`) from the last iterate of a solve
/// that stopped without converging (`Err`): after 60 iterations, or at a rate that is not
/// finite.
pub fn root_increasing(
    mut rate: impl FnMut(f64) -> (f64, f64),
    c: f64,
    rhs: f64,
    start: f64,
    tolerance: f64,
) -> Result<f64, f64> {
    let (mut low, mut high) = (f64::NEG_INFINITY, f64::INFINITY);
    let (mut g_low, mut g_high) = (0.0, 0.0);
    // Which end the last iterate replaced: -1 low, 1 high, 0 none yet.
    let mut last_end = 0;
    let mut g_previous = 0.0;
    let mut u = start;
    let mut reach = tolerance.max(f64::MIN_POSITIVE) * 1e6;
    for _ in 0..60 {
        let (f, df) = rate(u);
        let g = u - c * f - rhs;
        if g == 0.0 {
            return Ok(u);
        }
        if !g.is_finite() {
            return Err(u);
        }
        if g > 0.0 {
            if u < high {
                (high, g_high) = (u, g);
            }
            if last_end == 1 {
                g_low *= 0.5;
            }
            last_end = 1;
        } else {
            if u > low {
                (low, g_low) = (u, g);
            }
            if last_end == -1 {
                g_high *= 0.5;
            }
            last_end = -1;
        }
        let cycling = g * g_previous < 0.0 && g.abs() > 0.5 * g_previous.abs();
        g_previous = g;
        let slope = 1.0 - c * df;
        let mut next = if slope > 0.0 && !cycling { u - g / slope } else { f64::NAN };
        if !(next > low && next < high) {
            next = if low.is_finite() && high.is_finite() {
                let fraction = (-g_low / (g_high - g_low)).clamp(1.0 / 32.0, 31.0 / 32.0);
                let secant = low + fraction * (high - low);
                if secant > low && secant < high { secant } else { 0.5 * (low + high) }
            } else {
                reach *= 4.0;
                if g > 0.0 { u - reach } else { u + reach }
            };
        }
        if (next - u).abs() <= tolerance {
            return Ok(next);
        }
        u = next;
    }
    Err(u)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_local_solve_does_not_cycle_on_a_square_root_law() {
        // g(u) = u - c*f(u) - rhs with f an orifice-like flow -k*sign(u - 1)*sqrt(|u - 1|)
        // (plus a laminar core of 1e-6): stiff (c*k = 1e4), root near u = 1, where Newton
        // alone mirrors its iterate about the root at every step.
        let (k, c, rhs, core) = (1e4, 1.0, 1.0 + 1e-3, 1e-6);
        let mut evaluations = 0;
        let rate = |u: f64| {
            evaluations += 1;
            let d = u - 1.0;
            let r = (d * d + core * core).sqrt().sqrt();
            (-k * d / r, -k * (0.5 * d * d + core * core) / (r * r * r * r * r))
        };
        let tolerance = 1e-14;
        let root = solve_increasing(rate, c, rhs, 1.2, tolerance);
        // The residual a change of `tolerance` in u makes at the root (slope about
        // 1 + c*k/sqrt(core) = 1e7) bounds it.
        let d = root - 1.0;
        let g = root + c * k * d / (d * d + core * core).sqrt().sqrt() - rhs;
        assert!(g.abs() <= 10.0 * tolerance * (1.0 + c * k / core.sqrt()), "residual {g:e} at {root}");
        // Bisection alone from the first bracket (0.2 wide) to 1e-14 would take 44.
        assert!(evaluations <= 20, "{evaluations} evaluations");
    }

    #[test]
    fn a_solve_that_stops_without_converging_says_so() {
        // A root found (f = -u, root of u + u - 1 at 0.5) against a rate that is not finite
        // and one whose slope points away from every root, so that only the iteration
        // limit stops it (f = u*u + 1: g = u - u^2 - 2 has no root).
        assert_eq!(root_increasing(|u| (-u, -1.0), 1.0, 1.0, 3.0, 1e-12), Ok(0.5));
        assert!(root_increasing(|_| (f64::NAN, 0.0), 1.0, 1.0, 3.0, 1e-12).is_err());
        let last = root_increasing(|u| (u * u + 1.0, 2.0 * u), 1.0, 1.0, 3.0, 1e-12);
        assert!(last.is_err(), "{last:?}");
        // solve_increasing gives the same value either way.
        assert_eq!(solve_increasing(|u| (u * u + 1.0, 2.0 * u), 1.0, 1.0, 3.0, 1e-12), last.unwrap_err());
    }
}
