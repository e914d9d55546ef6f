"""The figures of the physics checks (tests/physics_*.rs and the thesis figures they follow),
made from the packaged FMU (fmpy) and the pump bench (CSV of `tools/pump-bench`):
`cargo xtask plots` runs both and writes target/plots/*.png (`--update-docs`: also docs/*.png).

    python examples/thesis_figures.py target/fmu/ieha.fmu target/plots/pump_bench.csv target/plots

Fig. 2.20: the dynamic (rotary) passive distributor with Rp at atmospheric pressure: the
    flow reaches the cylinder once the butterfly has moved.
Fig. 2.21: the per-piston pump: piston 0's pressure and the flow ripple.
Fig. 2.22: a 1 kg load pushing a wall through a spring-damper, per-piston pump: the force,
    the pressures and the leakage rise turn by turn.
Fig. 3.4: volumetric efficiency of the pump against the output pressure, per clearance.
Fig. 3.11: friction loss of a 30-piston pump against the output pressure.
Fig. 4.11: a charged accumulator supplies part of the working pressure: shaft power with Rp
    at 29 bar and at atmospheric pressure for the same motion.
Every panel prints the number a test checks, so the figure and the test can be compared.
"""

import argparse
import csv
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import simulate_fmu  # noqa: E402

E_MAX = 0.05e-2
X = -0.95 * E_MAX
AREA_A = 4.7124e-4
ATMOSPHERE = {"pump.supply_pressure": 0.0, "accumulator.precharge_pressure": 0.0}


def run(fmu, stop, interval, start, outputs):
    return simulate_fmu(
        str(fmu),
        fmi_type="CoSimulation",
        stop_time=stop,
        output_interval=interval,
        start_values={"spool.position": X, **start},
        output=outputs,
    )


def fig_2_20(fmu, out):
    r = run(fmu, 0.08, 2e-4, {"model.distributor": 1, **ATMOSPHERE},
            ["distributor.position", "pump.flow", "rod.velocity", "cylinder.p_a", "cylinder.p_b"])
    t = r["time"] * 1e3
    arrival = t[np.argmax(r["distributor.position"] < -0.99)]
    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    ax[0].plot(t, r["distributor.position"])
    ax[0].axvline(arrival, color="grey", ls=":")
    ax[0].set_ylabel("distributor position")
    ax[0].set_title(f"Fig. 2.20: rotary distributor, Rp at atmosphere; at the stop after {arrival:.1f} ms")
    ax[1].plot(t, r["pump.flow"] * 6e4, label="pump")
    ax[1].plot(t, r["rod.velocity"] * AREA_A * 6e4, label="into cylinder A (Y' ScylA)")
    ax[1].set_ylabel("flow [l/min]")
    ax[1].legend()
    ax[2].plot(t, r["cylinder.p_a"] / 1e5, label="pA")
    ax[2].plot(t, r["cylinder.p_b"] / 1e5, label="pB")
    ax[2].set_ylabel("pressure [bar]")
    ax[2].set_xlabel("time [ms]")
    ax[2].legend()
    fig.tight_layout()
    fig.savefig(out / "fig_2_20_distributor.png", dpi=110)
    plt.close(fig)


def fig_2_21(fmu, out):
    r = run(fmu, 0.06, 1e-5, {"model.pump": 1, "pump.pistons": 10, **ATMOSPHERE},
            ["pump.piston_pressure", "pump.flow", "cylinder.p_a", "pump.leakage"])
    t = r["time"]
    late = t >= 0.04
    flow = r["pump.flow"][late]
    fig, ax = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    ax[0].plot(t[late] * 1e3, r["pump.piston_pressure"][late] / 1e5, label="piston 0")
    ax[0].plot(t[late] * 1e3, r["cylinder.p_a"][late] / 1e5, label="cylinder A")
    ax[0].set_ylabel("pressure [bar]")
    ax[0].set_title("Fig. 2.21: per-piston pump, N = 10, Rp at atmosphere")
    ax[0].legend()
    ax[1].plot(t[late] * 1e3, flow * 6e4)
    ax[1].set_ylabel("pump flow [l/min]")
    ax[1].set_xlabel("time [ms]")
    ax[1].set_title(f"mean {flow.mean() * 6e4:.3f} l/min, ripple {np.ptp(flow) / flow.mean():.1%} peak to peak")
    fig.tight_layout()
    fig.savefig(out / "fig_2_21_pistons.png", dpi=110)
    plt.close(fig)


def fig_2_22(fmu, out):
    wall = {"load.mass": 1.0, "load.wall_position": 0.0, "load.wall_stiffness": 5000.0, "load.wall_damping": 20.0}
    r = run(fmu, 0.3, 2e-4, {"model.pump": 1, **ATMOSPHERE, **wall},
            ["rod.force", "pump.piston_pressure", "cylinder.p_a", "pump.leakage"])
    t = r["time"] * 1e3
    fig, ax = plt.subplots(3, 1, figsize=(7, 8), sharex=True)
    ax[0].plot(t, r["rod.force"])
    ax[0].set_ylabel("rod force [N]")
    ax[0].set_title("Fig. 2.22: 1 kg against a 5000 N/m, 20 N.s/m wall, per-piston pump")
    ax[1].plot(t, r["pump.piston_pressure"] / 1e5, lw=0.6, label="piston 0")
    ax[1].plot(t, r["cylinder.p_a"] / 1e5, label="cylinder A")
    ax[1].set_ylabel("pressure [bar]")
    ax[1].legend()
    ax[2].plot(t, r["pump.leakage"] * 6e4 * 1e3)
    ax[2].set_ylabel("leakage [ml/min]")
    ax[2].set_xlabel("time [ms]")
    fig.tight_layout()
    fig.savefig(out / "fig_2_22_wall.png", dpi=110)
    plt.close(fig)


def figs_3(bench_csv, out):
    rows = list(csv.DictReader(open(bench_csv)))
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for n, cl in sorted({(int(r["pistons"]), float(r["clearance_m"])) for r in rows}):
        pts = [r for r in rows if int(r["pistons"]) == n and float(r["clearance_m"]) == cl]
        bar = [float(r["output_pressure_pa"]) / 1e5 for r in pts]
        if n == 20:
            eta = [float(r["volumetric_efficiency"]) * 100 for r in pts]
            ax[0].plot(bar, eta, marker="o", ms=3, label=f"cl = {cl * 1e6:.0f} um")
        else:
            power = [float(r["friction_power_w"]) for r in pts]
            ax[1].plot(bar, power, marker="o", ms=3, label=f"N = {n}, cl = {cl * 1e6:.0f} um")
    ax[0].axhline(80, color="grey", ls=":")
    ax[0].axhline(90, color="grey", ls=":")
    ax[0].set_xlabel("output pressure [bar]")
    ax[0].set_ylabel("volumetric efficiency [%]")
    ax[0].set_title("Fig. 3.4: 20 pistons, Emax, 3000 rpm (thesis: ~80 % at 10 um, ~90 % at 8 um, 50 bar)")
    ax[0].legend()
    ax[1].axhline(20, color="grey", ls=":")
    ax[1].set_xlabel("output pressure [bar]")
    ax[1].set_ylabel("friction loss [W]")
    ax[1].set_title("Fig. 3.11: mu_pr = 0.1 (thesis: ~20 W at 50 bar)")
    ax[1].legend()
    for a in ax:
        a.title.set_fontsize(9)
    fig.tight_layout()
    fig.savefig(out / "fig_3_4_3_11_pump_bench.png", dpi=110)
    plt.close(fig)


def fig_4_11(fmu, out):
    # A viscous load needing about 43 bar in chamber A at the speed of 0.95 Emax; Rp charged to
    # 29 bar (1 l of gas precharged to 20 bar) against Rp at atmosphere.
    speed = 2 * 20 * 0.197e-4 * 0.95 * E_MAX * 50 / AREA_A
    load = {"load.viscous_friction": 43.3e5 * AREA_A / speed}
    charged = {"pump.supply_pressure": 29e5, "accumulator.precharge_pressure": 20e5, "accumulator.gas_volume": 1e-3}
    outs = ["power.shaft", "pump.friction_power", "accumulator.pressure", "cylinder.p_a"]
    rc = run(fmu, 0.5, 1e-3, {**load, **charged}, outs)
    ru = run(fmu, 0.5, 1e-3, {**load, **ATMOSPHERE}, outs)
    t = rc["time"]
    share = rc["accumulator.pressure"][-1] / rc["cylinder.p_a"][-1]
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(t, ru["power.shaft"], label="Rp at atmosphere")
    ax.plot(t, rc["power.shaft"], label=f"Rp at {rc['accumulator.pressure'][-1] / 1e5:.1f} bar")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("shaft power [W]")
    ax.set_title(f"Fig. 4.11: Rp supplies {share:.1%} of the {rc['cylinder.p_a'][-1] / 1e5:.1f} bar working pressure")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "fig_4_11_storage.png", dpi=110)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("fmu", type=Path)
    parser.add_argument("bench_csv", type=Path)
    parser.add_argument("out", type=Path)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    figs_3(args.bench_csv, args.out)
    fig_2_20(args.fmu, args.out)
    fig_2_21(args.fmu, args.out)
    fig_2_22(args.fmu, args.out)
    fig_4_11(args.fmu, args.out)
    print(f"wrote the figures into {args.out}")


if __name__ == "__main__":
    main()
