//! The integrator a model steps with: method selection and the retry policy shared by all
//! methods.

use super::{OdeSystem, Rk4, Sdirk2, StepError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// L-stable, second order, implicit: for stiff systems at large steps.
    Sdirk2,
    /// Classical explicit Runge-Kutta of order 4: the reference at small steps.
    Rk4,
}

impl Method {
    /// Methods by their option number (0: SDIRK2, 1: RK4).
    pub fn from_index(i: i32) -> Option<Self> {
        match i {
            0 => Some(Method::Sdirk2),
            1 => Some(Method::Rk4),
            _ => None,
        }
    }

    pub fn index(self) -> i32 {
        match self {
            Method::Sdirk2 => 0,
            Method::Rk4 => 1,
        }
    }
}

/// A failed attempt is retried as two half steps, down to 1/2^MAX_HALVINGS of the step.
const MAX_HALVINGS: u32 = 6;

#[derive(Clone, Debug)]
pub struct Integrator {
    method: Method,
    sdirk2: Sdirk2,
    rk4: Rk4,
    backup: Vec<f64>,
}

impl Integrator {
    pub fn new(method: Method) -> Self {
        Self { method, sdirk2: Sdirk2::default(), rk4: Rk4::default(), backup: Vec::new() }
    }

    pub fn method(&self) -> Method {
        self.method
    }

    /// Advances `x` from `t` by `h`. A step whose Newton iterations fail, or whose result
    /// `accept` refuses (a state out of its physical range), is retried in halves; if even
    /// the smallest pieces fail, `x` is back at its value at `t` and the error says why.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        accept: &dyn Fn(&[f64]) -> Result<(), String>,
    ) -> Result<(), StepError> {
        // The common case, one successful attempt, copies the state once and allocates nothing.
        let mut start = std::mem::take(&mut self.backup);
        start.clear();
        start.extend_from_slice(x);
        let result = match self.attempt(system, t, x, h, accept) {
            Ok(()) => Ok(()),
            Err(_) => {
                x.copy_from_slice(&start);
                self.in_halves(system, t, x, h, accept, 1)
            }
        };
        if result.is_err() {
            x.copy_from_slice(&start);
        }
        self.backup = start;
        result
    }

    /// One try of the method over [t, t + h], checked by `accept`.
    fn attempt<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        accept: &dyn Fn(&[f64]) -> Result<(), String>,
    ) -> Result<(), String> {
        match self.method {
            Method::Sdirk2 => {
                self.sdirk2.step(system, t, x, h).map_err(|_| "Newton iterations did not converge".to_string())
            }
            Method::Rk4 => {
                self.rk4.step(system, t, x, h);
                Ok(())
            }
        }?;
        accept(x)
    }

    /// [t, t + h] as two halves, each retried in halves again when it fails, down to
    /// `MAX_HALVINGS` levels. On error `x` is left wherever the last piece began.
    fn in_halves<S: OdeSystem + ?Sized>(
        &mut self,
        system: &S,
        t: f64,
        x: &mut [f64],
        h: f64,
        accept: &dyn Fn(&[f64]) -> Result<(), String>,
        depth: u32,
    ) -> Result<(), StepError> {
        let half = 0.5 * h;
        for t0 in [t, t + half] {
            let before = x.to_vec();
            if let Err(reason) = self.attempt(system, t0, x, half, accept) {
                x.copy_from_slice(&before);
                if depth >= MAX_HALVINGS {
                    return Err(StepError {
                        time: t0,
                        reason: format!("{reason} (step {half:e} s, after {depth} halvings)"),
                    });
                }
                self.in_halves(system, t0, x, half, accept, depth + 1)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl OdeSystem for Decay {
        fn dimension(&self) -> usize {
            1
        }
        fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
            dx[0] = -x[0];
        }
    }

    #[test]
    fn refused_results_are_retried_in_halves_then_reported() {
        let mut integrator = Integrator::new(Method::Rk4);
        let mut x = [1.0];
        // Refuse the first three attempts: the step is taken as 1/8 + 1/8 + 1/4 + 1/2 of h.
        let refusals = std::cell::Cell::new(3);
        let attempts = std::cell::Cell::new(0);
        let ok = integrator.step(&Decay, 0.0, &mut x, 0.1, &|_: &[f64]| {
            attempts.set(attempts.get() + 1);
            if refusals.get() > 0 {
                refusals.set(refusals.get() - 1);
                Err("refused".into())
            } else {
                Ok(())
            }
        });
        assert!(ok.is_ok());
        assert_eq!(attempts.get(), 3 + 4);
        // RK4 error per piece is about h^5/120 < 3e-9.
        assert!((x[0] - (-0.1f64).exp()).abs() < 1e-8, "{x:?}");

        let mut x = [1.0];
        let err = integrator.step(&Decay, 0.0, &mut x, 0.1, &|_: &[f64]| Err("never".into())).unwrap_err();
        assert!(err.reason.contains("never") && err.reason.contains("halvings"));
        assert_eq!(x, [1.0], "a failed step must leave the state untouched");
    }
}
