"""The step experiment of thesis Fig. 2.9, run on the packaged FMU with fmpy.

Spool step X = -0.95*Emax at t = 0, free 10 kg load, 0.2 s. Two parameter sets: Table 2.1
(the FMU's defaults, N = 20 pistons) and the set that reproduces Fig. 2.9 (N = 10, vent
orifice radius 0.99 mm: presets/fig_2_9.ssv, see presets/README.md). Writes a PNG with the
panels of Fig. 2.9 and prints the figures the thesis quotes. --ssv runs the step with the
start values of SSP parameter files instead (one run per file).

    python examples/step_demo.py target/fmu/ieha.fmu --out target/fmu/step_response.png
    python examples/step_demo.py target/fmu/ieha.fmu --ssv presets/fig_2_9.ssv
"""

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import simulate_fmu  # noqa: E402

import parameter_sets  # noqa: E402  (examples/parameter_sets.py, beside this file)

E_MAX = 0.05e-2  # m, Table 2.1
X_STEP = -0.95 * E_MAX
OUTPUTS = [
    "spool.position",
    "carriage.eccentricity",
    "carriage.velocity",
    "pump.flow",
    "cylinder.p_a",
    "cylinder.p_b",
    "rod.force",
    "rod.velocity",
    "rod.position",
]
AREA_A = 4.7124e-4  # m2, ScylA of Table 2.1 (the default of cylinder.area_a)


def default_sets():
    return {
        "Table 2.1 (N = 20)": {},
        "Fig. 2.9 set (N = 10, r_cyl = 0.99 mm)": parameter_sets.start_values(parameter_sets.preset("fig_2_9")),
    }


def run(fmu, extra, stop_time=0.2, interval=1e-4):
    start = {"spool.position": X_STEP, **extra}
    return simulate_fmu(
        fmu, fmi_type="CoSimulation", stop_time=stop_time, output_interval=interval, start_values=start, output=OUTPUTS
    )


def summary(name, r, area_a=AREA_A):
    t, e = r["time"], r["carriage.eccentricity"]
    t63 = t[np.argmax(e / X_STEP >= 1 - math.exp(-1))]
    steady = t >= 0.15
    speed = np.mean(r["rod.velocity"][steady])
    flow = np.mean(r["pump.flow"][steady])
    dp = np.mean((r["cylinder.p_a"] - r["cylinder.p_b"])[steady])
    print(
        f"{name}: E reaches 63 % of X at {t63 * 1e3:.2f} ms; steady pump flow {flow * 6e4:.3f} l/min, "
        f"rod speed {speed * 100:.2f} cm/s (flow/ScylA = {flow / area_a * 100:.2f} cm/s), "
        f"pA - pB = {dp / 1e5:.3f} bar"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("fmu")
    parser.add_argument("--out", default="step_response.png")
    parser.add_argument("--ssv", nargs="+", type=Path, metavar="FILE",
                        help="SSP parameter files (presets/*.ssv) whose start values to run the step with")
    args = parser.parse_args()

    if args.ssv:
        sets = {path.stem: parameter_sets.start_values(path) for path in args.ssv}
    else:
        sets = default_sets()
    results = {name: run(args.fmu, extra) for name, extra in sets.items()}
    for name, r in results.items():
        summary(name, r, sets[name].get("cylinder.area_a", AREA_A))

    fig, axes = plt.subplots(4, 2, figsize=(11, 12))
    # The plot's own letters run (a)-(h); each title names the panel of thesis Fig. 2.9 it
    # corresponds to. Fig. 2.9c (the piston pressures) has no counterpart: the averaged model
    # has no pistons.
    panels = [
        ("(a) X and E [cm], first 20 ms (Fig. 2.9a)", lambda r: r["carriage.eccentricity"] * 100, 20),
        ("(b) dE/dt [cm/s], first 20 ms (Fig. 2.9b)", lambda r: r["carriage.velocity"] * 100, 20),
        ("(c) pump flow [l/min] (Fig. 2.9d)", lambda r: r["pump.flow"] * 6e4, None),
        ("(d) pA - pB [bar] (Fig. 2.9e)", lambda r: (r["cylinder.p_a"] - r["cylinder.p_b"]) / 1e5, None),
        ("(e) hydraulic force on the rod [N] (Fig. 2.9f)", lambda r: r["rod.force"], None),
        ("(f) rod speed [cm/s] (Fig. 2.9g)", lambda r: r["rod.velocity"] * 100, None),
        ("(g) rod position [cm] (Fig. 2.9h)", lambda r: r["rod.position"] * 100, None),
        ("(h) cylinder pressures pA, pB [bar]", None, None),
    ]
    styles = ["-", "--", "-.", ":"]
    for ax, (title, f, xmax) in zip(axes.flat, panels):
        for i, (name, r) in enumerate(results.items()):
            style = styles[i % len(styles)]
            t_ms = r["time"] * 1e3
            if f is None:
                ax.plot(t_ms, r["cylinder.p_a"] / 1e5, style, color="C0", label=f"pA, {name.split(' (')[0]}")
                ax.plot(t_ms, r["cylinder.p_b"] / 1e5, style, color="C3", label=f"pB, {name.split(' (')[0]}")
            else:
                ax.plot(t_ms, f(r), style, label=name)
        if title.startswith("(a)"):
            t_ms = next(iter(results.values()))["time"] * 1e3
            ax.plot(t_ms, np.full_like(t_ms, X_STEP * 100), ":", color="k", label="X")
        if xmax:
            ax.set_xlim(0, xmax)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("time [ms]")
        ax.grid(True, alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    # Headroom above the highest curve, so the legend covers none of them.
    last = axes.flat[-1]
    last.set_ylim(top=last.get_ylim()[1] * 1.45)
    last.legend(fontsize=7, ncol=2, loc="upper right")
    fig.suptitle("IEHA FMU: spool step X = -0.95 Emax, free 10 kg load (thesis Fig. 2.9)")
    fig.tight_layout()
    fig.savefig(args.out, dpi=90)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
