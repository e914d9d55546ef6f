"""python -m ieha_sweep {efficiency,speed-map} ...: design sweeps of the IEHA FMU on Dask."""

import argparse
import os
import sys
from pathlib import Path

try:
    import distributed  # noqa: F401  (runner imports it where it starts the cluster)

    from . import runner, studies
except ModuleNotFoundError as e:  # the demo's environment has no Dask
    sys.exit(f"python -m ieha_sweep needs {e.name}: install the sweep's packages with "
             f".venv/bin/pip install -r requirements/sweep.txt")

REPOSITORY = Path(__file__).resolve().parents[1]


def grid(text):
    """'start:stop:count' (count points, ends included) or 'a,b,c'."""
    import numpy as np

    try:
        if ":" in text:
            a, b, n = text.split(":")
            return [float(v) for v in np.linspace(float(a), float(b), int(n))]
        return [float(v) for v in text.split(",")]
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"{text!r}: expected start:stop:count or a,b,c ({e})")


def seconds(text):
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive number of seconds")
    return value


def assignment(text):
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"{text!r}: expected name=value")
    try:
        number = int(value)
    except ValueError:
        try:
            number = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: the value must be a number")
    return name, number


def parser():
    p = argparse.ArgumentParser(
        prog="python -m ieha_sweep",
        description="Parameter studies of the IEHA FMU (thesis chapter 3) on Dask: one FMU "
        "instance per grid point, a LocalCluster by default or an existing scheduler.",
    )
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--fmu", default=os.environ.get("IEHA_FMU", str(REPOSITORY / "target/fmu/ieha.fmu")),
                        help="the .fmu (default: $IEHA_FMU or target/fmu/ieha.fmu); its bytes are shipped to the workers")
    common.add_argument("--out", default="target/sweeps", help="directory of the table (CSV, Parquet if pyarrow is installed) and the plot")
    common.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster)")
    common.add_argument("--workers", type=int, help="LocalCluster worker processes (default: the cores), one thread each")
    common.add_argument("--set", dest="extra", action="append", type=assignment, default=[], metavar="NAME=VALUE",
                        help="a start value for every point (repeatable), e.g. --set pump.pistons=10")
    common.add_argument("--no-progress", action="store_true",
                        help="no progress (by default dask.distributed's text bar on a terminal, else a line every few seconds)")
    common.add_argument("--progress-every", type=seconds, default=5.0, metavar="SECONDS",
                        help="seconds between progress lines when stdout is not a terminal (default 5)")
    sub = p.add_subparsers(dest="study", required=True)

    e = sub.add_parser("efficiency", parents=[common],
                       help="volumetric efficiency over clearance x output pressure (Fig. 3.4)",
                       description="Per-piston pump at Emax against a dead-weight load (chamber A held at the output pressure).")
    e.add_argument("--clearance", type=grid, default=grid("6e-6:12e-6:7"), help="piston clearances [m] (default 6e-6:12e-6:7)")
    e.add_argument("--pressure", type=grid, default=grid("1e6:6e6:6"), help="output pressures [Pa] (default 1e6:6e6:6)")
    e.add_argument("--revolutions", type=int, default=2, help="shaft revolutions averaged (default 2)")
    e.add_argument("--settle", type=float, default=0.06, help="time before averaging [s] (default 0.06)")

    s = sub.add_parser("speed-map", parents=[common],
                       help="rod speed / efficiency map over eccentricity x load force",
                       description="The actuator (Table 2.1, Rp at atmosphere), spool at -x Emax, a constant load force.")
    s.add_argument("--eccentricity", type=grid, default=grid("0.2:1.0:5"), help="|E|/Emax values (default 0.2:1.0:5)")
    s.add_argument("--force", type=grid, default=grid("0:2000:5"), help="load forces [N] (default 0:2000:5)")
    s.add_argument("--pump", choices=["averaged", "pistons"], default="pistons",
                   help="pump model: pistons (model.pump = 1, with leakage; default) or averaged (model.pump = 0)")
    s.add_argument("--stop-time", type=float, default=0.2, help="horizon [s] (default 0.2)")
    s.add_argument("--window", type=float, default=0.04, help="averaging window at the end [s] (default 0.04)")
    return p


def summary_efficiency(rows):
    ok = [r for r in rows if r.get("status") == "ok"]
    pressures = sorted({r["output_pressure_pa"] for r in ok})
    lines = ["volumetric efficiency [%] (rows: clearance [um], columns: output pressure [bar])",
             "          " + "".join(f"{p / 1e5:8.1f}" for p in pressures)]
    for cl in sorted({r["clearance_m"] for r in ok}):
        by_p = {r["output_pressure_pa"]: r for r in ok if r["clearance_m"] == cl}
        cells = "".join(f"{100 * by_p[p]['volumetric_efficiency']:8.1f}" if p in by_p else "       -" for p in pressures)
        lines.append(f"{cl * 1e6:8.2f}  " + cells)
    return "\n".join(lines)


def summary_speed_map(rows):
    ok = [r for r in rows if r.get("status") == "ok"]
    forces = sorted({r["load_force_n"] for r in ok})
    lines = ["rod speed [cm/s] / volumetric efficiency [%] (rows: |E|/Emax, columns: load force [N])",
             "       " + "".join(f"{f:>14.0f}" for f in forces)]
    for x in sorted({r["eccentricity_fraction"] for r in ok}):
        by_f = {r["load_force_n"]: r for r in ok if r["eccentricity_fraction"] == x}
        cells = "".join(
            f"{100 * by_f[f]['mean.rod.velocity']:7.2f}/{100 * by_f[f]['volumetric_efficiency']:5.1f}%" if f in by_f else " " * 14
            for f in forces)
        lines.append(f"{x:6.2f} " + cells)
    return "\n".join(lines)


def main(argv=None):
    args = parser().parse_args(argv)
    fmu = Path(args.fmu)
    if not fmu.is_file():
        print(f"no FMU at {fmu}: run cargo xtask fmu first, or give --fmu / IEHA_FMU", file=sys.stderr)
        return 2
    extra = dict(args.extra)
    if args.study == "efficiency":
        points = studies.efficiency_points(fmu, args.clearance, args.pressure, args.revolutions, args.settle, extra=extra)
        stem, derive, plot, summary = "efficiency", studies.derive_efficiency, studies.plot_efficiency, summary_efficiency
    else:
        points = studies.speed_map_points(fmu, args.eccentricity, args.force, 1 if args.pump == "pistons" else 0,
                                          args.stop_time, args.window, extra=extra)
        stem, derive, plot, summary = "speed_map", studies.derive_speed_map, studies.plot_speed_map, summary_speed_map
    with runner.dask_client(args.scheduler, args.workers) as client:
        n_workers = len(client.scheduler_info()["workers"])
        print(f"{len(points)} points on {n_workers} workers ({args.scheduler or 'LocalCluster'})", flush=True)
        rows, elapsed = runner.run_sweep(client, fmu, points, progress=not args.no_progress,
                                         every=args.progress_every)
    derive(rows)
    written = runner.write_table(rows, args.out, stem)
    png = os.path.join(args.out, f"{stem}.png")
    plot(rows, png)
    failed = [r for r in rows if r.get("status") != "ok"]
    print(summary(rows))
    for r in failed:
        print(f"point {r['index']} failed: {r['error']}")
    print(f"{len(rows)} points ({len(failed)} failed) in {elapsed:.1f} s wall on {n_workers} workers; "
          f"wrote {', '.join(written)}, {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
