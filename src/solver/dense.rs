//! LU factorisation with partial pivoting of the small dense iteration matrices of the
//! implicit methods, M = I - c*J, in place and without allocation.
//!
//! nalgebra's dynamically sized LU is general and allocates; these loops, specialised to
//! the models' sizes, take about half its time to factor and a third to solve, and the
//! solve runs several times per step.

#[derive(Clone, Debug, Default)]
pub struct DenseLu {
    n: usize,
    /// Row-major L (unit diagonal, below) and U (on and above the diagonal).
    a: Vec<f64>,
    pivots: Vec<usize>,
}

impl DenseLu {
    /// Factors I - c*J for the column-major n x n Jacobian `jac`; false if singular.
    pub fn factor_iteration_matrix(&mut self, n: usize, jac: &[f64], c: f64) -> bool {
        debug_assert_eq!(jac.len(), n * n);
        self.n = n;
        self.a.resize(n * n, 0.0);
        self.pivots.resize(n, 0);
        // The sizes of the models' iteration matrices get their own copies of the loops,
        // with constant bounds (unrolled, no bounds checks); the same operations in the
        // same order, so the same bits.
        match n {
            8 => iteration_matrix(8, &mut self.a, jac, c),
            10 => iteration_matrix(10, &mut self.a, jac, c),
            _ => iteration_matrix(n, &mut self.a, jac, c),
        }
        self.factor()
    }

    /// Factors the row-major n x n matrix `a`; false if singular.
    pub fn factor_row_major(&mut self, n: usize, a: &[f64]) -> bool {
        debug_assert_eq!(a.len(), n * n);
        self.n = n;
        self.a.clear();
        self.a.extend_from_slice(a);
        self.pivots.resize(n, 0);
        self.factor()
    }

    fn factor(&mut self) -> bool {
        let (n, a, pivots) = (self.n, &mut self.a[..], &mut self.pivots[..]);
        match n {
            8 => factor(8, a, pivots),
            10 => factor(10, a, pivots),
            _ => factor(n, a, pivots),
        }
    }

    /// Solves M x = b in place.
    pub fn solve(&self, b: &mut [f64]) {
        let (n, a, pivots) = (self.n, &self.a[..], &self.pivots[..]);
        match n {
            8 => solve(8, a, pivots, b),
            10 => solve(10, a, pivots, b),
            _ => solve(n, a, pivots, b),
        }
    }
}

/// a = I - c*J (row-major) from the column-major `jac`. Inlined into each size's branch,
/// where `n` is a constant.
#[inline(always)]
fn iteration_matrix(n: usize, a: &mut [f64], jac: &[f64], c: f64) {
    let (a, jac) = (&mut a[..n * n], &jac[..n * n]);
    for i in 0..n {
        for j in 0..n {
            a[i * n + j] = if i == j { 1.0 } else { 0.0 } - c * jac[j * n + i];
        }
    }
}

/// In-place LU with partial pivoting of the row-major n x n `a`; false if singular.
#[inline(always)]
fn factor(n: usize, a: &mut [f64], pivots: &mut [usize]) -> bool {
    let (a, pivots) = (&mut a[..n * n], &mut pivots[..n]);
    for k in 0..n {
        let mut p = k;
        let mut largest = a[k * n + k].abs();
        for i in k + 1..n {
            let v = a[i * n + k].abs();
            if v > largest {
                largest = v;
                p = i;
            }
        }
        pivots[k] = p;
        if largest == 0.0 || !largest.is_finite() {
            return false;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let inverse = 1.0 / a[k * n + k];
        for i in k + 1..n {
            let l = a[i * n + k] * inverse;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    true
}

/// Solves (LU) x = b in place from [`factor`]'s result.
#[inline(always)]
fn solve(n: usize, a: &[f64], pivots: &[usize], b: &mut [f64]) {
    let (a, pivots, b) = (&a[..n * n], &pivots[..n], &mut b[..n]);
    for k in 0..n {
        b.swap(k, pivots[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in i + 1..n {
            s -= a[i * n + j] * b[j];
        }
        b[i] = s / a[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn solves_like_nalgebra_with_pivoting() {
        let n = 8;
        // A Jacobian whose iteration matrix needs row exchanges (zero leading diagonal).
        let jac = DMatrix::<f64>::from_fn(n, n, |i, j| if i == j { 1.0 } else { ((i * 7 + j * 3) % 5) as f64 - 2.0 });
        let c = 1.0;
        let mut lu = DenseLu::default();
        assert!(lu.factor_iteration_matrix(n, jac.as_slice(), c));
        let m = DMatrix::<f64>::identity(n, n) - &jac * c;
        let b = DVector::<f64>::from_fn(n, |i, _| i as f64 - 3.0);
        let expected = m.clone().lu().solve(&b).unwrap();
        let mut x = b.as_slice().to_vec();
        lu.solve(&mut x);
        for i in 0..n {
            assert!((x[i] - expected[i]).abs() < 1e-12 * expected.amax(), "{x:?} vs {expected}");
        }
        let residual = &m * DVector::from_vec(x) - &b;
        assert!(residual.amax() < 1e-12);
    }

    #[test]
    fn a_singular_matrix_is_reported() {
        let mut lu = DenseLu::default();
        assert!(!lu.factor_iteration_matrix(2, &[1.0, 0.0, 0.0, 1.0], 1.0), "I - I = 0");
        // I - 0.5*[[1, 1], [1, 1]] = [[0.5, -0.5], [-0.5, 0.5]]: singular too.
        assert!(!lu.factor_iteration_matrix(2, &[1.0, 1.0, 1.0, 1.0], 0.5));
        assert!(lu.factor_iteration_matrix(2, &[1.0, 1.0, 1.0, 1.0], 0.25));
    }
}
