//! The outputs' time derivatives that fmi2GetRealOutputDerivatives returns
//! (`Ieha::output_rates`), checked against the outputs' own trajectory and against the
//! identities that tie them to other variables: an energy is the integral of its power, the
//! rod force is pA*ScylA - pB*ScylB (2.25), the averaged pump flow is 2*N*Sp*E*f (2.9).

use ieha::model::ieha::state;
use ieha::model::{Ieha, Outputs, Parameters};
use ieha::solver::Method;

/// Every output with its name, for the messages.
fn fields(o: &Outputs) -> [(&'static str, f64); 22] {
    [
        ("rod_position", o.rod_position),
        ("rod_velocity", o.rod_velocity),
        ("rod_force", o.rod_force),
        ("eccentricity", o.eccentricity),
        ("eccentricity_rate", o.eccentricity_rate),
        ("carriage_p_a", o.carriage_p_a),
        ("carriage_p_b", o.carriage_p_b),
        ("pump_flow", o.pump_flow),
        ("cylinder_p_a", o.cylinder_p_a),
        ("cylinder_p_b", o.cylinder_p_b),
        ("distributor_position", o.distributor_position),
        ("accumulator_pressure", o.accumulator_pressure),
        ("accumulator_volume", o.accumulator_volume),
        ("reservoir_volume", o.reservoir_volume),
        ("shaft_power", o.shaft_power),
        ("hydraulic_power", o.hydraulic_power),
        ("friction_power", o.friction_power),
        ("pump_leakage", o.pump_leakage),
        ("piston_pressure", o.piston_pressure),
        ("shaft_energy", o.shaft_energy),
        ("hydraulic_energy", o.hydraulic_energy),
        ("dissipated_energy", o.dissipated_energy),
    ]
}

/// The Fig. 2.9 spool step (-0.95 Emax at t = 0) with `params`.
fn step_response(mut params: Parameters, method: Method, step: f64, tolerance: f64) -> Ieha {
    params.solver.method = method;
    params.solver.step = step;
    params.solver.tolerance = tolerance;
    let mut model = Ieha::new(params, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model
}

#[test]
fn the_output_rates_are_the_slopes_of_the_outputs_trajectory() {
    // The averaged model integrated by RK4 at 20 ns (below the 46 ns its stability allows
    // the carriage pressures' -6e7 1/s; its own error is O(h^4)), the outputs' central
    // difference over +/- 0.2 us around t0 against the rates at t0. The difference's
    // truncation error is d^2/6 of the third derivative: 4e-5 of the slope of an oscillation
    // at 11.4 kHz; the largest seen is 7e-4 (reservoir.volume at 0.3 ms, its vent opening),
    // and 3e-3 of the rate is asked. The absolute floor, 1e-3 of the output's magnitude per
    // second, is 1e6 times the rounding of the difference (2e-16 over 4e-7 s) and covers the
    // outputs that stand still. t0 avoids the dead centres (t = k * 10 ms), where the
    // averaged pump's piston_pressure jumps from one side's pressure to the other's.
    let d = 2e-7;
    for t0 in [0.3e-3, 3e-3, 21e-3] {
        let mut model = step_response(Parameters::table_2_1(), Method::Rk4, 2e-8, 0.0);
        model.advance(t0 - d).unwrap();
        let before = model.outputs();
        model.advance(t0).unwrap();
        let rates = model.output_rates();
        model.advance(t0 + d).unwrap();
        let after = model.outputs();
        let mut checked = 0;
        for (((name, r), (_, y0)), (_, y1)) in fields(&rates).into_iter().zip(fields(&before)).zip(fields(&after)) {
            let slope = (y1 - y0) / (2.0 * d);
            let limit = 3e-3 * r.abs() + 1e-3 * y0.abs().max(y1.abs());
            assert!((slope - r).abs() <= limit, "t = {t0} s, {name}: rate {r:e}, slope of the trajectory {slope:e}");
            if r.abs() > 1e-2 * y0.abs() {
                checked += 1;
            }
        }
        // The step response moves: most outputs change by more than 1 % of themselves per second.
        assert!(checked >= 12, "t = {t0} s: only {checked} outputs moved");
    }
}

/// The identities the rates must keep in `model`'s current state.
fn assert_identities(model: &Ieha, what: &str) {
    let p = &model.params;
    let r = model.output_rates();
    let o = model.outputs();
    let close = |a: f64, b: f64, scale: f64, name: &str| {
        assert!((a - b).abs() <= 1e-6 * scale, "{what}: {name}: {a:e} against {b:e}");
    };
    // The energies are the integrals of the powers.
    close(r.shaft_energy, o.shaft_power, o.shaft_power.abs().max(1e-3), "energy.shaft' = power.shaft");
    close(
        r.hydraulic_energy,
        o.hydraulic_power,
        o.hydraulic_power.abs().max(1e-3),
        "energy.hydraulic' = power.hydraulic",
    );
    // The chambers' pressure rates in the pressure form of Model Exchange, and the force (2.25).
    let mut rates = [0.0; Ieha::CONTINUOUS_STATES];
    model.derivatives(model.time(), &mut rates);
    let (dpa, dpb) = (rates[state::M_A], rates[state::M_B]);
    let pressure_rate = dpa.abs().max(dpb.abs()).max(1e3);
    close(r.cylinder_p_a, dpa, pressure_rate, "cylinder.p_a'");
    close(r.cylinder_p_b, dpb, pressure_rate, "cylinder.p_b'");
    let force = p.cylinder.area_a * dpa - p.cylinder.area_b * dpb;
    close(r.rod_force, force, p.cylinder.area_a * pressure_rate, "rod.force' = ScylA pA' - ScylB pB'");
    // The states' own outputs are their rates.
    assert_eq!(r.rod_position, o.rod_velocity, "{what}: rod.position' = rod.velocity");
    assert_eq!(r.eccentricity, o.eccentricity_rate, "{what}: E' = carriage.velocity");
    assert!(fields(&r).iter().all(|(_, v)| v.is_finite()), "{what}: {r:?}");
}

#[test]
fn the_output_rates_keep_the_identities_of_the_model() {
    for t in [0.2e-3, 5e-3, 0.1] {
        let mut model = step_response(Parameters::table_2_1(), Method::Sdirk2, 1e-3, 1e-3);
        model.advance(t).unwrap();
        assert_identities(&model, &format!("averaged, t = {t} s"));
        // (2.9): |Q| = |2 N Sp E f|, its rate 2 N Sp f E' sign(E).
        let r = model.output_rates();
        let o = model.outputs();
        let pump = &model.params.pump;
        let expected = pump.flow(o.eccentricity_rate) * o.eccentricity.signum();
        // At the stop E' is near 0: the floor is 1e-9 of the flow per second.
        assert!(
            (r.pump_flow - expected).abs() <= 1e-6 * expected.abs() + 1e-9 * o.pump_flow,
            "t = {t}: pump.flow' {:e} against {expected:e}",
            r.pump_flow
        );
    }
    for (name, mut params) in [("per-piston", Parameters::table_2_1()), ("storage", Parameters::table_2_1())] {
        if name == "per-piston" {
            params.model.pump = ieha::model::params::PumpModel::Pistons;
        }
        let mut model = step_response(params, Method::Sdirk2, 1e-3, 1e-3);
        model.inputs.storage_active = name == "storage";
        model.advance(4e-3).unwrap();
        assert_identities(&model, name);
    }
}

#[test]
fn the_output_rates_are_finite_at_a_late_start_time() {
    // At t = 1e12 s the time step of the difference (1e-12..1e-6 s) is below half t's spacing
    // (1.2e-4 s): t + h is t. The rates must stay finite and the states' own outputs exact.
    let mut model = Ieha::new(Parameters::table_2_1(), 1e12);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model.advance(1e12 + 2e-3).unwrap();
    let (r, o) = (model.output_rates(), model.outputs());
    assert!(fields(&r).iter().all(|(_, v)| v.is_finite()), "{r:?}");
    assert_eq!(r.rod_position, o.rod_velocity);
    assert!(r.rod_force.abs() > 0.0);
}
