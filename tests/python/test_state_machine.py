"""The FMI 2.0 Co-Simulation state machine, through fmpy's low-level FMU2Slave.

Every forbidden call or bad argument must return fmi2Error, log a message through the host
logger that names the function and the variable or problem, and leave the instance in the
Error state, where (FMI 2.0.4, 4.2.4) getters, fmi2Reset, fmi2FreeInstance and the FMU-state
functions remain. fmi2Reset must bring the instance back to Instantiated with the start
values, and a full run must work again.
"""

import math

import numpy as np
import pytest
from fmpy.fmi2 import fmi2LastSuccessfulTime

from ieha_support import DISCARD, ERROR, OK

STOP = 0.01  # stopTime given to fmi2SetupExperiment in these tests [s]
H = 1e-4


def at_instantiated(s):
    pass


def at_initialization(s):
    s.fmu.setupExperiment(startTime=0.0, stopTime=STOP)
    s.fmu.enterInitializationMode()


def at_step_complete(s, steps=5):
    at_initialization(s)
    s.fmu.exitInitializationMode()
    for i in range(steps):
        assert s.do_step(i * H, H) == OK
    return steps * H


def at_terminated(s):
    at_step_complete(s)
    assert s.call("fmi2Terminate") == OK


def set_real(name, value):
    return lambda s: s.set_value(name, value)


# (id, how to get there, the faulty call, substrings the error message must contain)
CASES = [
    ("doStep in Instantiated", at_instantiated, lambda s: s.do_step(0.0, H),
     ["fmi2DoStep", "illegal call sequence", "Instantiated"]),
    ("doStep in InitializationMode", at_initialization, lambda s: s.do_step(0.0, H),
     ["fmi2DoStep", "illegal call sequence", "InitializationMode"]),
    ("fixed parameter after initialization", at_step_complete, set_real("load.mass", 5.0),
     ["fmi2SetReal", "load.mass", "StepComplete"]),
    ("fixed Integer parameter after initialization", at_step_complete,
     lambda s: s.set_value("pump.pistons", 10), ["fmi2SetInteger", "pump.pistons"]),
    ("NaN input", at_step_complete, set_real("spool.position", math.nan),
     ["fmi2SetReal", "spool.position", "NaN", "not a finite number"]),
    ("inf input", at_step_complete, set_real("load.force", math.inf),
     ["fmi2SetReal", "load.force", "inf", "not a finite number"]),
    ("-inf parameter", at_initialization, set_real("load.mass", -math.inf),
     ["fmi2SetReal", "load.mass", "not a finite number"]),
    ("below min", at_instantiated, set_real("load.mass", -1.0),
     ["fmi2SetReal", "load.mass", "-1", "minimum 0"]),
    ("below min in initialization", at_initialization, set_real("cylinder.vent_radius", -1e-3),
     ["fmi2SetReal", "cylinder.vent_radius", "minimum"]),
    ("Integer above max", at_initialization, lambda s: s.set_value("solver.method", 3),
     ["fmi2SetInteger", "solver.method", "maximum 2"]),
    ("Integer below min", at_instantiated, lambda s: s.set_value("pump.pistons", 0),
     ["fmi2SetInteger", "pump.pistons", "minimum 1"]),
    ("load.mode above max", at_initialization, lambda s: s.set_value("load.mode", 2),
     ["fmi2SetInteger", "load.mode", "maximum 1"]),
    ("load.mode after initialization", at_step_complete, lambda s: s.set_value("load.mode", 1),
     ["fmi2SetInteger", "load.mode"]),
    ("model.pump above max", at_initialization, lambda s: s.set_value("model.pump", 2),
     ["fmi2SetInteger", "model.pump", "maximum 1"]),
    ("model.distributor after initialization", at_step_complete, lambda s: s.set_value("model.distributor", 1),
     ["fmi2SetInteger", "model.distributor"]),
    ("distributor.opening_law below min", at_instantiated, lambda s: s.set_value("distributor.opening_law", -1),
     ["fmi2SetInteger", "distributor.opening_law", "minimum 0"]),
    ("air fraction above max", at_initialization, set_real("fluid.air_fraction", 0.5),
     ["fmi2SetReal", "fluid.air_fraction", "maximum"]),
    ("set an output", at_initialization, set_real("rod.position", 0.1),
     ["fmi2SetReal", "rod.position"]),
    ("unknown Real value reference in setReal", at_step_complete,
     lambda s: s.call("fmi2SetReal", *_vr_args(12345, 1.0)), ["fmi2SetReal", "12345"]),
    ("unknown value reference in getReal", at_step_complete,
     lambda s: s.call("fmi2GetReal", *_vr_args(12345, 0.0)), ["fmi2GetReal", "12345"]),
    ("Integer value reference of no Integer", at_initialization,
     lambda s: s.call("fmi2SetInteger", *_vr_args(130, 1, int)), ["fmi2SetInteger", "130"]),
    ("doStep after terminate", at_terminated, lambda s: s.do_step(5 * H, H),
     ["fmi2DoStep", "illegal call sequence", "Terminated"]),
    ("wrong communication point", at_step_complete, lambda s: s.do_step(7 * H, H),
     ["fmi2DoStep", "currentCommunicationPoint", "does not match"]),
    ("communication point in the past", at_step_complete, lambda s: s.do_step(0.0, H),
     ["fmi2DoStep", "currentCommunicationPoint"]),
    ("zero step", at_step_complete, lambda s: s.do_step(5 * H, 0.0),
     ["fmi2DoStep", "communicationStepSize", "positive"]),
    ("negative step", at_step_complete, lambda s: s.do_step(5 * H, -H),
     ["fmi2DoStep", "communicationStepSize", "positive"]),
    ("NaN step", at_step_complete, lambda s: s.do_step(5 * H, math.nan),
     ["fmi2DoStep", "communicationStepSize"]),
    ("step past stopTime", at_step_complete, lambda s: s.do_step(5 * H, STOP),
     ["fmi2DoStep", "stopTime"]),
    ("terminate twice", at_terminated, lambda s: s.call("fmi2Terminate"),
     ["fmi2Terminate", "illegal call sequence"]),
    ("exitInitializationMode twice", at_step_complete, lambda s: s.call("fmi2ExitInitializationMode"),
     ["fmi2ExitInitializationMode", "illegal call sequence"]),
    ("setupExperiment after initialization", at_step_complete,
     lambda s: s.call("fmi2SetupExperiment", 0, 0.0, 0.0, 0, 0.0), ["fmi2SetupExperiment"]),
    ("stopTime before startTime", at_instantiated,
     lambda s: s.call("fmi2SetupExperiment", 0, 0.0, 1.0, 1, 0.5), ["fmi2SetupExperiment", "stopTime"]),
    ("negative tolerance", at_instantiated,
     lambda s: s.call("fmi2SetupExperiment", 1, -1e-6, 0.0, 0, 0.0), ["fmi2SetupExperiment", "tolerance"]),
    ("enterInitializationMode twice", at_initialization,
     lambda s: s.call("fmi2EnterInitializationMode"), ["fmi2EnterInitializationMode", "illegal call sequence"]),
    ("cancelStep without an asynchronous step", at_step_complete,
     lambda s: s.call("fmi2CancelStep"), ["fmi2CancelStep", "illegal call sequence"]),
    ("invalid parameter found at exitInitializationMode", at_initialization,
     lambda s: (s.set_value("cylinder.initial_position", 1.0), s.call("fmi2ExitInitializationMode"))[1],
     ["fmi2ExitInitializationMode", "cylinder.initial_position"]),
    ("getReal in Instantiated", at_instantiated,
     lambda s: s.call("fmi2GetReal", *_vr_args(10, 0.0)), ["fmi2GetReal", "illegal call sequence"]),
    ("a parameter as the known of fmi2GetDirectionalDerivative", at_step_complete,
     lambda s: s.call("fmi2GetDirectionalDerivative", *_vr_args(12, 0.0)[:2], *_vr_args(150, 1.0), _vr_args(0, 0.0)[2]),
     ["fmi2GetDirectionalDerivative", "load.mass is not a known"]),
]


def _vr_args(ref, value, type_=float):
    from ctypes import c_double, c_int, c_uint

    vrs = (c_uint * 1)(ref)
    values = ((c_double if type_ is float else c_int) * 1)(value)
    return vrs, 1, values


@pytest.mark.parametrize("prepare, faulty, expected", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_refused_call_is_an_error_then_reset_recovers(make_slave, defaults, prepare, faulty, expected):
    s = make_slave("sm")
    prepare(s)
    before = len(s.log)
    assert faulty(s) == ERROR, s.log_text()
    errors = [r for r in s.log[before:] if r.status == ERROR]
    assert errors, "the error was not logged"
    assert all(r.category == "logStatusError" and r.instance == "sm" for r in errors)
    message = errors[-1].message
    for part in expected:
        assert part in message, f"{part!r} missing from the log message {message!r}"

    # Error state: getters still answer (values for debugging only), stepping is refused.
    assert s.call("fmi2GetReal", *_vr_args(s.variables["rod.position"].valueReference, 0.0)) == OK
    (x,) = s.get_reals(["spool.position"])
    assert math.isfinite(x)
    assert s.do_step(0.0, H) == ERROR
    assert "Error" in s.log[-1].message

    # fmi2Reset: back to Instantiated with the start values, and a full run works again.
    assert s.call("fmi2Reset") == OK
    assert s.set_value("load.mass", defaults["load.mass"]) == OK  # settable only before init
    s.fmu.setupExperiment(startTime=0.0, stopTime=STOP)  # allowed only in Instantiated
    s.fmu.enterInitializationMode()
    assert s.get_reals(["cylinder.vent_radius", "solver.step"]) == [
        defaults["cylinder.vent_radius"], defaults["solver.step"]]
    assert s.fmu.getInteger(s.vrs(["pump.pistons", "solver.method"])) == [
        defaults["pump.pistons"], defaults["solver.method"]]
    assert s.set_value("spool.position", -4e-4) == OK
    s.fmu.exitInitializationMode()
    n_errors = len(s.errors())
    r = s.step_through([H] * int(round(STOP / H)), ["carriage.eccentricity", "rod.position"])
    assert r["carriage.eccentricity"][-1] < 0 and r["rod.position"][-1] > 0
    assert s.call("fmi2Terminate") == OK
    assert len(s.errors()) == n_errors
    s.free()


def test_reset_restores_start_values_and_reproduces_a_fresh_run(make_slave):
    """Parameters set before a reset are forgotten; the rerun equals a fresh instance's run."""
    outputs = ["carriage.eccentricity", "rod.position", "cylinder.p_a", "cylinder.p_b"]
    fresh = make_slave("fresh").simulate(STOP, H, outputs, {"spool.position": -4e-4})
    s = make_slave("reused")
    s.simulate(STOP, H, outputs, {"spool.position": 3e-4, "load.mass": 2.0, "pump.pistons": 10})
    assert s.call("fmi2Reset") == OK
    again = s.simulate(STOP, H, outputs, {"spool.position": -4e-4})
    for name in outputs:
        assert np.array_equal(again[name], fresh[name]), name


def test_setters_are_all_or_nothing(make_slave):
    """One bad value in a setter call: no value of that call is stored."""
    s = make_slave()
    at_step_complete(s)
    assert s.set_value("spool.position", -2e-4) == OK
    assert s.set_value("load.force", 5.0) == OK
    from ctypes import c_double, c_uint

    refs = s.vrs(["spool.position", "load.force"])
    status = s.call("fmi2SetReal", (c_uint * 2)(*refs), 2, (c_double * 2)(3e-4, math.nan))
    assert status == ERROR
    assert "no value of this call was set" in s.errors()[-1].message
    assert s.get_reals(["spool.position", "load.force"]) == [-2e-4, 5.0]


def test_inputs_are_settable_between_steps(make_slave):
    s = make_slave()
    t = at_step_complete(s)
    assert s.set_value("spool.position", 2e-4) == OK
    assert s.set_value("load.force", -3.0) == OK
    assert s.set_value("load.position", 0.01) == OK
    assert s.set_value("load.velocity", -0.02) == OK
    for storage in (True, False):
        assert s.set_value("storage.active", storage) == OK
        assert s.fmu.getBoolean(s.vrs(["storage.active"])) == [int(storage)]
        assert s.do_step(t, H) == OK
        t += H
    assert not s.errors(), s.log_text()


def test_communication_point_within_rounding_is_accepted(make_slave):
    """Masters accumulate time differently: a point within rounding of the FMU's time is the
    same point; one off by 1e-6 relative (0.2 ns at 0.2 ms here) is not."""
    s = make_slave()
    t = at_step_complete(s, steps=2)
    assert s.do_step(t * (1 + 1e-14), H) == OK
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(3 * H, rel=1e-12)
    t = 3 * H
    assert s.do_step(t * (1 + 1e-6), H) == ERROR
    assert "currentCommunicationPoint" in s.errors()[-1].message


def test_step_ending_exactly_at_stop_time_is_accepted(make_slave):
    s = make_slave()
    t = at_step_complete(s)
    assert s.do_step(t, STOP - t) == OK
    assert s.call("fmi2Terminate") == OK
    assert not s.errors(), s.log_text()


def test_get_real_status_reports_the_last_successful_time(make_slave):
    s = make_slave()
    t = at_step_complete(s, steps=7)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(t, rel=1e-12)
    assert s.fmu.getBooleanStatus(3) is False  # fmi2Terminated: the slave never asks to stop


def test_numerical_failure_is_discarded_and_keeps_the_last_communication_point(make_slave):
    """Explicit RK4 at the 1e-4 s default step is far beyond its stability limit for the
    stiff carriage and chamber pressure modes: a step diverges. fmi2DoStep must then return
    fmi2Discard (not an error), keep the state of the last communication point, report that
    point as fmi2LastSuccessfulTime, allow the getters and fmi2Terminate, refuse fmi2DoStep."""
    outputs = ["carriage.eccentricity", "carriage.p_a", "carriage.p_b", "rod.position", "cylinder.p_a"]
    s = make_slave("rk4_too_coarse")
    s.initialize({"spool.position": -4.75e-4, "solver.method": 1})
    t = 0.0
    for _ in range(1000):
        before = s.get_reals(outputs)
        status = s.do_step(t, H)
        if status != OK:
            break
        t += H
    else:
        pytest.fail("RK4 at 1e-4 s never failed: the divergence check is missing?")
    assert status == DISCARD, s.log_text()
    assert not s.errors()
    discard = s.records(status=DISCARD)[-1]
    assert discard.category == "logStatusDiscard"
    assert "fmi2DoStep" in discard.message and "discarded" in discard.message
    assert s.get_reals(outputs) == before, "the state of the last communication point is kept"
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == t
    assert s.do_step(t, H) == ERROR  # StepFailed: fmi2DoStep is not allowed
    assert s.call("fmi2Reset") == OK


def test_terminate_after_discard(make_slave):
    s = make_slave()
    s.initialize({"spool.position": -4.75e-4, "solver.method": 1})
    t, status = 0.0, OK
    while status == OK and t < 0.1:
        status = s.do_step(t, H)
        t += H
    assert status == DISCARD
    assert s.call("fmi2Terminate") == OK  # allowed in StepFailed
    assert s.get_reals(["rod.position"])  # and getters after it
    assert not s.errors(), s.log_text()


def test_free_instance_in_every_state(make_slave):
    for prepare in (at_instantiated, at_initialization, at_step_complete, at_terminated):
        s = make_slave()
        prepare(s)
        s.free()
    s = make_slave()
    at_step_complete(s)
    s.set_value("load.mass", 1.0)  # -> Error
    s.free()


def test_null_component_and_null_logger_do_not_crash(fmu_dir, model_description):
    """Robustness at the C boundary: a NULL component is refused with fmi2Error, fmi2FreeInstance
    (NULL) is a no-op, and an instance whose host passed no logger still reports errors by
    status."""
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions

    callbacks = fmi2CallbackFunctions()  # every pointer NULL, the logger included
    f = FMU2Slave(guid=model_description.guid, unzipDirectory=str(fmu_dir),
                  modelIdentifier=model_description.coSimulation.modelIdentifier, instanceName="nolog")
    try:
        f.instantiate(callbacks=callbacks)
        for call in (lambda: f.fmi2DoStep(None, 0.0, H, 1), lambda: f.fmi2Terminate(None),
                     lambda: f.fmi2Reset(None)):
            try:
                status = call()
            except Exception as e:  # fmpy raises for status > warning
                status = e.status
            assert status == ERROR
        f.fmi2FreeInstance(None)
        try:
            f.doStep(0.0, H)  # Instantiated: an error, with nowhere to log it
            pytest.fail("fmi2DoStep in Instantiated was accepted")
        except Exception as e:
            assert e.status == ERROR
        assert f.fmi2Reset(f.component) == OK
    finally:
        f.freeInstance()
