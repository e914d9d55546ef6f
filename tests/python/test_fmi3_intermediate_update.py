"""FMI 3.0 intermediate update (Co-Simulation): the importer's callback at the end of every
internal step of an accepted fmi3DoStep, where it reads the intermediate variables it asked
for (the rod's motion and force, the cylinder's pressures, the carriage, the flow)."""

import xml.etree.ElementTree as ET
from ctypes import byref, c_double, c_int32, c_uint32
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

from ieha_support import closing_factory

INTERMEDIATE = ["rod.position", "rod.velocity", "rod.force", "cylinder.p_a", "cylinder.p_b",
                "carriage.eccentricity", "pump.flow"]
SPOOL_STEP = -0.95 * 5e-4  # Fig. 2.9's step


class Recorder:
    """An FMU3Slave whose intermediate-update callback records (time, the intermediate
    variables' values, the status of the read) at every call, and may call `extra` there."""

    def __init__(self, fmu3_dir, md3, required=None, extra=None):
        self.vr = {v.name: v.valueReference for v in md3.modelVariables}
        self.required = [self.vr[n] for n in INTERMEDIATE] if required is None else required
        self.points, self.messages, self.extra = [], [], extra
        self.slave = FMU3Slave(guid=md3.guid, unzipDirectory=fmu3_dir, modelIdentifier="ieha",
                               instanceName="fmi3-intermediate")
        self.slave.instantiate(
            logMessage=lambda _env, status, category, message: self.messages.append(message.decode()),
            intermediateUpdate=self.callback, requiredIntermediateVariables=self.required)

    def callback(self, _env, time, set_requested, get_allowed, finished, can_return_early, _early, _early_time):
        n = len(self.required)
        values = (c_double * n)()
        status = self.slave.dll.fmi3GetFloat64(self.slave.component, (c_uint32 * n)(*self.required), n, values, n)
        self.points.append((time, list(values), status, (set_requested, get_allowed, finished, can_return_early)))
        if self.extra is not None:
            self.extra(self)

    def start(self, **values):
        for name, value in values.items():
            if name == "pump.pistons":
                self.slave.setUInt64([self.vr[name]], [value])
            elif isinstance(value, int):
                self.slave.setInt32([self.vr[name]], [value])
            else:
                self.slave.setFloat64([self.vr[name]], [value])
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()

    def close(self):
        self.slave.freeInstance()


@pytest.fixture
def recorder(fmu3_dir, md3):
    yield from closing_factory(lambda **kwargs: Recorder(fmu3_dir, md3, **kwargs))


def test_fmi3_declares_the_intermediate_variables(fmu3_dir, md3):
    assert md3.coSimulation.providesIntermediateUpdate
    assert not md3.coSimulation.canReturnEarlyAfterIntermediateUpdate
    # fmpy does not read the variables' intermediateUpdate attribute.
    root = ET.parse(Path(fmu3_dir) / "modelDescription.xml").getroot()
    flagged = sorted(v.get("name") for v in root.iter() if v.get("intermediateUpdate") == "true")
    assert flagged == sorted(INTERMEDIATE)


@pytest.mark.parametrize("start", [
    {"spool.position": SPOOL_STEP},
    {"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": 10},
], ids=["averaged", "per-piston N=10"])
def test_every_internal_step_is_reported_in_order(recorder, start):
    """At the defaults the error control halves grid steps after the spool's step: the
    callback comes at the end of each accepted piece, in time order, the last at the step's
    end with the values read after it."""
    r = recorder()
    r.start(**start)
    t, h = 0.0, 1e-3
    for _ in range(5):
        before = len(r.points)
        r.slave.doStep(t, h)
        step_points = r.points[before:]
        times = [p[0] for p in step_points]
        assert len(times) >= 2 and all(a < b for a, b in zip(times, times[1:]))
        assert t < times[0] and times[-1] == pytest.approx(t + h, rel=0, abs=1e-15)
        assert all(p[2] == 0 and p[3] == (False, True, True, False) for p in step_points)
        assert step_points[-1][1] == r.slave.getFloat64(r.required), "the last is the step's end"
        t += h
    assert np.ptp([p[1][0] for p in r.points]) > 0, "the rod moved"


@pytest.mark.parametrize("start", [
    {"spool.position": SPOOL_STEP, "solver.step": 1e-4},
    {"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": 10},
], ids=["averaged at 0.1 ms", "per-piston N=10"])
def test_the_values_are_those_of_a_run_that_stops_there(recorder, start):
    """Without error control (solver.tolerance = 0) every internal step is a grid step, so a run
    whose communication points are the reported times takes the same steps: the values read
    there are the same, bit for bit."""
    start = {**start, "solver.tolerance": 0.0}
    r = recorder()
    r.start(**start)
    for k in range(3):
        r.slave.doStep(k * 1e-3, 1e-3)
    assert len(r.points) >= 18, "several internal steps per communication step"
    check = recorder(required=[])
    check.start(**start)
    now = 0.0
    for time, values, _, _ in r.points:
        check.slave.doStep(now, time - now)
        now = time
        assert check.slave.getFloat64(r.required) == values, time


def test_only_the_required_variables_are_read_there(recorder):
    def read_another(rec):
        status = rec.slave.dll.fmi3GetFloat64(rec.slave.component, (c_uint32 * 1)(rec.vr["accumulator.pressure"]), 1,
                                              (c_double * 1)(), 1)
        rec.points[-1] = rec.points[-1] + (status,)

    r = recorder(extra=read_another)
    vr_position = r.vr["rod.position"]
    r.start(**{"spool.position": SPOOL_STEP})
    with pytest.raises(FMICallException):
        r.slave.doStep(0.0, 1e-3)
    assert r.points[0][-1] == 3, "the read of a variable not asked for is an error"
    assert len(r.points) == 1, "no callback after the failed call"
    assert any("is not an intermediate variable of this instance" in m for m in r.messages), r.messages
    # The error ends in Terminated (FMI 3.0), where values are still read, and reset starts again.
    assert r.slave.getFloat64([vr_position]) == [r.slave.getFloat64([vr_position])[0]]
    with pytest.raises(FMICallException):
        r.slave.doStep(1e-3, 1e-3)
    r.slave.reset()


def test_no_other_function_is_called_there(recorder):
    def step_again(rec):
        flags, reached = [fmi3Boolean() for _ in range(3)], fmi3Float64()
        status = rec.slave.dll.fmi3DoStep(rec.slave.component, 0.0, 1e-3, True, *[byref(f) for f in flags],
                                          byref(reached))
        rec.points[-1] = rec.points[-1] + (status,)

    r = recorder(extra=step_again)
    r.start(**{"spool.position": SPOOL_STEP})
    with pytest.raises(FMICallException):
        r.slave.doStep(0.0, 1e-3)
    assert r.points[0][-1] == 3
    assert any("fmi3DoStep: illegal call sequence: not allowed in state IntermediateUpdateMode" in m
               for m in r.messages), r.messages


@pytest.mark.parametrize("required, why", [
    ("accumulator.pressure", "which is no variable with intermediateUpdate=\"true\""),
    ("rod.position", "without an intermediateUpdate callback"),
])
def test_instantiation_checks_the_required_variables(fmu3_dir, md3, required, why):
    vr = {v.name: v.valueReference for v in md3.modelVariables}
    messages = []
    slave = FMU3Slave(guid=md3.guid, unzipDirectory=fmu3_dir, modelIdentifier="ieha", instanceName="fmi3-iu-refused")
    callback = None if "without" in why else (lambda *args: None)
    with pytest.raises(Exception):
        slave.instantiate(logMessage=lambda _e, _s, _c, m: messages.append(m.decode()),
                          intermediateUpdate=callback, requiredIntermediateVariables=[vr[required]])
    assert any(why in m for m in messages), messages


def test_output_derivatives_are_those_at_the_internal_step(recorder):
    """fmi3GetOutputDerivatives there: the rod position's first derivative is the rod velocity
    read at the same internal step, bit for bit (der(Y) = Y')."""
    def derivative(rec):
        out = (c_double * 1)()
        status = rec.slave.dll.fmi3GetOutputDerivatives(rec.slave.component, (c_uint32 * 1)(rec.vr["rod.position"]), 1,
                                                        (c_int32 * 1)(1), out, 1)
        rec.points[-1] = rec.points[-1] + (status, out[0])

    r = recorder(extra=derivative)
    r.start(**{"spool.position": SPOOL_STEP, "model.pump": 1, "pump.pistons": 10})
    for k in range(3):
        r.slave.doStep(k * 1e-3, 1e-3)
    velocity = INTERMEDIATE.index("rod.velocity")
    assert all(p[4] == 0 and p[5] == p[1][velocity] for p in r.points)
    assert len({p[5] for p in r.points}) > 10, "the velocity changes from step to step"
