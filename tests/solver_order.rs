//! The implicit methods reach their orders on the IEHA itself, not only on test equations:
//! SDIRK2 second, SDIRK3 third, on the smooth part of the Fig. 2.9 step response (the rod
//! accelerating on its oil spring, 5 to 20 ms). The first millisecond is not smooth (the
//! spool's step, the carriage chamber near 0 bar): there both fall to about first order.

use ieha::model::{Ieha, Parameters};
use ieha::solver::{Method, OdeSystem};

const START: f64 = 5e-3;
const END: f64 = 20e-3;

/// The Fig. 2.9 step from rest to START, finely (SDIRK2 on a 0.1 us grid, no error control).
fn state_at_start() -> Vec<f64> {
    let mut params = Parameters::table_2_1();
    (params.solver.step, params.solver.tolerance) = (1e-7, 0.0);
    let mut model = Ieha::new(params, 0.0);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model.advance(START).unwrap();
    let mut all = vec![0.0; model.state().len() + model.quadratures().len()];
    model.continuous_states(&mut all);
    all
}

/// The states at END, each over its scale, from `start` at START with `method` on a fixed grid `h`.
fn run(start: &[f64], method: Method, h: f64) -> Vec<f64> {
    let mut params = Parameters::table_2_1();
    (params.solver.method, params.solver.step, params.solver.tolerance) = (method, h, 0.0);
    let mut model = Ieha::new(params, START);
    model.inputs.spool_position = -0.95 * model.params.carriage.e_max;
    model.set_continuous_states(start);
    model.advance(END).unwrap();
    let mut scale = vec![0.0; model.state().len()];
    model.dynamics().scales(model.state(), &mut scale);
    model.state().iter().zip(&scale).map(|(x, s)| x / s).collect()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
}

#[test]
fn sdirk2_and_sdirk3_reach_their_orders_on_the_step_response() {
    let start = state_at_start();
    // SDIRK3 at 0.2 us: its error there, (0.2/100)^3 of the one at 0.1 ms, is negligible.
    let reference = run(&start, Method::Sdirk3, 2e-7);
    let error = |method, h| distance(&run(&start, method, h), &reference);
    let (sdirk2, sdirk3) = (
        [error(Method::Sdirk2, 1e-4), error(Method::Sdirk2, 5e-5)],
        [error(Method::Sdirk3, 1e-4), error(Method::Sdirk3, 5e-5)],
    );
    println!("errors at 0.1 ms and 50 us, in state scales: SDIRK2 {sdirk2:?}, SDIRK3 {sdirk3:?}");
    // Halving the step divides the error by 2^order; 0.3 in the exponent allows the
    // higher-order terms at these steps (measured: 2.00 and 2.97). The errors
    // are far above the Newton tolerance (1e-7 of the scales; SDIRK3's at 50 us: 8e-7).
    let order = |e: [f64; 2]| (e[0] / e[1]).log2();
    assert!((order(sdirk2) - 2.0).abs() < 0.3, "SDIRK2 order {}", order(sdirk2));
    assert!((order(sdirk3) - 3.0).abs() < 0.3, "SDIRK3 order {}", order(sdirk3));
    // At the same step the third-order method is the more accurate (measured: 70x at 0.1 ms).
    assert!(sdirk3[0] < sdirk2[0] / 10.0, "SDIRK3 {:e} against SDIRK2 {:e}", sdirk3[0], sdirk2[0]);
}
