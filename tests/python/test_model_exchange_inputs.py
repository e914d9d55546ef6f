"""Model Exchange with ordinary inputs at ordinary tolerances: fmpy's CVODE on a spool ramp
and two sines given as input tables, at fmpy's defaults (the DefaultExperiment: 0.2 s, and
its tolerance) and at rtol 1e-6, against Co-Simulation on the same input.

fmpy 0.3.32 sets table inputs only between CVODE's steps (in the root function), never in the
right-hand side: a linearly interpolated table reaches the model as a jump at every internal
step, and the servo valve's carriage pressures follow each jump within a microsecond. CVODE,
held at order 1 by the jumps, then takes steps in proportion to its tolerance and runs out of
its 500 steps per output interval at tight tolerances. A held table (each sample repeated, so
that fmpy sees an input event at each) reaches the model unchanged between events, and runs
at any tolerance (docs/fmi.md, "Model Exchange")."""

from ctypes import c_double

import numpy as np
import pytest
from fmpy import simulate_fmu

from ieha_support import default_start

OUTPUTS = ["carriage.eccentricity", "rod.position", "cylinder.p_a", "cylinder.p_b"]
SAMPLE = 1e-3  # the sines' table rows, and the held tables' hold
STOP = 0.2  # the DefaultExperiment's stop time


def table(t, u):
    return np.array(list(zip(t, u)), dtype=[("time", np.double), ("spool.position", np.double)])


def ramp():
    """Three rows: from rest to the Fig. 2.9 step, -0.95 Emax, over 10 ms, then held."""
    e_max = default_start("carriage.e_max")
    return table([0.0, 0.01, STOP], [0.0, -0.95 * e_max, -0.95 * e_max])


def sine(frequency):
    """0.8 Emax at `frequency`, a row per millisecond."""
    t = np.arange(0.0, STOP + SAMPLE / 2, SAMPLE)
    return table(t, 0.8 * default_start("carriage.e_max") * np.sin(2 * np.pi * frequency * t))


def held(signal):
    """The signal sampled every SAMPLE and held: a jump at each sample (a repeated time)."""
    grid = np.arange(0.0, STOP + SAMPLE / 2, SAMPLE)
    values = np.interp(grid, signal["time"], signal["spool.position"])
    return table(np.repeat(grid, 2)[1:], np.repeat(values, 2)[:-1])


def shifted(signal, by):
    """The signal `by` seconds earlier: held over a Co-Simulation step of 2*by from its
    start, it is the input at the step's middle (second order, where holding the start
    lags by half a step)."""
    out = signal.copy()
    out["time"] = np.maximum(out["time"] - by, 0.0)
    return out


INPUTS = {"ramp": ramp, "2 Hz sine": lambda: sine(2.0), "10 Hz sine": lambda: sine(10.0)}


def model_exchange(fmu, signal, rtol=None):
    # No stop time, output interval or tolerance: fmpy takes them from the DefaultExperiment
    # (0.2 s, 1e-4) and the stop time (an output every 0.2 ms), unless rtol is given.
    return simulate_fmu(str(fmu), fmi_type="ModelExchange", input=signal, relative_tolerance=rtol, output=OUTPUTS)


def co_simulation(fmu, signal, interval):
    return simulate_fmu(str(fmu), fmi_type="CoSimulation", input=signal, output_interval=interval, output=OUTPUTS)


def assert_agree(me, cs):
    """Co-Simulation's accuracy targets (test_model_exchange.py: E within 1 % of Emax, the
    rod within 0.1 % of its largest excursion, the chamber pressures within 2 % of their span)
    with 1 kPa more on the pressures, whose span on the slow 2 Hz sine is only 5 kPa. CVODE at
    rtol 1e-4 and at 1e-6 gives the same differences to three digits: they are Co-Simulation's
    (SDIRK2 on its 1 ms grid), not CVODE's."""
    i = [int(np.argmin(np.abs(me["time"] - t))) for t in cs["time"]]
    assert np.allclose(me["time"][i], cs["time"], atol=1e-9)
    e_max = default_start("carriage.e_max")
    e_error = np.max(np.abs(me["carriage.eccentricity"][i] - cs["carriage.eccentricity"])) / e_max
    assert e_error < 0.01, f"E off by {e_error:.2%} of Emax"
    rod = np.max(np.abs(cs["rod.position"]))
    rod_error = np.max(np.abs(me["rod.position"][i] - cs["rod.position"])) / rod
    assert rod_error < 1e-3, f"rod off by {rod_error:.2e} of its excursion"
    for p in ["cylinder.p_a", "cylinder.p_b"]:
        span = np.max(cs[p]) - np.min(cs[p])
        error = np.max(np.abs(me[p][i] - cs[p]))
        assert error < 0.02 * span + 1e3, f"{p} off by {error:.0f} Pa, span {span:.0f} Pa"


def test_the_model_description_declares_the_nominals_the_fmu_returns(make_slave, model_description):
    """The states' nominal attributes (which importers scale their absolute tolerances by)
    are what fmi2GetNominalsOfContinuousStates returns at the start values, and the
    DefaultExperiment gives a tolerance."""
    states = [u.variable.derivative for u in model_description.derivatives]
    declared = [float(v.nominal) if v.nominal is not None else None for v in states]
    s = make_slave("me-nominals", model_exchange=True)
    f = s.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    nominals = (c_double * len(states))()
    f.getNominalsOfContinuousStates(nominals, len(states))
    assert declared == list(nominals)
    assert float(model_description.defaultExperiment.tolerance) == 1e-4


@pytest.mark.parametrize("name", INPUTS)
def test_model_exchange_runs_table_inputs_at_fmpy_defaults(fmu_path, name):
    """The table as fmpy interpolates it, at the DefaultExperiment's tolerance; Co-Simulation
    steps 0.2 ms (fmpy's output interval here) on the same table shifted by half a step."""
    signal = INPUTS[name]()
    me = model_exchange(fmu_path, signal)
    assert me["time"][-1] == pytest.approx(STOP)
    assert_agree(me, co_simulation(fmu_path, shifted(signal, 1e-4), 2e-4))


@pytest.mark.parametrize("rtol", [None, 1e-6])
@pytest.mark.parametrize("name", INPUTS)
def test_model_exchange_runs_held_inputs_at_tight_tolerances(fmu_path, name, rtol):
    """The table held over each millisecond, at the default tolerance and at 1e-6: exactly
    what Co-Simulation with 1 ms steps takes from the table (fmpy sets the input at each
    communication point and holds it over the step)."""
    signal = INPUTS[name]()
    me = model_exchange(fmu_path, held(signal), rtol)
    assert me["time"][-1] == pytest.approx(STOP)
    assert_agree(me, co_simulation(fmu_path, signal, SAMPLE))
