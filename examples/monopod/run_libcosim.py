#!/usr/bin/env python3
"""Runs the packaged hopping-monopod system, target/fmu/monopod.ssp (SSP 1.0: the .ssd, both
FMUs and the parameter files, packed by `cargo xtask fmu`), in libcosim, the Open Simulation
Platform's co-simulation engine (PyPI libcosimpy), and prints the apex heights; with
--compare also those of examples/monopod.py's Jacobi master on the FMUs given by --ieha and
--monopod.

libcosim reads the system, the parameter files the .ssd binds (the monopod_leg preset for the
IEHA, the controller mode for the monopod) and the 1 ms fixed-step algorithm from the
archive. Its fixed-step algorithm steps every FMU from its current inputs, then transfers the
outputs along the connections: inputs over [t_n, t_n+1] are the outputs at t_n, a Jacobi scheme.

    python examples/monopod/run_libcosim.py [--ssp target/fmu/monopod.ssp] [--mode passive|normal|storage] [--compare]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE.parent))
import monopod as master  # noqa: E402  (examples/monopod.py)

RECORD = {
    "monopod": ["body.height", "body.velocity", "spring.force", "spool.position"],
    "ieha": ["rod.position", "rod.velocity", "accumulator.pressure", "energy.shaft"],
}
RECORD_BOOL = {"monopod": ["contact.active", "storage.active"]}


def run(ssp, stop_time, mode=None, step=master.STEP):
    """Runs the system of `ssp` (an .ssp archive, or an .ssd beside its resources) for
    `stop_time` s; `mode` overrides the bound controller.mode. Returns arrays at the
    communication points, as master.simulate."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(ssp))
    assert execution is not None, f"libcosim cannot load {ssp}"
    index = {name: execution.slave_index_from_instance_name(name) for name in ("ieha", "monopod")}
    refs = {
        name: {v.name.decode(): v.reference for v in execution.slave_variables(i)} for name, i in index.items()
    }
    if mode is not None:
        execution.integer_initial_value(index["monopod"], refs["monopod"]["controller.mode"], master.MODES[mode])
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    n = int(round(stop_time / step))
    rec = {k: np.full(n + 1, np.nan) for group in (RECORD, RECORD_BOOL) for keys in group.values() for k in keys}
    rec["time"] = np.arange(n + 1) * step

    def record(i):
        for f, keys in RECORD.items():
            values = observer.last_real_values(index[f], [refs[f][k] for k in keys])
            for k, value in zip(keys, values):
                rec[k][i] = value
        for f, keys in RECORD_BOOL.items():
            values = observer.last_boolean_values(index[f], [refs[f][k] for k in keys])
            for k, value in zip(keys, values):
                rec[k][i] = float(value)

    # libcosim initializes in its first step (start values, the initial transfer), so the
    # values at t = 0 are not observable here: they stay NaN.
    for i in range(n):
        ok = execution.step(1)
        assert ok, f"libcosim step {i} failed: {execution.status()}"
        record(i + 1)
    rec["_status"] = execution.status()
    return rec


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ssp", type=Path, default=ROOT / "target/fmu/monopod.ssp")
    parser.add_argument("--ieha", type=Path, default=ROOT / "target/fmu/ieha.fmu", help="the IEHA FMU of --compare")
    parser.add_argument("--monopod", type=Path, default=ROOT / "target/fmu/monopod.fmu",
                        help="the monopod FMU of --compare")
    parser.add_argument("--mode", choices=list(master.MODES), default=None,
                        help="override the bound controller.mode (storage)")
    parser.add_argument("--stop-time", type=float, default=3.0)
    parser.add_argument("--compare", action="store_true", help="also run examples/monopod.py's Jacobi master")
    args = parser.parse_args(argv)
    r = run(args.ssp, args.stop_time, args.mode)
    touchdown = 0.3  # leg.rest_length + leg.offset, the monopod FMU's defaults
    heights, _ = master.apexes(r)
    print("libcosim apex heights above touchdown [cm]:", ", ".join(f"{(h - touchdown) * 100:.3f}" for h in heights))
    if args.compare:
        m = master.simulate(args.ieha, args.monopod, args.mode or "storage", args.stop_time, "jacobi")
        hm, _ = master.apexes(m)
        print("fmpy     apex heights above touchdown [cm]:", ", ".join(f"{(h - touchdown) * 100:.3f}" for h in hm))
        k = min(len(hm), len(heights))
        print(f"largest apex difference: {np.max(np.abs(hm[:k] - heights[:k])) * 1e3:.3g} mm;"
              f" largest body-height difference: {np.max(np.abs(m['body.height'][1:] - r['body.height'][1:])) * 1e3:.3g} mm")


if __name__ == "__main__":
    main()
