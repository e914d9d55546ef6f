//! All parameters of the averaged IEHA, grouped by component, with the thesis' defaults.

use super::accumulator::Accumulator;
use super::carriage::Carriage;
use super::coded::coded;
use super::cylinder::Cylinder;
use super::distributor::dynamic::{Kind as DistributorKind, Openings, PassiveDistributor, SPOOL_AREA};
use super::fluid::Fluid;
use super::load::Load;
use super::pump::averaged::Pump;
use super::pump::friction::PistonFriction;
use super::pump::leakage::PistonLeakage;
use super::pump::pistons::PistonPump;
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
    /// Steps outside this range are refused: below it a 1 ms step takes more internal steps
    /// than serve anything (RK4, the explicit reference, is stable for the carriage's
    /// chambers from 5e-8 s down), above it the carriage response (0.5 ms) is not resolved at
    /// all.
    pub const STEP_RANGE: std::ops::RangeInclusive<f64> = 5e-8..=1e-2;
    /// The smallest tolerance other than 0: Newton's tolerance follows it down, and below
    /// about 1e-12 of a state's scale (1e-16 with Newton's share) rounding keeps Newton from
    /// ever converging.
    pub const SMALLEST_TOLERANCE: f64 = 1e-12;
}

// The codes of `solver.method` (the solver knows nothing of them).
coded!(Method { 0 => Sdirk2 "SDIRK2", 1 => Rk4 "RK4", 2 => Sdirk3 "SDIRK3" });

/// How the pump is modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PumpModel {
    /// The flow source 2*N*Sp*E*f of the thesis' Simulink model (2.9).
    Averaged,
    /// N pistons with their own chambers, ports, leakage and force on the carriage.
    Pistons,
}

coded!(PumpModel { 0 => Averaged "averaged", 1 => Pistons "pistons" });

/// The structural options: which form of each component the model uses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelOptions {
    pub pump: PumpModel,
    /// The passive distributor with its own dynamics ([`PassiveDistributor`], the kind
    /// chosen there) instead of the ideal switch by sign(E).
    pub dynamic_distributor: bool,
}

impl ModelOptions {
    /// The thesis' Simulink model: averaged pump, ideal distributor.
    pub fn averaged() -> Self {
        Self { pump: PumpModel::Averaged, dynamic_distributor: false }
    }

    pub fn is_averaged(&self) -> bool {
        self.pump == PumpModel::Averaged && !self.dynamic_distributor
    }
}

/// `model.distributor`: the ideal switch by sign(E), or the dynamic passive distributor of
/// either kind ([`ModelOptions::dynamic_distributor`] and [`PassiveDistributor::kind`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DistributorModel {
    Ideal,
    Rotary,
    Linear,
}

coded!(DistributorModel { 0 => Ideal "ideal", 1 => Rotary "rotary", 2 => Linear "linear" });

/// The piston losses of chapter 3 that the FMU exposes; the rest of the geometry of
/// [`PistonLeakage`] and [`PistonFriction`] keeps the chapter's prototype values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PumpLosses {
    /// Radial clearance cl between piston and slot [m] (chapter 3: 10 um).
    pub clearance: f64,
    /// Piston length lp [m] (Table 2.1: 0.27 cm).
    pub piston_length: f64,
    /// Piston-rotor friction coefficient mu_pr (chapter 3: 0.1).
    pub friction_coefficient: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub model: ModelOptions,
    pub fluid: Fluid,
    pub valve: ServoValve,
    pub carriage: Carriage,
    pub pump: Pump,
    pub cylinder: Cylinder,
    pub load: Load,
    pub accumulator: Accumulator,
    /// Fluid volume in the atmospheric reservoir Ratm at the start [m3] (reconstructed).
    pub reservoir_initial_volume: f64,
    /// The per-piston pump (used with [`PumpModel::Pistons`]).
    pub pistons: PistonPump,
    pub losses: PumpLosses,
    /// The dynamic passive distributor (used with `model.dynamic_distributor`).
    pub distributor: PassiveDistributor,
    pub solver: SolverSettings,
}

/// The parameters of modelDescription.xml, one row each: the variable's name, its place in
/// [`Parameters`] and, after `:`, the check of its value: `in` a range (modelDescription.xml's
/// min/max: a test holds them equal) or `finite` for a Real, `count` in a range or `option`
/// (a [`Coded`] enum) for an Integer. A row ends with `set method` where the variable is
/// more than its place (the method sets it), with `then method` where a change must be
/// followed (the method is called after the place is set). The checks of several values together are written out in
/// [`Parameters::problems`].
///
/// `Parameters::problems` runs the rows' checks, and the FMU binding (`src/fmu/parameters.rs`)
/// generates the get, set and code checks of fmi2GetReal, fmi2SetReal, fmi2GetInteger and
/// fmi2SetInteger from the same rows: `each_parameter!(consumer! { ... })` calls
/// `consumer! { real [ROW...] integer [ROW...] ; ... }`, each ROW in the form
/// `{ "name" [place] [check] [setter] [hook] }`.
///
/// [`Coded`]: super::coded::Coded
macro_rules! each_parameter {
    ($consumer:ident! { $($head:tt)* }) => {
        $crate::model::params::each_parameter! { @rows $consumer { $($head)* }
            real {
                "fluid.bulk_modulus" => fluid.bulk_modulus: in 1e6..=1e10;
                "fluid.density" => fluid.density: in 500.0..=20000.0;
                "fluid.transition_pressure" => fluid.transition_pressure: in 1.0..=1e6;
                "fluid.viscosity" => fluid.viscosity: in 1e-5..=10.0;
                "fluid.air_fraction" => fluid.air_fraction: in 0.0..=0.05;
                "fluid.atmospheric_pressure" => fluid.atmospheric_pressure: in 10000.0..=1e6;
                "valve.supply_pressure" => valve.supply_pressure: in 10000.0..=1e7;
                "valve.radius" => valve.radius: in 1e-5..=1.0;
                "valve.discharge_coefficient" => valve.discharge_coefficient: in 0.01..=1.0;
                "valve.underlap" => valve.underlap: in 0.0..=1.0;
                "carriage.mass" => carriage.mass: in 1e-4..=1000.0;
                "carriage.area" => carriage.area: in 1e-7..=1.0;
                "carriage.e_max" => carriage.e_max: in 1e-6..=0.01;
                "carriage.volume" => carriage.volume: in 1e-10..=1.0;
                "carriage.dead_volume" => carriage.dead_volume: in 0.0..=1.0;
                "carriage.damping" => carriage.damping: in 0.0..=1e5;
                "carriage.stop_stiffness" => carriage.stop.stiffness: in 0.0..=1e11;
                "carriage.stop_damping" => carriage.stop.damping: in 0.0..=1e5;
                "pump.speed" => pump.speed: in 0.0..=10000.0;
                "pump.piston_area" => pump.piston_area: in 1e-8..=1e-2;
                "pump.supply_pressure" => accumulator.initial_pressure: in 0.0..=1e7; // and see Accumulator::problems
                "pump.port_angle" => pistons.port_angle: in 0.02..=1.0;
                "pump.gap_angle" => pistons.gap_angle: in 0.02..=1.0; // see PistonPump::problems
                "pump.port_area" => pistons.port_area: in 1e-10..=1.0;
                "pump.dead_volume" => pistons.dead_volume: in 1e-11..=1.0;
                "pump.piston_mass" => pistons.piston_mass: in 0.0..=1000.0;
                "pump.line_volume" => pistons.line_volume: in 1e-10..=1.0;
                "pump.clearance" => losses.clearance: in 1e-7..=1e-3; // and see Parameters::problems
                "pump.piston_length" => losses.piston_length: in 1e-4..=1.0; // see Parameters::problems
                "pump.friction_coefficient" => losses.friction_coefficient: in 0.0..=0.99;
                // Checked on the moving part of the distributor's kind: see Parameters::problems.
                "distributor.inertia" => distributor.butterfly.inertia: in 1e-10..=1.0, then follow_butterfly;
                "distributor.displacement" => distributor.butterfly.displacement: in 1e-10..=1e-3, then follow_butterfly;
                "distributor.damping" => distributor.butterfly.damping: in 0.0..=1.0, then follow_butterfly;
                "distributor.area" => distributor.full_area.rp_to_pump_a: in 1e-9..=1.0, set set_distributor_area;
                "cylinder.area_a" => cylinder.area_a: in 1e-6..=1.0;
                "cylinder.area_b" => cylinder.area_b: in 1e-6..=1.0;
                "cylinder.stroke" => cylinder.stroke: in 1e-3..=10.0;
                "cylinder.dead_volume" => cylinder.dead_volume: in 1e-9..=1.0;
                "cylinder.vent_radius" => cylinder.vent_radius: in 1e-6..=1.0;
                "cylinder.vent_discharge_coefficient" => cylinder.vent_discharge_coefficient: in 0.01..=1.0;
                "cylinder.leakage_coefficient" => cylinder.leakage_coefficient: in 0.0..=1e-8;
                "cylinder.initial_position" => cylinder.initial_position; // see Parameters::problems
                "cylinder.relief_pressure" => cylinder.relief_pressure: in 0.0..=1e8;
                "cylinder.stop_stiffness" => cylinder.stop.stiffness: in 0.0..=1e11;
                "cylinder.stop_damping" => cylinder.stop.damping: in 0.0..=1e6;
                "load.mass" => load.mass: in 1e-3..=1e5;
                "load.viscous_friction" => load.viscous_friction: in 0.0..=1e6;
                "load.coulomb_friction" => load.coulomb_friction: in 0.0..=1e6;
                "load.coulomb_velocity" => load.coulomb_velocity: in 1e-6..=10.0;
                "load.wall_position" => load.wall_position: finite;
                "load.wall_stiffness" => load.wall.stiffness: in 0.0..=1e10;
                "load.wall_damping" => load.wall.damping: in 0.0..=1e6;
                "accumulator.precharge_pressure" => accumulator.precharge_pressure: in 0.0..=1e7;
                "accumulator.gas_volume" => accumulator.gas_volume: in 1e-7..=1.0;
                "accumulator.polytropic_exponent" => accumulator.polytropic_exponent: in 1.0..=2.0;
                "reservoir.initial_volume" => reservoir_initial_volume: in 0.0..=1.0;
                "solver.step" => solver.step: in SolverSettings::STEP_RANGE;
                "solver.tolerance" => solver.tolerance: in 0.0..=1.0;
            }
            integer {
                "pump.pistons" => pump.pistons: count 1..=100;
                "model.pump" => model.pump: option;
                "model.distributor" => distributor_model(): option, set set_distributor_model;
                "distributor.opening_law" => distributor.opening_law: option;
                "load.mode" => load.mode: option;
                "solver.method" => solver.method: option;
            }
        }
    };
    // Each part of a row in brackets, for the consumers to pass on whole.
    (@rows $consumer:ident { $($head:tt)* }
        $($kind:ident {
            $($name:tt => $($field:ident).+ $(($($call:tt)*))? $(: $check:tt $($arg:expr)?)?
                $(, set $setter:ident)? $(, then $hook:ident)?;)*
        })*
    ) => {
        $consumer! {
            $($kind [$({
                $name [$($field).+ $(($($call)*))?] [$($check $($arg)?)?] [$($setter)?] [$($hook)?]
            })*])*
            ; $($head)*
        }
    };
}
pub(crate) use each_parameter;

impl Parameters {
    /// Table 2.1 (toe actuator of HYDROiD), completed with the reconstructed values that
    /// the table does not give (each documented where it is declared).
    pub fn table_2_1() -> Self {
        Self {
            model: ModelOptions::averaged(),
            fluid: Fluid::table_2_1(),
            valve: ServoValve::table_2_1(),
            carriage: Carriage::table_2_1(),
            pump: Pump::table_2_1(),
            cylinder: Cylinder::table_2_1(),
            load: Load::table_2_1(),
            accumulator: Accumulator::table_2_1(),
            reservoir_initial_volume: 500e-6,
            pistons: PistonPump::table_2_1(),
            losses: PumpLosses { clearance: 10e-6, piston_length: 2.7e-3, friction_coefficient: 0.1 },
            distributor: PassiveDistributor::table_2_1(),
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
        p.load.wall = super::hard_stop::HardStop::new(5000.0, 20.0);
        p
    }

    /// The internal grid step [s]: `solver.step`, and with the per-piston pump at most a
    /// quarter of the time a piston's orifice takes to cross the inter-channel gap (the
    /// port ramps of (2.42)-(2.46)), so that no step jumps over a port's opening.
    pub fn internal_step(&self) -> f64 {
        let omega = self.pump.speed.abs();
        if self.model.pump == PumpModel::Pistons && omega > 0.0 {
            self.solver.step.min((0.25 * self.pistons.port_angle / omega).max(*SolverSettings::STEP_RANGE.start()))
        } else {
            self.solver.step
        }
    }

    /// The annular leakage of the pistons (3.2) for these parameters: the slot radius from
    /// `pump.piston_area`, the stroke from `carriage.e_max`, the oil's viscosity.
    pub fn piston_leakage(&self) -> PistonLeakage {
        let prototype = PistonLeakage::table_2_1();
        let r = (self.pump.piston_area / std::f64::consts::PI).sqrt();
        // The rounded tip's axial length: a cap of the prototype's 6 mm radius on this piston.
        let tip_radius: f64 = 6e-3;
        PistonLeakage {
            clearance: self.losses.clearance,
            viscosity: self.fluid.viscosity,
            slot_radius: r,
            piston_length: self.losses.piston_length,
            tip_length: tip_radius - (tip_radius * tip_radius - (r * r).min(tip_radius * tip_radius)).sqrt(),
            max_eccentricity: self.carriage.e_max,
            ..prototype
        }
    }

    /// The piston-rotor friction balance of chapter 3 for these parameters.
    pub fn piston_friction(&self) -> PistonFriction {
        let prototype = PistonFriction::table_2_1();
        PistonFriction {
            piston_diameter: 2.0 * (self.pump.piston_area / std::f64::consts::PI).sqrt(),
            piston_length: self.losses.piston_length,
            piston_mass: self.pistons.piston_mass,
            centre_of_mass_height: 0.5 * self.losses.piston_length,
            max_eccentricity: self.carriage.e_max,
            clearance: self.losses.clearance,
            mu_rotor: self.losses.friction_coefficient,
            ..prototype
        }
    }

    /// Every physical-range violation, as readable messages (empty when valid): each row's
    /// check of its value ([`each_parameter!`]), then the checks of several values together.
    pub fn problems(&self) -> Vec<String> {
        let mut out = self.row_problems();
        out.extend(self.accumulator.problems());
        out.extend(self.pistons.problems());
        // The annular gap of (3.2) and the tilt of (3.1) are those of a thin film around the
        // piston: a clearance as wide as the piston's radius leaves no piston.
        let piston_radius = (self.pump.piston_area / std::f64::consts::PI).sqrt();
        if self.losses.clearance >= piston_radius {
            out.push(format!(
                "pump.clearance ({} m) must be smaller than the piston radius sqrt(pump.piston_area/pi) ({} m)",
                self.losses.clearance, piston_radius
            ));
        }
        if !(self.losses.piston_length > 2.0 * self.carriage.e_max && self.losses.piston_length.is_finite()) {
            out.push(format!(
                "pump.piston_length ({} m) must exceed the stroke 2*carriage.e_max ({} m): the piston would leave its slot",
                self.losses.piston_length,
                2.0 * self.carriage.e_max
            ));
        }
        if self.model.pump == PumpModel::Pistons && self.pump.pistons < 3 {
            out.push(format!(
                "the per-piston pump needs at least 3 pistons (pump.pistons = {}): its force on the carriage assumes an even spread",
                self.pump.pistons
            ));
        }
        // The moving part of the distributor's kind: the butterfly, or the spool built from it.
        let d = self.distributor.actuator();
        out.extend(check::positive("distributor.inertia", d.inertia));
        out.extend(check::positive("distributor.displacement", d.displacement));
        out.extend(check::non_negative("distributor.damping", d.damping));
        if self.carriage.min_chamber_volume() <= 0.0 {
            out.push(format!(
                "a carriage chamber would be empty at the stop: carriage.volume + carriage.dead_volume ({} m3) \
                 must exceed carriage.area * carriage.e_max ({} m3)",
                self.carriage.volume + self.carriage.dead_volume,
                self.carriage.area * self.carriage.e_max
            ));
        }
        let tolerance = self.solver.tolerance;
        if tolerance > 0.0 && tolerance < SolverSettings::SMALLEST_TOLERANCE {
            out.push(format!(
                "solver.tolerance ({tolerance:e}) must be 0 (no error control) or at least {:e}: Newton cannot meet a smaller one",
                SolverSettings::SMALLEST_TOLERANCE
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

    /// Each row's check of its value alone ([`each_parameter!`]): its declared range.
    pub fn row_problems(&self) -> Vec<String> {
        let mut out = Vec::new();
        each_parameter!(check_rows! { self, out });
        out
    }

    /// `distributor.area`: the same area on all six paths.
    pub fn set_distributor_area(&mut self, area: f64) {
        self.distributor.full_area = Openings::uniform(area);
    }

    /// The linear spool "with the same characteristics as the rotary distributor" (2.6.3.1),
    /// rebuilt from the butterfly after every change of it.
    pub fn follow_butterfly(&mut self) {
        self.distributor.spool = self.distributor.butterfly.linear_equivalent(SPOOL_AREA);
    }

    /// The value of `model.distributor`.
    pub fn distributor_model(&self) -> DistributorModel {
        match (self.model.dynamic_distributor, self.distributor.kind) {
            (false, _) => DistributorModel::Ideal,
            (true, DistributorKind::Rotary) => DistributorModel::Rotary,
            (true, DistributorKind::Linear) => DistributorModel::Linear,
        }
    }

    /// The ideal distributor keeps the default kind, which it does not use, so that the
    /// parameters follow from the option alone.
    pub fn set_distributor_model(&mut self, model: DistributorModel) {
        (self.model.dynamic_distributor, self.distributor.kind) = match model {
            DistributorModel::Ideal => (false, DistributorKind::Rotary),
            DistributorModel::Rotary => (true, DistributorKind::Rotary),
            DistributorModel::Linear => (true, DistributorKind::Linear),
        };
    }
}

/// [`Parameters::problems`]' share of the rows: each row's check of its value.
macro_rules! check_rows {
    ($(
        $kind:ident [$({ $name:tt [$($place:tt)*] [$($check:tt)*] $setter:tt $hook:tt })*]
    )* ; $p:ident, $out:ident) => {
        $($($crate::model::params::check_row!($out, $name, $p.$($place)*; $($check)*);)*)*
    };
}

macro_rules! check_row {
    ($out:ident, $name:literal, $value:expr;) => {};
    ($out:ident, $name:literal, $value:expr; finite) => {
        $out.extend($crate::model::params::check::finite($name, $value))
    };
    ($out:ident, $name:literal, $value:expr; in $range:expr) => {
        $out.extend($crate::model::params::check::within($name, $value, $range))
    };
    ($out:ident, $name:literal, $value:expr; count $range:expr) => {
        $out.extend($crate::model::params::check::count($name, $value.into(), $range))
    };
    // A code is checked when it is set (`check::option`): the place holds a valid value.
    ($out:ident, $name:literal, $value:expr; option) => {};
}
// By path, so that `Parameters::problems` above can call them.
pub(crate) use {check_row, check_rows};

/// The checks of the rows, each the message of a violation.
pub mod check {
    use crate::model::coded::Coded;
    use std::ops::{Bound, RangeBounds};

    pub fn positive(name: &str, v: f64) -> Option<String> {
        (!(v > 0.0 && v.is_finite())).then(|| format!("{name} must be positive and finite (got {v})"))
    }

    pub fn non_negative(name: &str, v: f64) -> Option<String> {
        (!(v >= 0.0 && v.is_finite())).then(|| format!("{name} must be zero or positive and finite (got {v})"))
    }

    pub fn finite(name: &str, v: f64) -> Option<String> {
        (!v.is_finite()).then(|| format!("{name} must be finite (got {v})"))
    }

    /// `range` open or closed at either end, `lo .. hi` in the message either way; each end
    /// written the shorter way (`1e-9`, not `0.000000001`).
    pub fn within(name: &str, v: f64, range: impl RangeBounds<f64>) -> Option<String> {
        let end = |b: Bound<&f64>| match b {
            Bound::Included(x) | Bound::Excluded(x) => {
                let (plain, scientific) = (x.to_string(), format!("{x:e}"));
                if scientific.len() < plain.len() { scientific } else { plain }
            }
            Bound::Unbounded => "inf".into(),
        };
        (!range.contains(&v))
            .then(|| format!("{name} must lie in {} .. {} (got {v})", end(range.start_bound()), end(range.end_bound())))
    }

    pub fn count(name: &str, n: i64, range: std::ops::RangeInclusive<i64>) -> Option<String> {
        (!range.contains(&n)).then(|| format!("{name} must lie in {} .. {} (got {n})", range.start(), range.end()))
    }

    /// The option of `code`, or why there is none; `_like` is a value of the option (its
    /// type says which option).
    pub fn option<T: Coded>(name: &str, code: i32, _like: T) -> Result<T, String> {
        T::from_code(code).ok_or_else(|| format!("{name} = {code} is not an option ({})", T::CODE_LIST))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_loss_models_follow_the_parameters_and_match_chapter_3_at_the_defaults() {
        let p = Parameters::table_2_1();
        let (leak, friction) = (p.piston_leakage(), p.piston_friction());
        // Table 2.1's Sp = 0.197 cm2 is pi*(2.5 mm)^2 rounded: the radius differs by 0.2 %.
        let prototype = PistonLeakage::table_2_1();
        assert!((leak.slot_radius / prototype.slot_radius - 1.0).abs() < 3e-3);
        assert!((leak.tip_length / prototype.tip_length - 1.0).abs() < 1e-2);
        assert_eq!((leak.clearance, leak.viscosity), (10e-6, 0.0208));
        assert!((friction.piston_diameter / PistonFriction::table_2_1().piston_diameter - 1.0).abs() < 3e-3);
        let mut q = p.clone();
        q.losses.clearance = 8e-6;
        assert_eq!((q.piston_leakage().clearance, q.piston_friction().clearance), (8e-6, 8e-6));
    }

    #[test]
    fn the_defaults_are_valid() {
        assert!(Parameters::table_2_1().problems().is_empty(), "{:?}", Parameters::table_2_1().problems());
        assert!(Parameters::fig_2_9().problems().is_empty());
    }

    #[test]
    fn a_clearance_not_smaller_than_the_piston_radius_is_refused() {
        let mut p = Parameters::table_2_1();
        // A piston of 1 mm2, whose radius (0.56 mm) the clearance's range (up to 1 mm) covers.
        p.pump.piston_area = 1e-6;
        let radius = (p.pump.piston_area / std::f64::consts::PI).sqrt();
        for clearance in [radius, 1.2 * radius, 1e-3] {
            p.losses.clearance = clearance;
            let problems = p.problems();
            assert_eq!(problems.len(), 1, "{problems:?}");
            assert!(problems[0].starts_with("pump.clearance") && problems[0].contains("piston radius"), "{problems:?}");
        }
        // Wide, but still a gap around a piston: accepted.
        p.losses.clearance = 0.5 * radius;
        assert!(p.problems().is_empty(), "{:?}", p.problems());
        // A smaller piston moves the bound with it.
        p.pump.piston_area *= 0.01;
        assert!(p.problems().join(" ").contains("pump.clearance"));
    }

    #[test]
    fn each_kind_of_row_check_says_what_it_wants() {
        let mut p = Parameters::table_2_1();
        p.fluid.density = 0.0;
        p.valve.underlap = -1.0;
        p.load.wall_position = f64::INFINITY;
        p.fluid.air_fraction = 0.06;
        p.accumulator.polytropic_exponent = 2.0; // the ends of a range are in it
        p.solver.step = 0.0;
        p.pump.pistons = 0;
        let problems = p.problems();
        for expected in [
            "fluid.density must lie in 500 .. 2e4 (got 0)",
            "valve.underlap must lie in 0 .. 1 (got -1)",
            "load.wall_position must be finite (got inf)",
            "fluid.air_fraction must lie in 0 .. 0.05 (got 0.06)",
            "solver.step must lie in 5e-8 .. 0.01 (got 0)",
            "pump.pistons must lie in 1 .. 100 (got 0)",
        ] {
            assert!(problems.iter().any(|m| m == expected), "{expected} missing in {problems:?}");
        }
        assert_eq!(problems.len(), 6, "{problems:?}");
    }

    #[test]
    fn the_options_codes_are_named_in_their_refusal() {
        assert_eq!(
            check::option("model.distributor", 3, DistributorModel::Ideal),
            Err("model.distributor = 3 is not an option (0: ideal, 1: rotary, 2: linear)".to_string())
        );
        assert_eq!(check::option("solver.method", 2, Method::Sdirk2), Ok(Method::Sdirk3));
        let mut p = Parameters::table_2_1();
        for model in [DistributorModel::Linear, DistributorModel::Rotary, DistributorModel::Ideal] {
            p.set_distributor_model(model);
            assert_eq!(p.distributor_model(), model);
        }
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
