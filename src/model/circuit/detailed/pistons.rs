//! The per-piston pump in the detailed circuit (`pump/pistons.rs` holds its laws): each
//! piston's chamber between its ports to the pump lines, its leak into the case, its friction
//! and its force on the carriage; the stage equations of the pistons, solved one by one, and
//! their partial derivatives, the local states of the integrator.

use crate::model::circuit::detailed::geometry::PistonAt;
use crate::model::circuit::detailed::lines::line_pressures;
use crate::model::circuit::ports::{Circuit, Ports};
use crate::model::fluid::Fluid;
use crate::model::pump::pistons::port_flow;
use crate::model::state::{E, E_DOT};
use crate::solver::root_increasing;
use std::cell::Ref;

/// The pistons at (t, x), the pump lines at `ev.side_a`, `ev.side_b`: their flows into the lines
/// (returned, A then B) and their shaft power, leak, dissipation, friction (with `friction`)
/// and force on the carriage, the first terms of `ev`'s. With `dx`, writes the pistons' rates.
pub fn pump(c: &Circuit, t: f64, x: &[f64], mut dx: Option<&mut [f64]>, friction: bool, ev: &mut Ports) -> (f64, f64) {
    let p = c.params;
    let layout = c.context.layout;
    let fluid = &p.fluid;
    let (e, e_dot) = (x[E], x[E_DOT]);
    let (mut into_a, mut into_b) = (0.0, 0.0);
    let omega = p.pump.speed;
    let (pistons, sp) = (&p.pistons, p.pump.piston_area);
    let gain = fluid.orifice_gain(pistons.discharge_coefficient);
    let first = layout.first_piston();
    let mut pressure_moment = 0.0;
    for (i, at) in geometry(c, t, e).iter().enumerate() {
        let (cos, sin) = (at.cos, at.sin);
        // The state is the liquid the chamber holds (see `Layout::first_piston`).
        let pi = fluid.pressure_of_content(x[first + i] / at.volume);
        let q_in_a = port_flow(fluid, pistons, gain, at.open_a, ev.side_a, pi);
        let q_in_b = port_flow(fluid, pistons, gain, at.open_b, ev.side_b, pi);
        let leak = at.leak_conductance * pi;
        if let Some(dx) = dx.as_deref_mut() {
            dx[first + i] = q_in_a + q_in_b - leak;
        }
        into_a -= q_in_a;
        into_b -= q_in_b;
        ev.leakage += leak;
        pressure_moment += pi * cos;
        // The shaft turns the pistons: its part of dV/dt is Sp*E*omega*sin(theta).
        ev.shaft_power -= pi * sp * e * omega * sin;
        ev.flows.dissipated_power += q_in_a * (ev.side_a - pi) + q_in_b * (ev.side_b - pi) + leak * pi;
        if friction {
            ev.friction_power += c.context.friction.friction_power_at((sin, cos), e, e_dot, omega, pi);
        }
    }
    let n = layout.pistons as f64;
    // (2.22), (2.48)-(2.49) summed over evenly spread pistons (`pump/pistons.rs`).
    ev.carriage_force = -sp * pressure_moment + n * pistons.piston_mass * omega * omega * e;
    ev.added_mass = 0.5 * n * pistons.piston_mass;
    (into_a, into_b)
}

/// Solves each piston's stage equation m - c*Q(m) = rhs for its liquid content m, the
/// lines and the carriage held (`OdeSystem::solve_locals`). Q, the net inflow through
/// the ports less the leak, falls as m (the pressure) rises, so the equation has one
/// root, found by [`root_increasing`]; what does not depend on m (angle, volume,
/// openings, the leak's conductance) is computed once per piston. Returns the number of
/// pistons whose solve stopped without converging (their last iterate kept).
pub fn solve(circuit: &Circuit, t: f64, x: &mut [f64], c: f64, rhs: &[f64], scale: &[f64]) -> u32 {
    let p = circuit.params;
    let layout = circuit.context.layout;
    let (fluid, pistons) = (&p.fluid, &p.pistons);
    let e = x[E];
    let (side_a, side_b) = line_pressures(p, layout, x);
    let first = layout.first_piston();
    let mut unconverged = 0;
    for (k, at) in geometry(circuit, t, e).iter().enumerate() {
        let (volume, open_a, open_b, leak_conductance) = (at.volume, at.open_a, at.open_b, at.leak_conductance);
        let rate = |content: f64| {
            let pressure = fluid.pressure_of_content(content / volume);
            let dp_dcontent = 1.0 / (volume * fluid.content(pressure).1);
            let (mut flow, mut conductance) = (-leak_conductance * pressure, leak_conductance);
            for (open, side) in [(open_a, side_a), (open_b, side_b)] {
                if open > 0.0 {
                    let o = fluid.orifice_flow_partials(
                        pistons.discharge_coefficient,
                        pistons.port_area * open,
                        side - pressure,
                    );
                    flow += o.flow;
                    conductance += o.d_dp;
                }
            }
            (flow, -conductance * dp_dcontent)
        };
        let i = first + k;
        let tolerance = 1e-10 * scale[i].max(x[i].abs());
        // One port open (the gap is at least a port wide, `PistonPump::problems`: never both).
        let (open, side) = if open_a > 0.0 { (open_a, side_a) } else { (open_b, side_b) };
        let root = if open > 0.0 && open_a * open_b == 0.0 {
            let ka = pistons.discharge_coefficient * (2.0 / fluid.density).sqrt() * (pistons.port_area * open);
            match solve_through_port(fluid, volume, leak_conductance, ka, side, c, rhs[i], x[i], tolerance) {
                Ok(root) => root,
                Err(start) => root_increasing(rate, c, rhs[i], start, tolerance),
            }
        } else {
            root_increasing(rate, c, rhs[i], x[i], tolerance)
        };
        x[i] = root.unwrap_or_else(|last| {
            unconverged += 1;
            last
        });
    }
    unconverged
}

/// The partial derivatives with respect to the pistons' contents m_k
/// (`OdeSystem::local_partials`), from the same laws as [`pump`]: with
/// p_k = P(m_k/V_k) and dp_k/dm_k = 1/(V_k h'(p_k)) (the cavitation law), the port
/// orifices' conductances G_A, G_B = dQ/d(dp) (2.41)-(2.46) and the leak's G_leak (3.2):
///   d m_k'/d m_k   = -(G_A + G_B + G_leak) dp_k/dm_k
///   d line_A'/d m_k = G_A dp_k/dm_k, the same for B (what the port takes from its line)
///   d E''/d m_k    = -Sp cos(theta_k) dp_k/dm_k / (m_carr + N m_p/2)   (2.22), (2.48)
/// Nothing else depends on a piston's content. `g` is the number of leading states.
pub fn partials(circuit: &Circuit, t: f64, x: &[f64], diagonal: &mut [f64], coupling: &mut [f64]) {
    let p = circuit.params;
    let layout = circuit.context.layout;
    let (fluid, pistons, sp) = (&p.fluid, &p.pistons, p.pump.piston_area);
    let e = x[E];
    let (side_a, side_b) = line_pressures(p, layout, x);
    let first = layout.first_piston();
    let g = first;
    let (line_a, line_b) = (layout.line_a(), layout.line_b());
    let inertia = p.carriage.mass + 0.5 * layout.pistons as f64 * pistons.piston_mass;
    for (k, at) in geometry(circuit, t, e).iter().enumerate() {
        let (cos, volume, open_a, open_b) = (at.cos, at.volume, at.open_a, at.open_b);
        let pressure = fluid.pressure_of_content(x[first + k] / volume);
        let dp_dm = 1.0 / (volume * fluid.content(pressure).1);
        let conductance = |open: f64, side: f64| {
            if open == 0.0 {
                0.0
            } else {
                fluid
                    .orifice_flow_partials(pistons.discharge_coefficient, pistons.port_area * open, side - pressure)
                    .d_dp
            }
        };
        let (g_a, g_b) = (conductance(open_a, side_a), conductance(open_b, side_b));
        let g_leak = at.leak_conductance;
        diagonal[k] = -(g_a + g_b + g_leak) * dp_dm;
        let column = &mut coupling[k * g..(k + 1) * g];
        column[line_a] = g_a * dp_dm;
        column[line_b] = g_b * dp_dm;
        column[E_DOT] = -sp * cos * dp_dm / inertia;
    }
}

/// The pistons at (t, E), kept for the calls that follow at the same (`geometry.rs`).
fn geometry<'c>(c: &'c Circuit, t: f64, e: f64) -> Ref<'c, [PistonAt]> {
    c.context.piston_geometry.at(c.params, &c.context.phases, &c.context.leakage, t, e)
}

/// Pressure [Pa] in the chamber of piston `i` at (t, x).
pub fn pressure(circuit: &Circuit, t: f64, x: &[f64], i: usize) -> f64 {
    let p = circuit.params;
    let (c, s) = piston_angle(circuit, t, i);
    let volume = p.pistons.chamber(p.pump.piston_area, p.carriage.e_max, x[E], 0.0, 0.0, (c, s)).0;
    p.fluid.pressure_of_content(x[circuit.context.layout.first_piston() + i] / volume)
}

/// Volume [m3] of the chamber of piston `i` at (t, x).
pub fn volume(circuit: &Circuit, t: f64, x: &[f64], i: usize) -> f64 {
    let p = circuit.params;
    let (c, s) = piston_angle(circuit, t, i);
    p.pistons.chamber(p.pump.piston_area, p.carriage.e_max, x[E], 0.0, 0.0, (c, s)).0
}

/// The stage equation m - c*Q(m) = rhs of a piston whose chamber is open to one port (of
/// Cd A sqrt(2/rho) = `ka`, on a side at `side`), solved in the port's flow rather than in
/// the content m: with w = Q_port/ka = dp/(dp^2 + pt^2)^(1/4) (the regularised orifice law,
/// dp = side - p), the law inverts in closed form, dp = w sqrt((w^2 + S)/2), S = sqrt(w^4 +
/// 4 pt^2), and with u = c*ka*w (a content) the equation reads
///   u - [V h(p(u)) + c G_leak p(u) - rhs] = 0,
/// whose bracket term falls with u, by kappa = V h'(p) |dp/dw| / (c ka) per unit of u: where
/// the port dominates the chamber's compliance (kappa < 1, the open port at Newton's steps)
/// it is nearly linear in u and Newton no longer meets the square-root shape that made it
/// cycle in m. Where kappa >= 1 (a port barely open, a cavitating chamber whose content
/// changes at an almost constant pressure) a tolerance on u is a looser one on m, and the
/// content is the better variable: `Err(start)` then gives the caller a start for its solve
/// in m (the root in u if found). `Ok`: the content V h(p) at the root, itself `Err` if the
/// solve in u stopped without converging.
// `!(kappa < KAPPA_LIMIT)`: a NaN kappa, too, goes to the solve in the content, in one
// comparison.
#[allow(clippy::too_many_arguments, clippy::neg_cmp_op_on_partial_ord)]
fn solve_through_port(
    fluid: &Fluid,
    volume: f64,
    leak_conductance: f64,
    ka: f64,
    side: f64,
    c: f64,
    rhs: f64,
    start: f64,
    tolerance: f64,
) -> Result<Result<f64, f64>, f64> {
    let pt = fluid.transition_pressure;
    let cka = c * ka;
    // Pressure drop dp(w) of the port passing ka*w, and d dp/dw = 2 T^(3/2)/S.
    let drop = |w: f64| {
        let w2 = w * w;
        let s = (w2 * w2 + 4.0 * pt * pt).sqrt();
        let t = 0.5 * (w2 + s);
        let root = t.sqrt();
        (w * root, 2.0 * t * root / s)
    };
    // kappa at the pressure p with d dp/dw there.
    let kappa = |pressure: f64, ddp_dw: f64| volume * fluid.content(pressure).1 * ddp_dw / cka;
    let p0 = fluid.pressure_of_content(start / volume);
    let dp0 = side - p0;
    let r0 = dp0 * dp0 + pt * pt;
    let quarter = r0.sqrt().sqrt();
    // d dp/dw = r^(5/4)/(dp^2/2 + pt^2), the inverse of the orifice law's d w/d dp.
    let k0 = kappa(p0, r0 * quarter / (0.5 * dp0 * dp0 + pt * pt));
    // Near vacuum (and below it, where `Fluid::content` continues past the inverse that
    // `Fluid::pressure_of_content` takes) the content is the variable.
    let band = CAVITATION_BAND * fluid.atmospheric_pressure - fluid.atmospheric_pressure;
    if !(k0 < KAPPA_LIMIT) || p0 < band {
        return Err(start);
    }
    let rate = |u: f64| {
        let (dp, ddp_dw) = drop(u / cka);
        let pressure = side - dp;
        let (h, slope) = fluid.content(pressure);
        let dp_du = -ddp_dw / cka; // dp/du of the chamber pressure
        (volume * h + c * leak_conductance * pressure - rhs, (volume * slope + c * leak_conductance) * dp_du)
    };
    // The start: the port's flow at the start's pressure; the tolerance on m as one on u.
    let weight = k0.max(1.0);
    let solved = root_increasing(rate, 1.0, 0.0, cka * dp0 / quarter, tolerance / weight);
    let mut converged = solved.is_ok();
    let mut u = solved.unwrap_or_else(|last| last);
    let (mut dp, ddp_dw) = drop(u / cka);
    let k = kappa(side - dp, ddp_dw);
    if !(k < KAPPA_LIMIT) || side - dp < band {
        return Err(volume * fluid.content(side - dp).0);
    }
    if k > 2.0 * weight {
        // The root is where m moves faster with u than at the start: finish at its weight.
        let solved = root_increasing(rate, 1.0, 0.0, u, tolerance / k);
        converged = solved.is_ok();
        u = solved.unwrap_or_else(|last| last);
        dp = drop(u / cka).0;
    }
    let content = volume * fluid.content(side - dp).0;
    Ok(if converged { Ok(content) } else { Err(content) })
}

/// Above this kappa (`solve_through_port`: m's sensitivity to the port's flow, 1e3 in a
/// cavitating chamber at 1e5 and more) the piston's stage equation is solved in its content.
const KAPPA_LIMIT: f64 = 1e3;

/// Absolute pressure, as a fraction of the atmosphere's, below which the piston's stage
/// equation is solved in its content (`solve_through_port`).
const CAVITATION_BAND: f64 = 0.1;

/// (cos, sin) of the angle of piston `i` at `t`.
fn piston_angle(circuit: &Circuit, t: f64, i: usize) -> (f64, f64) {
    let angle = (circuit.params.pump.speed * t).rem_euclid(std::f64::consts::TAU);
    let (s0, c0) = angle.sin_cos();
    let (cp, sp) = circuit.context.phases[i];
    (c0 * cp - s0 * sp, s0 * cp + c0 * sp)
}

#[cfg(test)]
mod port_solve_tests {
    use super::*;
    use crate::model::params::Parameters;
    use crate::solver::solve_increasing;

    #[test]
    fn the_solve_in_the_ports_flow_finds_the_root_of_the_solve_in_the_content() {
        // One open port (half open) on sides from atmosphere to 50 bar, stage coefficients of
        // steps from 0.1 us to 10 us, starts on either side of the root, and right-hand sides
        // that put the root near the side's pressure and up to 10 bar off it, vacuum included
        // (where the content is the variable: Err).
        let p = Parameters::table_2_1();
        let (fluid, pistons) = (&p.fluid, &p.pistons);
        let volume = pistons.dead_volume + p.pump.piston_area * p.carriage.e_max;
        let leak = 1e-13;
        let area = pistons.port_area * 0.5;
        let ka = pistons.discharge_coefficient * (2.0 / fluid.density).sqrt() * area;
        let (mut ok, mut total) = (0, 0);
        for c in [1e-7, 1e-6, 1e-5] {
            for side in [0.0, 1e5, 1e6, 5e6] {
                for p_start in [-1e5, 0.0, 1e5, 2e6, 6e6] {
                    let start = volume * fluid.content(p_start).0;
                    for shift in [-1e6, -1e3, 0.0, 1e3, 1e6] {
                        let rhs = volume * fluid.content(side + shift).0;
                        let rate = |content: f64| {
                            let pressure = fluid.pressure_of_content(content / volume);
                            let dp_dcontent = 1.0 / (volume * fluid.content(pressure).1);
                            let o = fluid.orifice_flow_partials(pistons.discharge_coefficient, area, side - pressure);
                            (o.flow - leak * pressure, -(o.d_dp + leak) * dp_dcontent)
                        };
                        let tolerance = 1e-10 * volume;
                        let reference = solve_increasing(rate, c, rhs, start, 1e-6 * tolerance);
                        total += 1;
                        if let Ok(Ok(m)) = solve_through_port(fluid, volume, leak, ka, side, c, rhs, start, tolerance) {
                            ok += 1;
                            assert!(
                                (m - reference).abs() <= 10.0 * tolerance,
                                "c {c:e}, side {side:e}, start {p_start:e}, shift {shift:e}: {m:e} against {reference:e}"
                            );
                        }
                    }
                }
            }
        }
        // Most of them in the port's flow.
        assert!(2 * ok > total, "{ok} of {total}");
    }
}
