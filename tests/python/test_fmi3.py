"""The FMI 3.0 FMU (target/fmu/ieha-fmi3.fmu) against the FMI 2.0 one: the same variables and
value references, the same results bit for bit in Co-Simulation and Model Exchange (one
library, one model), and FMI 3.0's own rules: its state machine, `time`, value counts, types
without variables, instantiation arguments, FMU states and logging."""

from ctypes import byref, c_double

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi3 import (FMU3Model, FMU3Slave, fmi3Boolean, fmi3ClockUpdateCallback, fmi3Float32, fmi3Float64,
                       fmi3IntermediateUpdateCallback, fmi3LockPreemptionCallback, fmi3LogMessageCallback,
                       fmi3UnlockPreemptionCallback, fmi3ValueReference)
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model
from fmpy.validation import validate_fmu

from ieha_support import closing_factory

# FMI 3.0's name of each FMI 2.0 variable type.
TYPE_NAMES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}

OUTPUTS = ["rod.position", "rod.velocity", "rod.force", "carriage.eccentricity", "pump.flow", "cylinder.p_a",
           "cylinder.p_b", "accumulator.pressure", "energy.shaft", "pump.piston_pressure"]


class Slave3:
    """An FMU3Slave whose log messages are recorded as (status, category, message)."""

    def __init__(self, fmu3_dir, md3, name="fmi3-test", logging_on=False):
        self.messages = []

        def record(_env, status, category, message):
            self.messages.append((status, (category or b"").decode(), message.decode()))

        self.callback = fmi3LogMessageCallback(record)
        self.slave = FMU3Slave(guid=md3.guid, unzipDirectory=fmu3_dir,
                               modelIdentifier=md3.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate(loggingOn=logging_on, logMessage=record)
        self.vr = {v.name: v.valueReference for v in md3.modelVariables}

    def errors(self):
        return [m for s, _, m in self.messages if s == 3]

    def close(self):
        self.slave.freeInstance()


@pytest.fixture
def slave3(fmu3_dir, md3):
    yield from closing_factory(lambda **kwargs: Slave3(fmu3_dir, md3, **kwargs))


def test_the_fmi3_fmu_passes_fmpys_validation(fmu3_path):
    assert validate_fmu(str(fmu3_path)) == []


def test_every_variable_is_in_both_fmus_with_its_value_reference(model_description, md3):
    fmi2 = {v.name: v for v in model_description.modelVariables}
    fmi3 = {v.name: v for v in md3.modelVariables}
    # What only FMI 3.0 declares: the independent variable, which FMI 2.0 leaves implicit,
    # the piston pressures as one array sized by the structural pump.pistons, and the
    # detailed forms' states with their derivatives (Model Exchange).
    assert fmi3.pop("time").causality == "independent"
    pressures = fmi3.pop("pump.piston_pressures")
    assert [d.valueReference for d in pressures.dimensions] == [fmi2["pump.pistons"].valueReference]
    pistons = fmi2["pump.pistons"].valueReference
    for name, length in [("distributor.motion", 2), ("pump.line_contents", 2), ("pump.chamber_contents", pistons)]:
        state, derivative = fmi3.pop(name), fmi3.pop(f"der({name})")
        assert derivative.derivative is state and state.causality == derivative.causality == "local", name
        for v in (state, derivative):
            d = v.dimensions[0]
            assert (d.valueReference if length == pistons else int(d.start)) == length, v.name
    assert sorted(fmi3) == sorted(fmi2)
    structural = {"pump.pistons": ("UInt64", "structuralParameter")}
    for name, v2 in fmi2.items():
        v3 = fmi3[name]
        kind, causality = structural.get(name, (TYPE_NAMES[v2.type], v2.causality))
        assert (v3.valueReference, v3.type, v3.causality, v3.variability, v3.initial) == (
            v2.valueReference, kind, causality, v2.variability, v2.initial), name
        # fmpy reads no min or max of UInt64 variables.
        bounds = (None, None) if v3.type == "UInt64" else (v2.min, v2.max)
        assert (v3.start, v3.min, v3.max, v3.unit, v3.nominal) == (v2.start, *bounds, v2.unit, v2.nominal), name
    assert len({v.valueReference for v in md3.modelVariables}) == len(md3.modelVariables), "unique across types"


@pytest.mark.parametrize("case", [
    {"spool.position": -0.95e-4},
    {"spool.position": -0.95e-4, "model.pump": 1, "pump.pistons": 10},
    {"spool.position": 0.5e-4, "model.distributor": 1, "storage.active": True},
], ids=["averaged", "per-piston N=10", "dynamic distributor in storage"])
def test_co_simulation_gives_the_fmi2_results_bit_for_bit(fmu_path, fmu3_path, case):
    """Both FMUs run the same library's model: every output at every point is the same double."""
    kwargs = dict(stop_time=0.02, output_interval=1e-3, start_values=case, output=OUTPUTS)
    fmi2 = simulate_fmu(str(fmu_path), fmi_type="CoSimulation", **kwargs)
    fmi3 = simulate_fmu(str(fmu3_path), fmi_type="CoSimulation", **kwargs)
    assert len(fmi3) == len(fmi2) == 21
    for name in OUTPUTS:
        np.testing.assert_array_equal(fmi3[name], fmi2[name], err_msg=name)
    assert np.ptp(fmi3["carriage.eccentricity"]) > 0, "the spool step moved the carriage"


def test_model_exchange_gives_the_fmi2_derivatives_bit_for_bit(fmu_dir, model_description, fmu3_dir, md3):
    """The same states give the same derivatives: FMI 3.0's vector is FMI 2.0's, then the
    detailed forms' states, which the averaged model holds at 0."""
    vr = {v.name: v.valueReference for v in md3.modelVariables}
    fmi2 = FMU2Model(guid=model_description.guid, unzipDirectory=fmu_dir, modelIdentifier="ieha", instanceName="me2")
    fmi3 = FMU3Model(guid=md3.guid, unzipDirectory=fmu3_dir, modelIdentifier="ieha", instanceName="me3")
    fmi2.instantiate()
    fmi3.instantiate()
    try:
        fmi2.setupExperiment(startTime=0.0)
        for m, setter in [(fmi2, fmi2.setReal), (fmi3, fmi3.setFloat64)]:
            setter([vr["spool.position"]], [-0.95 * 5e-4])
            m.enterInitializationMode()
            m.exitInitializationMode()
        fmi2.enterContinuousTimeMode()
        fmi3.updateDiscreteStates()
        fmi3.enterContinuousTimeMode()
        n2, n3 = model_description.numberOfContinuousStates, fmi3.getNumberOfContinuousStates()
        assert (n2, n3, md3.numberOfContinuousStates) == (13, 37, 37)
        x2, x3, dx2, dx3 = (c_double * n2)(), (c_double * n3)(), (c_double * n2)(), (c_double * n3)()
        fmi3.getContinuousStates(x3, n3)
        x3[4] = 1e-3  # the rod 1 mm out
        x3[8] = 1e-6  # some liquid in Rp
        x2[:] = x3[:n2]
        fmi2.setTime(2e-3)
        fmi3.setTime(2e-3)
        fmi2.fmi2SetContinuousStates(fmi2.component, x2, n2)
        fmi3.fmi3SetContinuousStates(fmi3.component, x3, n3)
        fmi2.fmi2GetDerivatives(fmi2.component, dx2, n2)
        fmi3.getContinuousStateDerivatives(dx3, n3)
        assert list(dx3[:n2]) == list(dx2) and any(v != 0.0 for v in dx2)
        assert list(dx3[n2:]) == [0.0] * (n3 - n2)
    finally:
        fmi2.freeInstance()
        fmi3.freeInstance()


def test_model_exchange_agrees_with_fmi2_within_cvodes_tolerance(fmu_path, fmu3_path):
    """fmpy's CVODE on either FMU: the same derivatives, but FMI 3.0's held states enter
    CVODE's error norm, so its steps differ; at rtol 1e-8 the runs differ by CVODE's global
    error, about 2e-7 of each output's range here: 2e-6 bounds it ten times over."""
    outputs = ["rod.position", "carriage.eccentricity", "pump.flow", "cylinder.p_a", "accumulator.volume"]
    kwargs = dict(stop_time=0.05, output_interval=1e-3, start_values={"spool.position": -0.95 * 5e-4},
                  output=outputs, fmi_type="ModelExchange", relative_tolerance=1e-8)
    fmi2 = simulate_fmu(str(fmu_path), **kwargs)
    fmi3 = simulate_fmu(str(fmu3_path), **kwargs)
    for name in outputs:
        np.testing.assert_allclose(fmi3[name], fmi2[name], rtol=0, atol=2e-6 * np.max(np.abs(fmi2[name])),
                                   err_msg=name)
    assert fmi3["rod.position"][-1] > 1e-3, "the rod moved"


def test_model_exchange_instantiates_and_refuses_co_simulation_calls(fmu3_dir, md3):
    messages = []

    def record(_env, status, category, message):
        messages.append(message.decode())

    model = FMU3Model(guid=md3.guid, unzipDirectory=fmu3_dir, modelIdentifier="ieha", instanceName="fmi3-me")
    model.instantiate(logMessage=record)
    try:
        assert model.getNumberOfEventIndicators() == 1
        model.enterInitializationMode()
        model.exitInitializationMode()
        flags, reached = [fmi3Boolean() for _ in range(3)], fmi3Float64()
        with pytest.raises(FMICallException):
            model.fmi3DoStep(model.component, 0.0, 1e-3, True, *[byref(f) for f in flags], byref(reached))
        assert any("fmi3DoStep: a Co-Simulation function, but the instance was instantiated for Model Exchange" in m
                   for m in messages), messages
    finally:
        model.freeInstance()


def test_an_error_ends_in_terminated_and_reset_starts_again(slave3):
    s = slave3()
    with pytest.raises(FMICallException):
        s.slave.doStep(0.0, 1e-3)
    assert any("fmi3DoStep: illegal call sequence: not allowed in state Instantiated" in m for m in s.errors())
    # FMI 3.0 section 2.3.1: after fmi3Error the FMU is Terminated, where values can be read...
    assert s.slave.getFloat64([s.vr["cylinder.area_a"]])[0] > 0
    # ...and not stepped: only fmi3Reset (or fmi3FreeInstance) leads on.
    with pytest.raises(FMICallException):
        s.slave.enterInitializationMode()
    s.slave.reset()
    s.slave.enterInitializationMode(startTime=0.0)
    s.slave.exitInitializationMode()
    _, terminate, early, reached = s.slave.doStep(0.0, 1e-3)
    assert (terminate, early, reached) == (False, False, 1e-3)
    s.slave.terminate()


def test_time_is_read_and_never_set(slave3):
    s = slave3()
    s.slave.enterInitializationMode(startTime=0.5)
    s.slave.exitInitializationMode()
    for k in range(3):
        s.slave.doStep(0.5 + k * 1e-3, 1e-3)
    time, position = s.slave.getFloat64([0, s.vr["rod.position"]])
    assert time == pytest.approx(0.503, abs=1e-12)
    with pytest.raises(FMICallException):
        s.slave.setFloat64([0], [1.0])
    assert any("value reference 0 is time" in m for m in s.errors())


def test_values_are_counted_and_types_without_variables_are_refused(slave3):
    s = slave3()
    s.slave.enterInitializationMode()
    vr = (fmi3ValueReference * 2)(s.vr["rod.position"], s.vr["rod.velocity"])
    out = (fmi3Float64 * 3)()
    with pytest.raises(FMICallException):
        s.slave.fmi3GetFloat64(s.slave.component, vr, 2, out, 3)
    assert any("nValues = 3 but the 2 value references have 2 values" in m for m in s.errors())

    s2 = slave3(name="fmi3-types")
    s2.slave.enterInitializationMode()
    none = (fmi3ValueReference * 0)()
    assert s2.slave.fmi3GetFloat32(s2.slave.component, none, 0, (fmi3Float32 * 0)(), 0) == 0
    one = (fmi3ValueReference * 1)(s2.vr["rod.position"])
    with pytest.raises(FMICallException):
        s2.slave.fmi3GetFloat32(s2.slave.component, one, 1, (fmi3Float32 * 1)(), 1)
    assert any("fmi3GetFloat32: unknown value reference" in m and "no Float32 variable" in m for m in s2.errors())


def test_start_values_are_read_before_initialization(slave3, md3):
    s = slave3()
    starts = {v.name: v.start for v in md3.modelVariables}
    assert s.slave.getFloat64([s.vr["cylinder.area_a"]])[0] == float(starts["cylinder.area_a"])
    assert s.slave.getUInt64([s.vr["pump.pistons"]])[0] == int(starts["pump.pistons"])
    with pytest.raises(FMICallException):
        s.slave.getFloat64([s.vr["rod.force"]])
    assert any("rod.force has no start value" in m for m in s.errors())


def test_a_restored_fmu_state_repeats_the_steps_bit_for_bit(slave3):
    s = slave3()
    s.slave.setFloat64([s.vr["spool.position"]], [-0.95e-4])
    s.slave.enterInitializationMode()
    s.slave.exitInitializationMode()
    t = 0.0
    for _ in range(10):
        s.slave.doStep(t, 1e-3)
        t += 1e-3
    state = s.slave.getFMUState()
    serialized = s.slave.serializeFMUState(state)
    watched = [s.vr[n] for n in OUTPUTS]
    first = []
    for k in range(10):
        s.slave.doStep(t + k * 1e-3, 1e-3)
        first.append(s.slave.getFloat64(watched))
    restored = s.slave.deserializeFMUState(serialized)
    s.slave.setFMUState(restored)
    again = []
    for k in range(10):
        s.slave.doStep(t + k * 1e-3, 1e-3)
        again.append(s.slave.getFloat64(watched))
    assert again == first
    s.slave.freeFMUState(state)
    s.slave.freeFMUState(restored)


def test_without_logging_only_errors_reach_the_host(slave3):
    quiet = slave3(name="fmi3-quiet")
    quiet.slave.enterInitializationMode()
    # A spool beyond its stops is held but not followed: fmi3Warning, logged only with logging on.
    beyond = 1.0e-3
    status = quiet.slave.fmi3SetFloat64(quiet.slave.component, (fmi3ValueReference * 1)(quiet.vr["spool.position"]),
                                        1, (fmi3Float64 * 1)(beyond), 1)
    assert status == 1
    assert quiet.messages == []
    loud = slave3(name="fmi3-loud", logging_on=True)
    loud.slave.enterInitializationMode()
    loud.slave.fmi3SetFloat64(loud.slave.component, (fmi3ValueReference * 1)(loud.vr["spool.position"]),
                              1, (fmi3Float64 * 1)(beyond), 1)
    assert any(s == 1 and c == "logStatusWarning" and m.startswith("fmi3SetFloat64:") for s, c, m in loud.messages)


def test_set_debug_logging_without_categories_switches_them_all(slave3):
    """FMI 3.0 (2.3.1, fmi3SetDebugLogging): nCategories = 0 applies loggingOn to every
    category, the status categories too; errors are logged whatever is switched."""
    s = slave3(name="fmi3-switched")
    s.slave.enterInitializationMode()
    spool = (fmi3ValueReference * 1)(s.vr["spool.position"])

    def beyond_the_stops():
        assert s.slave.fmi3SetFloat64(s.slave.component, spool, 1, (fmi3Float64 * 1)(1.0e-3), 1) == 1
        return [c for _, c, _ in s.messages]

    assert s.slave.fmi3SetDebugLogging(s.slave.component, True, 0, None) == 0
    assert "logStatusWarning" in beyond_the_stops()
    s.messages.clear()
    assert s.slave.fmi3SetDebugLogging(s.slave.component, False, 0, None) == 0
    assert beyond_the_stops() == []
    assert s.slave.dll.fmi3SetFloat64(s.slave.component, spool, 1, (fmi3Float64 * 1)(float("nan")), 1) == 3
    assert [c for _, c, _ in s.messages] == ["logStatusError"]


def test_instantiation_refuses_what_the_fmu_does_not_offer(fmu3_dir, md3):
    messages = []

    def record(_env, status, category, message):
        messages.append(message.decode())

    callback = fmi3LogMessageCallback(record)
    slave = FMU3Slave(guid=md3.guid, unzipDirectory=fmu3_dir, modelIdentifier="ieha", instanceName="x")
    try:
        token, path, no_update = md3.guid.encode(), b"", fmi3IntermediateUpdateCallback()
        wrong = slave.fmi3InstantiateCoSimulation(b"x", b"{not-the-token}", path, False, False, False, False,
                                                  None, 0, None, callback, no_update)
        events = slave.fmi3InstantiateCoSimulation(b"x", token, path, False, False, True, False, None, 0, None,
                                                   callback, no_update)
        wrong_me = slave.fmi3InstantiateModelExchange(b"x", b"{not-the-token}", path, False, False, None, callback)
        scheduled = slave.fmi3InstantiateScheduledExecution(b"x", token, path, False, False, None, callback,
                                                             fmi3ClockUpdateCallback(), fmi3LockPreemptionCallback(),
                                                             fmi3UnlockPreemptionCallback())
        assert not wrong and not events and not wrong_me and not scheduled
        assert any(m.startswith("fmi3InstantiateCoSimulation: instantiationToken '{not-the-token}' does not match")
                   for m in messages)
        assert any(m.startswith("fmi3InstantiateModelExchange: instantiationToken") for m in messages)
        assert any("eventModeUsed = true" in m for m in messages)
        assert any("fmi3InstantiateScheduledExecution: not supported" in m for m in messages)
    finally:
        slave.freeLibrary()


def run_with_pistons(s, pistons, pump, steps):
    """Configures `pistons` pistons and the pump form `pump`, then steps the spool step."""
    s.slave.enterConfigurationMode()
    s.slave.setUInt64([s.vr["pump.pistons"]], [pistons])
    s.slave.exitConfigurationMode()
    s.slave.setInt32([s.vr["model.pump"]], [pump])
    s.slave.setFloat64([s.vr["spool.position"]], [-0.95 * 5e-4])
    s.slave.enterInitializationMode()
    s.slave.exitInitializationMode()
    for k in range(steps):
        s.slave.doStep(k * 1e-3, 1e-3)
    return steps * 1e-3


@pytest.mark.parametrize("pistons", [7, 10])
def test_the_structural_pump_pistons_sizes_the_piston_pressures(slave3, md3, pistons):
    """The averaged pump: each piston's port is open to side A while sin(theta_i) > 0 (2.43)-(2.46),
    theta_i = omega t + 2 pi i / N, so the array holds the two sides' pressures in that pattern."""
    s = slave3(name=f"fmi3-array-{pistons}")
    t = run_with_pistons(s, pistons, 0, 20)
    vr = s.vr
    pressures = s.slave.getFloat64([vr["pump.piston_pressures"]], nValues=pistons)
    assert s.slave.getUInt64([vr["pump.pistons"]]) == [pistons]
    assert pressures[0] == s.slave.getFloat64([vr["pump.piston_pressure"]])[0], "the first is the scalar output"
    omega = s.slave.getFloat64([vr["pump.speed"]])[0]
    on_a = [np.sin(omega * t + 2 * np.pi * i / pistons) > 0 for i in range(pistons)]
    side_a = {p for p, a in zip(pressures, on_a) if a}
    side_b = {p for p, a in zip(pressures, on_a) if not a}
    assert len(side_a) == len(side_b) == 1 and side_a != side_b, (pressures, on_a)


def test_the_per_piston_pump_gives_every_chamber(slave3):
    s = slave3(name="fmi3-array-pistons")
    run_with_pistons(s, 10, 1, 20)
    vr = s.vr
    pressures = s.slave.getFloat64([vr["pump.piston_pressures"]], nValues=10)
    assert pressures[0] == s.slave.getFloat64([vr["pump.piston_pressure"]])[0]
    # Ten distinct chambers between vacuum and the relief pressure, as many delivering as filling.
    relief = s.slave.getFloat64([vr["cylinder.relief_pressure"]])[0]
    assert len(set(pressures)) == 10
    assert all(-1.01325e5 <= p <= relief for p in pressures), pressures
    median = np.median(pressures)
    assert sum(p > median for p in pressures) == 5


def test_structural_parameters_are_set_before_initialization_only(slave3):
    s = slave3(name="fmi3-structural")
    vr = s.vr
    s.slave.setUInt64([vr["pump.pistons"]], [10])  # Instantiated: as fmpy's simulate_fmu does
    s.slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.slave.setUInt64([vr["pump.pistons"]], [12])
    assert any("pump.pistons is a structural parameter: it is set in Configuration Mode" in m for m in s.errors())
    assert s.slave.getUInt64([vr["pump.pistons"]]) == [10]
    s.slave.reset()
    with pytest.raises(FMICallException):
        s.slave.setInt32([vr["pump.pistons"]], [10])
    assert any("pump.pistons is a structural parameter, a UInt64 in FMI 3.0" in m for m in s.errors())
    s.slave.reset()
    s.slave.enterConfigurationMode()
    with pytest.raises(FMICallException):
        s.slave.setUInt64([vr["pump.pistons"]], [101])
    assert any("pump.pistons = 101 is above its maximum 100" in m for m in s.errors())
    s.slave.reset()
    s.slave.enterConfigurationMode()
    with pytest.raises(FMICallException):
        s.slave.setFloat64([vr["load.mass"]], [2.0])
    assert any("only structural parameters (fmi3SetUInt64) may be set there" in m for m in s.errors())
    s.slave.reset()
    s.slave.enterInitializationMode()
    s.slave.exitInitializationMode()
    with pytest.raises(FMICallException):
        s.slave.getFloat64([vr["pump.piston_pressures"]], nValues=19)
    assert any("nValues = 19 but the 1 value references have 20 values" in m for m in s.errors())
    s.slave.reset()
    s.slave.enterInitializationMode()
    with pytest.raises(FMICallException):
        s.slave.setFloat64([vr["pump.piston_pressures"]], [0.0] * 20)
    assert any("pump.piston_pressures is computed by the model: it cannot be set" in m for m in s.errors())
