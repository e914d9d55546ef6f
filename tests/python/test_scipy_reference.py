"""The FMU (fmpy, Co-Simulation, the defaults: SDIRK2, 1 ms grid, solver.tolerance 1e-3, 1 ms
communication steps) against an independent integration of the same equations: SciPy's
Radau IIA (order 5, variable step) at rtol 1e-8, on the model's right-hand side through
references/reference_ffi (references/radau_pistons.py). Only the equations are shared; the
integrator, its step control and its error test are SciPy's. Two runs:

- the Fig. 2.9 step of the averaged model (X = -0.95 Emax from rest, free 10 kg load, 0.2 s);
- the same step with the per-piston pump, N = 10, for 20 ms.

Compared at every communication point: E, the pump flow, pA, pB and the rod position. Each
bound is the FMU's solver tolerance times the scale its error test uses for that state
(src/model/dynamics.rs `scales`; radau_pistons.Model.scales reads the same): a step is
refused until its estimated local error is within tol * scale. E and the chamber pressures
are contracting (E follows the spool through a first-order loop, the pressures settle through
the chambers' stiff modes), so their global error stays of the order of one local error; the
rod position integrates the velocity, so its error adds the velocity's over the run. The
reference's own error (rtol 1e-8, atol 1e-8 * scale) is five orders below these.

The cdylib is $IEHA_REFERENCE_FFI (cargo xtask test builds it), else
target/release/libieha_reference_ffi.so (cargo build --release -p ieha-reference-ffi).
Runtime: about 2 s of Radau per run, 5 s for the module.
"""

import math
import os
import sys

import numpy as np
import pytest

from ieha_support import REPOSITORY

sys.path.insert(0, str(REPOSITORY / "references"))
import radau_pistons  # noqa: E402

H = 1e-3  # communication step [s]: the default grid
RTOL = 1e-8  # the reference's relative tolerance (its atol: RTOL times each state's scale)
FMU_OUTPUTS = ["carriage.eccentricity", "pump.flow", "cylinder.p_a", "cylinder.p_b", "rod.position"]
# The columns of radau_pistons.OUTPUTS for FMU_OUTPUTS.
COLUMN = {"carriage.eccentricity": 2, "pump.flow": 1, "rod.position": 3, "cylinder.p_a": 4, "cylinder.p_b": 5}
# The scales of the FMU's error test (src/model/dynamics.rs): E e_max, the cylinder chambers'
# contents what 1 bar compresses (so 1 bar in pressure), the rod 1 mm and 1 cm/s.
PRESSURE_SCALE = 1e5
ROD_SCALE, ROD_SPEED_SCALE = 1e-3, 1e-2


def reference_library():
    path = os.environ.get("IEHA_REFERENCE_FFI") or str(REPOSITORY / "target/release/libieha_reference_ffi.so")
    if not os.path.isfile(path):
        pytest.fail(f"no {path}: run cargo build --release -p ieha-reference-ffi (cargo xtask test does), "
                    "or point IEHA_REFERENCE_FFI at the cdylib", pytrace=False)
    return radau_pistons.load(path)


def displacement_flow(defaults, pistons, e):
    """(2.9): Q = 2*N*Sp*|E|*f, f in rev/s."""
    return 2 * pistons * defaults["pump.piston_area"] * abs(e) * defaults["pump.speed"] / (2 * math.pi)


def bounds(defaults, stop, pistons, per_piston_flow=0.0):
    """The bound of each compared output: tol * scale, as the module doc says."""
    tol = defaults["solver.tolerance"]
    return {
        # E: contracting, one local error.
        "carriage.eccentricity": tol * defaults["carriage.e_max"],
        # The pump flow is (2.9) of E: E's bound carried through it, plus the pistons' share.
        "pump.flow": displacement_flow(defaults, pistons, tol * defaults["carriage.e_max"]) + per_piston_flow,
        # The chambers' pressures: contracting, one local error of their 1 bar scale.
        "cylinder.p_a": tol * PRESSURE_SCALE,
        "cylinder.p_b": tol * PRESSURE_SCALE,
        # The rod position: its own local error plus the velocity's, integrated over the run.
        "rod.position": tol * (ROD_SCALE + ROD_SPEED_SCALE * stop),
    }


def reference_at(lib, start_values, times):
    """Radau from rest, its outputs at `times` (rows, the columns of radau_pistons.OUTPUTS)."""
    model = radau_pistons.Model(lib, 0, start_values=start_values)
    try:
        sol, _ = radau_pistons.integrate(model, times[-1], RTOL)
        states = sol.sol(times)
        return np.array([model.outputs(t, states[:, i]) for i, t in enumerate(times)])
    finally:
        model.close()


def fmu_run(make_module_slave, start_values, stop, name):
    s = make_module_slave(name)
    r = s.simulate(stop, H, FMU_OUTPUTS, start_values=start_values)
    assert not s.errors(), s.log_text()
    s.free()
    return r


def worst(fmu, reference, name):
    """The largest |FMU - reference| of `name` and where."""
    err = np.abs(fmu[name] - reference[:, COLUMN[name]])
    k = int(np.argmax(err))
    return err[k], fmu["time"][k]


def assert_within(fmu, reference, limits, what):
    problems = []
    for name, limit in limits.items():
        err, t = worst(fmu, reference, name)
        if not err <= limit:
            problems.append(f"{name}: {err:.3g} at t = {t * 1e3:.0f} ms > {limit:.3g}")
    assert not problems, f"{what} against SciPy's Radau: " + "; ".join(problems)


@pytest.fixture(scope="module")
def lib():
    return reference_library()


@pytest.fixture(scope="module")
def step(defaults):
    return {"spool.position": -0.95 * defaults["carriage.e_max"]}


@pytest.fixture(scope="module")
def averaged_reference(lib, step):
    return reference_at(lib, step, np.arange(201) * H)


def test_the_fig_2_9_step_of_the_averaged_model_matches_radau(make_module_slave, defaults, step, averaged_reference):
    assert defaults["model.pump"] == 0 and defaults["solver.method"] == 0, "the averaged model, SDIRK2"
    fmu = fmu_run(make_module_slave, step, 0.2, "averaged")
    assert np.allclose(fmu["time"], np.arange(201) * H, rtol=0, atol=1e-12)
    # The run has moved: the rod travels millimetres, chamber A holds bars.
    assert averaged_reference[-1, COLUMN["rod.position"]] > 5e-3
    assert averaged_reference[:, COLUMN["cylinder.p_a"]].max() > 1e5
    assert_within(fmu, averaged_reference, bounds(defaults, 0.2, defaults["pump.pistons"]), "averaged model")


def test_the_comparison_tells_an_uncontrolled_step_apart(make_module_slave, defaults, step, averaged_reference):
    """The same run without error control (solver.tolerance = 0, every 1 ms grid step one
    step): E leaves the bound the controlled run meets, so the comparison can fail."""
    fmu = fmu_run(make_module_slave, {**step, "solver.tolerance": 0.0}, 0.2, "uncontrolled")
    err, _ = worst(fmu, averaged_reference, "carriage.eccentricity")
    assert err > bounds(defaults, 0.2, defaults["pump.pistons"])["carriage.eccentricity"]


def test_a_short_per_piston_run_matches_radau(make_module_slave, lib, defaults, step):
    pistons, stop = 10, 0.02
    start = {**step, "model.pump": 1, "pump.pistons": pistons}
    times = np.arange(int(round(stop / H)) + 1) * H
    reference = reference_at(lib, start, times)
    fmu = fmu_run(make_module_slave, start, stop, "pistons")
    tol = defaults["solver.tolerance"]
    # The pistons' share of the flow: each delivering chamber's content to tol * its scale
    # (what 10 bar compresses into it) over one grid step (the per-piston grid,
    # 0.25 * port_angle / speed); half the pistons deliver.
    model = radau_pistons.Model(lib, 0, start_values=start)
    chamber_scale = model.scales()[model.states - pistons]
    model.close()
    grid = min(defaults["solver.step"], 0.25 * defaults["pump.port_angle"] / defaults["pump.speed"])
    pistons_flow = math.ceil(pistons / 2) * tol * chamber_scale / grid
    assert reference[-1, COLUMN["pump.flow"]] > 0.5 * displacement_flow(defaults, pistons, step["spool.position"])
    assert_within(fmu, reference, bounds(defaults, stop, pistons, pistons_flow), "per-piston model, N = 10")
