//! The dynamic passive distributor in the circuit (thesis 2.6.3, Fig. 2.20):
//! its motion delays the flow to the cylinder, and it cannot switch the right way when
//! Rp's pressure is above the working pressure (2.6.3.1).

use ieha::model::distributor::dynamic::{Kind, OpeningLaw};
use ieha::model::state::Layout;
use ieha::model::{Ieha, Outputs, Parameters};
use ieha::solver::Method;

fn dynamic(kind: Kind, law: OpeningLaw, rp_pressure: f64) -> Parameters {
    let mut p = Parameters::table_2_1();
    p.model.dynamic_distributor = true;
    p.distributor.kind = kind;
    p.distributor.opening_law = law;
    p.accumulator.precharge_pressure = rp_pressure.min(p.accumulator.precharge_pressure);
    p.accumulator.initial_pressure = rp_pressure;
    p
}

/// docs/model.md, Fig. 2.20: the rotary distributor "at its stop after 16.8 ms" (tests/README.md).
const FIG_2_20_ARRIVAL: f64 = 16.8e-3;

/// The Fig. 2.9/2.20 step X = -0.95*Emax, outputs every `dt` until `t_end`.
fn step(p: Parameters, t_end: f64, dt: f64) -> (Ieha, Vec<(f64, Outputs)>) {
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    let n = (t_end / dt).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 1..=n {
        model.advance(k as f64 * dt).unwrap();
        out.push((model.time(), model.outputs()));
    }
    (model, out)
}

#[test]
fn with_rp_at_atmosphere_the_cylinder_gets_the_flow_once_the_distributor_has_moved() {
    let (model, run) = step(dynamic(Kind::Rotary, OpeningLaw::Circular, 0.0), 0.15, 2e-4);
    let p = &model.params;
    // X < 0: the distributor goes to -1 (chamber A fed). When does it get there?
    let arrival = run.iter().find(|(_, o)| o.distributor_position < -0.99).map(|(t, _)| *t).expect("never switched");
    println!("the distributor reaches its stop at {:.1} ms", arrival * 1e3);
    // Fig. 2.20: about 20 ms (read off the thesis' plot), the time the pump takes to fill the
    // butterfly's swept volume D*theta_s (0.29 cm3) with 18.7 cm3/s, less what passes the
    // opening orifices.
    assert!((10e-3..35e-3).contains(&arrival), "{arrival} s");
    // What docs/model.md quotes: the first 0.2 ms sample at the stop, as
    // examples/thesis_figures.py finds it on the same samples (half a sample: float times).
    assert!(
        (arrival - FIG_2_20_ARRIVAL).abs() < 1e-4,
        "at the stop after {arrival} s, docs/model.md quotes {FIG_2_20_ARRIVAL} s"
    );
    // Meanwhile the cylinder gets only part of the pump's flow (the rest moves the
    // butterfly): the rod's displaced volume lags the pumped volume by about D*theta_s.
    let swept = p.distributor.butterfly.displacement * p.distributor.butterfly.stroke;
    let (mut pumped, mut t_prev) = (0.0, 0.0);
    for (t, o) in &run {
        if *t > arrival {
            break;
        }
        pumped += o.pump_flow * (t - t_prev);
        t_prev = *t;
    }
    let at_arrival = &run.iter().find(|(t, _)| *t >= arrival).unwrap().1;
    let into_cylinder = (at_arrival.rod_position - p.cylinder.initial_position) * p.cylinder.area_a;
    let lag = pumped - into_cylinder;
    println!(
        "pumped {:.3} cm3, into the cylinder {:.3} cm3, swept {:.3} cm3",
        pumped * 1e6,
        into_cylinder * 1e6,
        swept * 1e6
    );
    assert!((lag / swept - 1.0).abs() < 0.25, "lag {lag:e} against the swept volume {swept:e}");
    // Afterwards all the flow (less leaks) reaches chamber A: the rod runs at Q/ScylA.
    let end = &run.last().unwrap().1;
    assert!((end.rod_velocity * p.cylinder.area_a / end.pump_flow - 1.0).abs() < 0.03, "{end:?}");
}

#[test]
fn with_rp_above_the_working_pressure_the_distributor_does_not_reach_its_stop() {
    // 2.6.3.1: fed at its stop, the butterfly is held by the pump's pressure rise only while
    // the cylinder's pressure exceeds Rp's; a free rod needs a fraction of a bar, Table
    // 2.1's Rp has 10. The butterfly leaves the stop and throttles, and the pump adds almost
    // nothing: its two lines sit near the same pressure.
    let (_, run) = step(dynamic(Kind::Rotary, OpeningLaw::Circular, 10e5), 0.1, 1e-3);
    let end = &run.last().unwrap().1;
    println!("distributor at {:.3}, piston side pressures", end.distributor_position);
    assert!(end.distributor_position > -0.9 && end.distributor_position < 0.0, "{}", end.distributor_position);
    // Compare: Rp at atmosphere, the same step ends at the stop.
    let (_, run) = step(dynamic(Kind::Rotary, OpeningLaw::Circular, 0.0), 0.1, 1e-3);
    assert!(run.last().unwrap().1.distributor_position < -0.99);
}

#[test]
fn the_distributor_reaches_its_stop_at_every_tolerance() {
    // At tolerances 3e-3 to 6e-3 the butterfly reaches its stop at 23 rad/s inside pieces
    // where the stop's damper engages over 0.1 mrad, a curvature the line search cannot
    // follow (`Newton::undamped` gets through it).
    // SDIRK3 (solver.method = 2) shares the Newton solver: it must get there too.
    let sdirk3 = [1e-3, 3e-3, 1e-2].map(|tolerance| (Method::Sdirk3, tolerance));
    let sdirk2 = [1e-3, 2e-3, 3e-3, 4e-3, 5e-3, 6e-3, 1e-2].map(|tolerance| (Method::Sdirk2, tolerance));
    for kind in [Kind::Rotary, Kind::Linear] {
        for (method, tolerance) in sdirk2.into_iter().chain(sdirk3) {
            let mut p = dynamic(kind, OpeningLaw::Circular, 0.0);
            (p.solver.method, p.solver.tolerance) = (method, tolerance);
            let (model, run) = step(p, 0.1, 1e-3);
            let end = &run.last().unwrap().1;
            assert!(
                end.distributor_position < -0.99,
                "{kind:?}, {method:?} at {tolerance}: {}",
                end.distributor_position
            );
            let failures = model.solver_stats().method.newton_failures;
            println!(
                "{kind:?}, {method:?}, tolerance {tolerance}: {failures} failed Newton solves (each retried in halves)"
            );
        }
    }
}

#[test]
fn every_opening_law_and_the_linear_spool_switch_the_distributor() {
    // The laws (2.64)-(2.68) open at different rates, so the switch takes different times;
    // the linear spool has the characteristics of the butterfly (2.6.3.1) and moves alike.
    let mut arrivals = Vec::new();
    for (kind, law) in [
        (Kind::Rotary, OpeningLaw::Circular),
        (Kind::Rotary, OpeningLaw::Rectangular),
        (Kind::Rotary, OpeningLaw::Triangular),
        (Kind::Linear, OpeningLaw::Circular),
    ] {
        let (_, run) = step(dynamic(kind, law, 0.0), 0.06, 2e-4);
        let arrival = run.iter().find(|(_, o)| o.distributor_position < -0.99).map(|(t, _)| *t);
        println!("{kind:?} {law:?}: at the stop after {:?} ms", arrival.map(|t| t * 1e3));
        arrivals.push(arrival.expect("never switched"));
    }
    assert!((arrivals[3] / arrivals[0] - 1.0).abs() < 0.01, "linear {} vs rotary {}", arrivals[3], arrivals[0]);
    // The triangular law opens fastest near closed, so the cylinder takes flow earlier and
    // less is left to move the butterfly: it arrives last; the circular law first.
    assert!(arrivals[0] <= arrivals[1] && arrivals[1] <= arrivals[2], "{arrivals:?}");
}

#[test]
fn in_storage_the_bypassed_distributor_is_held_and_the_pump_charges_rp() {
    // Storage (circuit/detailed/mod.rs, "Storage", reconstructed): the active distributor bypasses
    // the passive one, whose butterfly/spool is held by a viscous lock. Left free, the
    // reversed line pressures would throw it into its far stop at about 300 rad/s, and no
    // step gets through that. Table 2.1's Rp (10 bar), the Fig. 2.9 step.
    for kind in [Kind::Rotary, Kind::Linear] {
        let (mut model, _) = step(dynamic(kind, OpeningLaw::Circular, 10e5), 0.1, 1e-3);
        model.inputs.storage_active = true;
        let start = (model.time(), model.outputs());
        let spool_at_switch = model.state()[Layout::SPOOL];
        let (mut fastest, mut rp_max) = (0.0_f64, start.1.accumulator_pressure);
        for k in 1..=200 {
            model.advance(0.1 + k as f64 * 1e-3).unwrap_or_else(|e| panic!("{kind:?}, storage step {k}: {e:?}"));
            fastest = fastest.max(model.state()[Layout::SPOOL_RATE].abs());
            rp_max = rp_max.max(model.outputs().accumulator_pressure);
        }
        let end = (model.time(), model.outputs());
        // Held: the line pressures, which lie between Ratm's and Rp's (plus the orifices'
        // drops at this flow, under 0.1 bar), drive it at no more than D*dp/c through the lock.
        let d = &model.params.distributor;
        let a = d.actuator();
        let creep = a.displacement * (rp_max + 0.1e5) / (a.damping + d.storage_lock_damping());
        println!(
            "{kind:?}: fastest {fastest:.3e} (creep bound {creep:.3e}), Rp {:.2} -> {:.2} bar",
            start.1.accumulator_pressure / 1e5,
            end.1.accumulator_pressure / 1e5
        );
        assert!(fastest <= creep, "{kind:?}: {fastest} > {creep}");
        // Rp takes the displacement flow 2*N*Sp*|E|*f (2.9) of the averaged pump, less what
        // the creeping butterfly's chamber swallows (D*|d theta|/dt) and the distributor's
        // gap leak (3.4): 97 % efficiency at 50 bar, so under 1 % at 10 bar.
        let span = end.0 - start.0;
        let charged = (end.1.accumulator_volume - start.1.accumulator_volume) / span;
        let swallowed = a.displacement * (model.state()[Layout::SPOOL] - spool_at_switch).abs() / span;
        let displaced = model.params.pump.flow(end.1.eccentricity).abs();
        let leak = (displaced - swallowed - charged) / displaced;
        println!(
            "{kind:?}: Rp takes {charged:.4e} m3/s of {displaced:.4e}, the butterfly {swallowed:.3e}: {:.2} % leak",
            leak * 100.0
        );
        assert!((0.0..0.01).contains(&leak), "{kind:?}: leak {leak}");
        assert!(end.1.accumulator_pressure > start.1.accumulator_pressure);
        // Back to normal: the butterfly is free again and every step succeeds.
        model.inputs.storage_active = false;
        for k in 1..=100 {
            model.advance(0.3 + k as f64 * 1e-3).unwrap_or_else(|e| panic!("{kind:?}, normal step {k}: {e:?}"));
        }
        assert!(model.outputs().rod_velocity > 0.0);
    }
}
