"""fmi2DoStep (1 ms) + fmi2GetReal of 10 outputs from fmpy, as a Python master calls them:
fmpy.fmi2.FMU2Slave in a plain loop, on the IEHA FMU and on the floor FMU (fmus/null: the
same FMI layer, a doStep that does no work), next to a bare loop of two ctypes calls of a
trivial function of the same binary (fmi2GetTypesPlatform).

    .venv/bin/python benches/fmpy_overhead.py IEHA_FMU NULL_FMU OUT_CSV

Writes the rows in the columns of the benchmark table (benches/common/mod.rs). Best of the
repetitions, which are interleaved so that a noisy neighbour hits every variant alike.
"""

import csv
import os
import shutil
import sys
import time
from ctypes import c_void_p

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HEADER = [
    "section", "case", "configuration", "value", "unit", "E_err_1ms_pctX", "E_err_0.1ms_pctX",
    "rod_end_rel", "flow_last50ms_rel", "p_cyl_err_pct_range", "target", "note",
]
STEP = 1e-3
STEP_RUN = 200  # the Fig. 2.9 run, 0.2 s
FLOOR_PAIRS = 2000
SPOOL = -0.95 * 0.05e-2
# The outputs a master reads every step (benches/common/mod.rs, TEN_OUTPUTS).
TEN_OUTPUTS = ["rod.position", "rod.velocity", "rod.force", "carriage.eccentricity", "carriage.velocity",
               "carriage.p_a", "carriage.p_b", "pump.flow", "cylinder.p_a", "cylinder.p_b"]


def open_slave(path, name):
    md = read_model_description(path)
    directory = extract(path)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=directory, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
    slave.instantiate(loggingOn=False)
    by_name = {v.name: v.valueReference for v in md.modelVariables}
    if all(n in by_name for n in TEN_OUTPUTS):
        outputs = [by_name[n] for n in TEN_OUTPUTS]
    else:  # the floor FMU: its first ten outputs
        outputs = [v.valueReference for v in md.modelVariables if v.causality == "output"][:10]
    spool = [v.valueReference for v in md.modelVariables if v.name == "spool.position"]
    return slave, directory, outputs, spool


def initialize(slave, spool):
    slave.setupExperiment(startTime=0.0)
    if spool:
        slave.setReal(spool, [SPOOL])
    slave.enterInitializationMode()
    slave.exitInitializationMode()


def pairs(slave, vrs, n, t):
    start = time.perf_counter()
    for _ in range(n):
        slave.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
        slave.getReal(vrs)
        t += STEP
    return time.perf_counter() - start, t


def bare(function, n):
    start = time.perf_counter()
    for _ in range(n):
        function()
        function()
    return time.perf_counter() - start


def main():
    if len(sys.argv) != 4:
        raise SystemExit(__doc__)
    ieha_path, null_path, out = sys.argv[1:]
    try:
        os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        pass
    ieha, ieha_dir, ieha_vrs, spool = open_slave(ieha_path, "fmpy-ieha")
    null, null_dir, null_vrs, _ = open_slave(null_path, "fmpy-null")
    initialize(ieha, spool)
    initialize(null, [])
    trivial = null.dll.fmi2GetTypesPlatform
    trivial.argtypes = []
    trivial.restype = c_void_p

    best = {"bare": float("inf"), "floor": float("inf"), "ieha": float("inf")}
    t_null = 0.0
    reps = 0
    start = time.perf_counter()
    while reps < 7 or (reps < 50 and time.perf_counter() - start < 6.0):
        best["bare"] = min(best["bare"], bare(trivial, FLOOR_PAIRS) / FLOOR_PAIRS)
        elapsed, t_null = pairs(null, null_vrs, FLOOR_PAIRS, t_null)
        best["floor"] = min(best["floor"], elapsed / FLOOR_PAIRS)
        ieha.reset()
        initialize(ieha, spool)
        elapsed, _ = pairs(ieha, ieha_vrs, STEP_RUN, 0.0)
        best["ieha"] = min(best["ieha"], elapsed / STEP_RUN)
        reps += 1
    for slave in (ieha, null):
        slave.terminate()
        slave.freeInstance()
    for d in (ieha_dir, null_dir):
        shutil.rmtree(d, ignore_errors=True)

    ns = {k: v * 1e9 for k, v in best.items()}
    case = "fmpy FMU2Slave, Python loop"
    rows = [
        ["fmi-overhead", case, "bare: 2 ctypes calls of a trivial function (fmi2GetTypesPlatform)", ns["bare"],
         "ns/iteration", "", "", "", "", "", "", f"best of {reps}"],
        ["fmi-overhead", case, "floor FMU (fmus/null): doStep(1 ms) + getReal(10)", ns["floor"], "ns/pair",
         "", "", "", "", "", "", f"floor - bare = {ns['floor'] - ns['bare']:.0f} ns (fmpy's own work and the layer)"],
        ["fmi-overhead", case, "IEHA FMU: doStep(1 ms) + getReal(10), Fig. 2.9 run, defaults", ns["ieha"], "ns/pair",
         "", "", "", "", "", "", f"IEHA/floor = {ns['ieha'] / ns['floor']:.3g}x; IEHA - floor = "
                                 f"{ns['ieha'] - ns['floor']:.0f} ns (the model's own work); "
                                 f"{1e9 * STEP / ns['ieha']:.0f}x real time through fmpy"],
    ]
    os.makedirs(os.path.dirname(out) or ".", exist_ok=True)
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(HEADER)
        w.writerows(rows)
    print(f"fmpy_overhead.py: wrote {out}")


if __name__ == "__main__":
    main()
