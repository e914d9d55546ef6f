//! The averaged IEHA (the thesis' Simulink model, section 2.4): servo micro-valve and
//! carriage, averaged micro-pump, ideal passive distributor, asymmetric cylinder and load,
//! assembled into one system of 8 ordinary differential equations.

use super::distributor::Connection;
use super::params::{Parameters, SolverSettings};
use crate::solver::{Checkpoint, Integrator, OdeSystem, StepError, StepGrid};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Indices of the state vector.
pub mod state {
    /// Eccentricity E [m].
    pub const E: usize = 0;
    /// Eccentricity rate E' [m/s].
    pub const E_DOT: usize = 1;
    /// Carriage chamber pressures [Pa].
    pub const P_CARRIAGE_A: usize = 2;
    pub const P_CARRIAGE_B: usize = 3;
    /// Rod position Y [m] from mid-stroke and velocity Y' [m/s].
    pub const Y: usize = 4;
    pub const Y_DOT: usize = 5;
    /// Cylinder chamber pressures [Pa].
    pub const P_A: usize = 6;
    pub const P_B: usize = 7;
    pub const COUNT: usize = 8;
}

/// Inputs from the environment.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Spool position X [m]; the spool's own stops limit it to +/-Emax (2.6.1).
    pub spool_position: f64,
    /// External force Fext on the rod [N], opposing +Y (2.25).
    pub load_force: f64,
}

/// The model's equations for given parameters and inputs (held constant over a step).
pub struct Dynamics<'a> {
    pub params: &'a Parameters,
    pub inputs: &'a Inputs,
}

impl Dynamics<'_> {
    /// Spool position after its stops.
    #[inline]
    fn spool(&self) -> f64 {
        let e_max = self.params.carriage.e_max;
        self.inputs.spool_position.clamp(-e_max, e_max)
    }
}

impl OdeSystem for Dynamics<'_> {
    fn dimension(&self) -> usize {
        state::COUNT
    }

    /// Typical magnitudes of the states: they weigh Newton's corrections and, times
    /// `solver.tolerance`, set the error the integrator accepts per step.
    fn scales(&self, _x: &[f64], scale: &mut [f64]) {
        use state::*;
        let p = self.params;
        let pressure = p.valve.supply_pressure.max(1e5);
        scale[E] = p.carriage.e_max;
        scale[E_DOT] = p.carriage.e_max * 1e3; // Emax per millisecond
        scale[P_CARRIAGE_A] = pressure;
        scale[P_CARRIAGE_B] = pressure;
        // The rod's own motion sets its scales, not the stroke: 1 mm and 1 cm/s, and 1 bar
        // for the cylinder pressures (a free load runs at a few bar, which the force needs
        // to a fraction of a newton).
        scale[Y] = 1e-3;
        scale[Y_DOT] = 1e-2;
        scale[P_A] = 1e5;
        scale[P_B] = 1e5;
    }

    fn derivatives(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        use state::*;
        let p = self.params;
        let (e, e_dot) = (x[E], x[E_DOT]);

        // Servo valve with mechanical feedback u = X - E, carriage (2.10)-(2.14).
        let valve = p.valve.flows(&p.fluid, self.spool() - e, x[P_CARRIAGE_A], x[P_CARRIAGE_B]);
        let carriage = p.carriage.rates(
            &p.fluid,
            e,
            e_dot,
            x[P_CARRIAGE_A],
            x[P_CARRIAGE_B],
            valve.into_a,
            valve.into_b,
            p.pump.carriage_force(),
        );

        // Averaged pump (2.9) through the ideal distributor into the cylinder (2.25)-(2.26).
        let connection = Connection::from_eccentricity(e);
        let pump_flow = p.pump.flow(e).abs();
        let (q_a, q_b) = p.cylinder.port_flows(&p.fluid, connection, pump_flow, x[P_A], x[P_B]);
        let cylinder =
            p.cylinder.rates(&p.fluid, &p.load, x[Y], x[Y_DOT], x[P_A], x[P_B], q_a, q_b, self.inputs.load_force);

        dx[E] = e_dot;
        dx[E_DOT] = carriage.acceleration;
        dx[P_CARRIAGE_A] = carriage.p_a_rate;
        dx[P_CARRIAGE_B] = carriage.p_b_rate;
        dx[Y] = x[Y_DOT];
        dx[Y_DOT] = cylinder.acceleration;
        dx[P_A] = cylinder.p_a_rate;
        dx[P_B] = cylinder.p_b_rate;
    }

    /// The analytic Jacobian of `derivatives`, entry by entry from the same equations (a
    /// test compares it with central differences). Kinks (valve edges, stops, the
    /// distributor switch) take the one-sided derivative of the side the state is on.
    fn jacobian(&self, _t: f64, x: &[f64], j: &mut DMatrix<f64>) -> bool {
        use state::*;
        let p = self.params;
        let (fluid, c, cyl, load) = (&p.fluid, &p.carriage, &p.cylinder, &p.load);
        let beta = fluid.bulk_modulus;
        let (e, e_dot) = (x[E], x[E_DOT]);
        j.fill(0.0);

        // Carriage (2.13)-(2.14): E' and E''.
        let (valve, dvalve) = p.valve.flows_partials(fluid, self.spool() - e, x[P_CARRIAGE_A], x[P_CARRIAGE_B]);
        let (_, stop_de, stop_dv) = c.stop.force_partials(e, e_dot, -c.e_max, c.e_max);
        j[(E, E_DOT)] = 1.0;
        j[(E_DOT, E)] = stop_de / c.mass;
        j[(E_DOT, E_DOT)] = (stop_dv - c.damping) / c.mass;
        j[(E_DOT, P_CARRIAGE_A)] = c.area / c.mass;
        j[(E_DOT, P_CARRIAGE_B)] = -c.area / c.mass;
        // dpA/dt = beta/VA*(QA - S*E'), VA = V0 + S*E; u = X - E, so d/dE = -d/du.
        let (va, vb) = c.chamber_volumes(e);
        let net_a = valve.into_a - c.area * e_dot;
        j[(P_CARRIAGE_A, E)] = -beta * c.area / (va * va) * net_a - beta / va * dvalve.a_du;
        j[(P_CARRIAGE_A, E_DOT)] = -beta * c.area / va;
        j[(P_CARRIAGE_A, P_CARRIAGE_A)] = beta / va * dvalve.a_dpa;
        // dpB/dt = beta/VB*(QB + S*E'), VB = V0 - S*E.
        let net_b = valve.into_b + c.area * e_dot;
        j[(P_CARRIAGE_B, E)] = beta * c.area / (vb * vb) * net_b - beta / vb * dvalve.b_du;
        j[(P_CARRIAGE_B, E_DOT)] = beta * c.area / vb;
        j[(P_CARRIAGE_B, P_CARRIAGE_B)] = beta / vb * dvalve.b_dpb;

        // Pump (2.9) and ideal distributor: d|Q|/dE into the fed chamber, the vent on the other.
        let connection = Connection::from_eccentricity(e);
        let pump_flow = p.pump.flow(e).abs();
        let dflow_de = p.pump.flow(1.0) * e.signum();
        let (mut qa, mut qb) = (0.0, 0.0);
        let (mut dqa_de, mut dqb_de, mut dqa_dpa, mut dqb_dpb) = (0.0, 0.0, 0.0, 0.0);
        match connection {
            Connection::FeedA => {
                let (vent, dvent) = cyl.vent_flow_partials(fluid, x[P_B]);
                (qa, dqa_de, qb, dqb_dpb) = (pump_flow, dflow_de, -vent, -dvent);
            }
            Connection::FeedB => {
                let (vent, dvent) = cyl.vent_flow_partials(fluid, x[P_A]);
                (qa, dqa_dpa, qb, dqb_de) = (-vent, -dvent, pump_flow, dflow_de);
            }
            Connection::Closed => {}
        }

        // Rod (2.25).
        let half = 0.5 * cyl.stroke;
        let (_, wall_dy, wall_dv) = load.wall_force_partials(x[Y], x[Y_DOT]);
        let (_, stop_dy, stop_dv) = cyl.stop.force_partials(x[Y], x[Y_DOT], -half, half);
        j[(Y, Y_DOT)] = 1.0;
        j[(Y_DOT, Y)] = (wall_dy + stop_dy) / load.mass;
        j[(Y_DOT, Y_DOT)] = (wall_dv + stop_dv - load.friction_slope(x[Y_DOT])) / load.mass;
        j[(Y_DOT, P_A)] = cyl.area_a / load.mass;
        j[(Y_DOT, P_B)] = -cyl.area_b / load.mass;

        // Chambers (2.26) with the leakage Qleak = k*(pA - pB).
        let (vca, vcb) = cyl.chamber_volumes(x[Y]);
        let k = cyl.leakage_coefficient;
        let leak = k * (x[P_A] - x[P_B]);
        let net_a = qa - leak - cyl.area_a * x[Y_DOT];
        j[(P_A, E)] = beta / vca * dqa_de;
        j[(P_A, Y)] = -beta * cyl.area_a / (vca * vca) * net_a;
        j[(P_A, Y_DOT)] = -beta * cyl.area_a / vca;
        j[(P_A, P_A)] = beta / vca * (dqa_dpa - k);
        j[(P_A, P_B)] = beta / vca * k;
        let net_b = qb + leak + cyl.area_b * x[Y_DOT];
        j[(P_B, E)] = beta / vcb * dqb_de;
        j[(P_B, Y)] = beta * cyl.area_b / (vcb * vcb) * net_b;
        j[(P_B, Y_DOT)] = beta * cyl.area_b / vcb;
        j[(P_B, P_B)] = beta / vcb * (dqb_dpb - k);
        j[(P_B, P_A)] = beta / vcb * k;
        true
    }
}

/// Values the model reports, all derived from the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    pub rod_position: f64,
    pub rod_velocity: f64,
    /// Hydraulic force on the rod pA*ScylA - pB*ScylB [N] (2.25).
    pub rod_force: f64,
    pub eccentricity: f64,
    pub eccentricity_rate: f64,
    pub carriage_p_a: f64,
    pub carriage_p_b: f64,
    /// Flow delivered by the pump [m3/s], |2*N*Sp*E*f| (2.9).
    pub pump_flow: f64,
    pub cylinder_p_a: f64,
    pub cylinder_p_b: f64,
    /// -1: chamber A fed, 0: closed, +1: chamber B fed.
    pub distributor_position: f64,
}

/// The averaged IEHA with its state, stepping on a fixed internal grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ieha {
    pub params: Parameters,
    pub inputs: Inputs,
    x: Vec<f64>,
    grid: StepGrid,
    /// Integrator with what it carries between steps (Jacobian, subdivision depth); its
    /// workspace is rebuilt on restore.
    integrator: Integrator,
    /// Where `advance` returns to when it fails (reused buffers, not saved).
    #[serde(skip)]
    undo: Undo,
}

#[derive(Clone, Debug, Default)]
struct Undo {
    x: Vec<f64>,
    grid: Option<StepGrid>,
    integrator: Checkpoint,
}

/// Bounds outside which a pressure can only come from a diverging integration: 10 kbar,
/// and 10 bar below vacuum (the model has no cavitation law, so slightly sub-atmospheric
/// values are the model's own, far lower ones are numerical).
const MAX_PRESSURE: f64 = 1e9;
const MIN_PRESSURE: f64 = -1e6;

impl Ieha {
    /// A model at rest at `start_time` with the given parameters (assumed valid).
    pub fn new(params: Parameters, start_time: f64) -> Self {
        let mut model = Self {
            grid: StepGrid::new(start_time, params.solver.step),
            integrator: Integrator::new(params.solver.method, params.solver.tolerance),
            params,
            inputs: Inputs::default(),
            x: vec![0.0; state::COUNT],
            undo: Undo::default(),
        };
        model.restart(start_time);
        model
    }

    /// Puts the model at rest at `start_time`: carriage centred with both chambers at the
    /// null equilibrium Ps/2 (symmetric underlap), rod at its initial position, cylinder
    /// chambers at atmospheric pressure.
    pub fn restart(&mut self, start_time: f64) {
        use state::*;
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.x[P_CARRIAGE_A] = 0.5 * self.params.valve.supply_pressure;
        self.x[P_CARRIAGE_B] = 0.5 * self.params.valve.supply_pressure;
        self.x[Y] = self.params.cylinder.initial_position;
        self.grid = StepGrid::new(start_time, self.params.solver.step);
        self.integrator = Integrator::new(self.params.solver.method, self.params.solver.tolerance);
    }

    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Replaces the state (Model Exchange: the environment integrates it).
    pub fn set_state(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }

    /// The time derivatives of the state at `t`.
    pub fn derivatives(&self, t: f64, dx: &mut [f64]) {
        Dynamics { params: &self.params, inputs: &self.inputs }.derivatives(t, &self.x, dx);
    }

    /// Typical magnitudes of the states.
    pub fn state_scales(&self, scale: &mut [f64]) {
        Dynamics { params: &self.params, inputs: &self.inputs }.scales(&self.x, scale);
    }

    pub fn time(&self) -> f64 {
        self.grid.time()
    }

    /// Counters of the integrator since the last restart.
    pub fn solver_stats(&self) -> crate::solver::IntegratorStats {
        self.integrator.stats()
    }

    /// Integrates up to `t_end`. All or nothing: on failure the model is back where it
    /// was, integrator memory included, so retrying gives the same result.
    pub fn advance(&mut self, t_end: f64) -> Result<(), StepError> {
        let Self { params, inputs, x, grid, integrator, undo } = self;
        if integrator.method() != params.solver.method || integrator.tolerance() != params.solver.tolerance {
            *integrator = Integrator::new(params.solver.method, params.solver.tolerance);
        }
        undo.x.clone_from(x);
        undo.grid = Some(grid.clone());
        integrator.checkpoint(&mut undo.integrator);
        let dynamics = Dynamics { params, inputs };
        let result = grid.advance(t_end, |t, dt| integrator.step(&dynamics, t, x, dt, &|x| check_state(params, x)));
        if result.is_err() {
            x.clone_from(&undo.x);
            if let Some(g) = undo.grid.take() {
                *grid = g;
            }
            integrator.rollback(&undo.integrator);
        }
        result
    }

    /// Checks a state that comes from outside (a deserialized FMU state): the right number
    /// of finite states and inputs, a usable time grid, and, for a state of a running
    /// simulation (`in_range`), the physical range every step result passes.
    pub fn check_restored(&self, in_range: bool) -> Result<(), String> {
        if self.x.len() != state::COUNT {
            return Err(format!("{} states, the model has {}", self.x.len(), state::COUNT));
        }
        if let Some(i) = self.x.iter().position(|v| !v.is_finite()) {
            return Err(format!("state {i} is not finite"));
        }
        if !self.grid.is_valid() || !SolverSettings::STEP_RANGE.contains(&self.grid.step()) {
            return Err("the solver's time grid is not valid".into());
        }
        if !self.integrator.fits(state::COUNT) {
            return Err("the solver's memory does not fit the model".into());
        }
        if !self.inputs.spool_position.is_finite() || !self.inputs.load_force.is_finite() {
            return Err("an input is not finite".into());
        }
        if in_range { check_state(&self.params, &self.x) } else { Ok(()) }
    }

    /// The initial state must lie in the range every step result is checked against.
    pub fn check_initial_state(&self) -> Result<(), String> {
        check_state(&self.params, &self.x).map_err(|e| format!("the initial state is outside the model's range: {e}"))
    }

    pub fn outputs(&self) -> Outputs {
        use state::*;
        let (p, x) = (&self.params, &self.x);
        Outputs {
            rod_position: x[Y],
            rod_velocity: x[Y_DOT],
            rod_force: p.cylinder.hydraulic_force(x[P_A], x[P_B]),
            eccentricity: x[E],
            eccentricity_rate: x[E_DOT],
            carriage_p_a: x[P_CARRIAGE_A],
            carriage_p_b: x[P_CARRIAGE_B],
            pump_flow: p.pump.flow(x[E]).abs(),
            cylinder_p_a: x[P_A],
            cylinder_p_b: x[P_B],
            distributor_position: Connection::from_eccentricity(x[E]).position(),
        }
    }
}

/// Rejects states that no physical motion can reach: they mean the integration diverged.
fn check_state(p: &Parameters, x: &[f64]) -> Result<(), String> {
    use state::*;
    let fail = |reason: String| Err(reason);
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return fail(format!("state {i} is not finite"));
    }
    for (name, i) in [
        ("carriage chamber A", P_CARRIAGE_A),
        ("carriage chamber B", P_CARRIAGE_B),
        ("cylinder chamber A", P_A),
        ("cylinder chamber B", P_B),
    ] {
        if !(MIN_PRESSURE..=MAX_PRESSURE).contains(&x[i]) {
            return fail(format!("{name} pressure {:.4e} Pa is beyond any physical value", x[i]));
        }
    }
    let (va, vb) = p.carriage.chamber_volumes(x[E]);
    if va <= 0.0 || vb <= 0.0 {
        return fail(format!("the carriage went through its stop (E = {:.4e} m)", x[E]));
    }
    let (va, vb) = p.cylinder.chamber_volumes(x[Y]);
    if va <= 0.0 || vb <= 0.0 {
        return fail(format!("the rod went through its end stop (Y = {:.4e} m)", x[Y]));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// States that visit every branch: both distributor sides, open and closed valve edges,
    /// pressures in the laminar band and far from it, the stops, the wall, friction.
    fn probe_states() -> Vec<(Parameters, Inputs, Vec<f64>)> {
        use state::*;
        let mut with_friction = Parameters::fig_2_22();
        with_friction.load.viscous_friction = 30.0;
        with_friction.load.coulomb_friction = 4.0;
        let base = Parameters::table_2_1();
        let e_max = base.carriage.e_max;
        let mut out = Vec::new();
        for (params, spool, x) in [
            (base.clone(), -0.95, [-1e-4, -0.3, 2e4, 9.8e5, 0.01, 0.03, 3.3e5, 1.6e5]),
            (base.clone(), 0.95, [2e-4, 0.1, 9.99e5, 300.0, -0.1, -0.02, 1.2e5, 2.4e5]),
            (base.clone(), -0.9999, [-0.95 * e_max, -1e-5, 5.1e5, 4.9e5, 0.2, 0.04, 3.0e5, 1.7e5]),
            (base.clone(), 1.0, [1.01 * e_max, 0.02, 6e5, 4e5, 0.2905, 0.01, 2e5, 500.0]),
            (with_friction, -0.95, [-3e-4, -0.05, 3e5, 7e5, 0.002, 0.004, 2.5e6, 1e3]),
        ] {
            let inputs = Inputs { spool_position: spool * e_max, load_force: 3.0 };
            let mut v = vec![0.0; COUNT];
            v.copy_from_slice(&x);
            out.push((params, inputs, v));
        }
        out
    }

    #[test]
    fn the_analytic_jacobian_matches_central_differences() {
        for (k, (params, inputs, x)) in probe_states().into_iter().enumerate() {
            let d = Dynamics { params: &params, inputs: &inputs };
            let n = state::COUNT;
            let mut analytic = DMatrix::zeros(n, n);
            assert!(d.jacobian(0.0, &x, &mut analytic));
            let mut scale = vec![0.0; n];
            d.scales(&x, &mut scale);
            for col in 0..n {
                let h = 1e-7 * scale[col];
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[col] += h;
                xm[col] -= h;
                let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
                d.derivatives(0.0, &xp, &mut fp);
                d.derivatives(0.0, &xm, &mut fm);
                for row in 0..n {
                    let fd = (fp[row] - fm[row]) / (2.0 * h);
                    let a = analytic[(row, col)];
                    // Entries are compared relative to the largest of their row (scaled by
                    // the column's state scale), the size that matters in a Newton step.
                    let row_size = (0..n).map(|c| analytic[(row, c)].abs() * scale[c]).fold(1e-300, f64::max);
                    assert!(
                        (a - fd).abs() * scale[col] <= 1e-5 * row_size,
                        "probe {k}: d f{row} / d x{col}: analytic {a:e}, differences {fd:e}"
                    );
                }
            }
        }
    }

    /// Jacobian of the carriage loop (states E, E', pA, pB of the carriage) at the null
    /// equilibrium X = E = 0, by central differences, scaled by the state scales so that
    /// the eigenvalue solver sees entries of comparable size.
    fn carriage_loop_eigenvalues(underlap: f64) -> Vec<nalgebra::Complex<f64>> {
        let mut params = Parameters::table_2_1();
        params.valve.underlap = underlap;
        let model = Ieha::new(params, 0.0);
        let inputs = Inputs::default();
        let d = Dynamics { params: &model.params, inputs: &inputs };
        let x0 = model.state().to_vec();
        let mut scale = vec![0.0; state::COUNT];
        d.scales(&x0, &mut scale);
        let n = 4;
        let mut j = DMatrix::<f64>::zeros(n, n);
        for col in 0..n {
            let h = 1e-6 * scale[col];
            let (mut xp, mut xm) = (x0.clone(), x0.clone());
            xp[col] += h;
            xm[col] -= h;
            let (mut fp, mut fm) = (vec![0.0; state::COUNT], vec![0.0; state::COUNT]);
            d.derivatives(0.0, &xp, &mut fp);
            d.derivatives(0.0, &xm, &mut fm);
            for row in 0..n {
                j[(row, col)] = (fp[row] - fm[row]) / (2.0 * h) * scale[col] / scale[row];
            }
        }
        j.complex_eigenvalues().iter().copied().collect()
    }

    #[test]
    fn the_carriage_loop_is_stable_at_null_with_one_micron_of_underlap() {
        let ev = carriage_loop_eigenvalues(1e-6);
        assert!(ev.iter().all(|e| e.re < 0.0), "{ev:?}");
        // The oil-spring pair: natural frequency sqrt(2*beta*Scarr^2/(V*m)) with
        // V = Vcarr + Vdead, about 11.4 kHz. Its damping ratio is about 1.2 % at 1 um of
        // underlap and crosses zero near 0.7 um: thin, but positive.
        let p = Parameters::table_2_1();
        let v = p.carriage.volume + p.carriage.dead_volume;
        let omega = (2.0 * p.fluid.bulk_modulus * p.carriage.area.powi(2) / (v * p.carriage.mass)).sqrt();
        let pair = ev.iter().max_by(|a, b| a.im.abs().total_cmp(&b.im.abs())).unwrap();
        assert!((pair.norm() / omega - 1.0).abs() < 0.1, "{pair} vs {omega}");
        let zeta = -pair.re / pair.norm();
        assert!(zeta > 0.005 && zeta < 0.2, "damping ratio {zeta}");
    }

    #[test]
    fn a_nearly_zero_lap_spool_makes_the_carriage_loop_unstable() {
        // The pitfall of ieha-model.md: without null leakage the valve flow gain beats the
        // damping of the oil-spring mode. An L-stable solver would hide it in a simulation.
        let ev = carriage_loop_eigenvalues(0.1e-6);
        assert!(ev.iter().any(|e| e.re > 0.0), "{ev:?}");
    }

    #[test]
    fn a_failed_advance_leaves_the_model_as_it_was() {
        // RK4 on pieces of 1e-2/1024 s is far beyond its stability limit (about 5e-8 s).
        let mut p = Parameters::table_2_1();
        p.solver.method = crate::solver::Method::Rk4;
        p.solver.step = 1e-2;
        let mut model = Ieha::new(p, 0.0);
        model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
        let before = (model.state().to_vec(), model.time());
        let first = model.advance(1e-2).unwrap_err();
        assert_eq!((model.state().to_vec(), model.time()), before);
        let second = model.advance(1e-2).unwrap_err();
        assert_eq!(first, second, "a retry from the same state fails the same way");
    }

    #[test]
    fn the_fig_2_9_step_is_fast_and_settles_on_x() {
        let mut model = Ieha::new(Parameters::table_2_1(), 0.0);
        let x = -0.95 * model.params.carriage.e_max;
        model.inputs.spool_position = x;
        model.advance(1e-3).unwrap();
        assert!(model.outputs().eccentricity / x > 1.0 - (-1.0f64).exp(), "63 % within 1 ms");
        model.advance(0.2).unwrap();
        let out = model.outputs();
        assert!((out.eccentricity / x - 1.0).abs() < 1e-3);
        // Chamber A fed: the rod moves towards +Y at Q/ScylA, less the leakage to chamber B.
        let p = &model.params;
        let leak = p.cylinder.leakage_coefficient * (out.cylinder_p_a - out.cylinder_p_b);
        let expected = (out.pump_flow - leak) / p.cylinder.area_a;
        assert!((out.rod_velocity / expected - 1.0).abs() < 1e-3, "{} vs {expected}", out.rod_velocity);
        assert!(out.cylinder_p_a > out.cylinder_p_b);
    }
}
