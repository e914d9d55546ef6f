"""The independent reference of the work-precision benchmark: fmpy's CVODE (variable-step,
variable-order BDF from SUNDIALS) on the FMU's Model Exchange interface at rtol 1e-10.

    .venv/bin/python references/cvode.py FMU CASES OUT_DIR

CASES is the CSV that `cargo bench --bench work_precision -- --cases CASES` writes (case,
stop_time, variable, value: the experiments as start values, one source for both sides).
For each case it writes OUT_DIR/cvode_<case>.csv with the outputs every 0.1 ms from t = 0,
and OUT_DIR/cvode_timing.csv with CVODE's wall time. Then the held sine at rtol 1e-8
(OUT_DIR/cvode_held-sine.csv, every 1 ms): the spool set to a 2 Hz sine of 0.8 Emax and held
over each 1 ms, given to fmpy as an input table with a jump at every millisecond. `cargo xtask bench` runs it when the
FMU declares Model Exchange; on any failure the benchmark falls back to its own RK4 and says
so in its table.
"""

import csv
import sys
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np
import fmpy.sundials
from fmpy import read_model_description, simulate_fmu

SAMPLE = 1e-4
RTOL = 1e-10
OUTPUTS = ["carriage.eccentricity", "rod.position", "pump.flow", "cylinder.p_a", "cylinder.p_b"]
# The held sine: benches/work_precision.rs `held_sine_accuracy` runs the same input.
HELD_RTOL = 1e-8
HELD_STEPS = 1000
HELD_PERIOD = 1e-3
# CVODE's steps within one output interval: after each jump of the held input it restarts at
# order 1, and fmpy's default of 500 ends the run at 1.8 ms.
HELD_MAX_STEPS = 1_000_000


def read_cases(path):
    cases = OrderedDict()
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            case = cases.setdefault(row["case"], {"stop_time": float(row["stop_time"]), "start": {}})
            case["start"][row["variable"]] = float(row["value"])
    return cases


def start_values(model_description, start):
    """Integer variables get ints: fmpy sets them with fmi2SetInteger."""
    kinds = {v.name: v.type for v in model_description.modelVariables}
    out = {}
    for name, value in start.items():
        if name not in kinds:
            raise SystemExit(f"cvode.py: {name} is not a variable of the FMU")
        out[name] = int(round(value)) if kinds[name] == "Integer" else value
    return out


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    fmu, cases_path, out_dir = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    out_dir.mkdir(parents=True, exist_ok=True)
    md = read_model_description(fmu)
    if md.modelExchange is None:
        raise SystemExit("cvode.py: the FMU has no Model Exchange interface")
    timings = []
    for name, case in read_cases(cases_path).items():
        stop = case["stop_time"]
        t0 = time.perf_counter()
        r = simulate_fmu(
            fmu,
            fmi_type="ModelExchange",
            solver="CVode",
            relative_tolerance=RTOL,
            stop_time=stop,
            output_interval=SAMPLE,
            record_events=False,
            start_values=start_values(md, case["start"]),
            output=OUTPUTS,
        )
        wall = time.perf_counter() - t0
        n = int(round(stop / SAMPLE))
        grid = np.arange(n + 1) * SAMPLE
        idx = np.array([int(np.argmin(np.abs(r["time"] - t))) for t in grid])
        if not np.allclose(r["time"][idx], grid, rtol=0, atol=1e-9):
            raise SystemExit(f"cvode.py: {name}: CVODE's output misses the 0.1 ms grid")
        path = out_dir / f"cvode_{name}.csv"
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["time"] + OUTPUTS)
            for k, i in enumerate(idx):
                w.writerow([repr(float(grid[k]))] + [repr(float(r[o][i])) for o in OUTPUTS])
        timings.append((name, stop, wall))
        print(f"cvode.py: {name}: CVODE rtol {RTOL:g}, {stop:g} s simulated in {wall:.2f} s wall -> {path}")
    held_wall = held_sine(fmu, md, out_dir)
    with open(out_dir / "cvode_timing.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "stop_time_s", "wall_s", "rtol"])
        for name, stop, wall in timings:
            w.writerow([name, stop, repr(wall), RTOL])
        w.writerow(["held-sine", HELD_STEPS * HELD_PERIOD, repr(held_wall), HELD_RTOL])


def held_sine(fmu, md, out_dir):
    """The held sine on the Model Exchange interface; returns CVODE's wall time."""
    e_max = next(float(v.start) for v in md.modelVariables if v.name == "carriage.e_max")
    t = np.arange(HELD_STEPS) * HELD_PERIOD
    x = 0.8 * e_max * np.sin(2 * np.pi * 2.0 * t)
    rows = [(0.0, x[0])]
    for k in range(1, HELD_STEPS):
        rows += [(t[k], x[k - 1]), (t[k], x[k])]
    rows.append((HELD_STEPS * HELD_PERIOD, x[-1]))
    # The other continuous inputs at their start values, so that fmpy has a column for each
    # (fmpy sets table inputs in continuous-time mode too, where FMI refuses discrete ones:
    # storage.active stays at its start, with fmpy's warning that it has no column).
    others = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real" and v.name != "spool.position"]
    dtype = [("time", np.float64), ("spool.position", np.float64)] + [(v.name, np.float64) for v in others]
    signal = np.array([r + tuple(float(v.start) for v in others) for r in rows], dtype=dtype)
    init = fmpy.sundials.CVodeSolver.__init__

    def more_steps(self, *args, **kwargs):
        init(self, *args, **{**kwargs, "maxNumSteps": HELD_MAX_STEPS})

    fmpy.sundials.CVodeSolver.__init__ = more_steps
    try:
        t0 = time.perf_counter()
        r = simulate_fmu(
            fmu,
            fmi_type="ModelExchange",
            solver="CVode",
            relative_tolerance=HELD_RTOL,
            stop_time=HELD_STEPS * HELD_PERIOD,
            output_interval=HELD_PERIOD,
            record_events=False,
            input=signal,
            output=["carriage.eccentricity", "rod.position"],
        )
        wall = time.perf_counter() - t0
    finally:
        fmpy.sundials.CVodeSolver.__init__ = init
    path = out_dir / "cvode_held-sine.csv"
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "carriage.eccentricity", "rod.position"])
        for k in range(HELD_STEPS + 1):
            i = int(np.argmin(np.abs(r["time"] - k * HELD_PERIOD)))
            if abs(r["time"][i] - k * HELD_PERIOD) > 1e-9:
                raise SystemExit(f"cvode.py: held sine: no output at {k * HELD_PERIOD} s")
            w.writerow([repr(float(k * HELD_PERIOD)), repr(float(r["carriage.eccentricity"][i])), repr(float(r["rod.position"][i]))])
    print(f"cvode.py: held sine: CVODE rtol {HELD_RTOL:g}, 1 s simulated in {wall:.2f} s wall -> {path}")
    return wall


if __name__ == "__main__":
    main()
