"""FMI 3.0 Model Exchange of every configuration: the detailed forms' states (the dynamic
distributor's motion, the pump lines, every piston chamber, sized by the structural
pump.pistons) follow FMI 2.0's, so fmpy's CVODE integrates the per-piston model and the dynamic
distributor, an independent reference for the Co-Simulation solver."""

import copy
from ctypes import c_double

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Model

# FMI 2.0's states: the averaged model's eight and five quadratures; FMI 3.0 adds the
# distributor's motion (2), the pump lines (2) and one chamber per piston.
FMI2_STATES = 13
FIXED_EXTRA = 4
SPOOL_STEP = -0.95 * 5e-4  # Fig. 2.9's step, 95 % of Emax

OUTPUTS = ["rod.position", "pump.flow", "pump.piston_pressure", "carriage.eccentricity", "cylinder.p_a",
           "distributor.position", "accumulator.pressure"]


@pytest.fixture
def model(fmu3_dir, md3):
    messages = []
    m = FMU3Model(guid=md3.guid, unzipDirectory=fmu3_dir, modelIdentifier="ieha", instanceName="fmi3-me-detailed")
    m.instantiate(logMessage=lambda _env, status, category, message: messages.append(message.decode()))
    m.messages = messages
    m.vr = {v.name: v.valueReference for v in md3.modelVariables}
    yield m
    m.freeInstance()


def states_of(m, n):
    x = (c_double * n)()
    m.getContinuousStates(x, n)
    return np.array(x)


def derivatives_of(m, n):
    dx = (c_double * n)()
    m.getContinuousStateDerivatives(dx, n)
    return np.array(dx)


def for_pistons(md3, pistons):
    """The model description with the state count of `pistons` pistons: fmpy takes the count
    from the XML's start values, not from fmi3GetNumberOfContinuousStates."""
    md = copy.deepcopy(md3)
    md.numberOfContinuousStates = FMI2_STATES + FIXED_EXTRA + pistons
    return md


def test_the_state_count_follows_the_structural_pump_pistons(model, md3):
    default = int(next(v.start for v in md3.modelVariables if v.name == "pump.pistons"))
    assert md3.numberOfContinuousStates == model.getNumberOfContinuousStates() == FMI2_STATES + FIXED_EXTRA + default
    model.setUInt64([model.vr["pump.pistons"]], [7])
    assert model.getNumberOfContinuousStates() == FMI2_STATES + FIXED_EXTRA + 7


def test_kinematic_load_mode_is_still_refused(model):
    model.setInt32([model.vr["load.mode"]], [1])
    model.enterInitializationMode()
    with pytest.raises(FMICallException):
        model.exitInitializationMode()
    assert any("load.mode = 1 (kinematic) needs Co-Simulation" in m for m in model.messages), model.messages


def initialized(m, **values):
    for name, value in values.items():
        if name == "pump.pistons":
            m.setUInt64([m.vr[name]], [value])
        elif isinstance(value, bool):
            m.setBoolean([m.vr[name]], [value])
        elif isinstance(value, int):
            m.setInt32([m.vr[name]], [value])
        else:
            m.setFloat64([m.vr[name]], [value])
    m.enterInitializationMode()
    m.exitInitializationMode()
    m.updateDiscreteStates()
    m.enterContinuousTimeMode()
    return m.getNumberOfContinuousStates()


def test_the_averaged_model_holds_the_detailed_states_at_zero(model):
    n = initialized(model, **{"spool.position": SPOOL_STEP})
    model.setTime(1e-3)
    dx = derivatives_of(model, n)
    assert np.all(states_of(model, n)[FMI2_STATES:] == 0.0)
    assert np.all(dx[FMI2_STATES:] == 0.0)
    assert np.any(dx[:FMI2_STATES] != 0.0), "the spool step drives the averaged states"


def test_the_state_arrays_are_the_states_and_their_derivatives(model):
    """Each array is its part of the state vector and of the derivatives, bit for bit, in
    the order of ModelStructure: distributor.motion, pump.line_contents, pump.chamber_contents."""
    pistons = 10
    n = initialized(model, **{"spool.position": SPOOL_STEP, "model.pump": 1, "model.distributor": 1,
                              "pump.pistons": pistons})
    assert n == FMI2_STATES + FIXED_EXTRA + pistons
    model.setTime(2e-4)
    x = states_of(model, n)
    x[0] = SPOOL_STEP  # the carriage at the spool's position: the pistons stroke
    model.fmi3SetContinuousStates(model.component, (c_double * n)(*x), n)
    x, dx = states_of(model, n), derivatives_of(model, n)
    first = FMI2_STATES
    for name, length in [("distributor.motion", 2), ("pump.line_contents", 2), ("pump.chamber_contents", pistons)]:
        state = model.getFloat64([model.vr[name]], nValues=length)
        rate = model.getFloat64([model.vr[f"der({name})"]], nValues=length)
        assert list(x[first:first + length]) == state, name
        assert list(dx[first:first + length]) == rate, name
        first += length
    # The chambers hold liquid (Rp's 10 bar at the start); with the carriage off centre some
    # are compressed while others expand.
    chambers = x[FMI2_STATES + FIXED_EXTRA:]
    rates = dx[FMI2_STATES + FIXED_EXTRA:]
    assert np.all(chambers > 0) and np.any(rates > 0) and np.any(rates < 0)


def test_setting_the_states_moves_the_detailed_ones(model):
    n = initialized(model, **{"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": 10})
    x = states_of(model, n)
    x[-1] *= 1.01
    model.fmi3SetContinuousStates(model.component, (c_double * n)(*x), n)
    assert states_of(model, n)[-1] == x[-1]


def run(fmu3_path, md, interface, start_values, stop_time):
    """The outputs every 10 us; fmpy adds a row at each time event (the per-piston pump's port
    edges), so of Model Exchange's rows the last one at each sample time is kept."""
    kwargs = dict(fmi_type=interface, start_values=start_values, stop_time=stop_time, output_interval=1e-5,
                  output=OUTPUTS)
    if interface == "ModelExchange":
        kwargs.update(model_description=md, relative_tolerance=1e-8)
    result = simulate_fmu(str(fmu3_path), **kwargs)
    samples = np.round(result["time"] / 1e-5)
    result = result[np.isclose(result["time"], samples * 1e-5, rtol=0, atol=1e-12)]
    samples = np.round(result["time"] / 1e-5)
    return result[np.append(samples[1:] != samples[:-1], True)]


@pytest.mark.parametrize("pistons", [10, 20])
def test_cvode_on_the_per_piston_model_confirms_the_co_simulation_solver(fmu3_path, md3, pistons):
    """CVODE at rtol 1e-8 on Model Exchange solves the full per-piston equations tightly: the
    Co-Simulation solver at its defaults meets the accuracy targets against it (mean flow
    within 0.1 %, piston-0 pressure within 2 % of its range at every 10 us sample, the ripple
    within 5 %), and the rod within 0.1 % of its travel."""
    start = {"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": pistons}
    me = run(fmu3_path, for_pistons(md3, pistons), "ModelExchange", start, 0.02)
    cs = run(fmu3_path, md3, "CoSimulation", start, 0.02)
    assert len(me) == len(cs) == 2001
    late = slice(1000, None)  # the second half, past the carriage's and the rod's start
    mean_me, mean_cs = me["pump.flow"][late].mean(), cs["pump.flow"][late].mean()
    assert abs(mean_cs - mean_me) <= 1e-3 * abs(mean_me)
    piston = me["pump.piston_pressure"]
    assert np.max(np.abs(cs["pump.piston_pressure"] - piston)) <= 0.02 * np.ptp(piston)
    ripple_me, ripple_cs = np.ptp(me["pump.flow"][late]), np.ptp(cs["pump.flow"][late])
    assert abs(ripple_cs - ripple_me) <= 0.05 * ripple_me
    travel = np.ptp(me["rod.position"])
    assert travel > 1e-4, "the rod moved"
    assert np.max(np.abs(cs["rod.position"] - me["rod.position"])) <= 1e-3 * travel


@pytest.mark.parametrize("start", [
    {"spool.position": 0.5e-4, "model.distributor": 1, "storage.active": True},
    {"spool.position": SPOOL_STEP, "model.distributor": 2},
    {"spool.position": SPOOL_STEP, "model.distributor": 1, "model.pump": 1},
], ids=["rotary in storage", "linear spool", "rotary with the per-piston pump"])
def test_cvode_on_the_dynamic_distributor_confirms_the_co_simulation_solver(fmu3_path, md3, start):
    """The distributor's displacement, the rod and Rp's pressure within 0.1 % of their ranges
    over 20 ms (the accuracy target of the rod, applied to every slow state)."""
    me = run(fmu3_path, md3, "ModelExchange", start, 0.02)
    cs = run(fmu3_path, md3, "CoSimulation", start, 0.02)
    for name in ["distributor.position", "rod.position", "accumulator.pressure"]:
        scale = max(np.ptp(me[name]), 1e-12)  # storage locks the rod: both hold it exactly
        assert np.max(np.abs(cs[name] - me[name])) <= 1e-3 * scale, name
    assert np.ptp(me["distributor.position"]) > 0.01, "the distributor moved"


def test_directional_derivatives_take_the_state_arrays_whole(model):
    """A state array as a known takes one seed per element, a derivative array as an unknown
    gives one sensitivity per element; the product matches central differences of
    fmi3GetContinuousStateDerivatives along the same seed (both second-order accurate at a
    relative step of 1e-6: 1e-4 of the largest sensitivity bounds their difference)."""
    pistons = 5
    n = initialized(model, **{"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": pistons})
    model.setTime(3e-4)
    x = states_of(model, n)
    x[0] = SPOOL_STEP
    model.fmi3SetContinuousStates(model.component, (c_double * n)(*x), n)
    vr = model.vr
    chambers, rates = vr["pump.chamber_contents"], vr["der(pump.chamber_contents)"]
    seed = np.linspace(1.0, 2.0, pistons) * 1e-9  # about the chambers' liquid, 2.6e-8 m3
    unknowns = [rates, vr["der(pump.line_contents)"]]
    sensitivity = np.array(model.getDirectionalDerivative(unknowns, [chambers], list(seed), pistons + 2))
    first = FMI2_STATES + FIXED_EXTRA
    h = 1e-6 * np.max(np.abs(x[first:])) / np.max(np.abs(seed))

    def rates_at(sign):
        moved = x.copy()
        moved[first:] += sign * h * seed
        model.fmi3SetContinuousStates(model.component, (c_double * n)(*moved), n)
        dx = derivatives_of(model, n)
        return np.concatenate([dx[first:], dx[FMI2_STATES + 2:first]])

    difference = (rates_at(1.0) - rates_at(-1.0)) / (2 * h)
    assert np.max(np.abs(sensitivity)) > 0
    np.testing.assert_allclose(sensitivity, difference, rtol=0, atol=1e-4 * np.max(np.abs(difference)))
    with pytest.raises(FMICallException):
        model.getDirectionalDerivative([rates], [chambers], [1.0], pistons)
    assert any("seeds for the 5 values of the knowns" in m for m in model.messages), model.messages


def test_the_port_edges_are_time_events(model, md3):
    """The per-piston pump's port ramps (2.45)-(2.46) start and end where sin(theta_i) is
    +-k or +-f, k, f = (gap -+ port)/2, at theta_i = omega t + 2 pi i / N: known in advance,
    so fmi3UpdateDiscreteStates gives the next one as the next time event."""
    pistons = 7
    initialized(model, **{"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": pistons})
    value = {v.name: float(v.start) for v in md3.modelVariables if v.name in ("pump.speed", "pump.port_angle",
                                                                              "pump.gap_angle")}
    omega, port, gap = value["pump.speed"], value["pump.port_angle"], value["pump.gap_angle"]
    ends = [0.5 * (gap - port), 0.5 * (gap + port)]
    angles = {a % (2 * np.pi) for s in ends + [-e for e in ends] for a in (np.arcsin(s), np.pi - np.arcsin(s))}
    edges = sorted((a - 2 * np.pi * i / pistons) % (2 * np.pi) / omega for a in angles for i in range(pistons))
    edges = [e for e in edges if e > 1e-12] + [e + 2 * np.pi / omega for e in edges]
    t = 0.0
    for expected in edges[:12]:
        model.enterEventMode()
        *_, defined, next_time = model.updateDiscreteStates()
        assert defined and next_time == pytest.approx(expected, rel=1e-12, abs=1e-15), (t, next_time)
        t = next_time
        model.enterContinuousTimeMode()
        model.setTime(t)


def test_the_averaged_model_has_no_time_events(model):
    initialized(model, **{"spool.position": SPOOL_STEP})
    model.enterEventMode()
    *_, defined, _next_time = model.updateDiscreteStates()
    assert not defined
