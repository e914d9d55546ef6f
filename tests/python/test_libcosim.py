"""The FMU runs unchanged in libcosim (Open Simulation Platform, PyPI libcosimpy): the Fig. 2.9
step (X = -0.95*Emax from t = 0, free 10 kg load, 0.2 s, the Fig. 2.9 parameter set of
presets/fig_2_9.ssv) with a fixed 1 ms communication step, once through fmpy's FMU2Slave and
once as a single-FMU libcosim execution (examples/cosim_libcosim.py), compared at every
communication point.

Tolerance: both masters call the same ieha.so with the same parameters, the same input and
the same communication points (libcosim's integer nanoseconds give 1e-3 s exactly, as
fmpy's step does), and the FMU is deterministic (masters whose communication points fall on
the internal grid get bit-identical results: src/solver/grid.rs). So they must agree to
rounding: 1e-12 of each signal's range. Anything larger means the masters drove the FMU
differently (another step, start value or call order)."""

import subprocess
import sys

import numpy as np
import pytest

from ieha_support import REPOSITORY

# libcosimpy is pinned in requirements/cosim.txt: a missing package fails here, it is not skipped.
import libcosimpy  # noqa: E402, F401

sys.path.insert(0, str(REPOSITORY / "examples"))
from cosim_libcosim import run_fixed_step  # noqa: E402
import parameter_sets  # noqa: E402

H, STOP = 1e-3, 0.2
SIGNALS = ["rod.position", "carriage.eccentricity", "pump.flow"]


def start_values(defaults):
    preset = parameter_sets.start_values(parameter_sets.preset("fig_2_9"))
    return {**preset, "spool.position": -0.95 * defaults["carriage.e_max"]}


@pytest.fixture(scope="module")
def runs(fmu_path, make_module_slave, defaults):
    values = start_values(defaults)
    fmpy_run = make_module_slave("fmpy").simulate(STOP, H, SIGNALS, start_values=values)
    cosim = run_fixed_step({"ieha": fmu_path}, H, STOP, start_values={"ieha": values}, outputs={"ieha": SIGNALS})
    return fmpy_run, cosim


def test_libcosim_runs_the_whole_step_response(runs):
    fmpy_run, cosim = runs
    assert cosim["status_time"] == pytest.approx(STOP, abs=1e-12)
    assert len(cosim["time"]) == len(fmpy_run["time"]) - 1 == round(STOP / H)
    np.testing.assert_allclose(cosim["time"], fmpy_run["time"][1:], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", SIGNALS)
def test_libcosim_and_fmpy_agree_to_rounding(runs, name):
    fmpy_run, cosim = runs
    a, b = fmpy_run[name][1:], cosim["ieha"][name]
    scale = np.max(np.abs(a)) - min(0.0, np.min(a))
    assert scale > 0, f"{name} did not move: the step was not applied"
    worst = np.max(np.abs(a - b))
    assert worst <= 1e-12 * scale, f"{name}: libcosim differs from fmpy by {worst:.3e} (range {scale:.3e})"


def test_both_runs_are_the_fig_2_9_step(runs, defaults):
    # Not a comparison of the masters: a check that both ran the experiment asked for, E at
    # the spool position within 1 % after the first 10 ms, the rod moving towards +Y.
    _, cosim = runs
    x = -0.95 * defaults["carriage.e_max"]
    e = cosim["ieha"]["carriage.eccentricity"][cosim["time"] >= 0.01]
    assert np.all(np.abs(e - x) < 0.01 * abs(x))
    assert cosim["ieha"]["rod.position"][-1] > 0


# The helper's command line checks the start values against the modelDescription (and one
# initialization in fmpy) before libcosim sees them: libcosim aborts the whole process
# (exit 134, "terminate called after throwing an instance of 'cosim::error'") on a start
# value the FMU refuses. Subprocesses, so that such an abort fails the test and not pytest.
HELPER = REPOSITORY / "examples" / "cosim_libcosim.py"


def helper(fmu_path, *args):
    return subprocess.run([sys.executable, str(HELPER), str(fmu_path), *args], capture_output=True, text=True,
                          timeout=300)  # a generous bound: a run takes about a second


def declared_range(fmu_path, name):
    """A variable's min .. max as the helper writes it, from the FMU's modelDescription."""
    from fmpy import read_model_description
    v = next(v for v in read_model_description(str(fmu_path)).modelVariables if v.name == name)
    low, high = (getattr(v, k, None) or getattr(v.declaredType, k) for k in ("min", "max"))
    return f"{float(low):g} .. {float(high):g}"


@pytest.mark.parametrize("args, says", [
    (["--set", "load.mas=20"], "ieha has no variable 'load.mas'; did you mean load.mass"),
    (["--set", "load.mass=-1"], "ieha.load.mass = -1.0 is outside its range {load.mass} kg"),
    # Inside every declared range, refused by the FMU's own check at initialization.
    (["--set", "cylinder.initial_position=1"], "ieha refuses the start values: fmi2ExitInitializationMode: "
                                               "invalid parameters: cylinder.initial_position (1 m) must lie within"),
    (["--set", "pump.pistons=2.5"], "ieha.pump.pistons is an Integer: got 2.5"),
    (["--set", "rod.position=0.1"], "ieha.rod.position is an output"),
    (["--output", "rod.positon"], "ieha has no variable 'rod.positon'; did you mean rod.position"),
])
def test_a_bad_start_value_or_name_is_a_one_line_error(fmu_path, args, says):
    says = says.replace("{load.mass}", declared_range(fmu_path, "load.mass"))
    done = helper(fmu_path, *args)
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("error: "), done.stderr
    assert says in done.stderr, done.stderr
    assert done.stdout == ""


def test_run_fixed_step_raises_on_a_refused_value_instead_of_aborting(fmu_path):
    probe = (f"import sys; sys.path.insert(0, {str(HELPER.parent)!r})\n"
             "from cosim_libcosim import run_fixed_step, StartValueError\n"
             "try:\n"
             f"    run_fixed_step({{'ieha': {str(fmu_path)!r}}}, 1e-3, 0.01, start_values={{'ieha': {{'load.mass': -1}}}})\n"
             "except StartValueError as e:\n    print(e)\n")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, (done.returncode, done.stderr)
    assert done.stdout.strip() == f"ieha.load.mass = -1.0 is outside its range {declared_range(fmu_path, 'load.mass')} kg"


def test_the_helper_runs_good_start_values(fmu_path, defaults):
    # The Fig. 2.9 set of the docs' snippet: the rod ends at 3.923 mm, as fmpy's run above.
    done = helper(fmu_path, "--set", "pump.pistons=10", "--set", "cylinder.vent_radius=0.00099",
                  "--set", f"spool.position={-0.95 * defaults['carriage.e_max']!r}", "--output", "rod.position")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("t = 0.2 s, rod.position = 0.00392"), done.stdout
