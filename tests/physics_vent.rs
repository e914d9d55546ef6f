//! The vent orifice (2.41) in every model: the chamber the pump does not feed returns to Ratm
//! through it, so its radius sets the back pressure pB, and at steady free motion the force
//! balance pA*ScylA = pB*ScylB (2.25) sets pA - pB = pB*(ScylB/ScylA - 1). In the averaged
//! model the vent is the whole return path; in the detailed ones it lies in series with the
//! passive distributor's return orifice (`docs/model.md`, "The vent in the detailed models"):
//! 1/K^2 = 1/(Cd_d A_d)^2 + 1/(Cd_v pi r^2)^2.

use ieha::model::distributor::dynamic::Kind;
use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};

/// The default vent and a wider one: a smaller vent, a larger back pressure.
const RADII: [f64; 2] = [1.0e-3, 1.4e-3];

/// The models: the averaged one and each detailed one, with the Fig. 2.9 set (N = 10) and Rp
/// at atmosphere (where the dynamic distributor reaches its stop, 2.6.3.1).
fn models() -> Vec<(&'static str, Parameters)> {
    let mut base = Parameters::fig_2_9();
    base.accumulator.precharge_pressure = 0.0;
    base.accumulator.initial_pressure = 0.0;
    let mut pistons = base.clone();
    pistons.model.pump = PumpModel::Pistons;
    let mut rotary = base.clone();
    rotary.model.dynamic_distributor = true;
    let mut linear = rotary.clone();
    linear.distributor.kind = Kind::Linear;
    vec![("averaged", base), ("per-piston pump", pistons), ("rotary distributor", rotary), ("linear spool", linear)]
}

/// Means of pA, pB [Pa] and the rod speed [m/s] over a revolution after the Fig. 2.9 step
/// X = -0.95*Emax has run for `settle` (chamber A fed, B vented).
fn steady(p: Parameters, settle: f64) -> (f64, f64, f64) {
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model.advance(settle).unwrap();
    let revolution = std::f64::consts::TAU / model.params.pump.speed;
    let n = 40;
    let (mut pa, mut pb, mut v) = (0.0, 0.0, 0.0);
    for k in 1..=n {
        model.advance(settle + k as f64 * revolution / n as f64).unwrap();
        let o = model.outputs();
        (pa, pb, v) = (pa + o.cylinder_p_a / n as f64, pb + o.cylinder_p_b / n as f64, v + o.rod_velocity / n as f64);
    }
    (pa, pb, v)
}

#[test]
fn the_vent_radius_sets_the_back_pressure_in_every_model() {
    for (name, params) in models() {
        let mut differences = Vec::new();
        for radius in RADII {
            let mut p = params.clone();
            p.cylinder.vent_radius = radius;
            let (pa, pb, v) = steady(p.clone(), 0.1);
            let cyl = &p.cylinder;
            // What leaves chamber B: its shrinking volume and the leak from A.
            let q = cyl.area_b * v + cyl.leakage_coefficient * (pa - pb);
            // The return path's Cd*A: the vent alone, or after the distributor's return
            // orifice (fully open at steady state).
            let vent = cyl.vent_discharge_coefficient * std::f64::consts::PI * radius * radius;
            let path = if params.model.is_averaged() {
                vent
            } else {
                let orifice = p.distributor.discharge_coefficient * p.distributor.full_area.cylinder_b_to_atm;
                1.0 / (1.0 / vent.powi(2) + 1.0 / orifice.powi(2)).sqrt()
            };
            // (2.41) turned around: pB = rho/2 (Q/(Cd A))^2, here through the model's
            // laminar transition, w = dp/(dp^2 + pt^2)^(1/4) = Q/(Cd A sqrt(2/rho)) inverted.
            let (w, pt) = (q / (path * (2.0 / p.fluid.density).sqrt()), p.fluid.transition_pressure);
            let expected_pb = w * ((w * w + (w.powi(4) + 4.0 * pt * pt).sqrt()) / 2.0).sqrt();
            println!(
                "{name}, r = {:.1} mm: pA - pB = {:.4} bar, pB = {:.4} bar against {:.4} bar, v = {:.3} cm/s",
                radius * 1e3,
                (pa - pb) / 1e5,
                pb / 1e5,
                expected_pb / 1e5,
                v * 1e2
            );
            assert!((pb / expected_pb - 1.0).abs() < 0.005, "{name}, r = {radius}: pB {pb} against {expected_pb}");
            // Steady free motion: pA*ScylA = pB*ScylB.
            let balance = pb * cyl.area_b / cyl.area_a;
            assert!((pa / balance - 1.0).abs() < 0.005, "{name}, r = {radius}: pA {pa} against {balance}");
            differences.push(pa - pb);
        }
        // The smaller vent holds the larger pressure difference, by the law's ratio.
        assert!(differences[0] > 2.0 * differences[1], "{name}: {differences:?}");
    }
}
