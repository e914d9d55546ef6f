//! The chambers' relief valves (`cylinder.rs`: Q = g*(p - p_relief) to Ratm above the
//! cracking pressure) in a run: the pump drives the rod into its end stop and keeps
//! delivering, so chamber A's pressure rises until its relief valve takes the pump's flow.
//! Without the valve it would rise without bound (the pump is a flow source).

use ieha::model::{Ieha, Parameters};

#[test]
fn the_relief_valve_caps_a_chamber_held_at_the_end_stop() {
    let mut p = Parameters::table_2_1();
    let half = 0.5 * p.cylinder.stroke;
    p.cylinder.initial_position = half - 2e-3; // 2 mm from the stop: there in 0.05 s
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    let (mut peak, mut course) = (0.0f64, Vec::new());
    for k in 1..=600 {
        model.advance(k as f64 * 1e-3).unwrap();
        let o = model.outputs();
        peak = peak.max(o.cylinder_p_a);
        course.push(o);
    }
    let c = &model.params.cylinder;
    let last = &course[course.len() - 1];
    assert!(last.rod_position > half - 1e-3 && last.rod_velocity.abs() < 1e-6, "the rod rests at the stop");
    // At rest the pump's flow leaves chamber A through the leakage k*(pA - pB) and the
    // relief valve g*(pA - p_relief): pA = (Q + k*pB + g*p_relief)/(g + k), 9 bar above the
    // cracking pressure at the defaults. Tolerance: the solver's, 1e-3 of the chambers'
    // 1 bar scale (100 Pa); the valve's time constant V*/(beta*g) is 17 ms, the run holds
    // the stop for 0.3 s after cracking.
    let (g, k) = (c.relief_gain, c.leakage_coefficient);
    let expected = (last.pump_flow + k * last.cylinder_p_b + g * c.relief_pressure) / (g + k);
    println!("pA {:.6e} Pa, expected {expected:.6e} Pa, peak {peak:.6e} Pa", last.cylinder_p_a);
    assert!(expected > c.relief_pressure + 5e5);
    assert!((last.cylinder_p_a - expected).abs() < 100.0, "pA {} Pa, the valve's law {expected} Pa", last.cylinder_p_a);
    // Capped: the pressure never went beyond that level on the way (the valve opens as it
    // rises; the rod's impact on the stop rings below it).
    assert!(peak < expected + 100.0, "peak {peak} Pa above the capped {expected} Pa");
}
