"""The independent reference of the work-precision benchmark: fmpy's CVODE (variable-step,
variable-order BDF from SUNDIALS) on the FMU's Model Exchange interface at rtol 1e-10.

    .venv/bin/python references/cvode.py FMU CASES OUT_DIR

CASES is the CSV that `cargo bench --bench work_precision -- --cases CASES` writes (case,
stop_time, variable, value: the experiments as start values, one source for both sides).
For each case it writes OUT_DIR/cvode_<case>.csv with the outputs every 0.1 ms from t = 0,
and OUT_DIR/cvode_timing.csv with CVODE's wall time. `cargo xtask bench` runs it when the
FMU declares Model Exchange; on any failure the benchmark falls back to its own RK4 and says
so in its table.
"""

import csv
import sys
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu

SAMPLE = 1e-4
RTOL = 1e-10
OUTPUTS = ["carriage.eccentricity", "rod.position", "pump.flow", "cylinder.p_a", "cylinder.p_b"]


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
    with open(out_dir / "cvode_timing.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "stop_time_s", "wall_s", "rtol"])
        for name, stop, wall in timings:
            w.writerow([name, stop, repr(wall), RTOL])


if __name__ == "__main__":
    main()
