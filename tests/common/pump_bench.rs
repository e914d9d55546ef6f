//! The pump alone between two fixed pressures: the bench of Fig. 3.4 (volumetric
//! efficiency) and Fig. 3.11 (friction), a fixture of the model's own per-piston equations
//! for `tests/physics_pistons.rs` and `tools/pump-bench` (which includes this file).
//! The pump lines are held at the intake (the case, 0 Pa) and the output pressure, E at
//! -Emax (side A delivers) and the shaft speed fixed; only the piston chambers evolve, by the
//! integrator of the model.

use ieha::model::circuit::detailed::{self, lines, pistons};
use ieha::model::context::Context;
use ieha::model::params::{Parameters, PumpModel};
use ieha::model::{Dynamics, Ieha, Inputs};
use ieha::solver::{Integrator, Method, OdeSystem};
use std::f64::consts::TAU;

/// What the bench measures over a revolution.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BenchResult {
    /// Delivered volume over the geometric one, 2*N*Sp*Emax*f per second.
    pub volumetric_efficiency: f64,
    /// Mean piston-rotor friction power [W].
    pub friction_power: f64,
    /// Mean leak past the pistons [m3/s].
    pub leakage: f64,
}

/// The bench's system: the full state vector of the per-piston model, every state but the
/// pistons held. Quadratures: the volume delivered into the output line, the leak, the
/// friction energy.
pub struct PumpBench {
    pub params: Parameters,
    context: Context,
    inputs: Inputs,
}

impl PumpBench {
    /// The bench for `params` (switched to the per-piston pump) at the output pressure
    /// `p_out` [Pa], and its initial state: each piston at the pressure of the side its port
    /// is open to.
    pub fn new(mut params: Parameters, p_out: f64) -> (Self, Vec<f64>) {
        params.model.pump = PumpModel::Pistons;
        params.accumulator.initial_pressure = 0.0;
        params.accumulator.precharge_pressure = 0.0;
        let context = Context::new(&params);
        let layout = context.layout;
        let mut x = Ieha::new(params.clone(), 0.0).state().to_vec();
        x[0] = -params.carriage.e_max;
        (x[layout.line_a()], x[layout.line_b()]) = lines::line_states(&params, layout, &x, p_out, 0.0);
        let bench = Self { params, context, inputs: Inputs::default() };
        let circuit = bench.dynamics().circuit;
        for k in 0..layout.pistons {
            let theta = TAU * k as f64 / layout.pistons as f64;
            let pressure = if theta.sin() > 0.0 { p_out } else { 0.0 };
            x[layout.first_piston() + k] =
                pistons::volume(&circuit, 0.0, &x, k) * bench.params.fluid.content(pressure).0;
        }
        (bench, x)
    }

    fn dynamics(&self) -> Dynamics<'_> {
        Dynamics::new(&self.params, &self.inputs, &self.context, 0.0)
    }

    /// Runs two revolutions in `steps_per_revolution` steps each and measures the second.
    pub fn run(params: Parameters, p_out: f64, steps_per_revolution: usize) -> BenchResult {
        let (system, mut x) = Self::new(params, p_out);
        let p = &system.params;
        let revolution = TAU / p.pump.speed;
        let mut integrator = Integrator::new(Method::Sdirk2, 1e-4);
        let mut q = vec![0.0; 3];
        let h = revolution / steps_per_revolution as f64;
        let mut at_one = [0.0; 3];
        for k in 0..2 * steps_per_revolution {
            integrator.step(&system, k as f64 * h, &mut x, &mut q, h, true, &|_| Ok(())).expect("the bench's step");
            if k + 1 == steps_per_revolution {
                at_one.copy_from_slice(&q);
            }
        }
        let geometric = p.pump.flow(p.carriage.e_max).abs() * revolution;
        BenchResult {
            volumetric_efficiency: (q[0] - at_one[0]) / geometric,
            leakage: (q[1] - at_one[1]) / revolution,
            friction_power: (q[2] - at_one[2]) / revolution,
        }
    }
}

impl OdeSystem for PumpBench {
    fn dimension(&self) -> usize {
        self.context.layout.count()
    }
    fn scales(&self, x: &[f64], scale: &mut [f64]) {
        self.dynamics().scales(x, scale)
    }
    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.dynamics().derivatives(t, x, dx);
        // Everything but the pistons is held.
        let first = self.context.layout.first_piston();
        dx[..first].iter_mut().for_each(|v| *v = 0.0);
    }
    fn quadratures(&self) -> usize {
        3
    }
    fn quadrature_rates(&self, t: f64, x: &[f64], dq: &mut [f64]) {
        let ev = detailed::evaluate(&self.dynamics().circuit, t, x, None, true);
        dq[0] = ev.pump_flow;
        dq[1] = ev.leakage;
        dq[2] = ev.friction_power;
    }
    fn local_states(&self) -> usize {
        self.context.layout.pistons
    }
    fn solve_locals(&self, t: f64, x: &mut [f64], c: f64, rhs: &[f64], scale: &[f64]) -> u32 {
        pistons::solve(&self.dynamics().circuit, t, x, c, rhs, scale)
    }
}
