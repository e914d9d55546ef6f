//! All parameters of the averaged IEHA, grouped by component, with the thesis' defaults.

use super::accumulator::Accumulator;
use super::carriage::Carriage;
use super::cylinder::Cylinder;
use super::fluid::Fluid;
use super::load::Load;
use super::pump::Pump;
use super::servo_valve::ServoValve;
use crate::solver::Method;
use serde::{Deserialize, Serialize};

/// How the model is integrated inside each communication step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverSettings {
    pub method: Method,
    /// Internal grid step [s]: the longest step the integrator takes.
    pub step: f64,
    /// Error tolerance of the implicit method, relative to each state's scale (0: none,
    /// every grid interval is one step).
    pub tolerance: f64,
}

impl SolverSettings {
    /// Steps outside this range are refused: below it a communication step could take
    /// forever, above it the carriage response (0.5 ms) is not resolved at all.
    pub const STEP_RANGE: std::ops::RangeInclusive<f64> = 1e-9..=1e-2;
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub fluid: Fluid,
    pub valve: ServoValve,
    pub carriage: Carriage,
    pub pump: Pump,
    pub cylinder: Cylinder,
    pub load: Load,
    pub accumulator: Accumulator,
    /// Fluid volume in the atmospheric reservoir Ratm at the start [m3] (reconstructed).
    pub reservoir_initial_volume: f64,
    pub solver: SolverSettings,
}

impl Parameters {
    /// Table 2.1 (toe actuator of HYDROiD), completed with the reconstructed values that
    /// the table does not give (each documented where it is declared).
    pub fn table_2_1() -> Self {
        Self {
            fluid: Fluid::table_2_1(),
            valve: ServoValve::table_2_1(),
            carriage: Carriage::table_2_1(),
            pump: Pump::table_2_1(),
            cylinder: Cylinder::table_2_1(),
            load: Load::table_2_1(),
            accumulator: Accumulator::table_2_1(),
            reservoir_initial_volume: 500e-6,
            solver: SolverSettings { method: Method::Sdirk2, step: 1e-3, tolerance: 1e-3 },
        }
    }

    /// The parameter set that reproduces Fig. 2.9. The thesis' text implies N = 10 pistons
    /// (ripple at "10 omega", piston spacing 2*pi/10). The vent radius follows from the
    /// residual pressure difference of 0.45 bar at steady speed v = Q/ScylA: the force
    /// balance pA*ScylA = pB*ScylB gives pA - pB = pB*(ScylB/ScylA - 1), and (2.41) with
    /// the vented flow ScylB*v gives r_cyl = 0.99 mm.
    pub fn fig_2_9() -> Self {
        let mut p = Self::table_2_1();
        p.pump.pistons = 10;
        p.cylinder.vent_radius = 0.99e-3;
        p
    }

    /// The experiment of Fig. 2.22: a 1 kg load pushing, from the start, against a wall
    /// through a spring-damper of 5000 N/m and 20 N.s/m.
    pub fn fig_2_22() -> Self {
        let mut p = Self::table_2_1();
        p.load.mass = 1.0;
        p.load.wall_position = 0.0;
        p.load.wall = super::hard_stop::HardStop { stiffness: 5000.0, damping: 20.0 };
        p
    }

    /// Every physical-range violation, as readable messages (empty when valid).
    pub fn problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        let mut positive = |name: &str, v: f64| {
            if !(v > 0.0 && v.is_finite()) {
                out.push(format!("{name} must be positive and finite (got {v})"));
            }
        };
        positive("fluid.bulk_modulus", self.fluid.bulk_modulus);
        positive("fluid.density", self.fluid.density);
        positive("fluid.transition_pressure", self.fluid.transition_pressure);
        positive("valve.supply_pressure", self.valve.supply_pressure);
        positive("valve.radius", self.valve.radius);
        positive("valve.discharge_coefficient", self.valve.discharge_coefficient);
        positive("carriage.mass", self.carriage.mass);
        positive("carriage.area", self.carriage.area);
        positive("carriage.e_max", self.carriage.e_max);
        positive("carriage.volume", self.carriage.volume);
        positive("pump.piston_area", self.pump.piston_area);
        positive("cylinder.area_a", self.cylinder.area_a);
        positive("cylinder.area_b", self.cylinder.area_b);
        positive("cylinder.stroke", self.cylinder.stroke);
        positive("cylinder.dead_volume", self.cylinder.dead_volume);
        positive("cylinder.vent_radius", self.cylinder.vent_radius);
        positive("cylinder.vent_discharge_coefficient", self.cylinder.vent_discharge_coefficient);
        positive("load.mass", self.load.mass);
        positive("load.coulomb_velocity", self.load.coulomb_velocity);
        if !SolverSettings::STEP_RANGE.contains(&self.solver.step) {
            out.push(format!(
                "solver.step = {} s is outside {:e} .. {:e} s",
                self.solver.step,
                SolverSettings::STEP_RANGE.start(),
                SolverSettings::STEP_RANGE.end()
            ));
        }

        let non_negative = [
            ("valve.underlap", self.valve.underlap),
            ("carriage.dead_volume", self.carriage.dead_volume),
            ("carriage.damping", self.carriage.damping),
            ("carriage.stop_stiffness", self.carriage.stop.stiffness),
            ("carriage.stop_damping", self.carriage.stop.damping),
            ("pump.speed", self.pump.speed),
            ("cylinder.leakage_coefficient", self.cylinder.leakage_coefficient),
            ("cylinder.stop_stiffness", self.cylinder.stop.stiffness),
            ("cylinder.stop_damping", self.cylinder.stop.damping),
            ("load.viscous_friction", self.load.viscous_friction),
            ("load.coulomb_friction", self.load.coulomb_friction),
            ("load.wall_stiffness", self.load.wall.stiffness),
            ("load.wall_damping", self.load.wall.damping),
            ("solver.tolerance", self.solver.tolerance),
        ];
        for (name, v) in non_negative {
            if !(v >= 0.0 && v.is_finite()) {
                out.push(format!("{name} must be zero or positive and finite (got {v})"));
            }
        }
        if !self.load.wall_position.is_finite() {
            out.push(format!("load.wall_position must be finite (got {})", self.load.wall_position));
        }
        out.extend(self.accumulator.problems());
        if !(self.reservoir_initial_volume >= 0.0 && self.reservoir_initial_volume.is_finite()) {
            out.push(format!(
                "reservoir.initial_volume must be zero or positive (got {})",
                self.reservoir_initial_volume
            ));
        }
        if !(self.fluid.atmospheric_pressure > 0.0 && self.fluid.atmospheric_pressure.is_finite()) {
            out.push(format!("fluid.atmospheric_pressure must be positive (got {})", self.fluid.atmospheric_pressure));
        }
        if self.pump.pistons < 1 {
            out.push("pump.pistons must be at least 1".into());
        }
        if self.carriage.min_chamber_volume() <= 0.0 {
            out.push(format!(
                "a carriage chamber would be empty at the stop: carriage.volume + carriage.dead_volume ({} m3) \
                 must exceed carriage.area * carriage.e_max ({} m3)",
                self.carriage.volume + self.carriage.dead_volume,
                self.carriage.area * self.carriage.e_max
            ));
        }
        let half = 0.5 * self.cylinder.stroke;
        if self.cylinder.initial_position.is_nan() || self.cylinder.initial_position.abs() > half {
            out.push(format!(
                "cylinder.initial_position ({} m) must lie within +/- cylinder.stroke/2 ({half} m)",
                self.cylinder.initial_position
            ));
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid() {
        assert!(Parameters::table_2_1().problems().is_empty(), "{:?}", Parameters::table_2_1().problems());
        assert!(Parameters::fig_2_9().problems().is_empty());
    }

    #[test]
    fn each_violation_is_named() {
        let mut p = Parameters::table_2_1();
        p.load.mass = 0.0;
        p.pump.pistons = 0;
        p.cylinder.initial_position = 1.0;
        p.fluid.density = f64::NAN;
        let problems = p.problems().join("\n");
        for name in ["load.mass", "pump.pistons", "cylinder.initial_position", "fluid.density"] {
            assert!(problems.contains(name), "{name} missing in {problems}");
        }
    }
}
