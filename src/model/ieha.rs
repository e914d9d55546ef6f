//! The IEHA model with its state, stepping on a fixed internal grid: the equations are in
//! [`super::dynamics`], this file holds the state, the stepping, the checks and the outputs.

use super::circuit::detailed::{lines, pistons};
use super::context::Context;
use super::dynamics::Dynamics;
use super::inputs::Inputs;
use super::load::LoadMode;
use super::params::{Parameters, SolverSettings};
use super::state::Layout;
pub use super::state::{self, quadrature};
use crate::solver::{Checkpoint, Integrator, OdeSystem, StepError, StepGrid};
use serde::{Deserialize, Serialize};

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
    /// Gauge pressure [Pa] and fluid volume [m3] of the accumulator Rp.
    pub accumulator_pressure: f64,
    pub accumulator_volume: f64,
    /// Fluid volume of the atmospheric reservoir Ratm [m3].
    pub reservoir_volume: f64,
    /// Power into the pump's shaft [W]: |Q|*(p_delivery - p_intake) of the ideal pump.
    pub shaft_power: f64,
    /// Hydraulic power into the cylinder through its ports [W].
    pub hydraulic_power: f64,
    /// Piston-rotor friction power [W] (chapter 3): the reduced law for the averaged pump,
    /// the force balance of every piston for the per-piston one.
    pub friction_power: f64,
    /// Leak past the pistons into the case [m3/s] (0 for the averaged pump).
    pub pump_leakage: f64,
    /// Pressure in the chamber of piston 0 [Pa]; for the averaged pump, the pressure of the
    /// side its port is open to.
    pub piston_pressure: f64,
    /// Energies since the start [J]: into the shaft, into the cylinder, dissipated.
    pub shaft_energy: f64,
    pub hydraulic_energy: f64,
    pub dissipated_energy: f64,
}

impl Outputs {
    /// Every output of `self` and `other` combined by `f`.
    pub fn zip_with(&self, other: &Outputs, f: impl Fn(f64, f64) -> f64) -> Outputs {
        Outputs {
            rod_position: f(self.rod_position, other.rod_position),
            rod_velocity: f(self.rod_velocity, other.rod_velocity),
            rod_force: f(self.rod_force, other.rod_force),
            eccentricity: f(self.eccentricity, other.eccentricity),
            eccentricity_rate: f(self.eccentricity_rate, other.eccentricity_rate),
            carriage_p_a: f(self.carriage_p_a, other.carriage_p_a),
            carriage_p_b: f(self.carriage_p_b, other.carriage_p_b),
            pump_flow: f(self.pump_flow, other.pump_flow),
            cylinder_p_a: f(self.cylinder_p_a, other.cylinder_p_a),
            cylinder_p_b: f(self.cylinder_p_b, other.cylinder_p_b),
            distributor_position: f(self.distributor_position, other.distributor_position),
            accumulator_pressure: f(self.accumulator_pressure, other.accumulator_pressure),
            accumulator_volume: f(self.accumulator_volume, other.accumulator_volume),
            reservoir_volume: f(self.reservoir_volume, other.reservoir_volume),
            shaft_power: f(self.shaft_power, other.shaft_power),
            hydraulic_power: f(self.hydraulic_power, other.hydraulic_power),
            friction_power: f(self.friction_power, other.friction_power),
            pump_leakage: f(self.pump_leakage, other.pump_leakage),
            piston_pressure: f(self.piston_pressure, other.piston_pressure),
            shaft_energy: f(self.shaft_energy, other.shaft_energy),
            hydraulic_energy: f(self.hydraulic_energy, other.hydraulic_energy),
            dissipated_energy: f(self.dissipated_energy, other.dissipated_energy),
        }
    }
}

/// The averaged IEHA with its state, stepping on a fixed internal grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ieha {
    pub params: Parameters,
    pub inputs: Inputs,
    /// What the parameters imply (state layout, loss models); rebuilt by `restart`.
    context: Context,
    x: Vec<f64>,
    /// Quadratures: fluid volumes of Rp and Ratm, energies (see [`quadrature`]).
    q: Vec<f64>,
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
    q: Vec<f64>,
    grid: Option<StepGrid>,
    integrator: Checkpoint,
}

/// Bounds outside which a pressure can only come from a diverging integration: 10 kbar,
/// and 10 bar below atmospheric. The cylinder chambers and pump lines follow the cavitation
/// law (their pressure tends to vacuum as their liquid content falls); the carriage chambers
/// are plain pressure states without it, so slightly sub-atmospheric values are theirs, far
/// lower ones are numerical.
const MAX_PRESSURE: f64 = 1e9;
const MIN_PRESSURE: f64 = -1e6;

/// The most intervals of the internal grid one communication step may span: a bound on the
/// work of one fmi2DoStep, known before it starts (an interval is cut into at most 2^10
/// pieces, the integrator's `MAX_DEPTH`). 1 ms at the finest grid (`solver.step` = 5e-8 s), so a 1 ms step is always taken;
/// 20 s at the default grid of 1 ms.
pub const MAX_GRID_INTERVALS: f64 = 20_000.0;

impl Ieha {
    /// A model at rest at `start_time` with the given parameters (assumed valid).
    pub fn new(params: Parameters, start_time: f64) -> Self {
        let mut model = Self {
            context: Context::new(&params),
            grid: StepGrid::new(start_time, params.internal_step()),
            integrator: Integrator::new(params.solver.method, params.solver.tolerance),
            params,
            inputs: Inputs::default(),
            x: vec![0.0; state::COUNT],
            q: vec![0.0; quadrature::COUNT],
            undo: Undo::default(),
        };
        model.restart(start_time);
        model
    }

    /// Puts the model at rest at `start_time`: carriage centred with both chambers at the
    /// null equilibrium Ps/2 (symmetric underlap), rod at its initial position (the host's,
    /// in kinematic mode), cylinder chambers at atmospheric pressure, Rp at its initial
    /// pressure and the pistons and pump lines with it (last connected to Rp), the
    /// distributor closed, no energy spent. Takes the parameters as they are now.
    pub fn restart(&mut self, start_time: f64) {
        use state::*;
        let context = Context::reusing(&self.params, Some(&self.context));
        if self.context != context {
            self.context = context;
        }
        let p = &self.params;
        self.x.clear();
        self.x.resize(self.context.layout.count(), 0.0);
        let layout = self.context.layout;
        if layout.has_lines() {
            let p0 = p.accumulator.initial_pressure;
            (self.x[layout.line_a()], self.x[layout.line_b()]) = lines::line_states(p, layout, &self.x, p0, p0);
        }
        self.x[P_CARRIAGE_A] = 0.5 * p.valve.supply_pressure;
        self.x[P_CARRIAGE_B] = 0.5 * p.valve.supply_pressure;
        self.x[Y] = p.cylinder.initial_position;
        // Inputs set before the start hold at the start; their ramps begin there.
        self.inputs.ramps_from = start_time;
        if p.load.mode == LoadMode::Kinematic {
            (self.x[Y], self.x[Y_DOT]) = (self.inputs.load_position, self.inputs.load_velocity);
        }
        // The cylinder chambers hold their volumes of liquid at atmospheric pressure.
        (self.x[M_A], self.x[M_B]) = p.cylinder.excess_contents(&p.fluid, self.x[Y], 0.0, 0.0);
        self.q.iter_mut().for_each(|v| *v = 0.0);
        self.q[quadrature::ACCUMULATOR_VOLUME] = self.initial_accumulator_volume();
        self.q[quadrature::RESERVOIR_VOLUME] = p.reservoir_initial_volume;
        self.grid = StepGrid::new(start_time, self.params.internal_step());
        self.integrator = Integrator::new(self.params.solver.method, self.params.solver.tolerance);
        // The pistons hold their chamber's volume of liquid at the initial pressure.
        let (first, content) =
            (layout.first_piston(), self.params.fluid.content(self.params.accumulator.initial_pressure).0);
        for i in 0..layout.pistons {
            self.x[first + i] = pistons::volume(&self.dynamics().circuit, start_time, &self.x, i) * content;
        }
    }

    /// The equations at the current parameters, inputs and Rp pressure.
    pub fn dynamics(&self) -> Dynamics<'_> {
        self.dynamics_with(&self.q)
    }

    /// The equations at the current parameters and inputs, with the Rp pressure of the
    /// quadratures `q` instead of the model's own, as `advance` builds them for an internal
    /// step from `q`: for an outside integrator that carries its own (x, q) (the SciPy
    /// reference of the benchmarks, references/reference_ffi).
    pub fn dynamics_with(&self, q: &[f64]) -> Dynamics<'_> {
        Dynamics::new(&self.params, &self.inputs, &self.context, rp_pressure(&self.params, &self.inputs, q))
    }

    /// The state layout the parameters imply.
    pub fn layout(&self) -> Layout {
        self.context.layout
    }

    fn initial_accumulator_volume(&self) -> f64 {
        let a = &self.params.accumulator;
        a.fluid_volume(a.initial_pressure, self.params.fluid.atmospheric_pressure)
    }

    /// The states of the Newton iterations.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// The quadratures (see [`quadrature`]).
    pub fn quadratures(&self) -> &[f64] {
        &self.q
    }

    /// Number of continuous states seen from outside in their short form: the eight states
    /// of the averaged model, then the quadratures. The long form adds the detailed forms'
    /// states ([`Ieha::long_form`]).
    pub const CONTINUOUS_STATES: usize = state::COUNT + quadrature::COUNT;

    /// Number of continuous states seen from outside in their long form: the short form's,
    /// then the distributor's motion (2), the pump lines' contents (2) and every piston
    /// chamber's content (pump.pistons), whatever the configuration.
    pub fn long_continuous_states(&self) -> usize {
        Self::CONTINUOUS_STATES + 4 + self.params.pump.pistons as usize
    }

    /// The states the long form adds, in order: each the index of the model's state it is,
    /// or `None` where the configuration lacks it (it then reads 0 and has rate 0).
    fn long_form(&self) -> impl Iterator<Item = Option<usize>> + use<> {
        let layout = self.context.layout;
        let spool = [Layout::SPOOL, Layout::SPOOL_RATE].map(|i| layout.dynamic_distributor.then_some(i));
        let lines = [layout.line_a(), layout.line_b()].map(|i| layout.has_lines().then_some(i));
        let first = layout.first_piston();
        let pistons = (0..self.params.pump.pistons as usize).map(move |k| (layout.pistons > k).then_some(first + k));
        spool.into_iter().chain(lines).chain(pistons)
    }

    /// The continuous states seen from outside: the first eight states, then the
    /// quadratures, with the cylinder chambers as their pressures (the XML's cylinder.p_a
    /// and cylinder.p_b) where the model integrates their liquid contents; then, if `out`
    /// is as long as the long form, the states it adds.
    pub fn continuous_states(&self, out: &mut [f64]) {
        use state::*;
        let (short, long) = out.split_at_mut(Self::CONTINUOUS_STATES);
        short[..COUNT].copy_from_slice(&self.x[..COUNT]);
        (short[M_A], short[M_B]) = cylinder_pressures(&self.params, &self.x);
        short[COUNT..].copy_from_slice(&self.q);
        for (value, index) in long.iter_mut().zip(self.long_form()) {
            *value = index.map_or(0.0, |i| self.x[i]);
        }
    }

    /// Replaces the continuous states seen from outside, in the short or the long form
    /// (Model Exchange: the environment integrates them); the chambers' pressures become the
    /// contents they imply at the new rod position. The long form's states the
    /// configuration lacks are ignored.
    pub fn set_continuous_states(&mut self, all: &[f64]) {
        use state::*;
        let (short, long) = all.split_at(Self::CONTINUOUS_STATES);
        self.x[..COUNT].copy_from_slice(&short[..COUNT]);
        let p = &self.params;
        (self.x[M_A], self.x[M_B]) = p.cylinder.excess_contents(&p.fluid, short[Y], short[M_A], short[M_B]);
        self.q.copy_from_slice(&short[COUNT..]);
        for (&value, index) in long.iter().zip(self.long_form()) {
            if let Some(i) = index {
                self.x[i] = value;
            }
        }
    }

    /// Whether the model can hold `all` as its continuous states seen from outside: `Err`
    /// (the index of the first state it cannot, and why) if not; `Ok(Some(..))` if it holds
    /// them but evaluates a state at a limit of its laws. The cylinder chambers hold their
    /// liquid, whose pressure the cavitation law gives from its floor near vacuum up: below
    /// the floor a chamber holds as good as no liquid and is evaluated at vacuum; a pressure
    /// whose liquid overflows is no state of theirs, nor a rod position that leaves a
    /// chamber no volume one of the rod's.
    pub fn check_continuous_states(&self, all: &[f64]) -> Result<Option<(usize, String)>, (usize, String)> {
        use state::*;
        let (p, y) = (&self.params, all[Y]);
        let cyl = &p.cylinder;
        let (v_a, v_b) = cyl.chamber_volumes(y);
        if !(v_a > 0.0 && v_b > 0.0) {
            let half = 0.5 * cyl.stroke;
            let (lowest, highest) = (-half - cyl.dead_volume / cyl.area_a, half + cyl.dead_volume / cyl.area_b);
            let chamber = if v_a > 0.0 { "B" } else { "A" };
            let reason = format!(
                "it leaves cylinder chamber {chamber} no volume; the chambers have volume for rod positions between \
                 {lowest} and {highest} m"
            );
            return Err((Y, reason));
        }
        let (m_a, m_b) = cyl.excess_contents(&p.fluid, y, all[M_A], all[M_B]);
        let (p_a, p_b) = cyl.pressures(&p.fluid, y, m_a, m_b);
        for (i, content, back) in [(M_A, m_a, p_a), (M_B, m_b, p_b)] {
            if !(content.is_finite() && back.is_finite()) {
                return Err((i, "too high a pressure: the liquid the chamber holds at it overflows".into()));
            }
        }
        let lowest = p.fluid.lowest_pressure();
        Ok([M_A, M_B].into_iter().find(|&i| all[i] < lowest).map(|i| {
            let reason = format!(
                "below vacuum, taken as given, but the chamber holds as good as no liquid there and its laws see \
                 vacuum (the cavitation law holds from {lowest} Pa, 1e-9 atm absolute, up)"
            );
            (i, reason)
        }))
    }

    /// The shortest time constant [s] of the equations at the initial state of the current
    /// parameters, 1/max |df_i/dx_i| (the stiffest state's own rate, by central differences
    /// of 1e-6 of its scale), over the spool at its current position, half open and fully
    /// open either way: the carriage chambers' when the valve opens, under a microsecond at
    /// the defaults (at the valve's null they are slower). Explicit integration is stable
    /// only for steps shorter than about twice it. `None` if a rate is not finite.
    pub fn fastest_time_constant(&self) -> Option<f64> {
        let e_max = self.params.carriage.e_max;
        let mut fastest = 0.0_f64;
        for spool in [self.inputs.spool_position, -e_max, -0.5 * e_max, 0.5 * e_max, e_max] {
            let mut start = self.clone();
            start.inputs.spool_position = spool;
            start.restart(self.time());
            let (d, n, t) = (start.dynamics(), start.x.len(), start.time());
            let mut scale = vec![0.0; n];
            d.scales(&start.x, &mut scale);
            let (mut up, mut down) = (vec![0.0; n], vec![0.0; n]);
            for i in 0..n {
                let h = 1e-6 * scale[i];
                let mut x = start.x.clone();
                x[i] += h;
                d.derivatives(t, &x, &mut up);
                x[i] -= 2.0 * h;
                d.derivatives(t, &x, &mut down);
                fastest = fastest.max(((up[i] - down[i]) / (2.0 * h)).abs());
            }
        }
        (fastest > 0.0 && fastest.is_finite()).then(|| 1.0 / fastest)
    }

    /// The time derivatives of the continuous states seen from outside at `t`, in any form
    /// of the model, in the short form or (`out` as long) the long one.
    pub fn derivatives(&self, t: f64, out: &mut [f64]) {
        let (short, long) = out.split_at_mut(Self::CONTINUOUS_STATES);
        let (dx, dq) = short.split_at_mut(state::COUNT);
        if self.x.len() == state::COUNT {
            self.rates_at(t, &self.x, &self.q, dx, dq);
            long.iter_mut().for_each(|v| *v = 0.0);
        } else {
            let mut all = vec![0.0; self.x.len()];
            self.rates_at(t, &self.x, &self.q, &mut all, dq);
            dx.copy_from_slice(&all[..state::COUNT]);
            for (rate, index) in long.iter_mut().zip(self.long_form()) {
                *rate = index.map_or(0.0, |i| all[i]);
            }
        }
        // The chambers in pressure form: dp/dt = (Q - h(p)*dV/dt)/(V*h'(p)).
        {
            use state::*;
            let (x, cyl) = (&self.x, &self.params.cylinder);
            let (p_a, p_b) = cylinder_pressures(&self.params, x);
            let rates = super::cylinder::CylinderRates {
                acceleration: dx[Y_DOT],
                excess_a_rate: dx[M_A],
                excess_b_rate: dx[M_B],
            };
            (dx[M_A], dx[M_B]) = cyl.pressure_rates(&self.params.fluid, x[Y], x[Y_DOT], p_a, p_b, &rates);
        }
    }

    /// The Jacobian of [`Ieha::derivatives`]' first `state::COUNT` rates with respect to the
    /// same states, in the coordinates the interface gives them (the cylinder chambers as
    /// pressures), at time `t`: `None` but for the averaged model. From the analytic
    /// Jacobian of the liquid-content form, J_int, by the chain rule: with m = V(Y) e(p)
    /// (e = h - h0, e' = h', `Fluid::content_partials`), A = J_int dm/du, and each
    /// chamber's rate dp/dt = (m' - e(p) dV/dt)/(V h'(p)) differentiated in u.
    pub fn interface_jacobian(&self, t: f64) -> Option<nalgebra::DMatrix<f64>> {
        use state::*;
        if !self.context.layout.is_averaged() {
            return None;
        }
        let n = COUNT;
        let mut internal = nalgebra::DMatrix::zeros(n, n);
        if !self.dynamics_with(&self.q).jacobian(t, &self.x, &mut internal) {
            return None;
        }
        let (p, x) = (&self.params, &self.x);
        let (fluid, cyl) = (&p.fluid, &p.cylinder);
        let (p_a, p_b) = cylinder_pressures(p, x);
        let (v_a, v_b) = cyl.chamber_volumes(x[Y]);
        // (row, pressure, volume, dV/dY) of each chamber.
        let chambers = [(M_A, p_a, v_a, cyl.area_a), (M_B, p_b, v_b, -cyl.area_b)];
        // dm/du: the identity but for each chamber's content, m = V(Y) e(p).
        let mut dm_du = nalgebra::DMatrix::identity(n, n);
        let mut partials = [(0.0, 0.0, 0.0); 2];
        for (k, &(row, pressure, volume, dv_dy)) in chambers.iter().enumerate() {
            let (_, slope, second) = fluid.content_partials(pressure);
            let excess = fluid.excess_content(pressure);
            dm_du[(row, row)] = volume * slope;
            dm_du[(row, Y)] = dv_dy * excess;
            partials[k] = (excess, slope, second);
        }
        let a = &internal * &dm_du;
        let mut rates = vec![0.0; n];
        let mut all = vec![0.0; n];
        let mut dq = vec![0.0; quadrature::COUNT];
        self.rates_at(t, x, &self.q, &mut all, &mut dq);
        rates.copy_from_slice(&all[..n]);
        let mut out = a.clone();
        for (&(row, _, volume, dv_dy), &(excess, slope, second)) in chambers.iter().zip(&partials) {
            let denominator = volume * slope;
            // dp/dt of this chamber, as `Ieha::derivatives` gives it.
            let pressure_rate = (rates[row] - excess * dv_dy * x[Y_DOT]) / denominator;
            for j in 0..n {
                let mut numerator = a[(row, j)];
                if j == row {
                    numerator -= slope * dv_dy * x[Y_DOT];
                }
                if j == Y_DOT {
                    numerator -= excess * dv_dy;
                }
                let mut denominator_rate = 0.0;
                if j == Y {
                    denominator_rate += dv_dy * slope;
                }
                if j == row {
                    denominator_rate += volume * second;
                }
                out[(row, j)] = (numerator - pressure_rate * denominator_rate) / denominator;
            }
        }
        Some(out)
    }

    /// The rates of all the states (`dx`, as long as [`Ieha::state`]: the cylinder chambers
    /// as the liquid they hold) and of the quadratures at an outside state (t, x, q): Rp's
    /// pressure from `q` ([`Ieha::dynamics_with`]), and the makeup check valve in the form a
    /// variable-step solver can integrate.
    pub fn rates_at(&self, t: f64, x: &[f64], q: &[f64], dx: &mut [f64], dq: &mut [f64]) {
        let d = self.dynamics_with(q);
        d.derivatives(t, x, dx);
        d.quadrature_rates(t, x, dq);
        // The makeup check valve (`replenish`), continuous.
        use quadrature::*;
        if q[ACCUMULATOR_VOLUME] <= 0.0 && dq[ACCUMULATOR_VOLUME] < 0.0 {
            dq[RESERVOIR_VOLUME] += dq[ACCUMULATOR_VOLUME];
            dq[ACCUMULATOR_VOLUME] = 0.0;
        }
    }

    /// Typical magnitudes of the continuous states seen from outside, in the short or the
    /// long form (1 for the states the configuration lacks).
    pub fn state_scales(&self, out: &mut [f64]) {
        let (short, long) = out.split_at_mut(Self::CONTINUOUS_STATES);
        let (sx, sq) = short.split_at_mut(state::COUNT);
        let mut all = vec![0.0; self.x.len()];
        self.dynamics().scales(&self.x, &mut all);
        sx.copy_from_slice(&all[..state::COUNT]);
        // The chambers' pressures, 1 bar (the model's scale of their contents).
        (sx[state::M_A], sx[state::M_B]) = (1e5, 1e5);
        self.quadrature_scales(sq);
        for (scale, index) in long.iter_mut().zip(self.long_form()) {
            *scale = index.map_or(1.0, |i| all[i]);
        }
    }

    /// Typical magnitudes of the quadratures: the gas volume of Rp for the fluid volumes,
    /// 1 J for the energies.
    pub fn quadrature_scales(&self, sq: &mut [f64]) {
        let volume = self.params.accumulator.gas_volume;
        sq[quadrature::ACCUMULATOR_VOLUME] = volume;
        sq[quadrature::RESERVOIR_VOLUME] = volume;
        for e in [quadrature::DELIVERED_ENERGY, quadrature::HYDRAULIC_ENERGY, quadrature::DISSIPATED_ENERGY] {
            sq[e] = 1.0;
        }
    }

    pub fn time(&self) -> f64 {
        self.grid.time()
    }

    /// Counters of the integrator since the last restart.
    pub fn solver_stats(&self) -> crate::solver::IntegratorStats {
        self.integrator.stats()
    }

    /// From now on (`false`: no longer), until the next restart, records the end of every
    /// internal step: [`Ieha::take_trail`] returns them, for a check of the solution between
    /// communication points ([`Ieha::outputs_of`] at them). Interpolating between them is no
    /// such check: a chamber's pressure amplifies its content's error about 1e5 times.
    pub fn record_steps(&mut self, on: bool) {
        self.integrator.record(on);
    }

    /// The internal steps' ends recorded since the last call: (t, the state then the
    /// quadratures).
    pub fn take_trail(&mut self) -> Vec<(f64, Vec<f64>)> {
        self.integrator.take_trail()
    }

    /// A copy of the model at a recorded internal step's end (t, the state then the
    /// quadratures), for the values there; `None` if it is not one of this layout's.
    pub fn at_step_end(&self, (t, all): &(f64, Vec<f64>)) -> Option<Self> {
        if all.len() != self.x.len() + self.q.len() {
            return None;
        }
        let mut there = self.clone();
        let (x, q) = all.split_at(self.x.len());
        there.x.copy_from_slice(x);
        there.q.copy_from_slice(q);
        there.grid = self.grid.at(*t);
        Some(there)
    }

    /// Whether a communication step of `step` seconds spans at most
    /// [`MAX_GRID_INTERVALS`] intervals of the internal grid; `Err` says how many it spans and
    /// the longest step this grid takes in one call.
    pub fn check_step(&self, step: f64) -> Result<(), String> {
        let grid = self.grid.step();
        let intervals = step / grid;
        // The grid's last interval may be an exact remainder a rounding short of a whole one.
        if intervals <= MAX_GRID_INTERVALS * (1.0 + 1e-9) {
            return Ok(());
        }
        Err(format!(
            "it spans {intervals:.3e} intervals of the internal grid ({grid:e} s), more than the {MAX_GRID_INTERVALS} \
             one call takes ({:e} s at this grid); take shorter communication steps",
            MAX_GRID_INTERVALS * grid
        ))
    }

    /// Integrates up to `t_end`. All or nothing: on failure the model is back where it
    /// was, integrator memory included, so retrying gives the same result. In kinematic
    /// mode the rod starts the step where the host put it.
    pub fn advance(&mut self, t_end: f64) -> Result<(), StepError> {
        let Self { params, inputs, context, x, q, grid, integrator, undo } = self;
        if integrator.method() != params.solver.method || integrator.tolerance() != params.solver.tolerance {
            *integrator = Integrator::new(params.solver.method, params.solver.tolerance).recording_as(integrator);
        }
        let mark = integrator.trail_len();
        undo.x.clone_from(x);
        undo.q.clone_from(q);
        undo.grid = Some(grid.clone());
        integrator.checkpoint(&mut undo.integrator);
        if params.load.mode == LoadMode::Kinematic {
            let velocity = inputs.load_velocity_at(grid.time());
            move_rod_keeping_fluid(params, x, inputs.load_position, velocity);
        }
        let grid_step = grid.step();
        let result = grid.advance(t_end, |t, dt| {
            let dynamics = Dynamics::new(params, inputs, context, rp_pressure(params, inputs, q));
            let full = (dt - grid_step).abs() <= 1e-9 * grid_step;
            integrator.step(&dynamics, t, x, q, dt, full, &|x| check_state(params, context, x))?;
            replenish(q);
            check_quadratures(params, q).map_err(|reason| StepError { time: t + dt, reason })
        });
        if result.is_err() {
            x.clone_from(&undo.x);
            q.clone_from(&undo.q);
            if let Some(g) = undo.grid.take() {
                *grid = g;
            }
            integrator.rollback(&undo.integrator);
            integrator.forget_trail_after(mark);
        }
        result
    }

    /// Checks a state that comes from outside (a deserialized FMU state): the right number
    /// of finite states and inputs, a usable time grid, and, for a state of a running
    /// simulation (`in_range`), the physical range every step result passes.
    pub fn check_restored(&self, in_range: bool) -> Result<(), String> {
        // A running simulation steps with the derived data, so they must follow from its
        // parameters. Before one runs (and in the error state) they may lag behind
        // parameters set since, as in the instance the state was taken from: `restart`
        // rebuilds them before the first step, and the lengths are checked below. Bit for
        // bit: parameters that fmi2ExitInitializationMode would refuse (a zero piston area)
        // give NaN in the derived data, and NaN != NaN.
        if in_range && postcard::to_stdvec(&self.context).ok() != postcard::to_stdvec(&Context::new(&self.params)).ok()
        {
            return Err("the state's derived data (layout, loss models) does not follow from its parameters".into());
        }
        let n = self.context.layout.count();
        if self.x.len() != n || self.q.len() != quadrature::COUNT {
            return Err(format!(
                "{} states and {} quadratures, the model has {} and {}",
                self.x.len(),
                self.q.len(),
                n,
                quadrature::COUNT
            ));
        }
        // Before initialization the states are recomputed from the parameters before they
        // are used (and such parameters may make them NaN); a running simulation's are its own.
        if in_range && let Some(i) = self.x.iter().chain(&self.q).position(|v| !v.is_finite()) {
            return Err(format!("state {i} is not finite"));
        }
        if !self.grid.is_valid() || !SolverSettings::STEP_RANGE.contains(&self.grid.step()) {
            return Err("the solver's time grid is not valid".into());
        }
        if !self.integrator.fits(n) {
            return Err("the solver's memory does not fit the model".into());
        }
        let i = &self.inputs;
        let values = [
            i.spool_position,
            i.load_force,
            i.load_position,
            i.load_velocity,
            i.spool_rate,
            i.load_force_rate,
            i.load_acceleration,
        ];
        if !values.iter().chain([&i.ramps_from]).all(|v| v.is_finite()) {
            return Err("an input is not finite".into());
        }
        if in_range {
            check_state(&self.params, &self.context, &self.x)?;
            check_quadratures(&self.params, &self.q)?;
        }
        Ok(())
    }

    /// The initial state must lie in the range every step result is checked against.
    pub fn check_initial_state(&self) -> Result<(), String> {
        check_state(&self.params, &self.context, &self.x)
            .map_err(|e| format!("the initial state is outside the model's range: {e}"))
    }

    pub fn outputs(&self) -> Outputs {
        self.outputs_at(self.time())
    }

    /// The outputs of the current state at the time `t` (Model Exchange: the environment's
    /// time; the pistons' angles depend on it).
    pub fn outputs_at(&self, t: f64) -> Outputs {
        self.outputs_of(t, &self.x, &self.q)
    }

    /// The time derivatives of the outputs at the current state, along the trajectory the
    /// model follows from it (its rates, its inputs' ramps, the pistons' angles): the
    /// outputs read from the state take its rates exactly, the others a central difference
    /// of [`Ieha::outputs_of`] over t +/- h, (x, q) +/- h*(x', q'): a directional derivative
    /// along a straight line, exact for the outputs linear in the state, in error by h^2/6
    /// times their third derivative along it otherwise. h moves no state by more than 1e-3
    /// of its scale (the laws bend on the scale of the states', so that error is near 1e-7
    /// of the rate) and is at most 1e-6 s (the pistons turn by 3e-4 rad); the rounding of the
    /// difference is 2e-16/h of an output's magnitude per second. At a jump of an output (the
    /// ideal distributor's position, the averaged pump's piston pressure at a dead centre)
    /// the derivative is that of its regularised band, or the jump over 2h within h of it;
    /// at a kink (a hard stop's contact) the mean of the two slopes.
    pub fn output_rates(&self) -> Outputs {
        use quadrature::*;
        use state::*;
        let (t, n, m) = (self.time(), self.x.len(), self.q.len());
        let (mut dx, mut dq) = (vec![0.0; n], vec![0.0; m]);
        self.rates_at(t, &self.x, &self.q, &mut dx, &mut dq);
        let (mut sx, mut sq) = (vec![0.0; n], vec![0.0; m]);
        self.dynamics().scales(&self.x, &mut sx);
        self.quadrature_scales(&mut sq);
        let fastest = dx.iter().zip(&sx).chain(dq.iter().zip(&sq)).map(|(r, s)| r.abs() / s).fold(0.0, f64::max);
        let h = (1e-3 / fastest).clamp(1e-12, 1e-6);
        // t + h exact; at a time so large that h is below its spacing, t itself (the angles
        // then stand still over the difference).
        let h = if t + h > t { (t + h) - t } else { h };
        let along = |sign: f64| {
            let x: Vec<f64> = self.x.iter().zip(&dx).map(|(x, r)| x + sign * h * r).collect();
            let q: Vec<f64> = self.q.iter().zip(&dq).map(|(q, r)| q + sign * h * r).collect();
            self.outputs_of(t + sign * h, &x, &q)
        };
        let mut rates = along(1.0).zip_with(&along(-1.0), |a, b| (a - b) / (2.0 * h));
        (rates.rod_position, rates.rod_velocity) = (dx[Y], dx[Y_DOT]);
        (rates.eccentricity, rates.eccentricity_rate) = (dx[E], dx[E_DOT]);
        (rates.carriage_p_a, rates.carriage_p_b) = (dx[P_CARRIAGE_A], dx[P_CARRIAGE_B]);
        rates.accumulator_volume = dq[ACCUMULATOR_VOLUME];
        rates.reservoir_volume = dq[RESERVOIR_VOLUME];
        rates.hydraulic_energy = dq[HYDRAULIC_ENERGY];
        rates.dissipated_energy = dq[DISSIPATED_ENERGY];
        rates
    }

    /// The first time after `t` at which a piston's port ramp starts or ends (2.45)-(2.46),
    /// with the per-piston pump: the port laws bend there, at angles known in advance,
    /// theta_i = omega t + 2 pi i / N. `None` for the averaged pump or a shaft at rest.
    pub fn next_port_edge(&self, t: f64) -> Option<f64> {
        use std::f64::consts::TAU;
        let (omega, n) = (self.params.pump.speed, self.context.layout.pistons);
        if n == 0 || !(omega > 0.0 && t.is_finite()) {
            return None;
        }
        // Closer than this [rad] is the edge just passed, seen through rounding.
        const PASSED: f64 = 1e-9;
        let shaft = (omega * t).rem_euclid(TAU);
        let edges = self.params.pistons.ramp_edges();
        let ahead = (0..n)
            .flat_map(|i| edges.iter().map(move |phi| (phi - TAU * i as f64 / n as f64 - shaft).rem_euclid(TAU)))
            .map(|delta| if delta < PASSED { delta + TAU } else { delta })
            .fold(f64::INFINITY, f64::min);
        ahead.is_finite().then(|| t + ahead / omega)
    }

    /// The pressure of every piston's chamber at time `t` into `out` (`pump.pistons` long):
    /// the per-piston pump's chambers, or for the averaged pump the side each piston's port
    /// opens to, A while sin(theta_i) > 0 (2.43)-(2.46); the first is `piston_pressure`.
    pub fn piston_pressures_at(&self, t: f64, out: &mut [f64]) {
        let circuit = self.dynamics_with(&self.q).circuit;
        if self.context.layout.pistons > 0 {
            for (i, pressure) in out.iter_mut().enumerate() {
                *pressure = pistons::pressure(&circuit, t, &self.x, i);
            }
            return;
        }
        let ev = super::circuit::evaluate(&circuit, t, &self.x, true);
        let (speed, n) = (self.params.pump.speed, f64::from(self.params.pump.pistons));
        for (i, pressure) in out.iter_mut().enumerate() {
            let theta = speed * t + std::f64::consts::TAU * i as f64 / n;
            *pressure = if theta.sin() > 0.0 { ev.side_a } else { ev.side_b };
        }
    }

    /// The outputs of an outside state (t, x, q) (an outside integrator's; Rp's pressure
    /// from `q` as in [`Ieha::dynamics_with`]).
    pub fn outputs_of(&self, t: f64, x: &[f64], q: &[f64]) -> Outputs {
        use quadrature::*;
        use state::*;
        let p = &self.params;
        let circuit = self.dynamics_with(q).circuit;
        let ev = super::circuit::evaluate(&circuit, t, x, true);
        let p_atm = p.fluid.atmospheric_pressure;
        let fluid = q[ACCUMULATOR_VOLUME].max(0.0);
        let gas_energy = p.accumulator.stored_energy(self.initial_accumulator_volume(), fluid, p_atm);
        let layout = self.context.layout;
        let piston_pressure = if layout.pistons > 0 {
            pistons::pressure(&circuit, t, x, 0)
        } else if (p.pump.speed * t).sin() > 0.0 {
            ev.side_a
        } else {
            ev.side_b
        };
        Outputs {
            accumulator_pressure: p.accumulator.pressure(fluid, p_atm),
            accumulator_volume: fluid,
            reservoir_volume: q[RESERVOIR_VOLUME],
            shaft_power: ev.shaft_power + ev.friction_power,
            hydraulic_power: ev.flows.q_a * ev.p_a + ev.flows.q_b * ev.p_b,
            friction_power: ev.friction_power,
            pump_leakage: ev.leakage,
            piston_pressure,
            shaft_energy: q[DELIVERED_ENERGY] + gas_energy,
            hydraulic_energy: q[HYDRAULIC_ENERGY],
            dissipated_energy: q[DISSIPATED_ENERGY],
            rod_position: x[Y],
            rod_velocity: x[Y_DOT],
            rod_force: p.cylinder.hydraulic_force(ev.p_a, ev.p_b),
            eccentricity: x[E],
            eccentricity_rate: x[E_DOT],
            carriage_p_a: x[P_CARRIAGE_A],
            carriage_p_b: x[P_CARRIAGE_B],
            pump_flow: ev.pump_flow,
            cylinder_p_a: ev.p_a,
            cylinder_p_b: ev.p_b,
            distributor_position: ev.distributor_position,
        }
    }
}

/// Pressure of Rp as the pump sees it [Pa]: the gas law at its fluid volume, or atmospheric
/// once it is empty and the pump draws from it (the makeup valve opens).
fn rp_pressure(p: &Parameters, inputs: &Inputs, q: &[f64]) -> f64 {
    let fluid = q[quadrature::ACCUMULATOR_VOLUME];
    if fluid <= 0.0 && !inputs.storage_active {
        0.0
    } else {
        p.accumulator.pressure(fluid.max(0.0), p.fluid.atmospheric_pressure)
    }
}

/// Puts the rod where a host says it is (kinematic mode). The chambers keep the liquid
/// they hold, m + h0*V (their states `state::M_A`, `state::M_B` are m = V*(h - h0)), so their
/// pressures follow the volume the host's motion swept: a host that samples its motion
/// coarsely moves the pressures by the volume it skipped, instead of creating or losing
/// fluid at every step.
fn move_rod_keeping_fluid(p: &Parameters, x: &mut [f64], position: f64, velocity: f64) {
    use state::*;
    let h0 = p.fluid.atmospheric_content();
    let (old_a, old_b) = p.cylinder.chamber_volumes(x[Y]);
    let (new_a, new_b) = p.cylinder.chamber_volumes(position);
    x[M_A] += h0 * (old_a - new_a);
    x[M_B] += h0 * (old_b - new_b);
    (x[Y], x[Y_DOT]) = (position, velocity);
}

/// The makeup check valve between Ratm and the pump's intake (reconstructed, the usual
/// replenishing valve of a closed circuit): once Rp is empty the pump draws from Ratm at
/// atmospheric pressure instead of stopping. Applied after each internal step, which is
/// exact: the volumes do not act back on the motion, so only the account of where the
/// deficit came from changes.
fn replenish(q: &mut [f64]) {
    use quadrature::*;
    if q[ACCUMULATOR_VOLUME] < 0.0 {
        q[RESERVOIR_VOLUME] += q[ACCUMULATOR_VOLUME];
        q[ACCUMULATOR_VOLUME] = 0.0;
    }
}

/// Rp can be filled past any physical pressure in storage mode, and Ratm can run dry: the
/// averaged model has no law for a stalled motor or a cavitating intake.
fn check_quadratures(p: &Parameters, q: &[f64]) -> Result<(), String> {
    let (acc, res) = (q[quadrature::ACCUMULATOR_VOLUME], q[quadrature::RESERVOIR_VOLUME]);
    if acc > 0.99 * p.accumulator.gas_volume {
        return Err(format!(
            "the accumulator Rp is full ({:.4e} m3 of fluid in {:.4e} m3; pressure {:.4e} Pa)",
            acc,
            p.accumulator.gas_volume,
            p.accumulator.pressure(acc, p.fluid.atmospheric_pressure)
        ));
    }
    if res < 0.0 {
        return Err("the atmospheric reservoir Ratm ran dry (larger reservoir.initial_volume)".into());
    }
    Ok(())
}

/// Rejects states that no physical motion can reach: they mean the integration diverged.
fn check_state(p: &Parameters, context: &Context, x: &[f64]) -> Result<(), String> {
    use state::*;
    let fail = |reason: String| Err(reason);
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return fail(format!("state {i} is not finite"));
    }
    let (va, vb) = p.cylinder.chamber_volumes(x[Y]);
    if va <= 0.0 || vb <= 0.0 {
        return fail(format!("the rod went through its end stop (Y = {:.4e} m)", x[Y]));
    }
    let (p_a, p_b) = cylinder_pressures(p, x);
    for (name, pressure) in [
        ("carriage chamber A", x[P_CARRIAGE_A]),
        ("carriage chamber B", x[P_CARRIAGE_B]),
        ("cylinder chamber A", p_a),
        ("cylinder chamber B", p_b),
    ] {
        if !(MIN_PRESSURE..=MAX_PRESSURE).contains(&pressure) {
            return fail(format!("{name} pressure {pressure:.4e} Pa is beyond any physical value"));
        }
    }
    let (va, vb) = p.carriage.chamber_volumes(x[E]);
    if va <= 0.0 || vb <= 0.0 {
        return fail(format!("the carriage went through its stop (E = {:.4e} m)", x[E]));
    }
    let layout = context.layout;
    if layout.dynamic_distributor {
        let stroke = p.distributor.actuator().stroke;
        if x[Layout::SPOOL].abs() > 2.0 * stroke {
            return fail(format!("the distributor went through its stop ({:.4e})", x[Layout::SPOOL]));
        }
    }
    if layout.has_lines() {
        let (va, vb) = lines::line_volumes(p, layout, x);
        if va <= 0.0 || vb <= 0.0 {
            return fail(format!("the distributor swept a pump line empty ({:.4e})", x[Layout::SPOOL]));
        }
        let (pa, pb) = lines::line_pressures(p, layout, x);
        for pressure in [pa, pb] {
            if !(MIN_PRESSURE..=MAX_PRESSURE).contains(&pressure) {
                return fail(format!("a pump line's pressure {pressure:.4e} Pa is beyond any physical value"));
            }
        }
    }
    // A piston chamber's liquid: at most what MAX_PRESSURE packs into the largest chamber.
    let largest = p.pistons.dead_volume + 2.0 * p.pump.piston_area * p.carriage.e_max;
    let most = largest * p.fluid.content(MAX_PRESSURE).0;
    if let Some(i) = (layout.first_piston()..layout.count()).find(|&i| !(x[i] > -most && x[i] < most)) {
        return fail(format!(
            "piston {} holds {:.4e} m3 of liquid, beyond any physical value",
            i - layout.first_piston(),
            x[i]
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::jacobian_check::assert_matches_central_differences;

    /// The interface Jacobian against central differences of `Ieha::derivatives` in the
    /// interface's coordinates (states set with `set_continuous_states`), during a spool
    /// step, a reversal and in storage mode: each entry within 1e-5 of its row's largest
    /// (scaled by the states' scales), as the dynamics' own analytic Jacobian is checked.
    #[test]
    fn the_interface_jacobian_matches_central_differences_of_the_interface_rates() {
        for (k, (spool, storage, time)) in
            [(-4e-4, false, 5e-3), (3e-4, false, 2e-2), (-4e-4, true, 1e-2)].into_iter().enumerate()
        {
            let mut model = Ieha::new(Parameters::table_2_1(), 0.0);
            model.inputs.spool_position = spool;
            model.inputs.storage_active = storage;
            model.advance(time).unwrap();
            let t = model.time();
            let analytic = model.interface_jacobian(t).expect("the averaged model has it");
            let mut u = vec![0.0; Ieha::CONTINUOUS_STATES];
            model.continuous_states(&mut u);
            let mut scale = vec![0.0; Ieha::CONTINUOUS_STATES];
            model.state_scales(&mut scale);
            let rates = |col: usize, delta: f64| {
                let mut m = model.clone();
                let mut v = u.clone();
                v[col] += delta;
                m.set_continuous_states(&v);
                let mut out = vec![0.0; Ieha::CONTINUOUS_STATES];
                m.derivatives(t, &mut out);
                out
            };
            assert_matches_central_differences(&analytic, &scale, rates, &format!("case {k}"));
        }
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
