//! The hopping monopod of thesis section 4.2 as an FMI 2.0 Co-Simulation FMU, built on the
//! generic FMI layer `fmi_export::fmi2` alone, without the `ieha` crate: the proof that the
//! layer knows nothing of hydraulics. Tables 4.1-4.2 are lost; the robot is the one
//! presets/README.md sizes the `monopod_leg` actuator for (6 kg body, leg spring 3500 N/m in
//! series with the actuator, 6 cm hops).
//!
//! Mechanics (z up, ground at z = 0):
//! - the body, mass M, at height z: M z'' = F_s - M g. The IEHA's cylinder is fixed to it;
//!   the rod's own inertia and weight are the IEHA's (`load.mass`).
//! - the rod, at Y from the IEHA (+Y extends the leg), carries the spring's top at
//!   z - leg.offset - Y; over a communication step it moves as Y0 + Y0' (t - t0), from the
//!   rod.position and rod.velocity inputs at the step's start.
//! - the leg spring k, free length l0, to a massless foot on a Kelvin-Voigt ground (k_c, c_c)
//!   whose deformation p >= 0 is the foot's one state. With the approach
//!   a = l0 + leg.offset + Y - z, the spring's force is F_s = k max(a - p, 0) and the foot
//!   balances it with the ground's: c_c p' = k max(a - p, 0) - k_c p. The contact is
//!   unilateral by construction: no damper pulls the foot back.
//!
//! Integration, on a fixed internal grid of `solver.step` (0.1 ms):
//! - the ground equation, linear in p on each side of the switch and stiff for small c_c, is
//!   solved exactly over the step for an approach a(t) linear between its ends (stable, no
//!   spurious energy at the contact, exact equilibrium), on the branch consistent at the
//!   step's end;
//! - the body by velocity Verlet (symplectic for the leg spring, exact in free flight), whose
//!   only stability limit is h sqrt(k/M) << 2: the stiff ground is in the foot's exact
//!   solution.
//!
//! The hop controller drives the IEHA's `spool.position` and `storage.active` from the contact,
//! the body's velocity, the rod position and, for the storage strategy, the accumulator
//! pressure, through the phases of [`Phase`]; every command is a smootherstep ramp of
//! `controller.ramp`. The passive mode holds the actuator (storage.active, spool 0) and knows
//! phases 0 and 1 only.

use fmi_export::fmi2::{self, StepFailure, Variable};
use serde::{Deserialize, Serialize};

// The generated accessors this FMU does not call (`value_reference`, `Boolean::start`).
#[allow(dead_code)]
mod md {
    include!(concat!(env!("OUT_DIR"), "/model_description.rs"));
}
use md::{Boolean, Integer, Real};

/// Hop phases, as `controller.phase` reports them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Phase {
    /// In the air, until touchdown.
    Flight = 0,
    /// Going down with the spool at 0: no pump flow, and the averaged distributor's vents stay
    /// closed near E = 0, so the oil holds the rod; until maximum compression (body velocity
    /// >= 0).
    StanceDown = 1,
    /// Spool to -`controller.spool` (chamber A fed): the rod extends and compresses the spring
    /// further, until it has gone `controller.push` less what the stopping ramp still runs.
    Push = 2,
    /// Spool at -`controller.hold_spool`, feeding only the leakage, until take-off.
    Hold = 3,
    /// storage.active holds the cylinder while the spool swings to +0.02 `controller.spool`.
    SpoolOver = 4,
    /// Chamber B fed, back to where the push began.
    Retract = 5,
    /// Spool at 0: the inactive phase of Fig. 4.8.
    Idle = 6,
    /// Storage strategy: storage.active with the spool at +`controller.spool`, the pump refills
    /// Rp from Ratm until accumulator.pressure reaches `controller.charge_pressure`; then Idle.
    Charge = 7,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Mode {
    Passive,
    Normal,
    Storage,
}

/// A smootherstep command 6s^5 - 15s^4 + 10s^3 from `from` to `to`: zero rate and
/// acceleration at both ends, the gentlest on the IEHA's oil column.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Ramp {
    start: f64,
    duration: f64,
    from: f64,
    to: f64,
}

impl Ramp {
    fn constant(value: f64) -> Self {
        Self { start: 0.0, duration: 0.0, from: value, to: value }
    }
    fn value(&self, t: f64) -> f64 {
        let s = if self.duration <= 0.0 { 1.0 } else { ((t - self.start) / self.duration).clamp(0.0, 1.0) };
        self.from + (self.to - self.from) * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    }
    fn done(&self, t: f64) -> bool {
        t >= self.start + self.duration - 1e-12
    }
}

/// Parameters, as modelDescription.xml declares them (fixed: set before initialization ends).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Parameters {
    mass: f64,
    gravity: f64,
    stiffness: f64,
    rest_length: f64,
    offset: f64,
    contact_stiffness: f64,
    contact_damping: f64,
    initial_height: f64,
    initial_velocity: f64,
    step: f64,
    mode: i32,
    spool: f64,
    hold_spool: f64,
    push: f64,
    ramp: f64,
    charge_pressure: f64,
}

/// What the monopod is at one instant.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct State {
    time: f64,
    /// Body height and velocity [m, m/s].
    z: f64,
    v: f64,
    /// Ground deformation under the foot [m].
    p: f64,
    /// The rod position this state was computed with [m].
    y: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
struct Controller {
    phase: Phase,
    spool: Ramp,
    storage: bool,
    /// Rod position where the last push began: the retraction goes back to it.
    push_origin: f64,
    /// Charged once per flight (no on-off cycling about the target).
    charged: bool,
    hops: i32,
    contact: bool,
}

/// What the controller sees at the end of an internal step.
struct Sensed {
    time: f64,
    contact: bool,
    /// The contact ended in this step.
    takeoff: bool,
    /// The rod [m, m/s]: its position in the state, its velocity the input.
    rod_position: f64,
    rod_velocity: f64,
    /// The body's velocity [m/s].
    body_velocity: f64,
    accumulator_pressure: f64,
}

impl Controller {
    /// A new spool command: a ramp from where the spool is at `t` to `target`.
    fn command(&mut self, t: f64, target: f64, duration: f64) {
        self.spool = Ramp { start: t, duration, from: self.spool.value(t), to: target };
    }

    /// The passive mode: the actuator held (storage, spool 0), the phase the contact's.
    fn hold_passive(&mut self, contact: bool) {
        self.storage = true;
        self.spool = Ramp::constant(0.0);
        self.phase = if contact { Phase::StanceDown } else { Phase::Flight };
    }

    /// A touchdown outside the stance: whatever flight work is left, the stance starts with
    /// the spool at 0; the cylinder stays held (storage) until it is there.
    fn start_stance(&mut self, t: f64, ramp: f64) {
        self.phase = Phase::StanceDown;
        self.command(t, 0.0, ramp);
        self.charged = false;
    }

    /// The next phase, where the current one's end condition holds, and its spool command.
    fn advance(&mut self, now: &Sensed, par: &Parameters) {
        let (t, ramp) = (now.time, par.ramp);
        match self.phase {
            Phase::Flight | Phase::Idle => {
                if par.mode == 2 && !now.contact && self.spool.done(t) {
                    // The inactive phase of the storage strategy: the cylinder held in storage
                    // mode, and the pump refills Rp once per flight.
                    self.storage = true;
                    if !self.charged && now.accumulator_pressure < par.charge_pressure {
                        self.phase = Phase::Charge;
                        self.command(t, par.spool, ramp);
                    }
                }
            }
            Phase::Charge => {
                if now.accumulator_pressure >= par.charge_pressure {
                    self.phase = Phase::Idle;
                    self.charged = true;
                    self.command(t, 0.0, ramp);
                }
            }
            Phase::StanceDown => {
                if self.storage && self.spool.done(t) && self.spool.to == 0.0 {
                    self.storage = false;
                }
                if !now.contact {
                    self.phase = Phase::Flight;
                } else if !self.storage && now.body_velocity >= 0.0 {
                    // Maximum compression: push.
                    self.phase = Phase::Push;
                    self.push_origin = now.rod_position;
                    self.command(t, -par.spool, ramp);
                }
            }
            Phase::Push => {
                // The stopping ramp still runs about ydot * ramp / 2.
                let travelled = now.rod_position - self.push_origin;
                if now.takeoff || travelled >= par.push - 0.5 * now.rod_velocity.max(0.0) * ramp {
                    self.phase = Phase::Hold;
                    self.command(t, -par.hold_spool, ramp);
                }
            }
            Phase::Hold => {
                if !now.contact {
                    self.phase = Phase::SpoolOver;
                    self.storage = true;
                    self.command(t, 0.02 * par.spool, ramp);
                }
            }
            Phase::SpoolOver => {
                if self.spool.done(t) {
                    self.phase = Phase::Retract;
                    self.storage = false;
                    self.command(t, par.spool, ramp);
                }
            }
            Phase::Retract => {
                // A stopping ramp of two ramps runs about |ydot| * ramp.
                if now.rod_position - self.push_origin <= (-now.rod_velocity).max(0.0) * ramp && self.spool.done(t) {
                    self.phase = Phase::Idle;
                    self.command(t, 0.0, 2.0 * ramp);
                }
            }
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Monopod {
    par: Parameters,
    rod_position: f64,
    rod_velocity: f64,
    accumulator_pressure: f64,
    /// Start time: the origin of the internal grid.
    origin: f64,
    state: State,
    ctl: Controller,
}

impl Monopod {
    fn mode(&self) -> Mode {
        match self.par.mode {
            0 => Mode::Passive,
            1 => Mode::Normal,
            _ => Mode::Storage,
        }
    }

    /// How far the free spring would reach below the ground, for body height z and rod y.
    fn approach(&self, z: f64, y: f64) -> f64 {
        self.par.rest_length + self.par.offset + y - z
    }

    /// Compression of the leg spring.
    fn compression(&self, s: &State) -> f64 {
        (self.approach(s.z, s.y) - s.p).max(0.0)
    }

    fn spring_force(&self, s: &State) -> f64 {
        self.par.stiffness * self.compression(s)
    }

    fn acceleration(&self, s: &State) -> f64 {
        self.spring_force(s) / self.par.mass - self.par.gravity
    }

    /// The ground deformation in equilibrium with the spring at approach a (quasi-static).
    fn static_penetration(&self, a: f64) -> f64 {
        let k = self.par.stiffness;
        k * a.max(0.0) / (k + self.par.contact_stiffness)
    }

    /// Exact solution of the foot-ground equation over `h` for the approach going linearly
    /// from a0 to a1, from the deformation p0: first the contact branch
    /// c p' = k (a - p) - k_c p, kept if it leaves the spring compressed at the end, else the
    /// free recovery c p' = -k_c p.
    fn ground(&self, p0: f64, a0: f64, a1: f64, h: f64) -> f64 {
        let (k, kc, c) = (self.par.stiffness, self.par.contact_stiffness, self.par.contact_damping);
        let total = k + kc;
        // c = 0: lambda = inf, decay 0: the algebraic series springs, p = k a/(k + k_c).
        let lambda = total / c;
        let decay = (-lambda * h).exp();
        let rate = (a1 - a0) / h;
        // Particular solution for the linear forcing: p*(t) = k/(k + k_c) (a(t) - a'/lambda).
        let lag = if lambda.is_finite() { rate / lambda } else { 0.0 };
        let particular = |a: f64| k / total * (a - lag);
        let contact = particular(a1) + (p0 - particular(a0)) * decay;
        if contact <= a1 {
            contact.max(0.0)
        } else {
            let free = if c > 0.0 { (-kc / c * h).exp() } else { 0.0 };
            p0 * free
        }
    }

    /// One internal step of length h from `s`, the rod at y0 + yd (t - t0).
    fn substep(&self, s: &State, h: f64, y1: f64) -> State {
        let a_n = self.acceleration(s);
        let z = s.z + h * s.v + 0.5 * h * h * a_n;
        let p = self.ground(s.p, self.approach(s.z, s.y), self.approach(z, y1), h);
        let mut next = State { time: s.time + h, z, v: s.v, p, y: y1 };
        let a_1 = self.acceleration(&next);
        next.v = s.v + 0.5 * h * (a_n + a_1);
        next
    }

    /// The controller at the end of an internal step (time t, state s).
    fn control(&mut self, t: f64) {
        let s = self.state;
        let contact = self.compression(&s) > 0.0;
        let touchdown = contact && !self.ctl.contact;
        let takeoff = !contact && self.ctl.contact;
        self.ctl.contact = contact;
        if touchdown {
            self.ctl.hops += 1;
        }
        let c = &mut self.ctl;
        if self.par.mode == 0 {
            c.hold_passive(contact);
        } else if touchdown && !matches!(c.phase, Phase::StanceDown | Phase::Push | Phase::Hold) {
            c.start_stance(t, self.par.ramp);
        } else {
            let sensed = Sensed {
                time: t,
                contact,
                takeoff,
                rod_position: s.y,
                rod_velocity: self.rod_velocity,
                body_velocity: s.v,
                accumulator_pressure: self.accumulator_pressure,
            };
            c.advance(&sensed, &self.par);
        }
    }

    /// The state at `time` from the parameters and inputs: the body where the parameters put
    /// it, the ground in equilibrium with the spring (undeformed in flight).
    fn initial_state(&self, time: f64) -> State {
        let (z, y) = (self.par.initial_height, self.rod_position);
        let p = self.static_penetration(self.approach(z, y));
        State { time, z, v: self.par.initial_velocity, p, y }
    }

    fn initialize(&mut self, time: f64) {
        self.origin = time;
        self.state = self.initial_state(time);
        let contact = self.compression(&self.state) > 0.0;
        self.ctl = Controller {
            phase: if contact { Phase::StanceDown } else { Phase::Flight },
            spool: Ramp::constant(0.0),
            storage: self.mode() == Mode::Passive,
            push_origin: self.rod_position,
            charged: false,
            hops: 0,
            contact,
        };
    }

    fn mechanical_energy(&self) -> f64 {
        let s = &self.state;
        let d = self.compression(s);
        self.par.mass * (self.par.gravity * s.z + 0.5 * s.v * s.v)
            + 0.5 * self.par.stiffness * d * d
            + 0.5 * self.par.contact_stiffness * s.p * s.p
    }

    fn foot_height(&self) -> f64 {
        let s = &self.state;
        if self.compression(s) > 0.0 { -s.p } else { -self.approach(s.z, s.y) }
    }
}

impl fmi2::Model for Monopod {
    const GUID: &'static str = md::GUID;
    const MODEL_IDENTIFIER: &'static str = md::MODEL_IDENTIFIER;
    const VARIABLES: &'static [Variable] = md::VARIABLES;
    const LOG_CATEGORIES: &'static [&'static str] = md::LOG_CATEGORIES;
    const STATE_VERSION: u32 = 1;

    fn new() -> Self {
        let par = Parameters {
            mass: Real::BodyMass.start(),
            gravity: Real::Gravity.start(),
            stiffness: Real::LegStiffness.start(),
            rest_length: Real::LegRestLength.start(),
            offset: Real::LegOffset.start(),
            contact_stiffness: Real::ContactStiffness.start(),
            contact_damping: Real::ContactDamping.start(),
            initial_height: Real::BodyInitialHeight.start(),
            initial_velocity: Real::BodyInitialVelocity.start(),
            step: Real::SolverStep.start(),
            mode: Integer::ControllerMode.start(),
            spool: Real::ControllerSpool.start(),
            hold_spool: Real::ControllerHoldSpool.start(),
            push: Real::ControllerPush.start(),
            ramp: Real::ControllerRamp.start(),
            charge_pressure: Real::ControllerChargePressure.start(),
        };
        let mut m = Self {
            par,
            rod_position: Real::RodPosition.start(),
            rod_velocity: Real::RodVelocity.start(),
            accumulator_pressure: Real::AccumulatorPressure.start(),
            origin: 0.0,
            state: State { time: 0.0, z: 0.0, v: 0.0, p: 0.0, y: 0.0 },
            ctl: Controller {
                phase: Phase::Flight,
                spool: Ramp::constant(0.0),
                storage: false,
                push_origin: 0.0,
                charged: false,
                hops: 0,
                contact: false,
            },
        };
        m.initialize(0.0);
        m
    }

    fn get_real(&self, vr: u32) -> f64 {
        let Some(var) = Real::from_value_reference(vr) else { return f64::NAN };
        let p = &self.par;
        let s = &self.state;
        match var {
            Real::BodyMass => p.mass,
            Real::Gravity => p.gravity,
            Real::LegStiffness => p.stiffness,
            Real::LegRestLength => p.rest_length,
            Real::LegOffset => p.offset,
            Real::ContactStiffness => p.contact_stiffness,
            Real::ContactDamping => p.contact_damping,
            Real::BodyInitialHeight => p.initial_height,
            Real::BodyInitialVelocity => p.initial_velocity,
            Real::SolverStep => p.step,
            Real::ControllerSpool => p.spool,
            Real::ControllerHoldSpool => p.hold_spool,
            Real::ControllerPush => p.push,
            Real::ControllerRamp => p.ramp,
            Real::ControllerChargePressure => p.charge_pressure,
            Real::RodPosition => self.rod_position,
            Real::RodVelocity => self.rod_velocity,
            Real::AccumulatorPressure => self.accumulator_pressure,
            Real::BodyHeight => s.z,
            Real::BodyVelocity => s.v,
            Real::SpringLength => p.rest_length - self.compression(s),
            Real::SpringForce | Real::ContactForce => self.spring_force(s),
            Real::ContactPenetration => s.p,
            Real::FootHeight => self.foot_height(),
            Real::EnergyMechanical => self.mechanical_energy(),
            Real::SpoolPosition => self.ctl.spool.value(s.time),
        }
    }

    fn get_integer(&self, vr: u32) -> i32 {
        match Integer::from_value_reference(vr) {
            Some(Integer::ControllerMode) => self.par.mode,
            Some(Integer::ControllerPhase) => self.ctl.phase as i32,
            Some(Integer::HopCount) => self.ctl.hops,
            None => 0,
        }
    }

    fn get_boolean(&self, vr: u32) -> bool {
        match Boolean::from_value_reference(vr) {
            Some(Boolean::StorageActive) => self.ctl.storage,
            Some(Boolean::ContactActive) => self.compression(&self.state) > 0.0,
            None => false,
        }
    }

    fn get_string(&self, _vr: u32) -> &str {
        ""
    }

    fn set_real(&mut self, vr: u32, value: f64) {
        let Some(var) = Real::from_value_reference(vr) else { return };
        let p = &mut self.par;
        match var {
            Real::BodyMass => p.mass = value,
            Real::Gravity => p.gravity = value,
            Real::LegStiffness => p.stiffness = value,
            Real::LegRestLength => p.rest_length = value,
            Real::LegOffset => p.offset = value,
            Real::ContactStiffness => p.contact_stiffness = value,
            Real::ContactDamping => p.contact_damping = value,
            Real::BodyInitialHeight => p.initial_height = value,
            Real::BodyInitialVelocity => p.initial_velocity = value,
            Real::SolverStep => p.step = value,
            Real::ControllerSpool => p.spool = value,
            Real::ControllerHoldSpool => p.hold_spool = value,
            Real::ControllerPush => p.push = value,
            Real::ControllerRamp => p.ramp = value,
            Real::ControllerChargePressure => p.charge_pressure = value,
            Real::RodPosition => self.rod_position = value,
            Real::RodVelocity => self.rod_velocity = value,
            Real::AccumulatorPressure => self.accumulator_pressure = value,
            // Outputs: the layer refuses them before they get here.
            Real::BodyHeight
            | Real::BodyVelocity
            | Real::SpringLength
            | Real::SpringForce
            | Real::ContactForce
            | Real::ContactPenetration
            | Real::FootHeight
            | Real::EnergyMechanical
            | Real::SpoolPosition => {}
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) {
        if let Some(Integer::ControllerMode) = Integer::from_value_reference(vr) {
            self.par.mode = value;
        }
    }
    fn set_boolean(&mut self, _vr: u32, _value: bool) {}
    fn set_string(&mut self, _vr: u32, _value: &str) {}

    fn update_initial_values(&mut self, start_time: f64) {
        self.initialize(start_time);
    }

    fn exit_initialization(&mut self, start_time: f64) -> Result<(), String> {
        let problems = self.parameter_problems();
        if !problems.is_empty() {
            return Err(problems.join("; "));
        }
        self.initialize(start_time);
        Ok(())
    }

    fn parameter_problems(&self) -> Vec<String> {
        let p = &self.par;
        let mut problems = Vec::new();
        if p.step * (p.stiffness / p.mass).sqrt() > 0.5 {
            problems.push(format!(
                "solver.step = {} s is too long for the leg spring: h sqrt(k/M) = {:.2} must stay below 0.5",
                p.step,
                p.step * (p.stiffness / p.mass).sqrt()
            ));
        }
        if p.initial_height - self.foot_reach_of_rod() <= 0.0 {
            problems.push("body.initial_height puts the spring's top below the ground".into());
        }
        problems
    }

    fn do_step(&mut self, time: f64, step: f64) -> Result<(), StepFailure> {
        // Internal steps end on the grid origin + k h, the last one on the communication point;
        // an end within 1e-9 h of a grid point snaps onto it (the rule of the IEHA's
        // src/solver/grid.rs). Masters whose points fall on the grid up to rounding (libcosim
        // passes durations computed from integer nanoseconds) take the very same internal
        // steps as one passing exact multiples: results bit-identical, whatever the master.
        const SNAP: f64 = 1e-9;
        let (y0, yd) = (self.rod_position, self.rod_velocity);
        let saved = (self.state, self.ctl.clone());
        let (origin, h) = (self.origin, self.par.step);
        let t_end = time + step;
        let tol = SNAP * h.min(t_end - origin).abs();
        // The rod jumps to the new input at the communication point, then moves linearly.
        let t_comm = self.state.time;
        self.state.y = y0;
        while t_end - self.state.time > tol {
            let t = self.state.time;
            let k = ((t - origin) / h + SNAP).floor() + 1.0;
            let next = origin + k * h;
            let target = if next <= t_end + tol { next } else { t_end };
            let mut s = self.substep(&self.state, target - t, y0 + yd * (target - t_comm));
            s.time = target;
            self.state = s;
            self.control(target);
        }
        let s = self.state;
        if [s.z, s.v, s.p].iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            (self.state, self.ctl) = saved;
            Err(StepFailure { time, reason: "the monopod's state is not finite".into() })
        }
    }

    fn check_restored(&self, _initialized: bool) -> Result<(), String> {
        let s = &self.state;
        if [self.origin, s.time, s.z, s.v, s.p, s.y].iter().all(|x| x.is_finite()) && s.p >= 0.0 {
            Ok(())
        } else {
            Err("the monopod state is not finite, or the ground deformation is negative".into())
        }
    }
}

impl Monopod {
    /// Height of the spring's top below the body at the initial rod position.
    fn foot_reach_of_rod(&self) -> f64 {
        self.par.offset + self.rod_position
    }
}

fmi_export::export_fmi2!(Monopod);
