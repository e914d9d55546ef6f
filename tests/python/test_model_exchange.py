"""FMI 2.0 Model Exchange: the same binary exposes the model's equations to the importer's
own integrator. With fmpy's CVODE (variable step, variable order BDF, at tight tolerances)
it is a reference that is not ours for the fixed-grid SDIRK2 of the Co-Simulation interface.
"""

from ctypes import c_double, c_void_p

import numpy as np
import pytest
from fmpy import simulate_fmu

from ieha_support import ERROR, OK

X = -4.75e-4  # the Fig. 2.9 step, -0.95*Emax
STATES = [
    "carriage.eccentricity",
    "carriage.velocity",
    "carriage.p_a",
    "carriage.p_b",
    "rod.position",
    "rod.velocity",
    "cylinder.p_a",
    "cylinder.p_b",
    # Quadratures: integrated along the solution, never acting back on it.
    "accumulator.volume",
    "reservoir.volume",
    "energy.delivered",
    "energy.hydraulic",
    "energy.dissipated",
]


def test_the_derivatives_section_lists_the_states_in_order(model_description):
    derivatives = [u.variable for u in model_description.derivatives]
    states = [d.derivative.name for d in derivatives]
    assert states == STATES
    assert model_description.numberOfEventIndicators == 1


def cvode(fmu_path, stop_time, rtol=1e-10, **start):
    return simulate_fmu(
        str(fmu_path),
        fmi_type="ModelExchange",
        solver="CVode",
        relative_tolerance=rtol,
        stop_time=stop_time,
        output_interval=1e-4,
        start_values={"spool.position": X, **start},
        output=STATES + ["pump.flow", "rod.force"],
    )


def co_simulation(fmu_path, stop_time, interval=1e-3, **start):
    return simulate_fmu(
        str(fmu_path),
        fmi_type="CoSimulation",
        stop_time=stop_time,
        output_interval=interval,
        start_values={"spool.position": X, **start},
        output=STATES + ["pump.flow", "rod.force"],
    )


def at(r, times):
    idx = [int(np.argmin(np.abs(r["time"] - t))) for t in times]
    assert np.allclose(r["time"][idx], times, atol=1e-9)
    return idx


@pytest.mark.parametrize("interval", [1e-3, 1e-4])
def test_co_simulation_matches_cvode_on_the_fig_2_9_step(fmu_path, interval):
    """The solver's accuracy targets: E within 1 % of |X| over the whole response, the first
    millisecond included, and the rod position within 0.1 %, at the default settings, sampled
    at the communication points of a 1 ms and a 0.1 ms master.
    CVODE at rtol 1e-10 is converged far below these bounds (rtol 1e-8 gives the same
    values to 1e-6)."""
    stop = 0.2
    ref = cvode(fmu_path, stop)
    cs = co_simulation(fmu_path, stop, interval)
    times = cs["time"][1:]
    i = at(ref, times)
    e_error = np.max(np.abs(cs["carriage.eccentricity"][1:] - ref["carriage.eccentricity"][i])) / abs(X)
    assert e_error < 0.01, f"E off by {e_error:.2%} of |X|"
    y_error = abs(cs["rod.position"][-1] - ref["rod.position"][-1]) / abs(ref["rod.position"][-1])
    assert y_error < 1e-3, f"rod position off by {y_error:.2e}"
    for p in ["cylinder.p_a", "cylinder.p_b"]:
        span = np.max(ref[p]) - np.min(ref[p])
        assert np.max(np.abs(cs[p][1:] - ref[p][i])) < 0.02 * span, p


def test_cvode_reference_is_converged(fmu_path):
    """Two tolerances, the same answer: what the previous test compares against is the
    solution of the equations, not an artefact of CVODE's tolerance."""
    a, b = cvode(fmu_path, 0.05, rtol=1e-8), cvode(fmu_path, 0.05, rtol=1e-10)
    assert np.max(np.abs(a["carriage.eccentricity"] - b["carriage.eccentricity"])) < 1e-4 * abs(X)
    assert abs(a["rod.position"][-1] - b["rod.position"][-1]) < 1e-6 * abs(b["rod.position"][-1])


def test_the_wall_push_of_fig_2_22_agrees_too(fmu_path):
    """A load pushing against a spring-damper wall: the contact law (a penalty spring that
    never pulls) has a kink, which CVODE steps through and SDIRK2 on its grid."""
    wall = {"load.mass": 1.0, "load.wall_position": 0.0, "load.wall_stiffness": 5000.0, "load.wall_damping": 20.0}
    ref = cvode(fmu_path, 0.1, **wall)
    cs = co_simulation(fmu_path, 0.1, **wall)
    i = at(ref, cs["time"][1:])
    force_span = np.max(ref["rod.force"]) - np.min(ref["rod.force"])
    assert force_span > 1.0, "the wall is pushed"
    assert np.max(np.abs(cs["rod.force"][1:] - ref["rod.force"][i])) < 0.02 * force_span


def test_model_exchange_state_machine(make_slave):
    s = make_slave("me", model_exchange=True)
    f = s.fmu
    n = len(STATES)
    x = (c_double * n)()
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    assert s.set_value("spool.position", X) == OK
    f.exitInitializationMode()
    # Event mode: no discrete states, no time events, nothing to iterate on.
    assert f.newDiscreteStates() == (False, False, False, False, False, 0.0)
    # A Co-Simulation function (FMU2Model does not bind it: call the symbol, pointer typed).
    assert s.fmu.dll.fmi2DoStep(c_void_p(f.component), c_double(0.0), c_double(1e-3), 1) == ERROR
    assert "Co-Simulation function" in s.errors()[-1].message and "Model Exchange" in s.errors()[-1].message
    assert s.call("fmi2Reset") == OK
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    assert s.set_value("spool.position", X) == OK
    f.exitInitializationMode()
    f.newDiscreteStates()
    f.enterContinuousTimeMode()

    # The state vector is the outputs that are states, in the Derivatives order.
    f.getContinuousStates(x, n)
    assert list(x) == list(s.get_reals(STATES))
    dx = (c_double * n)()
    f.getDerivatives(dx, n)
    # der(E) = dE/dt = the state carriage.velocity (0 at rest); the valve is open, so the
    # carriage chamber pressures move at once.
    assert dx[0] == x[1] == 0.0
    assert dx[2] != 0.0 and dx[3] != 0.0
    derivative_variables = ["der(carriage.velocity)", "der(carriage.p_a)", "der(carriage.p_b)"]
    assert list(s.get_reals(derivative_variables)) == [dx[1], dx[2], dx[3]]

    # New states: the outputs follow them; wrong sizes and NaN are refused and change nothing.
    x[0] = -1e-4
    f.setContinuousStates(x, n)
    assert s.get_reals(["carriage.eccentricity"]) == [-1e-4]
    z = (c_double * 1)()
    f.getEventIndicators(z, 1)
    assert z[0] == -1e-4  # the distributor switches where E changes sign
    assert s.call("fmi2SetContinuousStates", x, n - 1) == ERROR
    assert str(n) in s.errors()[-1].message


def test_bad_states_are_refused_and_change_nothing(make_slave):
    s = make_slave("me-bad", model_exchange=True)
    f = s.fmu
    n = len(STATES)
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    f.enterContinuousTimeMode()
    x = (c_double * n)()
    f.getContinuousStates(x, n)
    before = list(x)
    x[3] = float("nan")
    assert s.call("fmi2SetContinuousStates", x, n) == ERROR
    assert "not a finite number" in s.errors()[-1].message
    y = (c_double * n)()
    f.getContinuousStates(y, n)
    assert list(y) == before
    assert s.call("fmi2SetTime", float("inf")) == ERROR


# Probe states for the ModelStructure check, in the order of STATES: both distributor sides,
# an empty Rp (the makeup valve), a chamber over its relief pressure, the rod in its end stop.
PROBES = [
    ({}, [-1e-4, -0.3, 2e4, 9.8e5, 0.01, 0.03, 3.3e5, 1.6e5, 3e-5, 5e-4, 1.0, 2.0, 3.0]),
    ({}, [2e-4, 0.1, 9.99e5, 300.0, -0.1, -0.02, 1.2e5, 2.4e5, 3e-5, 5e-4, 1.0, 2.0, 3.0]),
    ({}, [-1e-4, -0.3, 2e4, 9.8e5, 0.01, 0.03, 3.3e5, 1.6e5, 0.0, 5e-4, 1.0, 2.0, 3.0]),
    ({}, [-2e-4, 0.0, 5e5, 5e5, 0.2905, 0.01, 1.05e7, 2e5, 3e-5, 5e-4, 1.0, 2.0, 3.0]),
    ({"storage.active": True}, [-1e-4, -0.3, 2e4, 9.8e5, 0.01, 0.03, 3.3e5, 1.6e5, 3e-5, 5e-4, 1.0, 2.0, 3.0]),
    # Fig. 2.22: the load against its wall, with friction.
    ({"load.mass": 1.0, "load.wall_position": 0.0, "load.wall_stiffness": 5000.0, "load.wall_damping": 20.0,
      "load.viscous_friction": 30.0, "load.coulomb_friction": 4.0},
     [-3e-4, -0.05, 3e5, 7e5, 0.002, 0.004, 2.5e6, 1e3, 3e-5, 5e-4, 1.0, 2.0, 3.0]),
]
# Absolute part of each state's perturbation (a relative 1e-3 is added).
NUDGE = [1e-7, 1e-3, 1e3, 1e3, 1e-5, 1e-4, 1e3, 1e3, 1e-7, 1e-7, 1e-2, 1e-2, 1e-2]
INPUTS = {"spool.position": 1e-5, "load.force": 1.0, "load.position": 1e-3, "load.velocity": 1e-3}


@pytest.mark.parametrize("probe", range(len(PROBES)))
def test_model_exchange_dependencies_cover_every_influence(make_slave, model_description, probe):
    """The ModelStructure of Model Exchange against the equations: nudging one state or one
    input changes only the derivatives and outputs whose dependencies list it. (A listed
    dependency need not show at every state: the vent of the fed chamber, a stop not
    touched.)"""
    md = model_description
    options, state = PROBES[probe]
    s = make_slave("me-structure", model_exchange=True)
    f = s.fmu
    s.initialize({"spool.position": X, **options})
    f.newDiscreteStates()
    f.enterContinuousTimeMode()
    n = len(STATES)
    derivatives = [u.variable.name for u in md.derivatives]
    outputs = [u.variable.name for u in md.outputs]
    declared = {u.variable.name: {d.name for d in u.dependencies} for u in list(md.derivatives) + list(md.outputs)}
    assert all(u.dependencies is not None for u in list(md.derivatives) + list(md.outputs))

    def evaluate(x):
        buffer = (c_double * n)(*x)
        f.setContinuousStates(buffer, n)
        dx = (c_double * n)()
        f.getDerivatives(dx, n)
        return dict(zip(derivatives, dx)) | dict(zip(outputs, s.get_reals(outputs)))

    base = evaluate(state)
    problems = []

    def compare(known, values):
        for name, value in values.items():
            if value != base[name] and known not in declared[name]:
                problems.append(f"{name} changes with {known}, which its dependencies do not list")

    for i, name in enumerate(STATES):
        x = list(state)
        x[i] += 1e-3 * abs(x[i]) + NUDGE[i]
        compare(name, evaluate(x))
    evaluate(state)
    for name, delta in INPUTS.items():
        value = s.get_reals([name])[0]
        assert s.set_value(name, value + delta) == OK
        compare(name, evaluate(state))
        assert s.set_value(name, value) == OK
    # The discrete input, in event mode.
    f.enterEventMode()
    storage = options.get("storage.active", False)
    assert s.set_value("storage.active", not storage) == OK
    dx = (c_double * n)()
    f.getDerivatives(dx, n)
    compare("storage.active", dict(zip(derivatives, dx)) | dict(zip(outputs, s.get_reals(outputs))))
    assert not problems, "\n".join(problems)
    assert not s.errors(), s.log_text()
