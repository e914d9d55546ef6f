"""The structural options on the FMI interface: model.pump (averaged or per-piston pump) and
model.distributor (ideal, rotary or linear dynamic distributor), with the pump outputs they
bring (pump.leakage, pump.piston_pressure, pump.friction_power). Co-Simulation runs them all;
Model Exchange, whose state vector the modelDescription.xml fixes, only the averaged model.

The per-piston model runs at about 0.2x real time: the runs here are 20 ms long.
"""

import numpy as np
import pytest
from ctypes import byref, c_double, c_size_t, create_string_buffer

from fmpy.fmi2 import fmi2FMUstate

from ieha_support import ERROR, OK

E_MAX = 0.05e-2
X = -0.95 * E_MAX  # the Fig. 2.9 spool step
OUTPUTS = ["pump.piston_pressure", "pump.leakage", "pump.friction_power", "pump.flow", "distributor.position",
           "rod.velocity", "carriage.eccentricity", "power.shaft", "cylinder.p_a"]


def step_run(make_slave, options, stop=0.02, h=1e-3):
    s = make_slave()
    r = s.simulate(stop, h, OUTPUTS, {"spool.position": X, **options})
    assert not s.errors(), s.log_text()
    assert all(np.all(np.isfinite(r[n])) for n in OUTPUTS)
    return r


def test_the_per_piston_pump_runs_the_spool_step(make_slave, defaults):
    r = step_run(make_slave, {"model.pump": 1})
    # The chamber of piston 0 swings between the sides it is connected to, once a revolution
    # (20 ms at 3000 rpm): near Rp's 10 bar on the intake half, the delivery pressure on the other.
    p = r["pump.piston_pressure"]
    assert p[0] == pytest.approx(defaults["pump.supply_pressure"], rel=1e-12)
    assert np.max(p) - np.min(p) > 1e5
    # The pistons leak into the case from the first instant (their chambers start at Rp's
    # pressure), and the carriage follows the spool.
    assert np.all(r["pump.leakage"] > 0.0)
    assert r["carriage.eccentricity"][-1] == pytest.approx(X, rel=0.05)
    # Chamber A fed: the rod moves towards +Y; the pump delivers less than the ideal 2*N*Sp*E*f
    # by its leakage, and the shaft pays the friction.
    q_ideal = 2 * defaults["pump.pistons"] * defaults["pump.piston_area"] * abs(X) * defaults["pump.speed"] / (2 * np.pi)
    assert r["distributor.position"][-1] == -1.0
    assert r["rod.velocity"][-1] > 0.0
    assert 0.8 * q_ideal < r["pump.flow"][-1] < q_ideal
    assert np.all(r["pump.friction_power"][1:] > 0.0)


@pytest.mark.parametrize("distributor", [1, 2], ids=["rotary", "linear"])
def test_the_dynamic_distributor_runs_the_spool_step(make_slave, distributor):
    r = step_run(make_slave, {"model.distributor": distributor})
    # E < 0 drives the butterfly (or spool) towards -1, the side that feeds chamber A. With
    # Rp at 10 bar and a free rod it stops short of the stop (distributor/dynamic.rs: the
    # working pressure is below Rp's).
    s = r["distributor.position"]
    assert s[0] == 0.0
    assert np.all(np.diff(s) < 0.0), s
    assert -1.0 <= s[-1] < -0.1
    assert np.all(r["pump.leakage"] == 0.0)  # the averaged pump has no piston chambers
    assert r["rod.velocity"][-1] > 0.0


def test_the_linear_spool_moves_like_the_butterfly(make_slave):
    """2.6.3.1: the linear spool has the same characteristics as the rotary distributor; the
    FMU derives it from the butterfly's parameters, also after they are set."""
    changed = {"distributor.inertia": 2.4e-6, "distributor.damping": 2.0e-4, "distributor.displacement": 0.9e-6}
    rotary = step_run(make_slave, {"model.distributor": 1, **changed})
    linear = step_run(make_slave, {"model.distributor": 2, **changed})
    assert np.allclose(linear["distributor.position"], rotary["distributor.position"], rtol=1e-6, atol=1e-9)
    default = step_run(make_slave, {"model.distributor": 1})
    assert np.max(np.abs(default["distributor.position"] - rotary["distributor.position"])) > 1e-3


def test_the_opening_law_and_area_reach_the_distributor(make_slave):
    base = step_run(make_slave, {"model.distributor": 1})
    for options in ({"distributor.opening_law": 2}, {"distributor.area": 0.5e-5}):
        r = step_run(make_slave, {"model.distributor": 1, **options})
        assert np.max(np.abs(r["cylinder.p_a"] - base["cylinder.p_a"])) > 100.0, options


@pytest.mark.parametrize("options", [{"model.pump": 1}, {"model.distributor": 1}, {"model.distributor": 2},
                                     {"model.pump": 1, "model.distributor": 1}])
def test_model_exchange_refuses_the_detailed_models(make_slave, options):
    s = make_slave("me-detailed", model_exchange=True)
    f = s.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    for name, value in options.items():
        assert s.set_value(name, value) == OK
    assert s.get_reals(["pump.piston_pressure"])  # initial values of the detailed layout
    assert s.call("fmi2ExitInitializationMode") == ERROR
    message = s.errors()[-1].message
    assert message.startswith("fmi2ExitInitializationMode") and "Co-Simulation" in message, message
    for name, value in options.items():
        assert f"{name} = {value}" in message, message
    # The error state: the Model Exchange getters still answer (FMI 2.0 allows them there).
    n = len(model_exchange_states(s))
    x, dx = (c_double * n)(), (c_double * n)()
    assert s.call("fmi2GetContinuousStates", x, n) == OK
    assert s.call("fmi2GetDerivatives", dx, n) == OK
    assert s.call("fmi2GetNominalsOfContinuousStates", x, n) == OK
    # Reset: the averaged model runs again.
    assert s.call("fmi2Reset") == OK
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    assert s.call("fmi2ExitInitializationMode") == OK


def model_exchange_states(s):
    return [u.variable.derivative.name for u in s.md.derivatives]


def serialized_state(s):
    state = s.fmu.getFMUstate()
    size = c_size_t()
    assert s.call("fmi2SerializedFMUstateSize", state, byref(size)) == OK
    buffer = create_string_buffer(size.value)
    assert s.call("fmi2SerializeFMUstate", state, buffer, size) == OK
    return buffer


def deserialize(s, buffer):
    return s.call("fmi2DeSerializeFMUstate", buffer, len(buffer), byref(fmi2FMUstate()))


def test_a_detailed_state_does_not_enter_model_exchange(make_slave):
    """FMU states of a per-piston Co-Simulation run: one in StepComplete belongs to the other
    interface; a terminated one is of a running simulation that Model Exchange could not
    integrate. Both are refused by a Model Exchange instance, with the reason; another
    Co-Simulation instance takes them."""
    cs = make_slave("cs-pistons")
    cs.initialize({"spool.position": X, "model.pump": 1})
    assert cs.do_step(0.0, 1e-3) == OK
    stepping = serialized_state(cs)
    assert cs.call("fmi2Terminate") == OK
    terminated = serialized_state(cs)
    for buffer, reason in ((stepping, "StepComplete"), (terminated, "model.pump = 1")):
        me = make_slave("me-restore", model_exchange=True)
        assert deserialize(me, buffer) == ERROR
        message = me.errors()[-1].message
        assert message.startswith("fmi2DeSerializeFMUstate") and reason in message, message
        assert deserialize(make_slave("cs-restore"), buffer) == OK


def test_the_pump_outputs_in_model_exchange_follow_the_time(make_slave):
    """The averaged pump's piston pressure is the side piston 0's port opens to: side A
    while sin(omega*t) > 0. In Model Exchange the time is fmi2SetTime's."""
    s = make_slave("me-time", model_exchange=True)
    f = s.fmu
    s.initialize({"spool.position": X})
    f.enterContinuousTimeMode()
    n = len(model_exchange_states(s))
    x = (c_double * n)()
    f.getContinuousStates(x, n)
    names = model_exchange_states(s)
    x[names.index("carriage.eccentricity")] = X  # chamber A fed: side A is cylinder A, side B Rp
    x[names.index("cylinder.p_a")] = 3e5
    f.setContinuousStates(x, n)
    omega = 3000 * 2 * np.pi / 60
    readings = []
    for t in (0.25 * 2 * np.pi / omega, 0.75 * 2 * np.pi / omega):
        f.setTime(t)
        readings.append(s.get_reals(["pump.piston_pressure", "cylinder.p_a", "accumulator.pressure"]))
    (a_side, p_a, _), (b_side, _, p_rp) = readings
    # The model holds the chamber's liquid: the pressure comes back through the cavitation
    # law, to rounding.
    assert a_side == p_a and abs(p_a - 3e5) <= 1e-12 * 3e5
    assert b_side == p_rp


@pytest.mark.parametrize("options", [{"model.pump": 1}, {"model.distributor": 1}], ids=["pistons", "rotary"])
def test_a_detailed_run_continues_bit_for_bit_from_a_serialized_state(make_slave, options):
    """The per-piston and distributor states travel in the FMU state: a run restored into
    another instance continues exactly as the original."""
    a = make_slave("origin")
    a.initialize({"spool.position": X, **options})
    for k in range(5):
        assert a.do_step(k * 1e-3, 1e-3) == OK
    buffer = serialized_state(a)
    continued = a.step_through([1e-3] * 5, OUTPUTS, t0=5e-3)
    b = make_slave("copy")
    b.initialize()
    restored = fmi2FMUstate()
    assert b.call("fmi2DeSerializeFMUstate", buffer, len(buffer), byref(restored)) == OK, b.log_text()
    assert b.call("fmi2SetFMUstate", restored) == OK
    again = b.step_through([1e-3] * 5, OUTPUTS, t0=5e-3)
    for name in OUTPUTS:
        assert np.array_equal(continued[name].view(np.uint64), again[name].view(np.uint64)), name
