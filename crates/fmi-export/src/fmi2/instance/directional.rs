//! fmi2GetDirectionalDerivative and fmi3GetDirectionalDerivative: the derivatives (Model
//! Exchange) and outputs with respect to the states (Model Exchange) and continuous inputs,
//! along a seed. Rows and columns the model's analytic Jacobian covers are exact; the others
//! are central differences on copies of the model, which is never changed.

use super::Instance;
use crate::fmi2::Model;
use crate::fmi2::logger::Status;
use crate::fmi2::state::{Function, Interface, Standard};
use crate::fmi2::variables::{Causality, Kind, Variability};

/// A variable of a directional derivative, by what it is to the model. Both variants hold a
/// usize, so the enum has no padding that valgrind would see read as uninitialised.
#[derive(Clone, Copy)]
enum Role {
    /// The derivative (an unknown) or the state (a known) of continuous state `i`.
    State(usize),
    /// A continuous Real output (an unknown) or input (a known), by value reference.
    Value(usize),
}

impl Role {
    fn value(vr: u32) -> Role {
        Role::Value(vr as usize)
    }
}

/// The relative size of a difference step: each known moves by at most this of its scale,
/// so the central difference's truncation error (h^2 f''') and its rounding error
/// (eps f / h) are both near 1e-9 relative for laws that bend on the scale of the states.
const DIFFERENCE_STEP: f64 = 1e-6;

impl<M: Model> Instance<M> {
    /// What `vr` is as an unknown (`known` false) or a known, or why it cannot be one: one
    /// role per value (an FMI 3.0 state array has one per element).
    fn roles_of(&self, vr: u32, known: bool) -> Result<Vec<Role>, String> {
        let me = self.interface == Interface::ModelExchange;
        let list = match (self.standard, known) {
            (Standard::Fmi2, true) => M::STATE_VALUE_REFERENCES,
            (Standard::Fmi2, false) => M::DERIVATIVE_VALUE_REFERENCES,
            (Standard::Fmi3, true) => M::FMI3_STATE_VALUE_REFERENCES,
            (Standard::Fmi3, false) => M::FMI3_DERIVATIVE_VALUE_REFERENCES,
        };
        if let Some(positions) = self.state_positions(list, vr).filter(|_| me) {
            return Ok(positions.map(Role::State).collect());
        }
        if let Some(a) = M::ARRAYS.iter().find(|a| a.value_reference == vr).filter(|_| self.standard == Standard::Fmi3)
        {
            return Err(format!("{} is an array that is no continuous state or derivative here", a.name));
        }
        self.role(vr, known).map(|r| vec![r])
    }

    /// What the scalar `vr` is as an unknown or a known, or why it cannot be one.
    fn role(&self, vr: u32, known: bool) -> Result<Role, String> {
        let me = self.interface == Interface::ModelExchange;
        let wanted = if known { Causality::Input } else { Causality::Output };
        match self.lookup(Kind::Real, vr) {
            Some(v) if v.causality == wanted && v.variability == Variability::Continuous => Ok(Role::value(vr)),
            Some(v) => Err(format!(
                "{} is not a{} here (a {} is: {})",
                v.name,
                if known { " known" } else { "n unknown" },
                if known { "known" } else { "unknown" },
                match (known, me) {
                    (true, true) => "a continuous state or a continuous Real input",
                    (true, false) => "a continuous Real input",
                    (false, true) => "a state derivative or a continuous Real output",
                    (false, false) => "a continuous Real output",
                }
            )),
            None => Err(format!("unknown value reference {vr}: no {} variable has it", self.type_name(Kind::Real))),
        }
    }

    /// The directional derivative of `unknowns` along `seed` on `knowns` into `out`.
    pub fn get_directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        out: &mut [f64],
    ) -> Status {
        let f = Function::GetDirectionalDerivative;
        if !M::PROVIDES_DIRECTIONAL_DERIVATIVE {
            return self.unsupported(f, "providesDirectionalDerivative=\"false\"");
        }
        if let Err(s) = self.enter(f) {
            return s;
        }
        let roles = |i: &Self, vrs: &[u32], known: bool| -> Result<Vec<Role>, String> {
            let mut all = Vec::new();
            for &vr in vrs {
                all.extend(i.roles_of(vr, known)?);
            }
            Ok(all)
        };
        let (rows, columns) = match (roles(self, unknowns, false), roles(self, knowns, true)) {
            (Ok(r), Ok(c)) => (r, c),
            (Err(e), _) | (_, Err(e)) => return self.fail(f, &format!("{e}; nothing was computed")),
        };
        if seed.len() != columns.len() || out.len() != rows.len() {
            let message = format!(
                "{} seeds for the {} values of the knowns and {} sensitivities for the {} values of the unknowns \
                 (one per scalar, an array's length for an array)",
                seed.len(),
                columns.len(),
                out.len(),
                rows.len()
            );
            return self.fail(f, &message);
        }
        if let Some(k) = seed.iter().position(|v| !v.is_finite()) {
            return self.fail(f, &format!("the seed of known {} is {}, not a finite number", knowns[k], seed[k]));
        }
        let jacobian = self.core.model.state_jacobian(self.core.time);
        let analytic = |role: &Role| match (role, &jacobian) {
            (Role::State(i), Some((n, _))) => *i < *n,
            _ => false,
        };
        // The seed split into what the analytic Jacobian covers and the rest.
        let rest: Vec<f64> = columns.iter().zip(seed).map(|(c, &v)| if analytic(c) { 0.0 } else { v }).collect();
        let full = self.difference(&rows, &columns, seed);
        let partial = if rest.iter().any(|&v| v != 0.0) {
            self.difference(&rows, &columns, &rest)
        } else {
            vec![0.0; rows.len()]
        };
        for (k, row) in rows.iter().enumerate() {
            out[k] = match (row, &jacobian) {
                (Role::State(i), Some((n, j))) if analytic(row) => {
                    let exact: f64 = columns
                        .iter()
                        .zip(seed)
                        .filter_map(|(c, &v)| match c {
                            Role::State(col) if *col < *n => Some(j[i * n + col] * v),
                            _ => None,
                        })
                        .sum();
                    exact + partial[k]
                }
                _ => full[k],
            };
        }
        match out.iter().position(|v| !v.is_finite()) {
            Some(k) => {
                out.iter_mut().for_each(|v| *v = 0.0);
                self.discard(f, &format!("the directional derivative of {} is not finite; 0 returned", unknowns[k]))
            }
            None => Status::Ok,
        }
    }

    /// The central difference of `rows` along `seed` on `columns`, on two copies of the model.
    fn difference(&self, rows: &[Role], columns: &[Role], seed: &[f64]) -> Vec<f64> {
        let model = &self.core.model;
        let n = self.continuous_state_count();
        let (mut states, mut nominals) = (vec![0.0; n], vec![1.0; n]);
        if self.interface == Interface::ModelExchange {
            model.get_continuous_states(&mut states);
            model.get_nominal_states(&mut nominals);
        }
        // The step: no known moves by more than DIFFERENCE_STEP of its scale.
        let scale = |c: &Role| match c {
            Role::State(i) => nominals[*i].abs().max(states[*i].abs()),
            Role::Value(vr) => model.get_real(*vr as u32).abs().max(1e-6),
        };
        let reach = columns.iter().zip(seed).map(|(c, v)| v.abs() / scale(c)).fold(0.0, f64::max);
        if reach == 0.0 {
            return vec![0.0; rows.len()];
        }
        let h = DIFFERENCE_STEP / reach;
        let evaluate = |sign: f64| {
            let mut copy = model.clone();
            let mut moved = states.clone();
            for (c, &v) in columns.iter().zip(seed) {
                match c {
                    Role::State(i) => moved[*i] += sign * h * v,
                    Role::Value(vr) => {
                        let vr = *vr as u32;
                        copy.set_real(vr, model.get_real(vr) + sign * h * v)
                    }
                }
            }
            if columns.iter().any(|c| matches!(c, Role::State(_))) {
                copy.set_continuous_states(&moved);
            }
            copy.forget_kept_values();
            let mut rates = vec![0.0; n];
            if rows.iter().any(|r| matches!(r, Role::State(_))) {
                copy.get_derivatives(self.core.time, &mut rates);
            }
            rows.iter()
                .map(|r| match r {
                    Role::State(i) => rates[*i],
                    Role::Value(vr) => copy.get_real(*vr as u32),
                })
                .collect::<Vec<_>>()
        };
        let (plus, minus) = (evaluate(1.0), evaluate(-1.0));
        plus.iter().zip(&minus).map(|(p, m)| (p - m) / (2.0 * h)).collect()
    }
}
