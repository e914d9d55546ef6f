//! The equations of the IEHA as an [`OdeSystem`]: the servo micro-valve and the carriage, the
//! cylinder with its load (the mechanics, here), fed by the power circuit (`circuit/`: the
//! pump, the distributors, Rp and Ratm, in the ideal or a detailed form).
//!
//! The averaged model has eight states in the Newton iterations; the detailed forms add the
//! pump lines, the dynamic distributor and the pistons (`state::Layout`). The fluid volumes of Rp
//! and Ratm and the energies are quadratures (integrals along the solution that never act
//! back on it in the averaged model: the pump is an ideal flow source, so the pressure of Rp
//! changes the power, not the motion).

use super::circuit::detailed::{self, lines, pistons};
use super::circuit::{Circuit, ideal};
use super::context::Context;
use super::inputs::Inputs;
use super::load::LoadMode;
use super::params::Parameters;
use super::state::{self, cylinder_pressures, quadrature};
use crate::solver::{OdeSystem, solve_increasing};
use nalgebra::DMatrix;

/// The model's equations for given parameters and inputs (held over a step, or ramped:
/// `Inputs::spool_rate`).
#[derive(Clone, Copy, Debug)]
pub struct Dynamics<'a> {
    /// The power circuit the mechanics are fed by: the parameters, what they imply, the
    /// mode of the active distributor and Rp's pressure over the step.
    pub circuit: Circuit<'a>,
    pub inputs: &'a Inputs,
}

impl<'a> Dynamics<'a> {
    /// The equations at `params` (with the `context` they imply) and `inputs`, with Rp at
    /// `rp_pressure` [Pa] over the step (see `circuit/mod.rs`, "Rp").
    pub fn new(params: &'a Parameters, inputs: &'a Inputs, context: &'a Context, rp_pressure: f64) -> Self {
        let circuit = Circuit { params, context, storage: inputs.storage_active, rp_pressure };
        Self { circuit, inputs }
    }

    /// Spool position at `t` after its stops.
    #[inline]
    fn spool(&self, t: f64) -> f64 {
        let e_max = self.circuit.params.carriage.e_max;
        self.inputs.spool_at(t).clamp(-e_max, e_max)
    }

    fn kinematic(&self) -> bool {
        self.circuit.params.load.mode == LoadMode::Kinematic
    }

    /// The carriage with its valve, and the cylinder with its load, given the circuit's
    /// flows into the cylinder chambers, the chambers' pressures and the pistons' force and
    /// added mass on the ring.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn mechanics(
        &self,
        t: f64,
        x: &[f64],
        dx: &mut [f64],
        piston_force: f64,
        added_mass: f64,
        q_a: f64,
        q_b: f64,
        (p_a, p_b): (f64, f64),
    ) {
        use state::*;
        let p = self.circuit.params;
        let (e, e_dot) = (x[E], x[E_DOT]);

        // Servo valve with mechanical feedback u = X - E, carriage (2.10)-(2.14).
        let valve = p.valve.flows(&p.fluid, self.spool(t) - e, x[P_CARRIAGE_A], x[P_CARRIAGE_B]);
        let carriage = p.carriage.rates(
            &p.fluid,
            e,
            e_dot,
            x[P_CARRIAGE_A],
            x[P_CARRIAGE_B],
            valve.into_a,
            valve.into_b,
            piston_force,
        );
        // The cylinder (2.25)-(2.26).
        let cylinder =
            p.cylinder.rates(&p.fluid, &p.load, x[Y], x[Y_DOT], p_a, p_b, q_a, q_b, self.inputs.load_force_at(t));

        dx[E] = e_dot;
        dx[E_DOT] = if added_mass == 0.0 {
            carriage.acceleration
        } else {
            carriage.acceleration * p.carriage.mass / (p.carriage.mass + added_mass)
        };
        dx[P_CARRIAGE_A] = carriage.p_a_rate;
        dx[P_CARRIAGE_B] = carriage.p_b_rate;
        dx[Y] = x[Y_DOT];
        // Kinematic load: the host owns the motion; the velocity holds over the step, or
        // changes at the rate the host gave it.
        dx[Y_DOT] = if self.kinematic() { self.inputs.load_acceleration } else { cylinder.acceleration };
        // The chambers' liquid beyond h(0) times their volumes: what flows in less h(0)
        // times the volume's growth.
        dx[M_A] = cylinder.excess_a_rate;
        dx[M_B] = cylinder.excess_b_rate;
    }

    /// Solves the stage equations p - c*p'(p) = rhs of the two carriage chambers, the
    /// carriage's position and speed held (`OdeSystem::solve_locals`). A chamber's rate
    /// beta/V (Q_valve(p) - dV/dt) of (2.12)-(2.14) depends on no other state's pressure
    /// and falls as its pressure rises (both its orifices pass less), so each equation has
    /// one root, found by [`solve_increasing`]. After a spool step one chamber drains
    /// towards the tank through a square-root orifice: found by the coupled Newton
    /// iteration, that pressure takes six to ten iterations per stage, each with a fresh
    /// Jacobian; solved here, Newton iterates on the carriage's motion alone.
    fn solve_carriage_pressures(&self, t: f64, x: &mut [f64], c: f64, rhs: &[f64], scale: &[f64]) {
        use state::*;
        let p = self.circuit.params;
        let (fluid, carriage) = (&p.fluid, &p.carriage);
        let beta = fluid.bulk_modulus;
        let u = self.spool(t) - x[E];
        let (v_a, v_b) = carriage.chamber_volumes(x[E]);
        let swept = carriage.area * x[E_DOT]; // dV_A/dt = -dV_B/dt
        let rate_a = |p_a: f64| {
            let (q, dq) = p.valve.into_a_partials(fluid, u, p_a);
            (beta / v_a * (q - swept), beta / v_a * dq)
        };
        let rate_b = |p_b: f64| {
            let (q, dq) = p.valve.into_b_partials(fluid, u, p_b);
            (beta / v_b * (q + swept), beta / v_b * dq)
        };
        let (a, b) = (x[P_CARRIAGE_A], x[P_CARRIAGE_B]);
        x[P_CARRIAGE_A] = solve_increasing(rate_a, c, rhs[P_CARRIAGE_A], a, 1e-10 * scale[P_CARRIAGE_A].max(a.abs()));
        x[P_CARRIAGE_B] = solve_increasing(rate_b, c, rhs[P_CARRIAGE_B], b, 1e-10 * scale[P_CARRIAGE_B].max(b.abs()));
    }

    /// The load's losses (friction, the damping of the wall and of the end stops), the
    /// host's in kinematic mode, and the cylinder's inter-chamber leakage [W].
    #[inline]
    fn cylinder_losses(&self, x: &[f64], p_a: f64, p_b: f64) -> f64 {
        use state::*;
        let p = self.circuit.params;
        let leak = p.cylinder.leakage_coefficient * (p_a - p_b);
        let load = if self.kinematic() {
            0.0
        } else {
            let (y, v, half) = (x[Y], x[Y_DOT], 0.5 * p.cylinder.stroke);
            p.load.friction(v) * v
                + p.load.wall.dissipated_power(y, v, f64::NEG_INFINITY, p.load.wall_position)
                + p.cylinder.stop.dissipated_power(y, v, -half, half)
        };
        leak * (p_a - p_b) + load
    }

    /// The carriage's rows of the Jacobian (2.13)-(2.14): E' and E'', and the rates of its
    /// chambers' pressures through the servo valve.
    fn carriage_partials(&self, t: f64, x: &[f64], j: &mut DMatrix<f64>) {
        use state::*;
        let p = self.circuit.params;
        let (fluid, c) = (&p.fluid, &p.carriage);
        let beta = fluid.bulk_modulus;
        let (e, e_dot) = (x[E], x[E_DOT]);
        let (valve, dvalve) = p.valve.flows_partials(fluid, self.spool(t) - e, x[P_CARRIAGE_A], x[P_CARRIAGE_B]);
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
    }
}

impl OdeSystem for Dynamics<'_> {
    fn dimension(&self) -> usize {
        self.circuit.context.layout.count()
    }

    /// Typical magnitudes of the states: they weigh Newton's corrections and, times
    /// `solver.tolerance`, set the error the integrator accepts per step.
    fn scales(&self, x: &[f64], scale: &mut [f64]) {
        use state::*;
        let p = self.circuit.params;
        let pressure = p.valve.supply_pressure.max(1e5);
        scale[E] = p.carriage.e_max;
        scale[E_DOT] = p.carriage.e_max * 1e3; // Emax per millisecond
        scale[P_CARRIAGE_A] = pressure;
        scale[P_CARRIAGE_B] = pressure;
        // The rod's own motion sets its scales, not the stroke: 1 mm and 1 cm/s, and for the
        // chambers' contents what 1 bar compresses into their volumes at the rod's position
        // (a free load runs at a few bar, which the force needs to a fraction of a newton).
        scale[Y] = 1e-3;
        scale[Y_DOT] = 1e-2;
        let cyl = &p.cylinder;
        let (va, vb) = cyl.chamber_volumes(x[Y]);
        scale[M_A] = va.max(cyl.dead_volume) * 1e5 / p.fluid.bulk_modulus;
        scale[M_B] = vb.max(cyl.dead_volume) * 1e5 / p.fluid.bulk_modulus;
        let layout = self.circuit.context.layout;
        if layout.dynamic_distributor {
            let stroke = p.distributor.actuator().stroke;
            scale[Layout::SPOOL] = stroke;
            scale[Layout::SPOOL_RATE] = stroke * 1e2; // a stroke in 10 ms
        }
        // The pump's lines and chambers swing by bars at every port change: 10 bar is their
        // scale (the accuracy the ripple needs: 1 % of it at the default tolerance), for the
        // lines what it compresses into their volumes.
        if layout.has_lines() {
            let (va, vb) = lines::line_volumes(p, layout, x);
            let least = 0.01 * p.pistons.line_volume;
            scale[layout.line_a()] = va.max(least) * 1e6 / p.fluid.bulk_modulus;
            scale[layout.line_b()] = vb.max(least) * 1e6 / p.fluid.bulk_modulus;
        }
        // A piston's liquid: what 10 bar compresses into its mean chamber volume.
        let chamber = p.pistons.dead_volume + p.pump.piston_area * p.carriage.e_max;
        scale[layout.first_piston()..layout.count()].iter_mut().for_each(|s| *s = chamber * 1e6 / p.fluid.bulk_modulus);
    }

    fn derivatives(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        if self.circuit.context.layout.is_averaged() {
            // Averaged pump (2.9) through the ideal distributors.
            let (p_a, p_b) = cylinder_pressures(self.circuit.params, x);
            let flows = ideal::flows(&self.circuit, x[state::E], p_a, p_b).flows;
            self.mechanics(t, x, dx, 0.0, 0.0, flows.q_a, flows.q_b, (p_a, p_b));
        } else {
            let ev = detailed::evaluate(&self.circuit, t, x, Some(dx), false);
            let (q_a, q_b) = (ev.flows.q_a, ev.flows.q_b);
            self.mechanics(t, x, dx, ev.carriage_force, ev.added_mass, q_a, q_b, (ev.p_a, ev.p_b));
        }
    }

    /// The analytic Jacobian of `derivatives`, entry by entry from the same equations (a
    /// test compares it with central differences). Kinks (valve edges, stops, the
    /// distributor switch) take the one-sided derivative of the side the state is on.
    fn jacobian(&self, t: f64, x: &[f64], j: &mut DMatrix<f64>) -> bool {
        if !self.circuit.context.layout.is_averaged() {
            return false; // the detailed forms use differences
        }
        use state::*;
        let p = self.circuit.params;
        let (fluid, cyl, load) = (&p.fluid, &p.cylinder, &p.load);
        j.fill(0.0);
        self.carriage_partials(t, x, j);

        // The chambers' pressures p = P(m/V) (`Fluid::pressure_of_excess`): dp/dm = P'/V,
        // dp/dY = -P'*m/V^2*dV/dY, with dVA/dY = ScylA and dVB/dY = -ScylB.
        let (vca, vcb) = cyl.chamber_volumes(x[Y]);
        let (p_a, dpa_dc) = fluid.pressure_of_excess(x[M_A] / vca);
        let (p_b, dpb_dc) = fluid.pressure_of_excess(x[M_B] / vcb);
        let (dpa_dm, dpb_dm) = (dpa_dc / vca, dpb_dc / vcb);
        let dpa_dy = -dpa_dm * x[M_A] / vca * cyl.area_a;
        let dpb_dy = dpb_dm * x[M_B] / vcb * cyl.area_b;

        // The pump, the distributors, the vents and the relief valves (`circuit/ideal.rs`).
        let flows = ideal::flow_partials(&self.circuit, x[E], p_a, p_b);

        // Rod (2.25); in kinematic mode the host owns it.
        let half = 0.5 * cyl.stroke;
        j[(Y, Y_DOT)] = 1.0;
        if !self.kinematic() {
            let (_, wall_dy, wall_dv) = load.wall_force_partials(x[Y], x[Y_DOT]);
            let (_, stop_dy, stop_dv) = cyl.stop.force_partials(x[Y], x[Y_DOT], -half, half);
            let pressure_dy = cyl.area_a * dpa_dy - cyl.area_b * dpb_dy;
            j[(Y_DOT, Y)] = (wall_dy + stop_dy + pressure_dy) / load.mass;
            j[(Y_DOT, Y_DOT)] = (wall_dv + stop_dv - load.friction_slope(x[Y_DOT])) / load.mass;
            j[(Y_DOT, M_A)] = cyl.area_a * dpa_dm / load.mass;
            j[(Y_DOT, M_B)] = -cyl.area_b * dpb_dm / load.mass;
        }

        // Chambers (2.26): dmA/dt = QA(E, pA) - Qleak - h0*ScylA*Y', dmB/dt = QB(E, pB) +
        // Qleak + h0*ScylB*Y', with the leakage Qleak = k*(pA - pB); the pressures through
        // the partials above.
        let k = cyl.leakage_coefficient;
        let (ga, gb) = (flows.dqa_dpa - k, flows.dqb_dpb - k);
        let h0 = fluid.atmospheric_content();
        j[(M_A, E)] = flows.dqa_de;
        j[(M_A, Y)] = ga * dpa_dy + k * dpb_dy;
        j[(M_A, M_A)] = ga * dpa_dm;
        j[(M_A, M_B)] = k * dpb_dm;
        j[(M_A, Y_DOT)] = -h0 * cyl.area_a;
        j[(M_B, E)] = flows.dqb_de;
        j[(M_B, Y)] = gb * dpb_dy + k * dpa_dy;
        j[(M_B, M_B)] = gb * dpb_dm;
        j[(M_B, M_A)] = k * dpa_dm;
        j[(M_B, Y_DOT)] = h0 * cyl.area_b;
        true
    }

    fn quadratures(&self) -> usize {
        quadrature::COUNT
    }

    /// The piston chambers, last in the state: each depends on its ports' lines and the
    /// carriage only.
    fn local_states(&self) -> usize {
        self.circuit.context.layout.pistons
    }

    fn solve_locals(&self, t: f64, x: &mut [f64], c: f64, rhs: &[f64], scale: &[f64]) -> u32 {
        if self.circuit.context.layout.is_averaged() {
            self.solve_carriage_pressures(t, x, c, rhs, scale);
            0
        } else {
            pistons::solve(&self.circuit, t, x, c, rhs, scale)
        }
    }

    /// The averaged model has no locals, but its carriage chambers are solved alone: see
    /// [`Dynamics::solve_carriage_pressures`].
    fn solves_locals(&self) -> bool {
        self.circuit.context.layout.is_averaged() || self.local_states() > 0
    }

    /// The pistons' columns analytic (`circuit::detailed::pistons::partials`); the solver differences
    /// the few leading columns and eliminates the pistons.
    fn local_partials(&self, t: f64, x: &[f64], diagonal: &mut [f64], coupling: &mut [f64]) -> bool {
        if self.circuit.context.layout.pistons == 0 {
            return false;
        }
        pistons::partials(&self.circuit, t, x, diagonal, coupling);
        true
    }

    fn quadrature_rates(&self, t: f64, x: &[f64], dq: &mut [f64]) {
        use quadrature::*;
        use state::*;
        if self.circuit.context.layout.is_averaged() {
            let (p_a, p_b) = cylinder_pressures(self.circuit.params, x);
            let cylinder_losses = self.cylinder_losses(x, p_a, p_b);
            let circuit = &self.circuit;
            let ideal = ideal::flows(circuit, x[E], p_a, p_b);
            let (side_a, side_b) = ideal::side_pressures(circuit, x[E], p_a, p_b);
            let friction = ideal::averaged_pump_friction(circuit, x[E], side_a, side_b);
            let flows = ideal.flows;
            dq[ACCUMULATOR_VOLUME] = flows.accumulator_rate;
            dq[RESERVOIR_VOLUME] = flows.reservoir_rate;
            dq[DELIVERED_ENERGY] = ideal.delivered_power + friction;
            dq[HYDRAULIC_ENERGY] = flows.q_a * p_a + flows.q_b * p_b;
            dq[DISSIPATED_ENERGY] = flows.dissipated_power + cylinder_losses + friction;
        } else {
            let ev = detailed::evaluate(&self.circuit, t, x, None, true);
            let (cylinder_losses, flows) = (self.cylinder_losses(x, ev.p_a, ev.p_b), ev.flows);
            dq[ACCUMULATOR_VOLUME] = flows.accumulator_rate;
            dq[RESERVOIR_VOLUME] = flows.reservoir_rate;
            dq[DELIVERED_ENERGY] =
                ev.shaft_power + ev.friction_power - self.circuit.rp_pressure * flows.accumulator_rate;
            dq[HYDRAULIC_ENERGY] = flows.q_a * ev.p_a + flows.q_b * ev.p_b;
            dq[DISSIPATED_ENERGY] = flows.dissipated_power + cylinder_losses + ev.friction_power;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::jacobian_check::assert_matches_central_differences;

    /// States that visit every branch: both distributor sides, open and closed valve edges,
    /// pressures in the laminar band and far from it, the stops, the wall, friction, storage
    /// mode and a kinematic load.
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
            // Inside the ideal switch's band, a chamber near vacuum, one over its relief.
            (base.clone(), 0.1, [2e-6, 0.01, 5e5, 5e5, 0.05, -0.01, -1.0e5, 1.05e7]),
            (base.clone(), -0.1, [-3e-6, -0.01, 5e5, 5e5, 0.05, 0.01, 1.05e7, -1.01e5]),
        ] {
            let inputs = Inputs { spool_position: spool * e_max, load_force: 3.0, ..Default::default() };
            let mut v = vec![0.0; COUNT];
            v.copy_from_slice(&x);
            // The chambers' pressures as the contents they hold at the rod's position.
            (v[M_A], v[M_B]) = params.cylinder.excess_contents(&params.fluid, v[Y], x[M_A], x[M_B]);
            out.push((params, inputs, v));
        }
        // Storage mode (cylinder held) and a host-driven rod.
        let (_, mut storage, mut kinematic) = out[0].clone();
        storage.storage_active = true;
        out.push((base.clone(), storage, kinematic.clone()));
        let mut params = base;
        params.load.mode = LoadMode::Kinematic;
        kinematic[Y_DOT] = -0.02;
        out.push((params, out[1].1.clone(), kinematic));
        out
    }

    #[test]
    fn the_averaged_circuit_is_the_detailed_one_without_lines() {
        // `ideal::flows` (the fast path of the averaged model) and `circuit::evaluate` (the
        // outputs, and every other form) must describe the same circuit.
        for (params, inputs, x) in probe_states() {
            let context = Context::new(&params);
            let d = Dynamics::new(&params, &inputs, &context, 1e6);
            let (p_a, p_b) = cylinder_pressures(&params, &x);
            let c = ideal::flows(&d.circuit, x[state::E], p_a, p_b);
            let ev = crate::model::circuit::evaluate(&d.circuit, 0.0, &x, false);
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs()) + 1e-18;
            let (cf, ef) = (c.flows, ev.flows);
            assert!(close(cf.q_a, ef.q_a) && close(cf.q_b, ef.q_b), "{c:?} {ev:?}");
            assert!(close(cf.accumulator_rate, ef.accumulator_rate) && close(cf.reservoir_rate, ef.reservoir_rate));
            assert!(close(c.pump_flow, ev.pump_flow));
            assert!(close(cf.dissipated_power, ef.dissipated_power));
            // The shaft: what the pump delivers less what Rp gives it.
            assert!(close(c.delivered_power + d.circuit.rp_pressure * cf.accumulator_rate, ev.shaft_power));
            assert_eq!(c.connection.position(), ev.distributor_position);
        }
    }

    #[test]
    fn the_analytic_jacobian_matches_central_differences() {
        for (k, (params, inputs, x)) in probe_states().into_iter().enumerate() {
            let context = Context::new(&params);
            let d = Dynamics::new(&params, &inputs, &context, 1e6);
            let n = state::COUNT;
            let mut analytic = DMatrix::zeros(n, n);
            assert!(d.jacobian(0.0, &x, &mut analytic));
            let mut scale = vec![0.0; n];
            d.scales(&x, &mut scale);
            let rates = |col: usize, delta: f64| {
                let mut moved = x.clone();
                moved[col] += delta;
                let mut f = vec![0.0; n];
                d.derivatives(0.0, &moved, &mut f);
                f
            };
            assert_matches_central_differences(&analytic, &scale, rates, &format!("probe {k}"));
        }
    }

    /// Jacobian of the carriage loop (states E, E', pA, pB of the carriage) at the null
    /// equilibrium X = E = 0, by central differences, scaled by the state scales so that
    /// the eigenvalue solver sees entries of comparable size.
    fn carriage_loop_eigenvalues(underlap: f64) -> Vec<nalgebra::Complex<f64>> {
        let mut params = Parameters::table_2_1();
        params.valve.underlap = underlap;
        let inputs = Inputs::default();
        let context = Context::new(&params);
        let d = Dynamics::new(&params, &inputs, &context, 1e6);
        // The model at rest (`Ieha::restart`): the carriage centred with both chambers at Ps/2,
        // the rod at its initial position with its chambers at atmospheric pressure.
        let mut x0 = vec![0.0; state::COUNT];
        x0[state::P_CARRIAGE_A] = 0.5 * params.valve.supply_pressure;
        x0[state::P_CARRIAGE_B] = 0.5 * params.valve.supply_pressure;
        x0[state::Y] = params.cylinder.initial_position;
        (x0[state::M_A], x0[state::M_B]) = params.cylinder.excess_contents(&params.fluid, x0[state::Y], 0.0, 0.0);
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
        // Without null leakage the valve flow gain beats the damping of the oil-spring
        // mode; an L-stable solver would hide that in a simulation.
        let ev = carriage_loop_eigenvalues(0.1e-6);
        assert!(ev.iter().any(|e| e.re > 0.0), "{ev:?}");
    }
}
