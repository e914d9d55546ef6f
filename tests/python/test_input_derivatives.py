"""canInterpolateInputs="true": a master that sets input derivatives gets the spool command
followed as ramps between its communication points: with the slope of its table's segment
(fmi2SetRealInputDerivatives after fmi2SetReal, as fmpy's Input does), a command sampled
every millisecond gives nearly what the same command set every 10 us gives.

The master loop is written out here: fmpy 0.3.32's simulate_fmu(set_input_derivatives=True)
allocates its derivative buffer for exactly nine inputs (`(value_type * 9)()`) and fails
("Can only assign sequence of same size") on an FMU with any other number.
"""

from ctypes import c_double, c_int, c_uint

import numpy as np
import pytest

from ieha_support import ERROR, OK, WARNING

E_MAX = 5e-4
AMPLITUDE = 0.8 * E_MAX
FREQUENCY = 10.0  # Hz
STOP = 0.05


def command(t):
    # Kept on one side of the null (E < 0 throughout, no switch of the distributor): from
    # -0.44 Emax at t = 0 (a step, as in Fig. 2.9) it swings between -0.08 and -0.8 Emax.
    return -AMPLITUDE * (0.55 + 0.45 * np.sin(2 * np.pi * FREQUENCY * t))


def run(slave, interval, ramped):
    """E every 1 ms, the command set every `interval` with (`ramped`) its secant's slope."""
    slave.initialize({"spool.position": command(0.0)})
    spool, e = slave.vrs(["spool.position", "carriage.eccentricity"])
    n, per_ms = int(round(STOP / interval)), int(round(1e-3 / interval))
    out, spool_read = [], []
    for k in range(n):
        t = k * interval
        slave.fmu.setReal([spool], [command(t)])
        if ramped:
            slave.fmu.setRealInputDerivatives([spool], [1], [(command(t + interval) - command(t)) / interval])
        assert slave.do_step(t, interval) == OK, slave.log_text()
        if (k + 1) % per_ms == 0:
            x, ecc = slave.fmu.getReal([spool, e])
            out.append(ecc)
            spool_read.append(x)
    return np.array(out), np.array(spool_read)


def test_input_derivatives_follow_the_command_between_communication_points(make_slave):
    reference, _ = run(make_slave("reference"), 1e-5, False)
    held, _ = run(make_slave("held"), 1e-3, False)
    ramped, spool = run(make_slave("ramped"), 1e-3, True)
    # fmi2GetReal of the spool after a step: where its ramp arrived, the next sample.
    times = np.arange(1, 51) * 1e-3
    assert np.allclose(spool, command(times), rtol=0, atol=1e-12 * E_MAX)
    error = {name: np.max(np.abs(r - reference)) / AMPLITUDE for name, r in (("held", held), ("ramped", ramped))}
    print(error)
    # Held for 1 ms, the command is up to 0.45*A*w*h = 0.028 A old at a step's end (h/2 on
    # average); E, following X, inherits that. The ramps are the reference's command itself
    # (to its 10 us hold, 0.45*A*w*1e-5 = 3e-4 A) and leave the solver's error (1.6e-4 of Emax
    # at the default tolerance).
    assert error["held"] > 0.01, error
    assert error["ramped"] < 3e-3, error
    assert error["ramped"] < error["held"] / 5, error


@pytest.mark.parametrize("name, order, status", [
    ("spool.position", 2, WARNING),  # only first derivatives are followed
    ("load.position", 1, WARNING),  # the rod's position follows load.velocity (and its derivative)
    ("rod.position", 1, ERROR),  # an output
])
def test_derivatives_the_model_does_not_use(make_slave, name, order, status):
    s = make_slave(f"derivative-{name}-{order}", logging_on=True)
    s.initialize()
    vr = s.vrs([name])[0]
    got = s.call("fmi2SetRealInputDerivatives", (c_uint * 1)(vr), 1, (c_int * 1)(order), (c_double * 1)(1.0))
    assert got == status, s.log_text()
    assert any("fmi2SetRealInputDerivatives" in r.message for r in s.records(status=status)), s.log_text()
    if status == WARNING:
        assert s.do_step(0.0, 1e-3) == OK
