//! The dynamic passive distributor in the circuit (issue 4, item 4; thesis 2.6.3, Fig. 2.20):
//! its motion delays the flow to the cylinder, and it cannot switch the right way when
//! Rp's pressure is above the working pressure (2.6.3.1).

use ieha::model::passive_distributor::{Kind, OpeningLaw};
use ieha::model::{Ieha, Outputs, Parameters};

fn dynamic(kind: Kind, law: OpeningLaw, rp_pressure: f64) -> Parameters {
    let mut p = Parameters::table_2_1();
    p.model.dynamic_distributor = true;
    p.distributor.kind = kind;
    p.distributor.opening_law = law;
    p.accumulator.precharge_pressure = rp_pressure.min(p.accumulator.precharge_pressure);
    p.accumulator.initial_pressure = rp_pressure;
    p
}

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
    // Fig. 2.20: about 20 ms, the time the pump takes to fill the butterfly's swept volume
    // D*theta_s (0.29 cm3) with 18.7 cm3/s, less what passes the opening orifices.
    assert!((10e-3..35e-3).contains(&arrival), "{arrival} s");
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
