//! The iteration matrix M = I - c*J of a system whose trailing l states are *local*
//! ([`super::OdeSystem::local_states`]): each local's rate depends on itself and on the
//! g = n - l leading states only, so J is a bordered (arrowhead) matrix
//!   J = [ J_GG  J_GL ]
//!       [ J_LG  diag ]
//! with a diagonal local block. Eliminating the locals leaves the g x g Schur complement
//!   S = (I - c*J_GG) - c^2 * J_GL * diag(1 - c*J_kk)^-1 * J_LG,
//! factored densely; factoring costs O(g^2 l + g^3) and a solve O(g l + g^2), linear in the
//! number of locals, where the dense LU of M costs O(n^3) and O(n^2).
//!
//! No pivoting across the local block: a local's pivot is 1 - c*J_kk, which for the rates
//! that fall with their own state (J_kk <= 0, every dissipative chamber) is at least 1. A
//! pivot near zero is reported as singular, as the dense LU reports a zero column.

use super::dense::DenseLu;

/// Where the blocks of a bordered Jacobian sit in its flat storage, for n states of which
/// the last `locals` are local (g = n - locals leading):
///   [0, g*g)                 J_GG, column-major
///   then g*l                 J_GL, column k of the locals' columns at k*g (rows 0..g)
///   then l*g                 J_LG, row k at k*g (columns 0..g)
///   then l                   the diagonal d f_k / d x_k of the locals
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    pub n: usize,
    pub locals: usize,
}

impl Layout {
    pub fn leading(&self) -> usize {
        self.n - self.locals
    }

    #[allow(clippy::len_without_is_empty)] // the length of a storage, never empty
    pub fn len(&self) -> usize {
        let (g, l) = (self.leading(), self.locals);
        g * g + 2 * g * l + l
    }

    pub fn border(&self) -> usize {
        self.leading() * self.leading()
    }

    pub fn rows(&self) -> usize {
        self.border() + self.leading() * self.locals
    }

    pub fn diagonal(&self) -> usize {
        self.rows() + self.leading() * self.locals
    }

    /// The entry (i, j) of J from its flat storage `jac` (0 where the structure has none).
    pub fn entry(&self, jac: &[f64], i: usize, j: usize) -> f64 {
        let g = self.leading();
        match (i < g, j < g) {
            (true, true) => jac[j * g + i],
            (true, false) => jac[self.border() + (j - g) * g + i],
            (false, true) => jac[self.rows() + (i - g) * g + j],
            (false, false) if i == j => jac[self.diagonal() + (i - g)],
            (false, false) => 0.0,
        }
    }

    /// The dense column-major n x n matrix of `jac` (tests and diagnostics).
    pub fn to_dense(&self, jac: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut out = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                out[j * n + i] = self.entry(jac, i, j);
            }
        }
        out
    }
}

#[derive(Clone, Debug, Default)]
pub struct BorderedLu {
    g: usize,
    l: usize,
    schur: DenseLu,
    /// Row-major S, before factoring.
    s: Vec<f64>,
    /// c*J_GL (column k at k*g), c*J_LG (row k at k*g), 1/(1 - c*J_kk).
    c_gl: Vec<f64>,
    c_lg: Vec<f64>,
    inv_d: Vec<f64>,
}

/// A local pivot 1 - c*J_kk below this is treated as singular (elimination without pivoting
/// would amplify rounding by its inverse).
const SMALLEST_PIVOT: f64 = 1e-12;

impl BorderedLu {
    /// Factors I - c*J for the bordered Jacobian `jac` of `layout`; false if singular.
    pub fn factor_iteration_matrix(&mut self, layout: Layout, jac: &[f64], c: f64) -> bool {
        debug_assert_eq!(jac.len(), layout.len());
        let (g, l) = (layout.leading(), layout.locals);
        self.g = g;
        self.l = l;
        self.c_gl.clear();
        self.c_gl.extend(jac[layout.border()..layout.rows()].iter().map(|v| c * v));
        self.c_lg.clear();
        self.c_lg.extend(jac[layout.rows()..layout.diagonal()].iter().map(|v| c * v));
        self.inv_d.clear();
        for &d in &jac[layout.diagonal()..] {
            let pivot = 1.0 - c * d;
            #[allow(clippy::neg_cmp_op_on_partial_ord)] // one comparison that NaN fails too
            if !(pivot.abs() >= SMALLEST_PIVOT) {
                return false;
            }
            self.inv_d.push(1.0 / pivot);
        }
        // S = I - c*J_GG - sum_k (c*J_GL[:, k]) (c*J_LG[k, :]) / D_k, row-major.
        self.s.resize(g * g, 0.0);
        for i in 0..g {
            for j in 0..g {
                self.s[i * g + j] = if i == j { 1.0 } else { 0.0 } - c * jac[j * g + i];
            }
        }
        // Zipped chunks: no bounds checks in the loops that run at every factorisation.
        for ((column, row), &inv) in self.c_gl.chunks_exact(g).zip(self.c_lg.chunks_exact(g)).zip(&self.inv_d) {
            for (&c_i, s_row) in column.iter().zip(self.s.chunks_exact_mut(g)) {
                let a = c_i * inv;
                if a != 0.0 {
                    for (s_ij, &r_j) in s_row.iter_mut().zip(row) {
                        *s_ij -= a * r_j;
                    }
                }
            }
        }
        self.schur.factor_row_major(g, &self.s)
    }

    /// Solves M x = b in place.
    pub fn solve(&self, b: &mut [f64]) {
        debug_assert_eq!(b.len(), self.g + self.l);
        // The per-piston model's ten leading states (eight, and the two pump lines) get their
        // own copy of the loops with a constant bound, as `DenseLu` does: the same operations
        // in the same order, so the same bits.
        match self.g {
            10 => self.eliminate_and_solve(10, b),
            g => self.eliminate_and_solve(g, b),
        }
    }

    /// [`Self::solve`] with `g` leading states (a constant where inlined).
    #[inline(always)]
    fn eliminate_and_solve(&self, g: usize, b: &mut [f64]) {
        let (lead, local) = b.split_at_mut(g);
        // Zipped chunks, no bounds checks: these loops run at every Newton iteration.
        // b_G + c*J_GL * D^-1 b_L, then S x_G = that.
        for ((column, &b_k), &inv) in self.c_gl.chunks_exact(g).zip(local.iter()).zip(&self.inv_d) {
            let y = b_k * inv;
            if y != 0.0 {
                for (lead_i, &c_i) in lead.iter_mut().zip(column) {
                    *lead_i += c_i * y;
                }
            }
        }
        self.schur.solve(lead);
        // x_L = D^-1 (b_L + c*J_LG x_G).
        for ((row, b_k), &inv) in self.c_lg.chunks_exact(g).zip(local.iter_mut()).zip(&self.inv_d) {
            let s = row.iter().zip(lead.iter()).fold(*b_k, |s, (&r_j, &x_j)| s + r_j * x_j);
            *b_k = s * inv;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A bordered Jacobian with leading entries of both signs and a dissipative local
    /// diagonal, deterministic.
    fn sample(layout: Layout) -> Vec<f64> {
        let mut seed = 0x2545f4914f6cdd1du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut jac: Vec<f64> = (0..layout.len()).map(|_| 10.0 * next()).collect();
        for d in &mut jac[layout.diagonal()..] {
            *d = -1e3 * (1.0 + d.abs());
        }
        jac
    }

    #[test]
    fn the_bordered_solve_is_the_dense_lu_on_the_same_matrix() {
        for (n, locals) in [(12, 2), (30, 20), (50, 40), (13, 0)] {
            let layout = Layout { n, locals };
            let jac = sample(layout);
            let c = 0.3;
            let mut bordered = BorderedLu::default();
            assert!(bordered.factor_iteration_matrix(layout, &jac, c));
            let mut dense = DenseLu::default();
            assert!(dense.factor_iteration_matrix(n, &layout.to_dense(&jac), c));
            let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.1).collect();
            let (mut x, mut y) = (b.clone(), b.clone());
            bordered.solve(&mut x);
            dense.solve(&mut y);
            let size = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for i in 0..n {
                // Both are backward stable on a matrix of condition ~1e2-1e3 here: 1e-12.
                assert!((x[i] - y[i]).abs() <= 1e-12 * size, "n {n} locals {locals} x{i}: {} vs {}", x[i], y[i]);
            }
        }
    }

    #[test]
    fn a_vanishing_local_pivot_is_reported() {
        let layout = Layout { n: 4, locals: 2 };
        let mut jac = sample(layout);
        jac[layout.diagonal()] = 2.0; // 1 - 0.5*2 = 0
        assert!(!BorderedLu::default().factor_iteration_matrix(layout, &jac, 0.5));
    }
}
