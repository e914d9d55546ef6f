//! Energy storage, fluid and energy accounting, and the kinematic coupling, checked against
//! the equations: the polytropic law, the conservation of fluid volume, the balance of
//! energy, and the force of the same motion imposed by a host.

use ieha::model::load::LoadMode;
use ieha::model::{Ieha, Outputs, Parameters};

const P_ATM: f64 = 101_325.0;

/// Runs `model` to `t_end` in communication steps of `h`, calling `each` after every step.
fn run(model: &mut Ieha, t_end: f64, h: f64, mut each: impl FnMut(&Ieha)) {
    let steps = ((t_end - model.time()) / h).round() as usize;
    let t0 = model.time();
    for k in 1..=steps {
        model.advance(t0 + k as f64 * h).unwrap();
        each(model);
    }
}

/// Liquid held by the cylinder chambers, at atmospheric density: V*h(p) each (1 + p/beta
/// far above vacuum, `Fluid::content`).
fn cylinder_fluid(model: &Ieha) -> f64 {
    let (p, o) = (&model.params, model.outputs());
    let (va, vb) = p.cylinder.chamber_volumes(o.rod_position);
    va * p.fluid.content(o.cylinder_p_a).0 + vb * p.fluid.content(o.cylinder_p_b).0
}

/// All the fluid of the power circuit: Rp, Ratm and the cylinder.
fn total_fluid(model: &Ieha) -> f64 {
    let o = model.outputs();
    o.accumulator_volume + o.reservoir_volume + cylinder_fluid(model)
}

#[test]
fn storage_mode_holds_the_rod_and_charges_rp_by_the_polytropic_law() {
    let mut model = Ieha::new(Parameters::table_2_1(), 0.0);
    model.inputs.storage_active = true;
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    let start = model.outputs();
    let mut moved = 0.0; // the integral of the pump flow, by the trapezoidal rule
    let mut last_flow = start.pump_flow;
    let h = 1e-4;
    run(&mut model, 1.0, h, |m| {
        let flow = m.outputs().pump_flow;
        moved += 0.5 * (flow + last_flow) * h;
        last_flow = flow;
    });
    let end = model.outputs();
    // The active distributor cuts the cylinder off: no flow in, the rod does not move.
    assert_eq!((end.rod_position, end.rod_velocity), (start.rod_position, start.rod_velocity));
    assert_eq!(end.distributor_position, 0.0);
    // All the pump's flow, |2*N*Sp*E*f| (2.9), went from Ratm into Rp. The trapezoidal sum
    // over 0.1 ms misses part of the 1 ms carriage transient only: 1e-3 of the volume.
    let a = &model.params.accumulator;
    let gained = end.accumulator_volume - start.accumulator_volume;
    assert!((gained / moved - 1.0).abs() < 1e-3, "{gained:e} vs {moved:e}");
    assert!((start.reservoir_volume - end.reservoir_volume - gained).abs() < 1e-12 * a.gas_volume);
    // (p + p_atm)*(V0 - Vf)^n is the same before and after: the polytropic gas law.
    let invariant = |o: &Outputs| {
        (o.accumulator_pressure + P_ATM) * (a.gas_volume - o.accumulator_volume).powf(a.polytropic_exponent)
    };
    assert!((invariant(&end) / invariant(&start) - 1.0).abs() < 1e-12);
    assert!(end.accumulator_pressure > 1.5 * start.accumulator_pressure, "{} Pa", end.accumulator_pressure);
    // The shaft does the charging: |Q|*p_Rp plus the pistons' friction, and its energy is
    // what the gas now holds plus what friction took (the only loss with the rod held).
    let q = end.pump_flow;
    assert!(end.friction_power > 0.0);
    assert!(((end.shaft_power - end.friction_power) / (q * end.accumulator_pressure) - 1.0).abs() < 1e-12);
    let stored = a.stored_energy(start.accumulator_volume, end.accumulator_volume, P_ATM);
    let expected = stored + end.dissipated_energy;
    assert!((end.shaft_energy / expected - 1.0).abs() < 1e-9, "{} J vs {expected} J", end.shaft_energy);
    assert_eq!(end.hydraulic_energy, 0.0);
}

/// A cycle through every path of the power circuit: A fed, B fed, storage, A fed again,
/// with a load force, friction and a wall. Calls `each` at every 1 ms.
fn cycle(params: Parameters, mut each: impl FnMut(&Ieha)) -> Ieha {
    let mut model = Ieha::new(params, 0.0);
    let e_max = model.params.carriage.e_max;
    model.inputs.load_force = 20.0;
    for (spool, storage, duration) in [(-0.9, false, 0.3), (0.7, false, 0.4), (0.8, true, 0.2), (-0.5, false, 0.3)] {
        model.inputs.spool_position = spool * e_max;
        model.inputs.storage_active = storage;
        let t_end = model.time() + duration;
        run(&mut model, t_end, 1e-3, &mut each);
    }
    model
}

fn cycle_parameters() -> Parameters {
    let mut p = Parameters::table_2_1();
    p.load.viscous_friction = 50.0;
    p.load.coulomb_friction = 5.0;
    p.load.wall_position = 0.01;
    // A well-damped wall, so that its loss is large enough for the energy balance to see.
    p.load.wall = ieha::model::hard_stop::HardStop::new(5000.0, 500.0);
    p
}

#[test]
fn fluid_volume_is_conserved_across_rp_ratm_and_the_cylinder() {
    // The largest drift of the total over the cycle, and the fluid the pump moved.
    let drift = |tolerance: f64| {
        let mut p = cycle_parameters();
        p.solver.tolerance = tolerance;
        let initial = total_fluid(&Ieha::new(p.clone(), 0.0));
        let (mut worst, mut through_pump) = (0.0f64, 0.0);
        let model = cycle(p, |m| {
            worst = worst.max((total_fluid(m) - initial).abs());
            through_pump += m.outputs().pump_flow * 1e-3;
        });
        let o = model.outputs();
        assert!(o.accumulator_volume > 0.0 && o.reservoir_volume > 0.0);
        (worst, through_pump)
    };
    // Every flow leaves one volume and enters another in the same equation; what is left
    // is the integrator's error on V(Y)*h(p), nonlinear in the states (a Runge-Kutta method
    // keeps linear invariants only), largest where a chamber dips towards vacuum at the
    // reversal and h bends. An integration error shrinks with the tolerance; a flow left
    // out of the account would not. Measured: 2.3e-5 of the moved fluid at 1e-3, 9e-7 at 1e-5.
    let (coarse, moved) = drift(1e-3);
    let (fine, _) = drift(1e-5);
    println!("fluid drift {coarse:e} m3 at tolerance 1e-3, {fine:e} m3 at 1e-5, for {moved:e} m3 through the pump");
    assert!(moved > 10e-6, "the cycle moved {moved:e} m3");
    assert!(coarse < 1e-4 * moved, "drift {coarse:e} m3 for {moved:e} m3 moved");
    assert!(fine < 0.1 * coarse, "the drift does not shrink with the tolerance: {fine:e} against {coarse:e}");
    assert!(fine < 2e-6 * moved);
}

/// Energy held in the state: the gas of Rp, the compressed oil of the cylinder chambers,
/// the moving mass, the springs of the wall and the end stops.
fn stored_energy(model: &Ieha, initial_accumulator_volume: f64) -> f64 {
    let (p, o) = (&model.params, model.outputs());
    let beta = p.fluid.bulk_modulus;
    let (va, vb) = p.cylinder.chamber_volumes(o.rod_position);
    let half = 0.5 * p.cylinder.stroke;
    p.accumulator.stored_energy(initial_accumulator_volume, o.accumulator_volume, P_ATM)
        + va * o.cylinder_p_a.powi(2) / (2.0 * beta)
        + vb * o.cylinder_p_b.powi(2) / (2.0 * beta)
        + 0.5 * p.load.mass * o.rod_velocity.powi(2)
        + p.load.wall.stored_energy(o.rod_position, f64::NEG_INFINITY, p.load.wall_position)
        + p.cylinder.stop.stored_energy(o.rod_position, -half, half)
}

#[test]
fn shaft_energy_is_work_on_the_load_plus_losses_plus_stored_energy() {
    let p = cycle_parameters();
    let start = Ieha::new(p.clone(), 0.0);
    let v0 = start.outputs().accumulator_volume;
    let (y0, e0) = (start.outputs().rod_position, stored_energy(&start, v0));
    let (mut wall_hit, mut p_max) = (false, 0.0f64);
    let mut throughput = 0.0; // the energy that went through the pump in either direction
    let model = cycle(p, |m| {
        let o = m.outputs();
        p_max = p_max.max(o.cylinder_p_a.abs()).max(o.cylinder_p_b.abs());
        wall_hit |= o.rod_position > m.params.load.wall_position;
        throughput += o.shaft_power.abs() * 1e-3;
    });
    let o = model.outputs();
    let work_on_load = model.inputs.load_force * (o.rod_position - y0);
    let balance = o.shaft_energy - (work_on_load + o.dissipated_energy + stored_energy(&model, v0) - e0);
    // The equations conserve energy up to the compressibility term p^2/(2*beta)*dV/dt of a
    // linear bulk modulus, at most p_max/(2*beta) of the energy through the chambers, and
    // the integration error (1e-4 of the throughput at tolerance 1e-3). A missing term
    // cannot hide in that: leaving out the wall's damper, the smallest loss here, gives an
    // imbalance ten times the tolerance.
    println!(
        "energy imbalance {balance:e} J of {throughput:e} J; dissipated {:e} J; p_max {p_max:e} Pa",
        o.dissipated_energy
    );
    assert!(wall_hit, "the cycle must reach the wall");
    assert!(o.dissipated_energy > 0.05 * throughput);
    let tolerance = (p_max / (2.0 * model.params.fluid.bulk_modulus) + 1e-4) * throughput;
    assert!(balance.abs() < tolerance, "imbalance {balance:e} J of {throughput:e} J");
}

#[test]
fn a_charged_accumulator_supplies_its_pressure_and_cuts_the_shaft_power() {
    // Fig. 4.11: Rp charged to about 29 bar supplies about 67 % of the pressure the motion
    // needs. The 67 % is an input here: a resistive (viscous) load sized so that the motion
    // needs pA = 29 bar / 0.67 = 43 bar in chamber A
    // at the steady speed Q/ScylA of (2.9); a constant force would back-drive the rod at
    // the start, before the pump has built any pressure.
    let mut p = Parameters::table_2_1();
    p.accumulator.precharge_pressure = 20e5;
    p.accumulator.gas_volume = 1e-3; // large enough to stay near 29 bar over the run
    p.accumulator.initial_pressure = 29e5;
    let working = 29e5 / 0.67;
    let c = &p.cylinder;
    // The steady speed (2.9) less the leakage to chamber B, and the vent's back-pressure
    // on chamber B from (2.41) turned around (the leakage is 2 % of the flow: the pressure
    // of B is taken at the speed without it).
    let flow = p.pump.flow(0.95 * p.carriage.e_max);
    let vent_area = std::f64::consts::PI * c.vent_radius.powi(2);
    let p_b = 0.5 * p.fluid.density * (c.area_b * flow / c.area_a / (c.vent_discharge_coefficient * vent_area)).powi(2);
    let speed = (flow - c.leakage_coefficient * (working - p_b)) / c.area_a;
    p.load.viscous_friction = (working * c.area_a - p_b * c.area_b) / speed;
    // Each run records, at every 1 ms point, Rp's pressure and the volume the pump has drawn
    // (rectangle rule on the pump flow).
    let steady = |params: Parameters| {
        let mut model = Ieha::new(params, 0.0);
        model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
        let (mut drawn, mut course) = (0.0, Vec::new());
        run(&mut model, 0.5, 1e-3, |m| {
            let o = m.outputs();
            drawn += 1e-3 * o.pump_flow;
            course.push((drawn, o.accumulator_pressure));
        });
        (model.outputs(), course)
    };
    let accumulator = p.accumulator.clone();
    let p_atm = p.fluid.atmospheric_pressure;
    let (charged, course) = steady(p.clone());
    let mut flat = p;
    flat.accumulator.precharge_pressure = 0.0;
    flat.accumulator.initial_pressure = 0.0;
    let (uncharged, _) = steady(flat);
    // Rp's pressure course: the pump draws its whole flow from Rp, so Rp is at the gas law's
    // pressure of its initial fluid less what the pump drew, at every point. Neither the
    // working pressure nor the 67 % fixes it. Tolerance: the rectangle rule's error, at most
    // one step's flow (1 ms x Q) in the drawn volume, carried through the gas law.
    let initial_fluid = accumulator.fluid_volume(accumulator.initial_pressure, p_atm);
    for &(drawn, pressure) in &course {
        let expected = accumulator.pressure(initial_fluid - drawn, p_atm);
        let slack = accumulator.pressure(initial_fluid - drawn - 1e-3 * flow, p_atm) - expected;
        assert!((pressure - expected).abs() <= slack.abs(), "Rp {pressure} Pa, the gas law {expected} Pa");
    }
    let (drawn, last) = course[course.len() - 1];
    assert!(last < 0.99 * accumulator.initial_pressure, "the run draws Rp down: {last} Pa after {drawn} m3");
    // The same motion: the averaged pump is a flow source, whatever its intake pressure.
    assert!((charged.rod_velocity / uncharged.rod_velocity - 1.0).abs() < 1e-6);
    assert!((charged.cylinder_p_a / working - 1.0).abs() < 0.01, "pA = {} Pa", charged.cylinder_p_a);
    // Hydraulic shaft power |Q|*(pA - pRp) against |Q|*pA: the accumulator's share of the
    // pressure. The pistons' friction grows with the intake pressure too (chapter 3's
    // balance) and takes back part of the saving.
    let hydraulic = |o: &Outputs| o.shaft_power - o.friction_power;
    let share = 1.0 - hydraulic(&charged) / hydraulic(&uncharged);
    let expected = charged.accumulator_pressure / charged.cylinder_p_a;
    assert!((share - expected).abs() < 1e-9, "{share} vs {expected}");
    let saving = 1.0 - charged.shaft_power / uncharged.shaft_power;
    println!(
        "Rp at {:.1} bar supplies {:.1} % of the {:.1} bar working pressure; with the pistons' friction ({:.1} W against {:.1} W) the shaft saves {:.1} %",
        charged.accumulator_pressure / 1e5,
        share * 100.0,
        charged.cylinder_p_a / 1e5,
        charged.friction_power,
        uncharged.friction_power,
        saving * 100.0
    );
    // Not a result: the working pressure was chosen as 29 bar / 0.67, so this only says the
    // load built the pressure it was sized for (pA within 1 %, above) while Rp ran down.
    assert!((share - 0.67).abs() < 0.02, "the accumulator supplies {:.1} % of the pressure", share * 100.0);
    assert!(saving > 0.0 && saving < share && charged.friction_power > uncharged.friction_power);
}

#[test]
fn an_empty_accumulator_hands_the_intake_over_to_ratm() {
    let mut p = Parameters::table_2_1();
    p.accumulator.gas_volume = 2e-6; // a 2 cm3 accumulator empties in a fraction of a second
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    let initial = total_fluid(&model);
    run(&mut model, 0.5, 1e-3, |_| {});
    let o = model.outputs();
    assert_eq!(o.accumulator_volume, 0.0);
    let drift = total_fluid(&model) - initial;
    assert!(drift.abs() < 1e-12, "fluid is still conserved (drift {drift:e}, initial {initial:e})");
    // The pump now lifts from atmospheric pressure: its shaft power is |Q|*pA (and friction).
    assert!(((o.shaft_power - o.friction_power) / (o.pump_flow * o.cylinder_p_a) - 1.0).abs() < 1e-9);
    assert!(o.rod_velocity > 0.0);
}

#[test]
fn a_kinematic_run_driven_by_a_mass_run_reproduces_its_force() {
    let mut p = Parameters::table_2_1();
    p.load.viscous_friction = 200.0;
    let h = 1e-3;
    let command = |m: &mut Ieha| {
        let t = m.time();
        m.inputs.spool_position = 0.8 * m.params.carriage.e_max * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
        m.inputs.load_force = 30.0;
    };
    // The mass run: its rod positions and velocities at the communication points.
    let mut mass = Ieha::new(p.clone(), 0.0);
    let mut trace = vec![(mass.outputs().rod_position, mass.outputs().rod_velocity, mass.outputs().rod_force)];
    for k in 1..=500 {
        command(&mut mass);
        mass.advance(k as f64 * h).unwrap();
        let o = mass.outputs();
        trace.push((o.rod_position, o.rod_velocity, o.rod_force));
    }
    // The kinematic run: a host sets the position at the start of each step and the mean
    // velocity over it, the secant a multibody solver knows after its own step.
    p.load.mode = LoadMode::Kinematic;
    let mut kinematic = Ieha::new(p, 0.0);
    let (mut worst, mut square_sum): (f64, f64) = (0.0, 0.0);
    let peak = trace.iter().map(|s| s.2.abs()).fold(0.0, f64::max);
    for k in 1..=500 {
        command(&mut kinematic);
        kinematic.inputs.load_position = trace[k - 1].0;
        kinematic.inputs.load_velocity = (trace[k].0 - trace[k - 1].0) / h;
        kinematic.advance(k as f64 * h).unwrap();
        let f = kinematic.outputs().rod_force;
        // The first 20 ms: both runs start from the same rest, the error is zero anyway.
        if k > 20 {
            worst = worst.max((f - trace[k].2).abs());
            square_sum += (f - trace[k].2).powi(2);
        }
    }
    let rms = (square_sum / 480.0).sqrt();
    println!("kinematic force error: worst {worst:.3} N, rms {rms:.3} N, peak force {peak:.1} N");
    assert!(peak > 30.0, "peak force {peak} N");
    // Within 1 %. The worst case is the step where the distributor switches (the
    // spool crosses zero at 0.25 s); elsewhere the error is the O(h^2) of the host's
    // piecewise-linear motion, a few tenths of a percent.
    assert!(worst < 0.01 * peak, "worst force error {worst} N of a {peak} N peak");
    assert!(rms < 0.003 * peak, "rms force error {rms} N of a {peak} N peak");
}
