//! The Butcher tableaus of the diagonally implicit methods, as data.

/// A diagonally implicit, stiffly accurate tableau of up to four stages, every one implicit
/// with gamma on the diagonal. The weights b are the last row of A: y(t + h) is the last
/// stage.
pub struct Tableau {
    pub stages: usize,
    pub gamma: f64,
    pub c: [f64; 4],
    /// Row i: a_i0 .. a_i,i-1, the entries left of the diagonal.
    pub a: [[f64; 3]; 4],
    pub b: [f64; 4],
    /// The embedded solution's weights.
    pub b_hat: [f64; 4],
    /// How much the error estimate of a step grows when the step doubles: 2^(p + 1) for an
    /// embedded solution of order p (its local error is O(h^(p + 1))).
    pub error_growth_per_doubling: f64,
}

/// gamma of Alexander's SDIRK2: the root 1 - sqrt(2)/2 of g^2 - 2g + 1/2, which makes the
/// method L-stable.
const SDIRK2_GAMMA: f64 = 1.0 - std::f64::consts::FRAC_1_SQRT_2;

/// Alexander (1977), the two-stage L-stable SDIRK of order 2, with the embedded first-order
/// solution y + h*k1:
///   Y1 = y + gamma*h*f(t + gamma*h, Y1)
///   Y2 = y + (1 - gamma)*h*f(t + gamma*h, Y1) + gamma*h*f(t + h, Y2),   y(t + h) = Y2
pub const SDIRK2: Tableau = Tableau {
    stages: 2,
    gamma: SDIRK2_GAMMA,
    c: [SDIRK2_GAMMA, 1.0, 0.0, 0.0],
    a: [[0.0; 3], [1.0 - SDIRK2_GAMMA, 0.0, 0.0], [0.0; 3], [0.0; 3]],
    b: [1.0 - SDIRK2_GAMMA, SDIRK2_GAMMA, 0.0, 0.0],
    b_hat: [1.0, 0.0, 0.0, 0.0],
    error_growth_per_doubling: 4.0,
};

/// gamma of Alexander's SDIRK3: the root of 6g^3 - 18g^2 + 9g - 1 in (1/6, 1/2), which makes
/// the method L-stable.
const SDIRK3_GAMMA: f64 = 0.435_866_521_508_459;
const SDIRK3_C2: f64 = 0.5 * (1.0 + SDIRK3_GAMMA);
const SDIRK3_B1: f64 = -0.25 * (6.0 * SDIRK3_GAMMA * SDIRK3_GAMMA - 16.0 * SDIRK3_GAMMA + 1.0);
const SDIRK3_B2: f64 = 0.25 * (6.0 * SDIRK3_GAMMA * SDIRK3_GAMMA - 20.0 * SDIRK3_GAMMA + 5.0);
/// The embedded second-order weights on the first two stages: b^1 + b^2 = 1 and
/// b^1*c1 + b^2*c2 = 1/2.
const SDIRK3_B_HAT2: f64 = (0.5 - SDIRK3_GAMMA) / (SDIRK3_C2 - SDIRK3_GAMMA);

/// Alexander (1977), the three-stage L-stable SDIRK of order 3 (Hairer and Wanner, Solving
/// ODEs II, Table IV.6.5), every stage implicit, with an embedded second-order solution on
/// its first two stages.
pub const SDIRK3: Tableau = Tableau {
    stages: 3,
    gamma: SDIRK3_GAMMA,
    c: [SDIRK3_GAMMA, SDIRK3_C2, 1.0, 0.0],
    a: [[0.0; 3], [SDIRK3_C2 - SDIRK3_GAMMA, 0.0, 0.0], [SDIRK3_B1, SDIRK3_B2, 0.0], [0.0; 3]],
    b: [SDIRK3_B1, SDIRK3_B2, SDIRK3_GAMMA, 0.0],
    b_hat: [1.0 - SDIRK3_B_HAT2, SDIRK3_B_HAT2, 0.0, 0.0],
    error_growth_per_doubling: 8.0,
};

#[cfg(test)]
mod tests {
    use super::*;

    /// Entry (i, j) of the full matrix A, diagonal included.
    fn a(tableau: &Tableau, i: usize, j: usize) -> f64 {
        if j < i {
            tableau.a[i][j]
        } else if i == j {
            tableau.gamma
        } else {
            0.0
        }
    }

    /// Checks the tableau's shape, the order conditions up to `order` and those of the
    /// embedded solution up to `embedded` (and not beyond: the estimate is not zero), and
    /// the growth of the estimate that follows from that order.
    fn assert_orders(tableau: &Tableau, order: u32, embedded: u32) {
        let (s, b, b_hat, c) = (tableau.stages, &tableau.b, &tableau.b_hat, &tableau.c);
        for i in 0..s {
            let row: f64 = (0..s).map(|j| a(tableau, i, j)).sum();
            assert!((row - c[i]).abs() < 1e-12, "row {i}: sum {row} against c {}", c[i]);
            assert!((a(tableau, s - 1, i) - b[i]).abs() < 1e-15, "not stiffly accurate at {i}");
        }
        assert!(b[s..].iter().chain(&b_hat[s..]).all(|&w| w == 0.0), "weights beyond the stages");
        let dot = |w: &[f64; 4], v: &dyn Fn(usize) -> f64| (0..s).map(|i| w[i] * v(i)).sum::<f64>();
        let ac = |i: usize| (0..s).map(|j| a(tableau, i, j) * c[j]).sum::<f64>();
        // Up to order 3: sum b = 1, b.c = 1/2, b.c^2 = 1/3, b.Ac = 1/6.
        let conditions = |w: &[f64; 4]| {
            [
                (1, dot(w, &|_| 1.0), 1.0),
                (2, dot(w, &|i| c[i]), 0.5),
                (3, dot(w, &|i| c[i] * c[i]), 1.0 / 3.0),
                (3, dot(w, &ac), 1.0 / 6.0),
            ]
        };
        for (p, value, expected) in conditions(b) {
            if p <= order {
                assert!((value - expected).abs() < 1e-11, "order {p}: {value} against {expected}");
            }
        }
        for (p, value, expected) in conditions(b_hat) {
            if p <= embedded {
                assert!((value - expected).abs() < 1e-11, "embedded order {p}: {value} against {expected}");
            }
        }
        // The embedded solution is not of the next order (b^.c^p = 1/(p + 1) fails): the
        // estimate is not zero.
        let (_, value, expected) = conditions(b_hat).into_iter().find(|&(p, ..)| p == embedded + 1).unwrap();
        assert!((value - expected).abs() > 1e-3, "the embedded solution is of order {}", embedded + 1);
        assert_eq!(tableau.error_growth_per_doubling, f64::from(2u32.pow(embedded + 1)));
    }

    #[test]
    fn the_sdirk2_tableau_meets_its_order_conditions() {
        assert_orders(&SDIRK2, 2, 1);
        // L-stability: gamma is the root of g^2 - 2g + 1/2.
        let g = SDIRK2.gamma;
        assert!((g * g - 2.0 * g + 0.5).abs() < 1e-15);
    }

    #[test]
    fn the_sdirk3_tableau_meets_its_order_conditions() {
        assert_orders(&SDIRK3, 3, 2);
        // L-stability: gamma is the root of 6g^3 - 18g^2 + 9g - 1.
        let g = SDIRK3.gamma;
        assert!((6.0 * g * g * g - 18.0 * g * g + 9.0 * g - 1.0).abs() < 1e-14);
    }
}
