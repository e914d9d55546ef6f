"""maxOutputDerivativeOrder="1": fmi2GetRealOutputDerivatives gives the outputs' first time
derivatives at a communication point, what a master extrapolates with (or hands to the next
FMU as its input derivatives) between two points. Driven through fmpy by a smooth command
followed as ramps, the derivatives at each 1 ms point are checked against the outputs'
own increments over the step.
"""

from ctypes import c_double, c_int, c_uint

import numpy as np

from ieha_support import ERROR, OK

E_MAX = 5e-4
STEP = 1e-3
STOP = 0.05
OUTPUTS = ["rod.position", "rod.force", "cylinder.p_a", "cylinder.p_b", "carriage.eccentricity", "energy.shaft",
           "energy.dissipated"]


def command(t):
    # As in test_input_derivatives.py: on one side of the null, from -0.44 Emax at t = 0.
    return -0.8 * E_MAX * (0.55 + 0.45 * np.sin(2 * np.pi * 10.0 * t))


def run(slave):
    """The outputs and their derivatives at the points 0, 1 ms, ..., STOP (the first pair
    after the first step)."""
    slave.initialize({"spool.position": command(0.0)})
    spool = slave.vrs(["spool.position"])[0]
    vrs = slave.vrs(OUTPUTS)
    values, rates = [], []
    for k in range(int(round(STOP / STEP))):
        t = k * STEP
        slave.fmu.setReal([spool], [command(t)])
        slave.fmu.setRealInputDerivatives([spool], [1], [(command(t + STEP) - command(t)) / STEP])
        assert slave.do_step(t, STEP) == OK, slave.log_text()
        values.append(slave.fmu.getReal(vrs))
        rates.append(slave.fmu.getRealOutputDerivatives(vrs, [1] * len(vrs)))
    return np.array(values), np.array(rates)


def test_output_derivatives_predict_the_next_point(make_slave):
    values, rates = run(make_slave("output-derivatives"))
    assert np.all(np.isfinite(rates))
    # After the step's first 10 ms (the spool's jump to -0.44 Emax at t = 0): each step's
    # increment against the trapezoid of the derivatives at its ends, the second-order
    # rule (error h^2/12 of the second derivative of the rate), and against the
    # first-order prediction from the start alone (what holding the value misses, h*y').
    dy = np.diff(values[9:], axis=0)
    trapezoid = 0.5 * STEP * (rates[9:-1] + rates[10:])
    euler = STEP * rates[9:-1]
    size = np.max(np.abs(dy), axis=0)
    trapezoid_error = np.max(np.abs(dy - trapezoid), axis=0) / size
    euler_error = np.max(np.abs(dy - euler), axis=0) / size
    print(dict(zip(OUTPUTS, zip(trapezoid_error, euler_error))))
    for name, t_err, e_err in zip(OUTPUTS, trapezoid_error, euler_error):
        # The command's curvature over 1 ms (w*h = 0.063) and the carriage's response to
        # each ramp's kink keep the trapezoid within 3.3 % of the largest increment (rod.force
        # and cylinder.p_b the worst); the start's slope alone is 45 % off at worst, where
        # holding the value would be 100 % off.
        assert t_err < 0.05, (name, t_err)
        assert e_err < 0.75, (name, e_err)
        assert t_err < e_err, (name, t_err, e_err)


def test_output_derivatives_refuse_what_they_cannot_give(make_slave):
    for name, order, words in [("rod.position", 2, "orders 1 to 1"), ("spool.position", 1, "not a continuous Real output")]:
        s = make_slave(f"refused-{name}-{order}", logging_on=True)
        s.initialize()
        assert s.do_step(0.0, STEP) == OK
        value = (c_double * 1)(0.0)
        got = s.call("fmi2GetRealOutputDerivatives", (c_uint * 1)(s.vrs([name])[0]), 1, (c_int * 1)(order), value)
        assert got == ERROR, s.log_text()
        assert any(words in r.message for r in s.records(status=ERROR)), s.log_text()
