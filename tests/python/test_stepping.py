"""Communication steps: any step size is accepted and handled exactly.

The FMU integrates on a fixed internal grid t0 + k*solver.step; a communication step is cut
into a partial step up to the next grid point, whole steps, and an exact remainder (no time
is dropped, the grid never drifts). Consequences tested here:
  - steps of any size give the result of the constant-step run to within the integrator's own
    discretization error (partial steps are shorter, never less accurate);
  - step patterns whose communication points all lie on the grid take the same internal steps,
    so their outputs are bit-identical;
  - runs are deterministic: Reset + rerun, or a second instance, reproduce a run bit for bit,
    and instances in one process do not interfere.
"""

import itertools

import numpy as np
import pytest
from fmpy.fmi2 import fmi2LastSuccessfulTime

from ieha_support import ERROR, OK, default_start

OUTPUTS = [
    "carriage.eccentricity",
    "carriage.velocity",
    "carriage.p_a",
    "carriage.p_b",
    "pump.flow",
    "rod.position",
    "rod.velocity",
    "rod.force",
    "cylinder.p_a",
    "cylinder.p_b",
]
X = -4.75e-4  # the Fig. 2.9 step, -0.95*Emax
H = default_start("solver.step")  # the internal grid the FMU ships with


def steps_until(pattern, stop):
    """The communication steps of `pattern` repeated until the accumulated time reaches stop."""
    out, t = [], 0.0
    for h in itertools.cycle(pattern):
        if t >= stop - 1e-12:
            return out
        out.append(h)
        t += h


def run(make_slave, steps, start_values=None, name=None, t0=0.0):
    s = make_slave(name)
    s.initialize({"spool.position": X, **(start_values or {})}, start_time=t0)
    r = s.step_through(steps, OUTPUTS, t0=t0)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == r["time"][-1]
    assert not s.errors(), s.log_text()
    return r, s


def on_grid(r, grid):
    """Samples of run r at the communication points that are multiples of `grid` (keyed by
    the multiple, so different ways of accumulating time do not matter)."""
    k = np.round(r["time"] / grid)
    hit = np.abs(r["time"] - k * grid) < 1e-9 * grid
    return {int(kk): i for kk, i in zip(k[hit], np.nonzero(hit)[0])}


def test_varying_steps_match_constant_steps(make_slave):
    """Steps of 1e-4, 3.7e-4, 1e-5 and 2e-5 s (three of them not multiples of solver.step)
    against constant 1e-4 s steps, over the 20 ms that hold the whole fast transient.

    Tolerance: the constant-step run is itself off the exact solution by its discretization
    error, which we measure against a run with a 100 times finer internal grid. The varying
    run takes the same or shorter internal steps under the same error control, so its own
    error against that reference must be of the same size: within three times the
    constant-step error, or 0.1 % of the output's range where both are tiny (max over time,
    per output). Every step of the pattern is shorter than the grid step, so a dropped
    remainder would lose most of the simulated time and be off by tens of percent."""
    stop = 0.02
    pattern = [1e-4, 3.7e-4, 1e-5, 2e-5]
    assert any(abs(h / H - round(h / H)) > 1e-6 for h in pattern)
    n = round(stop / H)
    constant, _ = run(make_slave, [H] * n, name="constant")
    varying, _ = run(make_slave, steps_until(pattern, stop), name="varying")
    fine, _ = run(make_slave, [H] * n, {"solver.step": H / 100}, name="fine")
    assert varying["time"][-1] == pytest.approx(stop, abs=1e-12)
    meet = max(H, 5e-4)  # the pattern is 0.5 ms long; it meets the grid at multiples of both
    c, v, f = on_grid(constant, meet), on_grid(varying, meet), on_grid(fine, meet)
    common = sorted(set(c) & set(v) & set(f))
    assert len(common) == round(stop / meet) + 1
    problems = []
    for name in OUTPUTS:
        a = constant[name][[c[k] for k in common]]
        b = varying[name][[v[k] for k in common]]
        exact = fine[name][[f[k] for k in common]]
        scale = np.max(np.abs(exact))
        error = np.max(np.abs(a - exact))
        varying_error = np.max(np.abs(b - exact))
        bound = max(3 * error, 1e-3 * scale)
        if not varying_error <= bound:
            problems.append(f"{name}: varying-step error {varying_error / scale:.3g} of the range > "
                            f"{bound / scale:.3g} (constant-step error {error / scale:.3g})")
    assert not problems, "\n".join(problems)


def test_partial_steps_keep_time_exact(make_slave):
    """Many odd steps: the FMU's time is the sum of the steps, and the rod travel matches a
    constant-step run (the remainder is integrated, not dropped)."""
    odd = [1.3e-5, 7.1e-5, 2.9e-4, 3.3e-6]
    steps = odd * 25
    r, s = run(make_slave, steps, name="odd")
    t = sum(steps)
    assert s.fmu.getRealStatus(fmi2LastSuccessfulTime) == pytest.approx(t, rel=1e-14)
    n = int(t // H)
    ref, _ = run(make_slave, [H] * n + [t - n * H], name="ref")
    assert ref["time"][-1] == pytest.approx(t, rel=1e-14)
    # Relative 1e-3: far below the change of the rod position over one internal step (Y grows
    # by over 1 % per 0.1 ms at 9.4 ms), far above the integrators' differences.
    assert r["rod.position"][-1] == pytest.approx(ref["rod.position"][-1], rel=1e-3)


@pytest.mark.parametrize(
    "pattern",
    [[4 * H], [H, 3 * H], [2 * H]],
    ids=["1x4H", "H+3H", "2x2H"],
)
def test_patterns_on_the_grid_are_bit_identical(make_slave, pattern):
    """Communication points on the internal grid (H = solver.step): the same internal steps
    are taken whatever the pattern, so the outputs at the common points (every 4 H) are
    bit-identical to those of steps of H."""
    stop = 20 * H
    reference, _ = run(make_slave, [H] * 20, name="reference")
    other, _ = run(make_slave, steps_until(pattern, stop), name="pattern")
    ref_at, other_at = on_grid(reference, 4 * H), on_grid(other, 4 * H)
    common = sorted(set(ref_at) & set(other_at))
    assert len(common) == 6
    for name in OUTPUTS:
        a = reference[name][[ref_at[k] for k in common]]
        b = other[name][[other_at[k] for k in common]]
        assert np.array_equal(a, b), f"{name} differs: max {np.max(np.abs(a - b))}"


def test_reset_then_rerun_is_bit_identical(make_slave):
    steps = steps_until([1e-4, 3.7e-4, 1e-5], 0.02)
    first, s = run(make_slave, steps, name="rerun")
    assert s.call("fmi2Reset") == OK
    s.initialize({"spool.position": X})
    second = s.step_through(steps, OUTPUTS)
    for name in OUTPUTS:
        assert np.array_equal(first[name], second[name]), name


def test_start_time_does_not_matter(make_slave):
    """The model is autonomous: started at t0 = 1 s, the run equals the run from 0 up to the
    rounding of the grid times near 1 s (relative 1e-16 on t, 1e-12 on step sizes): 1e-9 of
    each output's range is ample and a shifted grid or lost remainder would exceed it."""
    steps = [H] * 100
    a, _ = run(make_slave, steps, name="from0")
    b, _ = run(make_slave, steps, name="from1", t0=1.0)
    assert b["time"][-1] == pytest.approx(1.0 + 100 * H, abs=1e-12)
    for name in OUTPUTS:
        scale = np.max(np.abs(a[name]))
        assert np.max(np.abs(a[name] - b[name])) <= 1e-9 * scale, name


def test_two_instances_interleaved_do_not_interfere(make_slave):
    """Two instances with different inputs and parameters, stepped alternately with different
    step sizes, equal the same runs made alone; an error in one does not touch the other."""
    steps_a = [H] * 150
    steps_b = steps_until([3.7e-4, 1e-5], 0.015)
    alone_a, _ = run(make_slave, steps_a, name="alone_a")
    alone_b, _ = run(make_slave, steps_b, {"spool.position": 3e-4, "load.mass": 4.0}, name="alone_b")

    a, b = make_slave("a"), make_slave("b")
    a.initialize({"spool.position": X})
    b.initialize({"spool.position": 3e-4, "load.mass": 4.0})
    rows = {"a": [a.get_reals(OUTPUTS)], "b": [b.get_reals(OUTPUTS)]}
    ta = tb = 0.0
    ia = ib = 0
    while ia < len(steps_a) or ib < len(steps_b):
        if ia < len(steps_a):
            assert a.do_step(ta, steps_a[ia]) == OK
            ta += steps_a[ia]
            ia += 1
            rows["a"].append(a.get_reals(OUTPUTS))
        if ib < len(steps_b):
            assert b.do_step(tb, steps_b[ib]) == OK
            tb += steps_b[ib]
            ib += 1
            rows["b"].append(b.get_reals(OUTPUTS))
    for who, alone in (("a", alone_a), ("b", alone_b)):
        data = np.array(rows[who])
        for i, name in enumerate(OUTPUTS):
            assert np.array_equal(data[:, i], alone[name]), f"instance {who}: {name}"

    # An error in b is b's alone: logged to b's callback with b's name; a steps on.
    assert b.set_value("load.mass", 1.0) == ERROR
    assert b.errors()[-1].instance == "b"
    assert not a.errors(), a.log_text()
    assert all(r.instance == "a" for r in a.log)
    assert a.do_step(ta, H) == OK
    assert b.do_step(tb, H) == ERROR


def test_instances_in_parallel_threads(make_slave):
    """ctypes releases the GIL during fmi2DoStep: instances stepped in two threads at once
    must give the results of the same runs made one after the other (no global mutable
    state in the FMU)."""
    import threading

    configs = [({"spool.position": X}, [H] * 400), ({"spool.position": 3e-4}, [3.7e-4] * 100)]
    sequential = [run(make_slave, steps, sv, name=f"seq{i}")[0] for i, (sv, steps) in enumerate(configs)]
    slaves = [make_slave(f"thread{i}") for i in range(len(configs))]
    for s, (sv, _) in zip(slaves, configs):
        s.initialize({"spool.position": X, **sv})
    results, failures = [None] * len(configs), []

    def work(i):
        try:
            results[i] = slaves[i].step_through(configs[i][1], OUTPUTS)
        except BaseException as e:  # reported by the main thread
            failures.append(e)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(configs))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not failures, failures
    for i, (got, expected) in enumerate(zip(results, sequential)):
        for name in OUTPUTS:
            assert np.array_equal(got[name], expected[name]), f"thread {i}: {name}"


def test_long_step_is_accepted(make_slave):
    """A single communication step of the whole default experiment (0.2 s, 0.2/H internal
    grid steps) equals the run in steps of H at its end, bit for bit."""
    one, _ = run(make_slave, [0.2], name="one")
    many, _ = run(make_slave, [H] * round(0.2 / H), name="many")
    for name in OUTPUTS:
        assert one[name][-1] == many[name][-1], name
