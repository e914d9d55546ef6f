"""The step experiment of thesis Fig. 2.9 (section 2.4): spool step X = -0.95*Emax at t = 0,
free 10 kg load, 0.2 s, with the FMU's default parameters (Table 2.1).

Every expected value is derived from the model's equations and the parameters read back from
the FMU during initialization, never copied from a run:
  pump flow (2.9)       Q = 2*N*Sp*|E|*f,  f = omega/(2*pi)
  free rod (2.25)       m*Y'' = pA*ScylA - pB*ScylB         (no friction, no external force)
  chambers (2.26)       dpA/dt = beta/VA*(QA - ScylA*Y' - Qleak), Qleak = k*(pA - pB), B alike
  vent orifice (2.41)   Q = Cd*pi*r^2*sqrt(2*p/rho)  from the chamber the pump does not feed
Steady free motion: dp/dt = 0 and Y'' = 0, so with chamber A fed (E < 0)
  Y' = (Q - Qleak)/ScylA,  vent flow from B = ScylB*Y' + Qleak,  pA*ScylA = pB*ScylB,
and with chamber B fed (E > 0) the same with A and B exchanged and Y' < 0.
"""

import math

import numpy as np
import pytest

from ieha_support import assert_close

OUTPUTS = [
    "spool.position",
    "carriage.eccentricity",
    "carriage.velocity",
    "pump.flow",
    "cylinder.p_a",
    "cylinder.p_b",
    "rod.force",
    "rod.velocity",
    "rod.position",
    "distributor.position",
]
PARAMETERS = [
    "carriage.e_max",
    "pump.speed",
    "pump.piston_area",
    "cylinder.area_a",
    "cylinder.area_b",
    "cylinder.stroke",
    "cylinder.vent_radius",
    "cylinder.vent_discharge_coefficient",
    "cylinder.leakage_coefficient",
    "fluid.density",
    "fluid.transition_pressure",
    "load.mass",
    "load.viscous_friction",
    "load.coulomb_friction",
    "solver.step",
]
H = 1e-4  # communication step [s]: a tenth of the default 1 ms grid, so the internal step is at most 0.1 ms
WINDOW = 0.05  # "steady state": the last 50 ms of a run [s]


@pytest.fixture(scope="module")
def p(make_module_slave):
    """The parameters as the FMU has them (read back in initialization mode)."""
    s = make_module_slave("parameters")
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    values = dict(zip(PARAMETERS, s.get_reals(PARAMETERS)))
    (values["pump.pistons"],) = s.fmu.getInteger(s.vrs(["pump.pistons"]))
    (values["solver.method"],) = s.fmu.getInteger(s.vrs(["solver.method"]))
    s.free()
    # The experiment is the free-load one: nothing in these tests would hold with friction.
    assert values["load.viscous_friction"] == 0.0 and values["load.coulomb_friction"] == 0.0
    assert values["solver.method"] == 0, "the default method is SDIRK2"
    return values


def expected_flow(p, e):
    """(2.9): Q = 2*N*Sp*|E|*f, f in rev/s."""
    f = p["pump.speed"] / (2 * math.pi)
    return 2 * p["pump.pistons"] * p["pump.piston_area"] * abs(e) * f


def vent_pressure(p, q):
    """Gauge pressure that drives the flow q through the vent orifice (2.41), turbulent law:
    p = rho/2 * (q / (Cd*pi*r^2))^2."""
    area = math.pi * p["cylinder.vent_radius"] ** 2
    return 0.5 * p["fluid.density"] * (q / (p["cylinder.vent_discharge_coefficient"] * area)) ** 2


def laminar_factor(p, dp):
    """The FMU's laminar transition multiplies the turbulent flow by (1 + (pt/dp)^2)^(-1/4)."""
    return (1 + (p["fluid.transition_pressure"] / dp) ** 2) ** -0.25


def run(make_module_slave, x, stop_time, extra=None, name=None):
    s = make_module_slave(name)
    r = s.simulate(stop_time, H, OUTPUTS, start_values={"spool.position": x, **(extra or {})})
    assert not s.errors(), s.log_text()
    s.free()
    return r


def window(r, length=WINDOW):
    return r["time"] >= r["time"][-1] - length - 1e-12


@pytest.fixture(scope="module")
def x_neg(p):
    return -0.95 * p["carriage.e_max"]


@pytest.fixture(scope="module")
def fig_2_9(make_module_slave, x_neg):
    return run(make_module_slave, x_neg, 0.2, name="fig_2_9")


@pytest.fixture(scope="module")
def reverse(make_module_slave, p):
    """The mirror step X = +0.95*Emax. Fed through chamber B, the rod-load oscillation (about
    80 Hz) is less damped than with chamber A fed: it decays with a time constant of about
    45 ms, so this run lasts 0.4 s to leave a steady last 50 ms (amplitude there: a few
    hundredths of a newton)."""
    return run(make_module_slave, 0.95 * p["carriage.e_max"], 0.4, name="reverse")


# --- eccentricity: the carriage follows the spool ------------------------------------------


def test_eccentricity_reaches_63_percent_of_x_within_1_ms(fig_2_9, x_neg):
    t, e = fig_2_9["time"], fig_2_9["carriage.eccentricity"]
    assert e[0] == 0.0
    reached = np.nonzero(e / x_neg >= 1 - math.exp(-1))[0]
    assert reached.size, "E never reaches 63 % of X"
    assert t[reached[0]] <= 1e-3 + 1e-12, f"63 % of X reached at {t[reached[0]] * 1e3:.2f} ms"


def test_eccentricity_within_2_percent_of_x_after_5_ms(fig_2_9, x_neg):
    t, e = fig_2_9["time"], fig_2_9["carriage.eccentricity"]
    late = t >= 5e-3 - 1e-12
    worst = np.max(np.abs(e[late] - x_neg)) / abs(x_neg)
    assert worst < 0.02, f"|E - X| reaches {worst * 100:.3g} % of |X| after 5 ms"


# --- pump and rod at steady state ------------------------------------------------------------


def test_pump_flow_is_the_displacement_flow(fig_2_9, p, x_neg):
    q = fig_2_9["pump.flow"]
    # The output is the definition (2.9) of the current E, at every sample (to rounding).
    expected_now = [expected_flow(p, e) for e in fig_2_9["carriage.eccentricity"]]
    assert np.allclose(q, expected_now, rtol=1e-12, atol=0.0)
    # Over the last 50 ms, E = X (within 2 %, previous test), so the mean flow is that of |X|.
    assert_close(np.mean(q[window(fig_2_9)]), expected_flow(p, x_neg), 0.02, "mean pump.flow")


def test_chamber_a_fed_rod_moves_to_plus_y_at_flow_over_area_a(fig_2_9, p, x_neg):
    w = window(fig_2_9)
    assert np.all(fig_2_9["distributor.position"][fig_2_9["time"] > 1e-3] == -1.0), "chamber A fed"
    speed = np.mean(fig_2_9["rod.velocity"][w])
    # Q/ScylA; the inter-chamber leakage k*(pA - pB) takes about 0.1 % of Q (k = 1e-13
    # m3/(s.Pa), 1.7 bar), well inside the 2 %.
    assert_close(speed, expected_flow(p, x_neg) / p["cylinder.area_a"], 0.02, "steady rod speed")
    y = fig_2_9["rod.position"]
    assert y[-1] > 0 and np.all(np.diff(y[fig_2_9["time"] >= 5e-3]) > 0), "the rod moves to +Y"
    # Y is the integral of Y' (trapezoidal rule on the 0.1 ms samples; 0.1 % covers its error
    # on the start transient).
    integral = np.trapezoid(fig_2_9["rod.velocity"], fig_2_9["time"])
    assert_close(y[-1] - y[0], integral, 1e-3, "rod travel vs integral of rod.velocity")
    assert abs(y[-1]) < p["cylinder.stroke"] / 2, "the run must stay clear of the end stops"


def test_steady_force_balance_and_residual_pressure_difference(fig_2_9, p):
    w = window(fig_2_9)
    pa = np.mean(fig_2_9["cylinder.p_a"][w])
    pb = np.mean(fig_2_9["cylinder.p_b"][w])
    force = fig_2_9["rod.force"][w]
    sa, sb = p["cylinder.area_a"], p["cylinder.area_b"]
    # rod.force is its definition pA*ScylA - pB*ScylB at every sample.
    assert np.allclose(
        fig_2_9["rod.force"], fig_2_9["cylinder.p_a"] * sa - fig_2_9["cylinder.p_b"] * sb,
        rtol=0, atol=1e-9 * np.max(fig_2_9["cylinder.p_a"]) * sa,
    )
    # Free frictionless load at constant speed: m*Y'' = rod.force = 0. Tolerance: a force F
    # held over the 50 ms window would change the speed by F*T/m; keeping the speed within
    # the 2 % band of the speed test bounds |F| by 0.02*v*m/T (0.16 N here, 0.1 % of the
    # 157 N that chamber A alone exerts).
    v = np.mean(fig_2_9["rod.velocity"][w])
    f_tol = 0.02 * abs(v) * p["load.mass"] / WINDOW
    assert np.max(np.abs(force)) < f_tol, f"|rod.force| up to {np.max(np.abs(force)):.3g} N > {f_tol:.3g} N"
    # The pressure difference stays positive because the areas differ (Fig. 2.9e-f):
    # pA*ScylA = pB*ScylB with ScylB > ScylA.
    # pA - pB = pB*(ScylB/ScylA - 1) + F/ScylA, with |F| < f_tol.
    assert pa - pb > 0
    assert abs((pa - pb) - pb * (sb / sa - 1)) < f_tol / sa


def test_vented_chamber_b_pressure_follows_the_orifice_law(fig_2_9, p):
    w = window(fig_2_9)
    v = np.mean(fig_2_9["rod.velocity"][w])
    pa = np.mean(fig_2_9["cylinder.p_a"][w])
    pb = np.mean(fig_2_9["cylinder.p_b"][w])
    # Steady (2.26) for B: the vent takes what the shrinking chamber and the leakage push out.
    q_vent = p["cylinder.area_b"] * v + p["cylinder.leakage_coefficient"] * (pa - pb)
    expected = vent_pressure(p, q_vent)
    # The laminar transition changes the flow by (1+(pt/p)^2)^(-1/4): below 1e-4 here.
    assert abs(laminar_factor(p, expected) - 1) < 1e-4
    assert_close(pb, expected, 0.02, "cylinder.p_b vs (2.41)")


# --- the mirror step: chamber B fed ---------------------------------------------------------


def test_reverse_step_feeds_chamber_b_and_moves_the_rod_to_minus_y(reverse, p):
    x = 0.95 * p["carriage.e_max"]
    t, w = reverse["time"], window(reverse)
    e = reverse["carriage.eccentricity"]
    assert np.max(np.abs(e[t >= 5e-3] - x)) < 0.02 * x
    assert np.all(reverse["distributor.position"][t > 1e-3] == 1.0), "chamber B fed"
    speed = np.mean(reverse["rod.velocity"][w])
    assert speed < 0 and reverse["rod.position"][-1] < 0, "the rod moves to -Y"
    assert_close(-speed, expected_flow(p, x) / p["cylinder.area_b"], 0.02, "steady rod speed (B fed)")
    assert_close(np.mean(reverse["pump.flow"][w]), expected_flow(p, x), 0.02, "mean pump.flow")


def test_reverse_step_steady_pressures(reverse, p):
    w = window(reverse)
    v = np.mean(reverse["rod.velocity"][w])
    pa = np.mean(reverse["cylinder.p_a"][w])
    pb = np.mean(reverse["cylinder.p_b"][w])
    sa, sb = p["cylinder.area_a"], p["cylinder.area_b"]
    # Force balance pA*ScylA = pB*ScylB again, now with A the vented chamber.
    f_tol = 0.02 * abs(v) * p["load.mass"] / WINDOW
    assert np.max(np.abs(reverse["rod.force"][w])) < f_tol
    assert abs(pb * sb - pa * sa) < f_tol, "pB*ScylB = pA*ScylA (B fed)"
    # A vents the flow ScylA*|Y'| (plus the leakage k*(pA - pB), which flows out of A too).
    q_vent = sa * abs(v) + p["cylinder.leakage_coefficient"] * (pa - pb)
    expected = vent_pressure(p, q_vent)
    # Here the vent pressure is low (about 0.1 bar): the laminar factor is about 0.3 % on the
    # flow, 0.6 % on the pressure; correct for it and keep a 2 % tolerance.
    factor = laminar_factor(p, expected)
    assert abs(factor - 1) < 0.01
    assert_close(pa, expected / factor**2, 0.02, "cylinder.p_a vs (2.41) (B fed)")


# --- the reference integrator --------------------------------------------------------------


def test_rk4_reference_agrees_with_sdirk2_and_sdirk3(make_module_slave, x_neg):
    """RK4 (solver.method = 1) at 5e-8 s, below its stability limit for the stiff chamber
    pressure modes, against the default SDIRK2 and against SDIRK3 (solver.method = 2) at their
    default step and tolerance over the first 3 ms, the fast part of the response. E must
    agree within 1 % of |X| at every communication point."""
    stop = 3e-3
    rk4 = run(make_module_slave, x_neg, stop, {"solver.method": 1, "solver.step": 5e-8}, name="rk4")
    for name, method in [("sdirk2", 0), ("sdirk3", 2)]:
        implicit = run(make_module_slave, x_neg, stop, {"solver.method": method}, name=name)
        assert np.array_equal(rk4["time"], implicit["time"])
        diff = np.max(np.abs(rk4["carriage.eccentricity"] - implicit["carriage.eccentricity"]))
        assert diff < 0.01 * abs(x_neg), f"RK4 and {name} differ by {diff / abs(x_neg) * 100:.3g} % of |X|"
        # And the two really are different integrators (the comparison is not trivially true).
        assert not np.array_equal(rk4["carriage.eccentricity"], implicit["carriage.eccentricity"])


def test_spool_is_limited_by_its_stops(make_module_slave, p):
    """A command beyond Emax is clamped by the spool stops: E settles at Emax, not beyond."""
    r = run(make_module_slave, 2.0 * p["carriage.e_max"], 0.01, name="clamped")
    e = r["carriage.eccentricity"]
    assert np.max(e) <= p["carriage.e_max"] * 1.001
    assert abs(e[-1] - p["carriage.e_max"]) < 0.02 * p["carriage.e_max"]
