//! The IEHA model as an FMI 2.0 slave: each variable of modelDescription.xml bound to its
//! place in the model, the parameters through their rows (`each_parameter!` in
//! `model/params.rs`, expanded by `parameters.rs`). The `match` statements over the generated
//! enums are exhaustive, so a variable added to the XML without a binding does not compile.

mod parameters;
pub mod variables;

use crate::fmi2::{self, Interface, Standard, Start, StepFailure};
use crate::model::coded::Coded;
use crate::model::ieha::{quadrature, state};
use crate::model::load::LoadMode;
use crate::model::params::{PumpModel, each_parameter};
use crate::model::state::Layout;
use crate::model::state::cylinder_pressures;
use crate::model::{Ieha, Outputs, Parameters};
use parameters::{check_integer, get_integer, get_real, set_integer, set_real};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use variables::computed_reals;
use variables::{BooleanVariable as B, IntegerVariable as I, RealVariable as R, StringVariable as S};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IehaFmu {
    model: Ieha,
    /// Model Exchange: the time of the last fmi2SetTime since initialization (the model's
    /// own clock is its Co-Simulation grid, which Model Exchange does not advance).
    clock: Option<f64>,
    /// Model Exchange: the cylinder chambers' pressures as fmi2SetContinuousStates gave them.
    given: Option<GivenPressures>,
    /// What fmi2GetReal evaluated since the model last changed: a master that reads its
    /// outputs in several fmi2GetReal calls per step has them evaluated once. The layer says
    /// when the model changed (`forget_kept_values`). Not part of an FMU state's bytes.
    #[serde(skip)]
    kept: RefCell<Shared>,
}

/// The cylinder chambers' pressures an importer set, with the liquid contents they became
/// at its rod position: the model holds the contents, whose pressures round to within a few
/// ulps of the given ones. While the model holds these very contents the pressures read
/// (fmi2GetContinuousStates, fmi2GetReal) are the given ones, bit for bit.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct GivenPressures {
    pressures: (f64, f64),
    contents: (f64, f64),
    rod_position: f64,
}

impl GivenPressures {
    fn of(model: &Ieha, pressures: (f64, f64)) -> Self {
        let x = model.state();
        Self { pressures, contents: (x[state::M_A], x[state::M_B]), rod_position: x[state::Y] }
    }

    /// The given pressures, if the state `x` still holds the contents they became.
    fn at(&self, x: &[f64]) -> Option<(f64, f64)> {
        let holds = x.len() > state::M_B
            && (x[state::M_A], x[state::M_B], x[state::Y]) == (self.contents.0, self.contents.1, self.rod_position);
        holds.then_some(self.pressures)
    }
}

/// What the values of fmi2GetReal calls share, computed on first use: within one call, and
/// from call to call while the model does not change (`IehaFmu::kept`).
#[derive(Clone, Debug, Default)]
struct Shared {
    outputs: Option<Outputs>,
    derivatives: Option<[f64; Ieha::CONTINUOUS_STATES]>,
    /// The cylinder chambers' pressures (rod.force, cylinder.p_a, cylinder.p_b).
    pressures: Option<(f64, f64)>,
}

/// The field of [`Outputs`] that the output variable `v` reports; `None` for the other
/// variables.
fn output_field(v: R, o: &Outputs) -> Option<f64> {
    Some(match v {
        R::RodPosition => o.rod_position,
        R::RodVelocity => o.rod_velocity,
        R::RodForce => o.rod_force,
        R::CarriageEccentricity => o.eccentricity,
        R::CarriageVelocity => o.eccentricity_rate,
        R::CarriagePA => o.carriage_p_a,
        R::CarriagePB => o.carriage_p_b,
        R::PumpFlow => o.pump_flow,
        R::CylinderPA => o.cylinder_p_a,
        R::CylinderPB => o.cylinder_p_b,
        R::DistributorPosition => o.distributor_position,
        R::AccumulatorPressure => o.accumulator_pressure,
        R::AccumulatorVolume => o.accumulator_volume,
        R::ReservoirVolume => o.reservoir_volume,
        R::PowerShaft => o.shaft_power,
        R::PowerHydraulic => o.hydraulic_power,
        R::EnergyShaft => o.shaft_energy,
        R::EnergyHydraulic => o.hydraulic_energy,
        R::EnergyDissipated => o.dissipated_energy,
        R::PumpLeakage => o.pump_leakage,
        R::PumpPistonPressure => o.piston_pressure,
        R::PumpFrictionPower => o.friction_power,
        _ => return None,
    })
}

impl IehaFmu {
    fn with(model: Ieha) -> Self {
        Self { model, clock: None, given: None, kept: RefCell::default() }
    }

    pub fn model(&self) -> &Ieha {
        &self.model
    }

    /// The time the values refer to: fmi2SetTime's in Model Exchange, else the model's.
    fn time(&self) -> f64 {
        self.clock.unwrap_or_else(|| self.model.time())
    }

    fn outputs<'a>(&self, shared: &'a mut Shared) -> &'a Outputs {
        shared.outputs.get_or_insert_with(|| self.model.outputs_at(self.time()))
    }

    /// The cylinder chambers' pressures of the model's state, which its laws see.
    fn pressures(&self, shared: &mut Shared) -> (f64, f64) {
        *shared.pressures.get_or_insert_with(|| cylinder_pressures(&self.model.params, self.model.state()))
    }

    /// The states cylinder.p_a and cylinder.p_b: as the importer gave them while the model
    /// holds what they became, else those of the model's state.
    fn state_pressures(&self, shared: &mut Shared) -> (f64, f64) {
        self.given.and_then(|g| g.at(self.model.state())).unwrap_or_else(|| self.pressures(shared))
    }

    fn derivative(&self, shared: &mut Shared, i: usize) -> f64 {
        shared.derivatives.get_or_insert_with(|| self.interface_derivatives(self.time()))[i]
    }

    /// The derivatives of the interface's states (the first eight states, then the
    /// quadratures) at `t`.
    fn interface_derivatives(&self, t: f64) -> [f64; Ieha::CONTINUOUS_STATES] {
        let mut out = [0.0; Ieha::CONTINUOUS_STATES];
        self.model.derivatives(t, &mut out);
        out
    }

    fn reals(&self, vrs: &[u32], out: &mut [f64], shared: &mut Shared) {
        for (&vr, value) in vrs.iter().zip(out.iter_mut()) {
            *value = match R::from_value_reference(vr) {
                Some(v) => self.real(v, shared),
                None => f64::NAN,
            };
        }
    }

    /// The value of the Real variable `v`. State-only values are read from the state;
    /// the others come from one evaluation of the outputs, of the derivatives or of the
    /// cylinder pressures, shared by all the values of a call; the parameters from their
    /// rows' places (`each_parameter!`).
    #[inline(always)]
    fn real(&self, v: R, shared: &mut Shared) -> f64 {
        use quadrature::*;
        use state::*;
        let (p, inputs) = (&self.model.params, &self.model.inputs);
        let (x, q) = (self.model.state(), self.model.quadratures());
        each_parameter!(get_real! { v, p;
            // What a ramp set by fmi2SetRealInputDerivatives has reached by now.
            R::SpoolPosition => inputs.spool_at(self.time()),
            R::LoadForce => inputs.load_force_at(self.time()),
            R::LoadPosition => inputs.load_position,
            R::LoadVelocity => inputs.load_velocity_at(self.time()),
            // The state itself.
            R::RodPosition => x[Y],
            R::RodVelocity => x[Y_DOT],
            R::RodForce => {
                let (p_a, p_b) = self.pressures(shared);
                p.cylinder.hydraulic_force(p_a, p_b)
            },
            R::CarriageEccentricity => x[E],
            R::CarriageVelocity => x[E_DOT],
            R::CarriagePA => x[P_CARRIAGE_A],
            R::CarriagePB => x[P_CARRIAGE_B],
            R::CylinderPA => self.state_pressures(shared).0,
            R::CylinderPB => self.state_pressures(shared).1,
            R::AccumulatorVolume => q[ACCUMULATOR_VOLUME],
            R::ReservoirVolume => q[RESERVOIR_VOLUME],
            R::EnergyHydraulic => q[HYDRAULIC_ENERGY],
            R::EnergyDissipated => q[DISSIPATED_ENERGY],
            R::EnergyDelivered => q[DELIVERED_ENERGY],
            // One evaluation of the derivatives.
            R::DerCarriageVelocity => self.derivative(shared, E_DOT),
            R::DerCarriagePA => self.derivative(shared, P_CARRIAGE_A),
            R::DerCarriagePB => self.derivative(shared, P_CARRIAGE_B),
            R::DerRodVelocity => self.derivative(shared, Y_DOT),
            // Model Exchange's states are the chambers' pressures, the model's their contents.
            R::DerCylinderPA => self.derivative(shared, M_A),
            R::DerCylinderPB => self.derivative(shared, M_B),
            R::DerAccumulatorVolume => self.derivative(shared, state::COUNT + ACCUMULATOR_VOLUME),
            R::DerReservoirVolume => self.derivative(shared, state::COUNT + RESERVOIR_VOLUME),
            R::DerEnergyDelivered => self.derivative(shared, state::COUNT + DELIVERED_ENERGY),
            R::DerEnergyDissipated => self.derivative(shared, state::COUNT + DISSIPATED_ENERGY),
            // The rest, from one evaluation of the outputs.
            v => output_field(v, self.outputs(shared)).unwrap_or(f64::NAN),
        })
    }
}

impl fmi2::Model for IehaFmu {
    const GUID: &'static str = variables::GUID;
    const MODEL_IDENTIFIER: &'static str = variables::MODEL_IDENTIFIER;
    const VARIABLES: &'static [fmi2::Variable] = variables::VARIABLES;
    const LOG_CATEGORIES: &'static [&'static str] = variables::LOG_CATEGORIES;
    /// Bumped at every change of the serialized fields: FMU states of another version are
    /// refused.
    const STATE_VERSION: u32 = 8;
    const MODEL_EXCHANGE: bool = variables::MODEL_EXCHANGE;
    const CONTINUOUS_STATES: usize = variables::CONTINUOUS_STATES;
    const EVENT_INDICATORS: usize = variables::EVENT_INDICATORS;
    const PROVIDES_DIRECTIONAL_DERIVATIVE: bool = variables::PROVIDES_DIRECTIONAL_DERIVATIVE;
    const DERIVATIVE_VALUE_REFERENCES: &'static [u32] = &variables::DERIVATIVE_VALUE_REFERENCES;

    /// The core states' block, analytic (`Ieha::interface_jacobian`); the quadratures' rows
    /// and columns, the outputs and the inputs the layer differences.
    fn state_jacobian(&self, time: f64) -> Option<(usize, Vec<f64>)> {
        let j = self.model.interface_jacobian(time)?;
        let n = j.nrows();
        Some((n, (0..n * n).map(|k| j[(k / n, k % n)]).collect()))
    }
    const INTERMEDIATE_VARIABLES: &'static [u32] = &variables::INTERMEDIATE_VALUE_REFERENCES;

    fn record_internal_steps(&mut self, on: bool) {
        self.model.record_steps(on);
    }

    fn take_internal_steps(&mut self) -> Vec<(f64, Vec<f64>)> {
        self.model.take_trail()
    }

    /// The model at the step's end, its outputs computed afresh there.
    fn at_internal_step(&self, point: &(f64, Vec<f64>)) -> Self {
        Self::with(self.model.at_step_end(point).unwrap_or_else(|| self.model.clone()))
    }

    const STRUCTURAL_PARAMETERS: &'static [u32] = &variables::STRUCTURAL_VALUE_REFERENCES;
    const ARRAYS: &'static [fmi_export::fmi3::ArrayVariable] = &variables::ARRAYS;

    /// The one output array, FMI 3.0's `pump.piston_pressures` (the layer reads the state
    /// arrays from the long form of the states).
    fn get_array(&self, vr: u32, out: &mut [f64]) {
        match variables::ARRAYS.iter().find(|a| a.value_reference == vr).map(|a| a.name) {
            Some("pump.piston_pressures") => self.model.piston_pressures_at(self.time(), out),
            _ => out.iter_mut().for_each(|v| *v = f64::NAN),
        }
    }

    /// FMI 2.0's Model Exchange integrates the states its XML declares, those of the
    /// averaged model with the ideal distributor; the per-piston pump and the dynamic
    /// distributor have states of their own (a number that depends on pump.pistons), which
    /// FMI 3.0 declares (the long form of the states, `Ieha::long_continuous_states`).
    fn check_interface(&self, interface: Interface, standard: Standard) -> Result<(), String> {
        let p = &self.model.params;
        if interface == Interface::CoSimulation {
            return Ok(());
        }
        if p.load.mode == LoadMode::Kinematic {
            return Err("load.mode = 1 (kinematic) needs Co-Simulation: the host sets the rod's motion at each \
                        communication step, which Model Exchange does not have"
                .into());
        }
        if p.model.is_averaged() || standard == Standard::Fmi3 {
            return Ok(());
        }
        let mut detailed = Vec::new();
        if p.model.pump != PumpModel::Averaged {
            detailed.push(format!("model.pump = {} (per-piston pump)", p.model.pump.code()));
        }
        if p.model.dynamic_distributor {
            detailed.push(format!("model.distributor = {} (dynamic distributor)", p.distributor_model().code()));
        }
        Err(format!(
            "FMI 2.0's Model Exchange runs only the averaged model with the ideal distributor (model.pump = 0, \
             model.distributor = 0), whose {} continuous states modelDescription.xml declares; with {} the model has {} \
             states. Use Co-Simulation, the FMI 3.0 FMU's Model Exchange, or set model.pump = 0 and \
             model.distributor = 0",
            Ieha::CONTINUOUS_STATES,
            detailed.join(" and "),
            Layout::of(p).count() + quadrature::COUNT
        ))
    }

    /// The model's first eight states then its quadratures are FMI 2.0's state vector: the
    /// XML lists them in this order (a test checks it); FMI 3.0's is the long form, FMI 2.0's
    /// then the detailed forms' states. FMI 2.0's Model Exchange refuses the detailed layouts
    /// (`check_interface`): they are reached only before initialization or in the error
    /// state, where they show the same part of their state and ignore new values.
    fn get_continuous_states(&self, x: &mut [f64]) {
        self.model.continuous_states(x);
        if let Some(given) = self.given.and_then(|g| g.at(self.model.state())) {
            (x[state::M_A], x[state::M_B]) = given;
        }
    }

    const STATE_VALUE_REFERENCES: &'static [u32] = &variables::STATE_VALUE_REFERENCES;
    const FMI3_STATE_VALUE_REFERENCES: &'static [u32] = &variables::FMI3_STATE_VALUE_REFERENCES;
    const FMI3_DERIVATIVE_VALUE_REFERENCES: &'static [u32] = &variables::FMI3_DERIVATIVE_VALUE_REFERENCES;

    fn check_continuous_states(&self, x: &[f64]) -> Result<Option<fmi2::StateNote>, fmi2::StateNote> {
        let note = |(state, reason)| fmi2::StateNote { state, reason };
        self.model.check_continuous_states(x).map(|limited| limited.map(note)).map_err(note)
    }

    fn fastest_time_constant(&self) -> Option<f64> {
        self.model.fastest_time_constant()
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        if self.model.layout().is_averaged() || x.len() > Ieha::CONTINUOUS_STATES {
            self.model.set_continuous_states(x);
            self.given = Some(GivenPressures::of(&self.model, (x[state::M_A], x[state::M_B])));
        }
    }

    fn get_derivatives(&self, time: f64, dx: &mut [f64]) {
        self.model.derivatives(time, dx);
    }

    /// The per-piston pump's port ramps start and end at angles known in advance.
    fn next_time_event(&self, time: f64) -> Option<f64> {
        self.model.next_port_edge(time)
    }

    /// The ideal distributor switches with the sign of E.
    fn get_event_indicators(&self, _time: f64, z: &mut [f64]) {
        z[0] = self.model.state()[state::E];
    }

    fn get_nominal_states(&self, nominal: &mut [f64]) {
        if self.model.layout().is_averaged() || nominal.len() > Ieha::CONTINUOUS_STATES {
            self.model.state_scales(nominal);
        } else {
            nominal.iter_mut().for_each(|n| *n = 1.0);
        }
    }

    fn set_time(&mut self, time: f64) {
        self.clock = Some(time);
    }

    /// The start values of modelDescription.xml, applied over the thesis defaults (a test
    /// checks that the two agree).
    fn new() -> Self {
        let mut fmu = Self::with(Ieha::new(Parameters::table_2_1(), 0.0));
        for v in variables::VARIABLES {
            match v.start {
                Start::Real(x) => fmu.set_real(v.value_reference, x),
                Start::Integer(n) => fmu.set_integer(v.value_reference, n),
                Start::Boolean(b) => fmu.set_boolean(v.value_reference, b),
                Start::String(s) => fmu.set_string(v.value_reference, s),
                Start::None => {}
            }
        }
        fmu.model.restart(0.0);
        fmu
    }

    fn get_real(&self, vr: u32) -> f64 {
        match R::from_value_reference(vr) {
            Some(v) => self.real(v, &mut Shared::default()),
            None => f64::NAN,
        }
    }

    /// One evaluation of the outputs (and of the derivatives, and of the cylinder
    /// pressures) for the whole call at most, kept for the next calls until the model
    /// changes.
    fn get_reals(&self, vrs: &[u32], out: &mut [f64]) {
        // Never busy: nothing reached from here calls back into the model's getters.
        match self.kept.try_borrow_mut() {
            Ok(mut kept) => self.reals(vrs, out, &mut kept),
            Err(_) => self.reals(vrs, out, &mut Shared::default()),
        }
    }

    fn forget_kept_values(&mut self) {
        *self.kept.get_mut() = Shared::default();
    }

    /// A spool position beyond the spool's stops (+/-carriage.e_max, as set now) is taken,
    /// and the stops hold the spool there: said, not done silently.
    fn limited_real(&self, vr: u32, x: f64) -> Option<String> {
        let e_max = self.model.params.carriage.e_max;
        (R::from_value_reference(vr) == Some(R::SpoolPosition) && x.abs() > e_max).then(|| {
            format!(
                "spool.position = {x} m lies beyond the spool's stops at +/-{e_max} m (carriage.e_max): \
                 the spool rests at {} m",
                x.clamp(-e_max, e_max)
            )
        })
    }

    fn set_real(&mut self, vr: u32, x: f64) {
        let Some(v) = R::from_value_reference(vr) else {
            return;
        };
        let now = self.time();
        let (p, inputs) = (&mut self.model.params, &mut self.model.inputs);
        // An input set holds now; the other inputs' ramps go on.
        each_parameter!(set_real! { v, p, x;
            R::SpoolPosition => {
                inputs.ramps_at(now);
                inputs.spool_position = x
            },
            R::LoadForce => {
                inputs.ramps_at(now);
                inputs.load_force = x
            },
            R::LoadPosition => inputs.load_position = x,
            R::LoadVelocity => {
                inputs.ramps_at(now);
                inputs.load_velocity = x
            },
            // Outputs and locals: the layer refuses to set them.
            computed_reals!() => {},
        })
    }

    fn get_integer(&self, vr: u32) -> i32 {
        let p = &self.model.params;
        match I::from_value_reference(vr) {
            Some(v) => each_parameter!(get_integer! { v, p }),
            None => 0,
        }
    }

    fn check_integer(&self, vr: u32, n: i32) -> Result<(), String> {
        let p = &self.model.params;
        match I::from_value_reference(vr) {
            Some(v) => each_parameter!(check_integer! { v, p, n }),
            None => Ok(()),
        }
    }

    fn set_integer(&mut self, vr: u32, n: i32) {
        let p = &mut self.model.params;
        if let Some(v) = I::from_value_reference(vr) {
            each_parameter!(set_integer! { v, p, n })
        }
    }

    fn get_boolean(&self, vr: u32) -> bool {
        match B::from_value_reference(vr) {
            Some(B::StorageActive) => self.model.inputs.storage_active,
            None => false,
        }
    }

    fn set_boolean(&mut self, vr: u32, b: bool) {
        match B::from_value_reference(vr) {
            Some(B::StorageActive) => self.model.inputs.storage_active = b,
            None => {}
        }
    }

    fn get_string(&self, vr: u32) -> &str {
        match S::from_value_reference(vr) {
            Some(v) => match v {},
            None => "",
        }
    }

    fn set_string(&mut self, vr: u32, _s: &str) {
        if let Some(v) = S::from_value_reference(vr) {
            match v {}
        }
    }

    fn update_initial_values(&mut self, start_time: f64) {
        self.clock = None;
        self.model.restart(start_time);
    }

    fn parameter_problems(&self) -> Vec<String> {
        self.model.params.problems()
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        let problems = self.model.params.problems();
        if !problems.is_empty() {
            return Err(format!("invalid parameters: {}", problems.join("; ")));
        }
        self.clock = None;
        self.model.restart(start_time);
        self.model.check_initial_state()
    }

    fn check_restored(&self, initialized: bool) -> Result<(), String> {
        if self.clock.is_some_and(|t| !t.is_finite()) {
            return Err("the Model Exchange time is not finite".into());
        }
        // The given pressures must be what the contents were made of (a forged state's could
        // be anything).
        if let Some(g) = self.given.filter(|g| g.at(self.model.state()).is_some()) {
            let p = &self.model.params;
            let made = p.cylinder.excess_contents(&p.fluid, g.rod_position, g.pressures.0, g.pressures.1);
            if made != g.contents {
                return Err(format!(
                    "the given cylinder pressures {:?} are not those of the chambers' contents",
                    g.pressures
                ));
            }
        }
        // Parameters are not re-validated: a state saved in the error state may hold the
        // very values fmi2ExitInitializationMode refused, and no parameter value can make
        // the model panic (a bad one ends in a discarded step).
        self.model.check_restored(initialized)
    }

    fn time(&self) -> Option<f64> {
        Some(self.model.time())
    }

    const CAN_INTERPOLATE_INPUTS: bool = variables::CAN_INTERPOLATE_INPUTS;

    const MAX_OUTPUT_DERIVATIVE_ORDER: i32 = variables::MAX_OUTPUT_DERIVATIVE_ORDER;

    /// First derivatives, all from one [`Ieha::output_rates`] (the layer passes outputs and
    /// order 1 only).
    fn get_real_output_derivatives(&self, vrs: &[u32], _orders: &[i32], out: &mut [f64]) {
        let rates = self.model.output_rates();
        for (&vr, value) in vrs.iter().zip(out.iter_mut()) {
            *value = R::from_value_reference(vr).and_then(|v| output_field(v, &rates)).unwrap_or(f64::NAN);
        }
    }

    /// The spool position, the load force and (kinematic mode) the rod's velocity follow
    /// first derivatives as ramps from the current communication point
    /// (`Inputs::spool_rate`); the rod's position follows its velocity.
    fn set_real_input_derivative(&mut self, vr: u32, order: i32, value: f64) -> Result<(), String> {
        if order != 1 {
            return Err(format!("derivatives of order {order} are not used: the inputs follow first derivatives only"));
        }
        let now = self.time();
        let inputs = &mut self.model.inputs;
        match R::from_value_reference(vr) {
            Some(R::SpoolPosition) => {
                inputs.ramps_at(now);
                inputs.spool_rate = value;
            }
            Some(R::LoadForce) => {
                inputs.ramps_at(now);
                inputs.load_force_rate = value;
            }
            Some(R::LoadVelocity) => {
                inputs.ramps_at(now);
                inputs.load_acceleration = value;
            }
            _ => {
                return Err("the rod starts a step at load.position and moves with load.velocity; a derivative of \
                    load.position is not used (give load.velocity's)"
                    .into());
            }
        }
        Ok(())
    }

    fn check_step(&self, step: f64) -> Result<(), String> {
        self.model.check_step(step)
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), StepFailure> {
        self.model.advance(time + step).map_err(|e| StepFailure { time: e.time, reason: e.reason })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::{Category, Kind, Model};
    use crate::model::distributor::dynamic::SPOOL_AREA;
    use crate::model::distributor::dynamic::{Kind as DistributorKind, OpeningLaw, Openings};

    /// What the message to a diverging explicit importer states: the stiffest state's time
    /// constant, under a microsecond whether the valve is open or at its null.
    #[test]
    fn the_fastest_time_constant_is_far_below_an_importers_millisecond() {
        for spool in [0.0, -4.75e-4] {
            let mut fmu = IehaFmu::new();
            fmu.set_real(R::SpoolPosition.value_reference(), spool);
            let tau = fmu.fastest_time_constant().expect("the averaged model's Jacobian is analytic");
            assert!((1e-7..1e-6).contains(&tau), "spool {spool}: {tau} s");
        }
    }

    /// fmi2GetNominalsOfContinuousStates gives the nominals the XML declares, at the start
    /// values and after initialization (they follow the parameters that set the scales).
    #[test]
    fn the_states_nominals_are_those_the_xml_declares() {
        let mut fmu = IehaFmu::new();
        for initialized in [false, true] {
            if initialized {
                fmu.exit_initialization(0.0).unwrap();
            }
            let mut nominal = [0.0; Ieha::CONTINUOUS_STATES];
            fmu.get_nominal_states(&mut nominal);
            assert_eq!(nominal, variables::STATE_NOMINALS, "initialized: {initialized}");
        }
    }

    /// The rows' checks (`each_parameter!`) and the XML's min/max are the same range: each
    /// bound passes its row, and the next number beyond it fails it, naming the parameter. So
    /// the Rust API refuses what fmi2SetReal refuses. (The options' codes are checked by
    /// `coded!`.)
    #[test]
    fn the_rows_check_the_declared_ranges() {
        let mut checked = 0;
        let counted = |v: &&fmi2::Variable| v.kind == Kind::Real || v.name == "pump.pistons";
        for v in variables::VARIABLES.iter().filter(|v| v.causality == fmi2::Causality::Parameter).filter(counted) {
            let named = |x: f64| {
                let mut fmu = IehaFmu::new();
                match v.kind {
                    Kind::Real => fmu.set_real(v.value_reference, x),
                    // fmi2SetInteger keeps a count within its range: the place itself.
                    _ => fmu.model.params.pump.pistons = x as u32,
                }
                fmu.model.params.row_problems().iter().any(|m| m.starts_with(&format!("{} ", v.name)))
            };
            let next = |x: f64, up: bool| match (v.kind, up) {
                (Kind::Real, true) => x.next_up(),
                (Kind::Real, false) => x.next_down(),
                (_, up) => x + if up { 1.0 } else { -1.0 },
            };
            for (bound, up) in [(v.min, false), (v.max, true)] {
                let Some(bound) = bound else { continue };
                assert!(!named(bound), "{} = {bound}, a declared bound, fails its row", v.name);
                assert!(named(next(bound, up)), "{} = {}, beyond its bound, passes its row", v.name, next(bound, up));
                checked += 1;
            }
        }
        assert!(checked > 100, "{checked} bounds");
    }

    #[test]
    fn xml_start_values_are_the_thesis_defaults() {
        let from_xml = IehaFmu::new();
        assert_eq!(from_xml.model.params, Parameters::table_2_1());
        // Variable by variable, read from the Rust defaults without any start value applied:
        // a start that reaches no field (or the wrong one) shows here.
        let defaults = IehaFmu::with(Ieha::new(Parameters::table_2_1(), 0.0));
        for v in variables::VARIABLES.iter().filter(|v| v.causality == fmi2::Causality::Parameter) {
            match v.start {
                Start::Real(x) => assert_eq!(defaults.get_real(v.value_reference), x, "{}", v.name),
                Start::Integer(n) => assert_eq!(defaults.get_integer(v.value_reference), n, "{}", v.name),
                _ => panic!("{}: a parameter without a Real or Integer start", v.name),
            }
        }
    }

    /// The model in each configuration the options offer, after 2 ms of a spool step (in
    /// storage mode for the last one).
    fn configurations() -> Vec<(&'static str, IehaFmu)> {
        let options = [
            ("averaged", 0, 0, false),
            ("pistons", 1, 0, false),
            ("rotary distributor", 0, 1, false),
            ("linear distributor", 0, 2, false),
            ("pistons and rotary distributor", 1, 1, false),
            ("averaged, storage", 0, 0, true),
            ("pistons, storage", 1, 0, true),
        ];
        options
            .into_iter()
            .map(|(name, pump, distributor, storage)| {
                let mut fmu = IehaFmu::new();
                fmu.set_integer(I::ModelPump.value_reference(), pump);
                fmu.set_integer(I::ModelDistributor.value_reference(), distributor);
                fmu.set_boolean(B::StorageActive.value_reference(), storage);
                fmu.set_real(R::SpoolPosition.value_reference(), -0.95 * fmu.model.params.carriage.e_max);
                fmu.exit_initialization(0.0).unwrap();
                fmu.do_step(0.0, 2e-3).unwrap_or_else(|e| panic!("{name}: {e:?}"));
                (name, fmu)
            })
            .collect()
    }

    #[test]
    fn get_reals_gives_what_get_real_gives_for_every_variable() {
        let reals: Vec<u32> =
            variables::VARIABLES.iter().filter(|v| v.kind == Kind::Real).map(|v| v.value_reference).collect();
        for (name, mut fmu) in configurations() {
            for clock in [None, Some(fmu.model.time() + 1.234e-3)] {
                fmu.clock = clock;
                fmu.forget_kept_values(); // what the layer calls after fmi2SetTime
                let one_by_one: Vec<u64> = reals.iter().map(|&vr| fmu.get_real(vr).to_bits()).collect();
                let mut batch = vec![0.0; reals.len()];
                fmu.get_reals(&reals, &mut batch);
                for ((&vr, a), b) in reals.iter().zip(&one_by_one).zip(&batch) {
                    assert_eq!(*a, b.to_bits(), "{name}: vr {vr}");
                }
                // Any order, repeats, and a value reference the layer would have refused.
                let mixed: Vec<u32> =
                    reals.iter().rev().chain(reals.iter().step_by(3)).copied().chain([9999]).collect();
                let mut out = vec![0.0; mixed.len()];
                fmu.get_reals(&mixed, &mut out);
                for (&vr, x) in mixed.iter().zip(&out) {
                    assert_eq!(x.to_bits(), fmu.get_real(vr).to_bits(), "{name}: vr {vr}");
                }
            }
        }
    }

    /// Every Real variable read in one fmi2GetReal call, twice (the second time from what
    /// the first kept), checked against get_real, which keeps nothing.
    fn read_all(fmu: &IehaFmu, what: &str) -> Vec<u64> {
        let reals: Vec<u32> =
            variables::VARIABLES.iter().filter(|v| v.kind == Kind::Real).map(|v| v.value_reference).collect();
        let (mut first, mut again) = (vec![0.0; reals.len()], vec![0.0; reals.len()]);
        fmu.get_reals(&reals, &mut first);
        fmu.get_reals(&reals, &mut again);
        for ((&vr, a), b) in reals.iter().zip(&first).zip(&again) {
            assert_eq!(a.to_bits(), fmu.get_real(vr).to_bits(), "{what}: vr {vr}");
            assert_eq!(a.to_bits(), b.to_bits(), "{what}: vr {vr} read again");
        }
        first.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn kept_values_follow_every_change_of_the_model() {
        for (name, mut fmu) in configurations() {
            let mut before = read_all(&fmu, name);
            // A change that must show in the values, then one that may not, each followed as the
            // layer follows it: the kept values forgotten (fmi-export's tests check that it does).
            let mut changed = |fmu: &mut IehaFmu, what: &str, must: bool| {
                fmu.forget_kept_values();
                let now = read_all(fmu, &format!("{name}: after {what}"));
                assert!(!must || now != before, "{name}: {what} changed no value");
                before = now;
            };
            let e_max = fmu.model.params.carriage.e_max;
            fmu.set_real(R::SpoolPosition.value_reference(), 0.5 * e_max);
            changed(&mut fmu, "a new input", true);
            let t = fmu.model.time();
            fmu.do_step(t, 1e-3).unwrap();
            changed(&mut fmu, "a step", true);
            let area = fmu.get_real(R::CylinderAreaA.value_reference());
            fmu.set_real(R::CylinderAreaA.value_reference(), 1.1 * area);
            changed(&mut fmu, "a new parameter", true);
            let storage = fmu.get_boolean(B::StorageActive.value_reference());
            fmu.set_boolean(B::StorageActive.value_reference(), !storage);
            changed(&mut fmu, "a new Boolean input", false);
            fmu.set_integer(I::SolverMethod.value_reference(), 1);
            changed(&mut fmu, "a new Integer parameter", false);
            fmu.set_time(t + 1.5e-3);
            changed(&mut fmu, "fmi2SetTime", false);
            if fmu.model.layout().is_averaged() {
                let mut x = [0.0; Ieha::CONTINUOUS_STATES];
                fmu.get_continuous_states(&mut x);
                x[state::E] *= 0.5;
                fmu.set_continuous_states(&x);
                changed(&mut fmu, "fmi2SetContinuousStates", true);
            }
            fmu.update_initial_values(0.0);
            changed(&mut fmu, "a restart", true);
            // A copy (an FMU state) and a deserialized model read their own state.
            let copy = fmu.clone();
            read_all(&copy, &format!("{name}: a copy"));
            let bytes = postcard::to_stdvec(&fmu).unwrap();
            let decoded: IehaFmu = postcard::from_bytes(&bytes).unwrap();
            assert_eq!(read_all(&decoded, &format!("{name}: deserialized")), before, "{name}");
        }
    }

    /// Through the layer: a restored FMU state and a reset instance read the values of
    /// their own state, not those kept from before.
    #[test]
    fn restored_and_reset_instances_read_their_own_state() {
        use crate::fmi2::{Instance, Status};
        let reals: Vec<u32> =
            variables::VARIABLES.iter().filter(|v| v.kind == Kind::Real).map(|v| v.value_reference).collect();
        let spool = [-0.95 * Parameters::table_2_1().carriage.e_max];
        let start = |i: &mut Instance<IehaFmu>| {
            assert_eq!(i.set_real(&[R::SpoolPosition.value_reference()], &spool), Status::Ok);
            assert_eq!(i.setup_experiment(None, 0.0, None), Status::Ok);
            assert_eq!(i.enter_initialization_mode(), Status::Ok);
            assert_eq!(i.exit_initialization_mode(), Status::Ok);
        };
        let read = |i: &mut Instance<IehaFmu>| {
            let mut values = vec![0.0; reals.len()];
            assert_eq!(i.get_real(&reals, &mut values), Status::Ok);
            values.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        };
        let mut i = Instance::<IehaFmu>::co_simulation("kept").unwrap();
        start(&mut i);
        let at_start = read(&mut i);
        for k in 0..5 {
            assert_eq!(i.do_step(k as f64 * 1e-3, 1e-3), Status::Ok);
        }
        let at_5 = read(&mut i);
        assert_eq!(read(&mut i), at_5);
        let mut saved = std::ptr::null_mut();
        assert_eq!(i.get_fmu_state(&mut saved), Status::Ok);
        assert_eq!(i.do_step(5e-3, 1e-3), Status::Ok);
        let at_6 = read(&mut i);
        assert_ne!(at_6, at_5);
        assert_eq!(i.set_fmu_state(saved), Status::Ok);
        assert_eq!(read(&mut i), at_5);
        assert_eq!(i.do_step(5e-3, 1e-3), Status::Ok);
        assert_eq!(read(&mut i), at_6);
        assert_eq!(i.free_fmu_state(&mut saved), Status::Ok);
        assert_eq!(i.reset(), Status::Ok);
        start(&mut i);
        assert_eq!(read(&mut i), at_start);
    }

    #[test]
    fn every_real_is_finite_and_the_outputs_are_the_models() {
        for (name, fmu) in configurations() {
            let out = fmu.model.outputs();
            for var in variables::VARIABLES.iter().filter(|v| v.kind == Kind::Real) {
                let v = R::from_value_reference(var.value_reference).unwrap();
                let read = fmu.get_real(var.value_reference);
                assert!(read.is_finite(), "{name}: {v:?}");
                if let Some(expected) = output_field(v, &out) {
                    assert_eq!(read.to_bits(), expected.to_bits(), "{name}: {v:?}");
                }
            }
        }
    }

    #[test]
    fn every_output_has_a_derivative_in_every_layout() {
        use crate::fmi2::{Causality, Model};
        let outputs: Vec<u32> = variables::VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.value_reference)
            .collect();
        assert_eq!(outputs.len(), 22);
        assert_eq!(IehaFmu::MAX_OUTPUT_DERIVATIVE_ORDER, 1, "maxOutputDerivativeOrder in the XML");
        for (name, fmu) in configurations() {
            let rates = fmu.model.output_rates();
            let mut got = vec![f64::NAN; outputs.len()];
            fmu.get_real_output_derivatives(&outputs, &vec![1; outputs.len()], &mut got);
            for (&vr, value) in outputs.iter().zip(&got) {
                let v = R::from_value_reference(vr).unwrap();
                let expected = output_field(v, &rates).unwrap_or_else(|| panic!("{v:?} has no field"));
                assert!(value.is_finite(), "{name}: {v:?}");
                assert_eq!(value.to_bits(), expected.to_bits(), "{name}: {v:?}");
            }
            // The states' outputs are their rates.
            let at = |v: R| got[outputs.iter().position(|&o| o == v.value_reference()).unwrap()];
            assert_eq!(at(R::RodPosition), fmu.get_real(R::RodVelocity.value_reference()), "{name}");
            assert_eq!(at(R::CarriageVelocity), fmu.get_real(R::DerCarriageVelocity.value_reference()), "{name}");
        }
    }

    #[test]
    fn the_derivative_variables_work_in_every_layout() {
        use crate::solver::OdeSystem;
        for (name, fmu) in configurations() {
            let x = fmu.model.state();
            let mut dx = vec![0.0; x.len()];
            fmu.model.dynamics().derivatives(fmu.model.time(), x, &mut dx);
            assert_eq!(fmu.get_real(R::DerCarriagePA.value_reference()), dx[state::P_CARRIAGE_A], "{name}");
            let mut interface = [0.0; Ieha::CONTINUOUS_STATES];
            fmu.get_derivatives(fmu.model.time(), &mut interface);
            assert!(interface.iter().all(|d| d.is_finite()), "{name}: {interface:?}");
            // The chambers' pressure rates (the model integrates their contents).
            assert_eq!(fmu.get_real(R::DerCylinderPA.value_reference()), interface[state::M_A], "{name}");
            assert_eq!(interface[state::P_CARRIAGE_A], dx[state::P_CARRIAGE_A], "{name}");
            // The Model Exchange functions do not fail on a layout Model Exchange refuses.
            let (mut states, mut nominal) = ([0.0; Ieha::CONTINUOUS_STATES], [0.0; Ieha::CONTINUOUS_STATES]);
            fmu.get_continuous_states(&mut states);
            fmu.get_nominal_states(&mut nominal);
            assert_eq!(states[state::M_A], fmu.get_real(R::CylinderPA.value_reference()), "{name}");
        }
    }

    #[test]
    fn fmi2_model_exchange_refuses_the_detailed_models_which_fmi3_runs() {
        for (name, fmu) in configurations() {
            for standard in [Standard::Fmi2, Standard::Fmi3] {
                assert_eq!(fmu.check_interface(Interface::CoSimulation, standard), Ok(()), "{name}");
            }
            assert_eq!(fmu.check_interface(Interface::ModelExchange, Standard::Fmi3), Ok(()), "{name}");
            let me = fmu.check_interface(Interface::ModelExchange, Standard::Fmi2);
            if fmu.model.params.model.is_averaged() {
                assert_eq!(me, Ok(()), "{name}");
            } else {
                let e = me.unwrap_err();
                assert!(e.contains("Model Exchange") && e.contains("Co-Simulation"), "{name}: {e}");
                let p = &fmu.model.params.model;
                assert_eq!(e.contains("model.pump = 1 ("), p.pump == PumpModel::Pistons, "{name}: {e}");
                let distributor = format!("model.distributor = {} (", fmu.model.params.distributor_model().code());
                assert_eq!(e.contains(&distributor), p.dynamic_distributor, "{name}: {e}");
                let states = format!("has {} states", fmu.model.state().len() + quadrature::COUNT);
                assert!(e.contains(&states), "{name}: {e}");
            }
        }
    }

    #[test]
    fn the_options_map_to_the_model() {
        let mut fmu = IehaFmu::new();
        let set = |fmu: &mut IehaFmu, v: I, n: i32| {
            assert_eq!(fmu.check_integer(v.value_reference(), n), Ok(()));
            fmu.set_integer(v.value_reference(), n);
            assert_eq!(fmu.get_integer(v.value_reference()), n);
        };
        set(&mut fmu, I::ModelPump, 1);
        assert_eq!(fmu.model.params.model.pump, PumpModel::Pistons);
        set(&mut fmu, I::ModelDistributor, 2);
        assert!(
            fmu.model.params.model.dynamic_distributor && fmu.model.params.distributor.kind == DistributorKind::Linear
        );
        set(&mut fmu, I::ModelDistributor, 1);
        assert!(
            fmu.model.params.model.dynamic_distributor && fmu.model.params.distributor.kind == DistributorKind::Rotary
        );
        set(&mut fmu, I::ModelDistributor, 0);
        assert!(!fmu.model.params.model.dynamic_distributor);
        for (n, law) in [(1, OpeningLaw::Rectangular), (2, OpeningLaw::Triangular), (0, OpeningLaw::Circular)] {
            set(&mut fmu, I::DistributorOpeningLaw, n);
            assert_eq!(fmu.model.params.distributor.opening_law, law);
        }
        for (v, n) in [(I::ModelPump, 2), (I::ModelDistributor, 3), (I::DistributorOpeningLaw, -1)] {
            assert!(fmu.check_integer(v.value_reference(), n).is_err(), "{v:?} = {n}");
        }
        // The butterfly's parameters carry over to the linear spool (2.6.3.1).
        for (v, x) in [(R::DistributorInertia, 2e-6), (R::DistributorDisplacement, 1e-6), (R::DistributorDamping, 3e-4)]
        {
            fmu.set_real(v.value_reference(), x);
            let d = &fmu.model.params.distributor;
            assert_eq!(d.spool, d.butterfly.linear_equivalent(SPOOL_AREA), "{v:?}");
        }
        fmu.set_real(R::DistributorArea.value_reference(), 2e-5);
        assert_eq!(fmu.model.params.distributor.full_area, Openings::uniform(2e-5));
        assert_eq!(Parameters::table_2_1().distributor.spool, {
            let mut p = Parameters::table_2_1();
            p.follow_butterfly();
            p.distributor.spool
        });
    }

    #[test]
    fn every_variable_reads_back_what_was_set() {
        let mut fmu = IehaFmu::new();
        for (i, v) in variables::VARIABLES.iter().enumerate() {
            let settable = matches!(v.causality, fmi2::Causality::Parameter | fmi2::Causality::Input);
            match v.kind {
                Kind::Real if settable => {
                    let x = 1.5 + i as f64;
                    fmu.set_real(v.value_reference, x);
                    assert_eq!(fmu.get_real(v.value_reference), x, "{}", v.name);
                }
                Kind::Real => assert!(fmu.get_real(v.value_reference).is_finite(), "{}", v.name),
                Kind::Integer => {
                    fmu.set_integer(v.value_reference, 1);
                    assert_eq!(fmu.get_integer(v.value_reference), 1, "{}", v.name);
                }
                Kind::Boolean => assert!(!fmu.get_boolean(v.value_reference)),
                Kind::String => {}
            }
        }
    }

    /// FMI 3.0's states after FMI 2.0's are the arrays in the order of the long form: the
    /// distributor's motion, the pump lines, the chambers, each the model's own state.
    #[test]
    fn the_fmi3_state_arrays_are_the_long_form_in_its_order() {
        let names: Vec<&str> = variables::FMI3_STATE_VALUE_REFERENCES[Ieha::CONTINUOUS_STATES..]
            .iter()
            .map(|&vr| variables::ARRAYS.iter().find(|a| a.value_reference == vr).map_or("?", |a| a.name))
            .collect();
        assert_eq!(names, ["distributor.motion", "pump.line_contents", "pump.chamber_contents"]);
        let mut fmu = IehaFmu::new();
        fmu.set_integer(I::ModelPump.value_reference(), 1);
        fmu.set_integer(I::ModelDistributor.value_reference(), 1);
        fmu.set_integer(I::PumpPistons.value_reference(), 5);
        fmu.exit_initialization(0.0).unwrap();
        let n = fmu.model.long_continuous_states();
        assert_eq!(n, Ieha::CONTINUOUS_STATES + 4 + 5);
        let mut x = vec![0.0; n];
        fmu.get_continuous_states(&mut x);
        for (k, v) in x[Ieha::CONTINUOUS_STATES..].iter_mut().enumerate() {
            *v += 1e-12 * (k + 1) as f64;
        }
        fmu.set_continuous_states(&x);
        let layout = fmu.model.layout();
        let internal = fmu.model.state();
        let expected = [Layout::SPOOL, Layout::SPOOL_RATE, layout.line_a(), layout.line_b()]
            .into_iter()
            .chain(layout.first_piston()..layout.count());
        for (k, i) in expected.enumerate() {
            assert_eq!(internal[i], x[Ieha::CONTINUOUS_STATES + k], "long-form state {k}");
        }
        let mut nominal = vec![0.0; n];
        fmu.get_nominal_states(&mut nominal);
        assert!(nominal.iter().all(|v| v.is_finite() && *v > 0.0), "{nominal:?}");
    }

    #[test]
    fn the_xml_lists_the_states_in_the_model_order() {
        let expected = [
            (state::E, R::CarriageEccentricity),
            (state::E_DOT, R::CarriageVelocity),
            (state::P_CARRIAGE_A, R::CarriagePA),
            (state::P_CARRIAGE_B, R::CarriagePB),
            (state::Y, R::RodPosition),
            (state::Y_DOT, R::RodVelocity),
            (state::M_A, R::CylinderPA),
            (state::M_B, R::CylinderPB),
        ];
        assert_eq!(variables::CONTINUOUS_STATES, Ieha::CONTINUOUS_STATES);
        for (index, variable) in expected {
            assert_eq!(variables::STATE_VALUE_REFERENCES[index], variable.value_reference());
        }
        let quadratures = [
            (quadrature::ACCUMULATOR_VOLUME, R::AccumulatorVolume),
            (quadrature::RESERVOIR_VOLUME, R::ReservoirVolume),
            (quadrature::DELIVERED_ENERGY, R::EnergyDelivered),
            (quadrature::HYDRAULIC_ENERGY, R::EnergyHydraulic),
            (quadrature::DISSIPATED_ENERGY, R::EnergyDissipated),
        ];
        for (index, variable) in quadratures {
            assert_eq!(variables::STATE_VALUE_REFERENCES[state::COUNT + index], variable.value_reference());
        }
        assert_eq!(variables::EVENT_INDICATORS, 1);
    }

    #[test]
    fn each_event_indicator_is_the_variable_fmi3_names() {
        let mut fmu = IehaFmu::new();
        fmu.model.inputs.spool_position = -4e-4;
        fmu.model.advance(1e-3).unwrap();
        let mut z = [0.0; variables::EVENT_INDICATORS];
        fmu.get_event_indicators(fmu.model.time(), &mut z);
        assert_eq!(variables::EVENT_INDICATOR_VALUE_REFERENCES.len(), z.len());
        for (&value, &vr) in z.iter().zip(&variables::EVENT_INDICATOR_VALUE_REFERENCES) {
            assert_ne!(value, 0.0, "the spool step moved E");
            assert_eq!(value, fmu.get_real(vr));
        }
    }

    #[test]
    fn derivative_variables_are_the_model_derivatives() {
        let mut fmu = IehaFmu::new();
        fmu.model.inputs.spool_position = -4e-4;
        fmu.model.advance(1e-3).unwrap();
        let mut dx = [0.0; Ieha::CONTINUOUS_STATES];
        fmu.get_derivatives(fmu.model.time(), &mut dx);
        assert_eq!(fmu.get_real(R::DerCarriagePA.value_reference()), dx[state::P_CARRIAGE_A]);
        assert_eq!(fmu.get_real(R::DerRodVelocity.value_reference()), dx[state::Y_DOT]);
        assert_eq!(fmu.get_real(R::CarriageVelocity.value_reference()), dx[state::E]);
    }

    #[test]
    fn the_layer_categories_are_declared() {
        for c in Category::ALL {
            assert!(variables::LOG_CATEGORIES.contains(&c.name()), "{} missing from LogCategories", c.name());
        }
    }

    #[test]
    fn the_storage_input_switches_the_model() {
        let mut fmu = IehaFmu::new();
        let vr = B::StorageActive.value_reference();
        fmu.set_boolean(vr, true);
        assert!(fmu.model.inputs.storage_active && fmu.get_boolean(vr));
    }
}
