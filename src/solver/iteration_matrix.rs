//! The iteration matrix M = I - gamma*h*J that every implicit stage solves with: the Jacobian
//! J it is built from (dense, or bordered for a system with local states), its LU factors,
//! and the solves. J is taken where the caller says and kept until the caller refreshes it;
//! the factors are kept while gamma*h stays the same.

use super::bordered::{self, BorderedLu};
use super::dense::DenseLu;
use super::jacobian::{JacobianWork, bordered_jacobian, jacobian};
use super::system::OdeSystem;
use nalgebra::DMatrix;

/// M = I - gamma*h*J could not be factorised: a pivot vanished.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Singular;

#[derive(Clone, Debug)]
pub struct IterationMatrix {
    /// J, empty until the first refresh: column-major n*n if `locals` is 0, else the
    /// bordered storage of [`bordered::Layout`] (a system with that many local states and
    /// their partials).
    jacobian: Vec<f64>,
    /// The number of local states `jacobian` is stored for (0: dense).
    locals: usize,
    /// gamma*h of the current factorisation, if any.
    factored: Option<f64>,
    lu: DenseLu,
    bordered: BorderedLu,
    /// f at the point of the Jacobian, and the work space of its differences.
    f: Vec<f64>,
    dense: DMatrix<f64>,
    work: JacobianWork,
    /// Jacobians taken (each evaluates f once at its point) and factorisations made.
    pub jacobians: u64,
    pub factorisations: u64,
}

impl Default for IterationMatrix {
    fn default() -> Self {
        Self {
            jacobian: Vec::new(),
            locals: 0,
            factored: None,
            lu: DenseLu::default(),
            bordered: BorderedLu::default(),
            f: Vec::new(),
            dense: DMatrix::zeros(0, 0),
            work: JacobianWork::default(),
            jacobians: 0,
            factorisations: 0,
        }
    }
}

/// Whether `jacobian`, stored for `locals` local states, is empty or of the size its layout
/// has for dimension `n`.
fn jacobian_fits(jacobian: &[f64], locals: usize, n: usize) -> bool {
    let size = if locals == 0 {
        Some(n * n)
    } else if locals < n {
        Some(bordered::Layout { n, locals }.len())
    } else {
        None
    };
    size.is_some_and(|size| jacobian.is_empty() || jacobian.len() == size)
}

impl IterationMatrix {
    /// Whether a Jacobian for a system of dimension `n` is held.
    pub fn has_jacobian(&self, n: usize) -> bool {
        !self.jacobian.is_empty() && jacobian_fits(&self.jacobian, self.locals, n)
    }

    /// Whether the held Jacobian could belong to a system of dimension `n`: empty or of its
    /// size, and finite.
    pub fn fits(&self, n: usize) -> bool {
        jacobian_fits(&self.jacobian, self.locals, n) && self.jacobian.iter().all(|v| v.is_finite())
    }

    /// Takes J at (t, x), dropping the factorisation: bordered if the system has local states
    /// and their partials (linear in their number), dense otherwise.
    pub fn refresh<S: OdeSystem + ?Sized>(&mut self, system: &S, t: f64, x: &[f64]) {
        let n = x.len();
        // f(x) in a local: the differences below then read it without reloading the buffer.
        let mut f_x = std::mem::take(&mut self.f);
        f_x.resize(n, 0.0);
        system.derivatives(t, x, &mut f_x);
        self.jacobians += 1;
        self.factored = None;
        let locals = system.local_states();
        if locals > 0 && locals < n {
            let layout = bordered::Layout { n, locals };
            if bordered_jacobian(system, t, x, &f_x, layout, &mut self.jacobian, &mut self.work) {
                self.locals = locals;
                self.f = f_x;
                return;
            }
        }
        jacobian(system, t, x, &f_x, &mut self.dense, &mut self.work);
        self.f = f_x;
        self.locals = 0;
        self.jacobian.clear();
        self.jacobian.extend_from_slice(self.dense.as_slice());
        debug_assert_eq!(self.jacobian.len(), n * n);
    }

    /// Factorises M = I - gamma_h*J for dimension `n`, unless the current factorisation
    /// already is that one.
    pub fn factor(&mut self, n: usize, gamma_h: f64) -> Result<(), Singular> {
        if self.factored == Some(gamma_h) {
            return Ok(());
        }
        self.factorisations += 1;
        let factored = if self.locals == 0 {
            self.lu.factor_iteration_matrix(n, &self.jacobian, gamma_h)
        } else {
            let layout = bordered::Layout { n, locals: self.locals };
            self.bordered.factor_iteration_matrix(layout, &self.jacobian, gamma_h)
        };
        if factored {
            self.factored = Some(gamma_h);
            Ok(())
        } else {
            self.factored = None;
            Err(Singular)
        }
    }

    pub fn is_factored(&self) -> bool {
        self.factored.is_some()
    }

    /// b = M^-1 b on the current factorisation.
    pub fn solve(&self, b: &mut [f64]) {
        if self.locals == 0 {
            self.lu.solve(b);
        } else {
            self.bordered.solve(b);
        }
    }

    /// The diagonal entries J_ii of a system of dimension `n`, by index.
    pub fn diagonal(&self, n: usize) -> impl Fn(usize) -> f64 + '_ {
        let (layout, jacobian) = (bordered::Layout { n, locals: self.locals }, &self.jacobian[..]);
        move |i| layout.entry(jacobian, i, i)
    }

    /// Copies J and its layout out, for a saved state.
    pub fn save(&self, jacobian: &mut Vec<f64>, locals: &mut usize) {
        jacobian.clone_from(&self.jacobian);
        *locals = self.locals;
    }

    /// Continues from a saved J and its layout, dropping the factorisation of the one it
    /// replaces.
    pub fn restore(&mut self, jacobian: &[f64], locals: usize) {
        self.jacobian.clear();
        self.jacobian.extend_from_slice(jacobian);
        self.locals = locals;
        self.factored = None;
    }
}
