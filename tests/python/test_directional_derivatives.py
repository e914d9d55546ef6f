"""fmi2GetDirectionalDerivative and fmi3GetDirectionalDerivative on Model Exchange: the columns
of the Jacobian of the derivatives with respect to the states, against the kinematic
identities of the equations and against central differences of fmi2GetDerivatives taken here;
both standards give the same numbers; Co-Simulation's outputs with respect to its inputs."""

import ctypes

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Model, FMU2Slave
from fmpy.fmi3 import FMU3Model


@pytest.fixture(scope="module")
def me2(fmu_dir, model_description):
    """An FMI 2.0 Model Exchange instance 0.2 ms into the spool step, in continuous-time mode."""
    md = model_description
    model = FMU2Model(guid=md.guid, unzipDirectory=fmu_dir, modelIdentifier="ieha", instanceName="dd-me2")
    model.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    model.setReal([vr["spool.position"]], [-0.95 * 5e-4])
    model.setupExperiment(startTime=0.0)
    model.enterInitializationMode()
    model.exitInitializationMode()
    model.newDiscreteStates()
    model.enterContinuousTimeMode()
    # Explicit Euler far below the fastest time constant reaches a state off the rest point.
    n = md.numberOfContinuousStates
    t = 0.0
    for _ in range(2000):
        x = np.array(_states(model, n))
        dx = np.array(_derivatives(model, n))
        t += 1e-7
        model.setTime(t)
        _set_states(model, x + 1e-7 * dx)
    yield model, md, vr
    model.terminate()
    model.freeInstance()


def _states(model, n):
    x = (ctypes.c_double * n)()
    model.fmi2GetContinuousStates(model.component, x, n)
    return list(x)


def _set_states(model, x):
    model.fmi2SetContinuousStates(model.component, (ctypes.c_double * len(x))(*x), len(x))


def _derivatives(model, n):
    dx = (ctypes.c_double * n)()
    model.fmi2GetDerivatives(model.component, dx, n)
    return list(dx)


def state_and_derivative_references(md):
    states = [d.variable.derivative.valueReference for d in md.derivatives]
    derivatives = [d.variable.valueReference for d in md.derivatives]
    return states, derivatives


def test_the_kinematic_rows_are_the_identities_of_the_equations(me2):
    model, md, vr = me2
    states, derivatives = state_and_derivative_references(md)
    # der(rod.position) = rod.velocity and der(carriage.eccentricity) = carriage.velocity:
    # their rows are unit vectors, exactly (the analytic Jacobian).
    for position, velocity in [("rod.position", "rod.velocity"), ("carriage.eccentricity", "carriage.velocity")]:
        row = derivatives[states.index(vr[position])]
        for s in states:
            value = model.getDirectionalDerivative([row], [s], [1.0])[0]
            assert value == (1.0 if s == vr[velocity] else 0.0), (position, s, value)


def test_the_columns_match_central_differences_of_the_derivatives(me2):
    """Each column J e_k against (f(x + h e_k) - f(x - h e_k)) / 2h with h = 1e-6 of the state's
    nominal: the difference quotient is good to about 1e-6 of the row's size (truncation h^2,
    rounding eps/h), the tolerance below."""
    model, md, vr = me2
    states, derivatives = state_and_derivative_references(md)
    n = len(states)
    x = np.array(_states(model, n))
    nominals = np.array([d.variable.derivative.nominal or 1.0 for d in md.derivatives], dtype=float)
    jacobian = np.array([model.getDirectionalDerivative(derivatives, [s], [1.0]) for s in states]).T
    for k in range(n):
        h = 1e-6 * max(abs(nominals[k]), abs(x[k]))
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        _set_states(model, xp)
        fp = np.array(_derivatives(model, n))
        _set_states(model, xm)
        fm = np.array(_derivatives(model, n))
        _set_states(model, x)
        column = (fp - fm) / (2 * h)
        for i in range(n):
            row_size = max(np.max(np.abs(jacobian[i]) * np.maximum(np.abs(nominals), np.abs(x))), 1e-300)
            scale_k = max(abs(nominals[k]), abs(x[k]))
            assert abs(jacobian[i, k] - column[i]) * scale_k <= 1e-5 * row_size, (
                md.derivatives[i].variable.name, md.derivatives[k].variable.derivative.name,
                jacobian[i, k], column[i])


def test_a_seed_is_a_linear_combination_of_columns(me2):
    model, md, vr = me2
    states, derivatives = state_and_derivative_references(md)
    seed = np.linspace(-1.0, 1.0, len(states))
    combined = np.array(model.getDirectionalDerivative(derivatives, states, list(seed)))
    columns = np.array([model.getDirectionalDerivative(derivatives, [s], [1.0]) for s in states]).T
    np.testing.assert_allclose(combined, columns @ seed, rtol=1e-6, atol=1e-6 * np.max(np.abs(columns @ seed)))


def test_fmi3_gives_the_fmi2_numbers(me2, fmu3_path, tmp_path):
    model, md, vr = me2
    states, derivatives = state_and_derivative_references(md)
    n = len(states)
    x = _states(model, n)
    directory = extract(str(fmu3_path), str(tmp_path / "fmu3"))
    md3 = read_model_description(directory)
    m3 = FMU3Model(guid=md3.guid, unzipDirectory=directory, modelIdentifier="ieha", instanceName="dd-me3")
    m3.instantiate()
    try:
        m3.setFloat64([vr["spool.position"]], [-0.95 * 5e-4])
        m3.enterInitializationMode()
        m3.exitInitializationMode()
        m3.updateDiscreteStates()
        m3.enterContinuousTimeMode()
        m3.setTime(model_time := 2000 * 1e-7)
        # FMI 3.0's states are FMI 2.0's, then the detailed forms' (held at 0 in the averaged model).
        n3 = m3.getNumberOfContinuousStates()
        held = (ctypes.c_double * n3)()
        m3.getContinuousStates(held, n3)
        x3 = list(x) + list(held)[n:]
        m3.fmi3SetContinuousStates(m3.component, (ctypes.c_double * n3)(*x3), n3)
        model.setTime(model_time)
        for s in states:
            assert m3.getDirectionalDerivative(derivatives, [s], [1.0]) == model.getDirectionalDerivative(
                derivatives, [s], [1.0])
    finally:
        m3.freeInstance()


def test_what_is_not_an_unknown_or_a_known_is_refused(fmu_dir, model_description):
    md = model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=fmu_dir, modelIdentifier="ieha", instanceName="dd-cs")
    slave.instantiate()
    try:
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        slave.doStep(0.0, 1e-3)
        # Co-Simulation: outputs with respect to inputs; no output feeds through an input.
        assert slave.getDirectionalDerivative([vr["rod.force"]], [vr["load.force"]], [1.0]) == [0.0]
        with pytest.raises(FMICallException):
            slave.getDirectionalDerivative([vr["rod.force"]], [vr["load.mass"]], [1.0])
    finally:
        slave.freeInstance()
