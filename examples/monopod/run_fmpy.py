#!/usr/bin/env python3
"""Runs the packaged hopping-monopod system, target/fmu/monopod.ssp (SSP 1.0, built by
`cargo xtask fmu`), with fmpy's simulate_ssp, and prints the apex heights and Rp.

fmpy's simulate_ssp applies no ParameterBinding of the .ssd by itself (neither inline values
nor .ssv files): it takes one parameter set whose names carry the component's name
("ieha.cylinder.area_a"). bound_parameters() builds that set from the .ssp's own bindings,
the .ssv files inside the archive, as fmpy's read_ssd reads them. simulate_ssp steps every
FMU from the connector values of the last communication point, then transfers the outputs
(a Jacobi scheme, as libcosim's fixed-step algorithm); its connectors start at 0 where
libcosim transfers the initial outputs first.

    python examples/monopod/run_fmpy.py [--ssp target/fmu/monopod.ssp] [--stop-time 3]
"""

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE.parent))
import monopod as master  # noqa: E402  (examples/monopod.py)


def bound_parameters(ssp):
    """One fmpy ParameterSet with every component's bound parameters, named component.variable."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    merged = ParameterSet(name="bindings")
    for component in read_ssd(str(ssp)).system.elements:
        for binding in component.parameterBindings:
            for values in binding.parameterValues:
                for p in values.parameters:
                    merged.parameters.append(Parameter(name=f"{component.name}.{p.name}", type=p.type, value=p.value,
                                                       unit=p.unit))
    return merged


def run(ssp, stop_time, step=master.STEP):
    """simulate_ssp of `ssp` with its own parameters; returns the connectors by their
    unprefixed names (body.height, accumulator.pressure, ...) and "time", at the end of
    each step (simulate_ssp labels a row with the time its step started)."""
    from fmpy.ssp.simulation import simulate_ssp

    result = simulate_ssp(str(ssp), stop_time=stop_time, step_size=step, parameter_set=bound_parameters(ssp))
    rec = {"time": result["time"] + step}
    # A row is recorded after the transfer, when each input holds the output it is connected
    # to: either end of a connection gives its value.
    for name in result.dtype.names[1:]:
        rec.setdefault(name.split(".", 1)[1], result[name].astype(float))
    return rec


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ssp", type=Path, default=ROOT / "target/fmu/monopod.ssp")
    parser.add_argument("--stop-time", type=float, default=3.0)
    args = parser.parse_args(argv)
    r = run(args.ssp, args.stop_time)
    touchdown = 0.3  # leg.rest_length + leg.offset, the monopod FMU's defaults
    heights, _ = master.apexes(r)
    print("fmpy apex heights above touchdown [cm]:", ", ".join(f"{(h - touchdown) * 100:.3f}" for h in heights))
    print(f"Rp: {np.min(r['accumulator.pressure']) / 1e5:.2f} bar at least, {r['accumulator.pressure'][-1] / 1e5:.2f}"
          " bar at the end")


if __name__ == "__main__":
    main()
