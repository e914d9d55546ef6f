//! The IEHA model as an FMI 2.0 slave: each variable of modelDescription.xml bound to its
//! place in the model. The `match` statements over the generated enums are exhaustive, so a
//! variable added to the XML without a binding here does not compile.

pub mod variables;

use crate::fmi2::{self, Start, StepFailure};
use crate::model::ieha::{quadrature, state};
use crate::model::load::LoadMode;
use crate::model::{Ieha, Parameters};
use crate::solver::Method;
use serde::{Deserialize, Serialize};
use variables::{BooleanVariable as B, IntegerVariable as I, RealVariable as R, StringVariable as S};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct IehaFmu {
    model: Ieha,
}

impl IehaFmu {
    pub fn model(&self) -> &Ieha {
        &self.model
    }
}

impl fmi2::Model for IehaFmu {
    const GUID: &'static str = variables::GUID;
    const MODEL_IDENTIFIER: &'static str = variables::MODEL_IDENTIFIER;
    const VARIABLES: &'static [fmi2::Variable] = variables::VARIABLES;
    const LOG_CATEGORIES: &'static [&'static str] = variables::LOG_CATEGORIES;
    const STATE_VERSION: u32 = 3;
    const MODEL_EXCHANGE: bool = variables::MODEL_EXCHANGE;
    const CONTINUOUS_STATES: usize = variables::CONTINUOUS_STATES;
    const EVENT_INDICATORS: usize = variables::EVENT_INDICATORS;

    /// The model's states then its quadratures are the ME state vector: the XML lists them
    /// in this order (a test checks it).
    fn get_continuous_states(&self, x: &mut [f64]) {
        self.model.continuous_states(x);
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.model.set_continuous_states(x);
    }

    fn get_derivatives(&self, time: f64, dx: &mut [f64]) {
        self.model.derivatives(time, dx);
    }

    /// The ideal distributor switches with the sign of E.
    fn get_event_indicators(&self, _time: f64, z: &mut [f64]) {
        z[0] = self.model.state()[state::E];
    }

    fn get_nominal_states(&self, nominal: &mut [f64]) {
        self.model.state_scales(nominal);
    }

    /// The start values of modelDescription.xml, applied over the thesis defaults (a test
    /// checks that the two agree).
    fn new() -> Self {
        let mut fmu = Self { model: Ieha::new(Parameters::table_2_1(), 0.0) };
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
        let Some(v) = R::from_value_reference(vr) else {
            return f64::NAN;
        };
        let (p, inputs, out) = (&self.model.params, &self.model.inputs, self.model.outputs());
        let derivative = |i: usize| {
            let mut dx = [0.0; Ieha::CONTINUOUS_STATES];
            self.model.derivatives(self.model.time(), &mut dx);
            dx[i]
        };
        let quadrature = |i: usize| self.model.quadratures()[i];
        match v {
            R::SpoolPosition => inputs.spool_position,
            R::LoadForce => inputs.load_force,
            R::LoadPosition => inputs.load_position,
            R::LoadVelocity => inputs.load_velocity,
            R::AccumulatorPressure => out.accumulator_pressure,
            R::AccumulatorVolume => out.accumulator_volume,
            R::ReservoirVolume => out.reservoir_volume,
            R::PowerShaft => out.shaft_power,
            R::PowerHydraulic => out.hydraulic_power,
            R::EnergyShaft => out.shaft_energy,
            R::EnergyHydraulic => out.hydraulic_energy,
            R::EnergyDissipated => out.dissipated_energy,
            R::EnergyDelivered => quadrature(quadrature::DELIVERED_ENERGY),
            R::DerAccumulatorVolume => derivative(state::COUNT + quadrature::ACCUMULATOR_VOLUME),
            R::DerReservoirVolume => derivative(state::COUNT + quadrature::RESERVOIR_VOLUME),
            R::DerEnergyDelivered => derivative(state::COUNT + quadrature::DELIVERED_ENERGY),
            R::DerEnergyDissipated => derivative(state::COUNT + quadrature::DISSIPATED_ENERGY),
            R::AccumulatorPrechargePressure => p.accumulator.precharge_pressure,
            R::AccumulatorGasVolume => p.accumulator.gas_volume,
            R::AccumulatorPolytropicExponent => p.accumulator.polytropic_exponent,
            R::ReservoirInitialVolume => p.reservoir_initial_volume,
            R::FluidAtmosphericPressure => p.fluid.atmospheric_pressure,
            R::RodPosition => out.rod_position,
            R::RodVelocity => out.rod_velocity,
            R::RodForce => out.rod_force,
            R::CarriageEccentricity => out.eccentricity,
            R::CarriageVelocity => out.eccentricity_rate,
            R::CarriagePA => out.carriage_p_a,
            R::CarriagePB => out.carriage_p_b,
            R::PumpFlow => out.pump_flow,
            R::CylinderPA => out.cylinder_p_a,
            R::CylinderPB => out.cylinder_p_b,
            R::DistributorPosition => out.distributor_position,
            R::ValveSupplyPressure => p.valve.supply_pressure,
            R::ValveRadius => p.valve.radius,
            R::ValveDischargeCoefficient => p.valve.discharge_coefficient,
            R::ValveUnderlap => p.valve.underlap,
            R::CarriageMass => p.carriage.mass,
            R::CarriageArea => p.carriage.area,
            R::CarriageEMax => p.carriage.e_max,
            R::CarriageVolume => p.carriage.volume,
            R::CarriageDeadVolume => p.carriage.dead_volume,
            R::CarriageDamping => p.carriage.damping,
            R::CarriageStopStiffness => p.carriage.stop.stiffness,
            R::CarriageStopDamping => p.carriage.stop.damping,
            R::PumpSpeed => p.pump.speed,
            R::PumpPistonArea => p.pump.piston_area,
            R::PumpSupplyPressure => p.accumulator.initial_pressure,
            R::CylinderAreaA => p.cylinder.area_a,
            R::CylinderAreaB => p.cylinder.area_b,
            R::CylinderStroke => p.cylinder.stroke,
            R::CylinderDeadVolume => p.cylinder.dead_volume,
            R::CylinderVentRadius => p.cylinder.vent_radius,
            R::CylinderVentDischargeCoefficient => p.cylinder.vent_discharge_coefficient,
            R::CylinderLeakageCoefficient => p.cylinder.leakage_coefficient,
            R::CylinderInitialPosition => p.cylinder.initial_position,
            R::CylinderStopStiffness => p.cylinder.stop.stiffness,
            R::CylinderStopDamping => p.cylinder.stop.damping,
            R::FluidBulkModulus => p.fluid.bulk_modulus,
            R::FluidDensity => p.fluid.density,
            R::FluidTransitionPressure => p.fluid.transition_pressure,
            R::LoadMass => p.load.mass,
            R::LoadViscousFriction => p.load.viscous_friction,
            R::LoadCoulombFriction => p.load.coulomb_friction,
            R::LoadCoulombVelocity => p.load.coulomb_velocity,
            R::LoadWallPosition => p.load.wall_position,
            R::LoadWallStiffness => p.load.wall.stiffness,
            R::LoadWallDamping => p.load.wall.damping,
            R::SolverStep => p.solver.step,
            R::SolverTolerance => p.solver.tolerance,
            R::DerCarriageVelocity => derivative(state::E_DOT),
            R::DerCarriagePA => derivative(state::P_CARRIAGE_A),
            R::DerCarriagePB => derivative(state::P_CARRIAGE_B),
            R::DerRodVelocity => derivative(state::Y_DOT),
            R::DerCylinderPA => derivative(state::P_A),
            R::DerCylinderPB => derivative(state::P_B),
        }
    }

    fn set_real(&mut self, vr: u32, x: f64) {
        let Some(v) = R::from_value_reference(vr) else {
            return;
        };
        let (p, inputs) = (&mut self.model.params, &mut self.model.inputs);
        let field = match v {
            R::SpoolPosition => &mut inputs.spool_position,
            R::LoadForce => &mut inputs.load_force,
            R::LoadPosition => &mut inputs.load_position,
            R::LoadVelocity => &mut inputs.load_velocity,
            // Outputs and derivatives: the layer refuses to set them.
            R::RodPosition
            | R::RodVelocity
            | R::RodForce
            | R::CarriageEccentricity
            | R::CarriageVelocity
            | R::CarriagePA
            | R::CarriagePB
            | R::PumpFlow
            | R::CylinderPA
            | R::CylinderPB
            | R::DistributorPosition
            | R::DerCarriageVelocity
            | R::DerCarriagePA
            | R::DerCarriagePB
            | R::DerRodVelocity
            | R::DerCylinderPA
            | R::DerCylinderPB
            | R::AccumulatorPressure
            | R::AccumulatorVolume
            | R::ReservoirVolume
            | R::PowerShaft
            | R::PowerHydraulic
            | R::EnergyShaft
            | R::EnergyHydraulic
            | R::EnergyDissipated
            | R::EnergyDelivered
            | R::DerAccumulatorVolume
            | R::DerReservoirVolume
            | R::DerEnergyDelivered
            | R::DerEnergyDissipated => return,
            R::ValveSupplyPressure => &mut p.valve.supply_pressure,
            R::ValveRadius => &mut p.valve.radius,
            R::ValveDischargeCoefficient => &mut p.valve.discharge_coefficient,
            R::ValveUnderlap => &mut p.valve.underlap,
            R::CarriageMass => &mut p.carriage.mass,
            R::CarriageArea => &mut p.carriage.area,
            R::CarriageEMax => &mut p.carriage.e_max,
            R::CarriageVolume => &mut p.carriage.volume,
            R::CarriageDeadVolume => &mut p.carriage.dead_volume,
            R::CarriageDamping => &mut p.carriage.damping,
            R::CarriageStopStiffness => &mut p.carriage.stop.stiffness,
            R::CarriageStopDamping => &mut p.carriage.stop.damping,
            R::PumpSpeed => &mut p.pump.speed,
            R::PumpPistonArea => &mut p.pump.piston_area,
            R::PumpSupplyPressure => &mut p.accumulator.initial_pressure,
            R::AccumulatorPrechargePressure => &mut p.accumulator.precharge_pressure,
            R::AccumulatorGasVolume => &mut p.accumulator.gas_volume,
            R::AccumulatorPolytropicExponent => &mut p.accumulator.polytropic_exponent,
            R::ReservoirInitialVolume => &mut p.reservoir_initial_volume,
            R::FluidAtmosphericPressure => &mut p.fluid.atmospheric_pressure,
            R::CylinderAreaA => &mut p.cylinder.area_a,
            R::CylinderAreaB => &mut p.cylinder.area_b,
            R::CylinderStroke => &mut p.cylinder.stroke,
            R::CylinderDeadVolume => &mut p.cylinder.dead_volume,
            R::CylinderVentRadius => &mut p.cylinder.vent_radius,
            R::CylinderVentDischargeCoefficient => &mut p.cylinder.vent_discharge_coefficient,
            R::CylinderLeakageCoefficient => &mut p.cylinder.leakage_coefficient,
            R::CylinderInitialPosition => &mut p.cylinder.initial_position,
            R::CylinderStopStiffness => &mut p.cylinder.stop.stiffness,
            R::CylinderStopDamping => &mut p.cylinder.stop.damping,
            R::FluidBulkModulus => &mut p.fluid.bulk_modulus,
            R::FluidDensity => &mut p.fluid.density,
            R::FluidTransitionPressure => &mut p.fluid.transition_pressure,
            R::LoadMass => &mut p.load.mass,
            R::LoadViscousFriction => &mut p.load.viscous_friction,
            R::LoadCoulombFriction => &mut p.load.coulomb_friction,
            R::LoadCoulombVelocity => &mut p.load.coulomb_velocity,
            R::LoadWallPosition => &mut p.load.wall_position,
            R::LoadWallStiffness => &mut p.load.wall.stiffness,
            R::LoadWallDamping => &mut p.load.wall.damping,
            R::SolverStep => &mut p.solver.step,
            R::SolverTolerance => &mut p.solver.tolerance,
        };
        *field = x;
    }

    fn get_integer(&self, vr: u32) -> i32 {
        let p = &self.model.params;
        match I::from_value_reference(vr) {
            Some(I::PumpPistons) => p.pump.pistons as i32,
            Some(I::SolverMethod) => p.solver.method.index(),
            Some(I::LoadMode) => p.load.mode.index(),
            None => 0,
        }
    }

    fn check_integer(&self, vr: u32, n: i32) -> Result<(), String> {
        match I::from_value_reference(vr) {
            Some(I::PumpPistons) if n < 1 => Err(format!("pump.pistons = {n}: a pump needs at least one piston")),
            Some(I::SolverMethod) if Method::from_index(n).is_none() => {
                Err(format!("solver.method = {n} is not an option (0: SDIRK2, 1: RK4)"))
            }
            Some(I::LoadMode) if LoadMode::from_index(n).is_none() => {
                Err(format!("load.mode = {n} is not an option (0: mass, 1: kinematic)"))
            }
            _ => Ok(()),
        }
    }

    fn set_integer(&mut self, vr: u32, n: i32) {
        let p = &mut self.model.params;
        match I::from_value_reference(vr) {
            Some(I::PumpPistons) => p.pump.pistons = n.max(1) as u32,
            Some(I::SolverMethod) => p.solver.method = Method::from_index(n).unwrap_or(p.solver.method),
            Some(I::LoadMode) => p.load.mode = LoadMode::from_index(n).unwrap_or(p.load.mode),
            None => {}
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
        self.model.restart(start_time);
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        let problems = self.model.params.problems();
        if !problems.is_empty() {
            return Err(format!("invalid parameters: {}", problems.join("; ")));
        }
        self.model.restart(start_time);
        self.model.check_initial_state()
    }

    fn check_restored(&self, initialized: bool) -> Result<(), String> {
        // Parameters are not re-validated: a state saved in the error state may hold the
        // very values fmi2ExitInitializationMode refused, and no parameter value can make
        // the model panic (a bad one ends in a discarded step).
        self.model.check_restored(initialized)
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), StepFailure> {
        self.model.advance(time + step).map_err(|e| StepFailure { time: e.time, reason: e.reason })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::{Category, Kind, Model};

    #[test]
    fn xml_start_values_are_the_thesis_defaults() {
        let from_xml = IehaFmu::new();
        assert_eq!(from_xml.model.params, Parameters::table_2_1());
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

    #[test]
    fn the_xml_lists_the_states_in_the_model_order() {
        let expected = [
            (state::E, R::CarriageEccentricity),
            (state::E_DOT, R::CarriageVelocity),
            (state::P_CARRIAGE_A, R::CarriagePA),
            (state::P_CARRIAGE_B, R::CarriagePB),
            (state::Y, R::RodPosition),
            (state::Y_DOT, R::RodVelocity),
            (state::P_A, R::CylinderPA),
            (state::P_B, R::CylinderPB),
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
