#!/usr/bin/env python3
"""Hopping monopod (thesis section 4.2): a fixed-step co-simulation master coupling the IEHA
FMU (target/fmu/ieha.fmu, preset presets/monopod_leg.ssv) to the monopod FMU
(target/fmu/monopod.fmu, fmus/monopod), with fmpy's FMU2Slave at a 1 ms communication step.

The system (Fig. 4.5): a 6 kg body carries the IEHA's cylinder; the rod pushes the leg
spring (k = 3500 N/m) onto a massless foot; the ground is a unilateral spring-damper with
high damping (20 kN/m, 500 N.s/m: 28 % of a 6 cm hop's energy is lost per hop, about
what the 5 mm push at 220 N gives back).

Coupling: force coupling. The IEHA integrates its rod with `load.mass` (0.5 kg: rod, spring
housing) under `load.force` = the monopod's `spring.force`; the monopod gets the rod's
position and velocity back and moves the spring's top with them. This is right here because
the series spring makes the interface compliant: the stiffest mode the coupling carries is
the rod mass on the leg spring, sqrt(k/m) = 84 rad/s, so h omega = 0.08 at h = 1 ms and the
explicit exchange of a fixed-step master is stable and accurate. The stiff part, the rod on
its oil column (a 3 ms period, pressures of 1e7 Pa per mm), stays inside the IEHA's implicit
solver. Kinematic coupling (`load.mode = 1`) would instead impose the rod's motion from the
monopod and send the oil column's force back across the interface, a stiff exchange at 1 ms.

Connections (both schemes, and examples/monopod/SystemStructure.ssd):
  monopod spring.force    -> IEHA load.force
  monopod spool.position  -> IEHA spool.position
  monopod storage.active  -> IEHA storage.active
  IEHA rod.position       -> monopod rod.position
  IEHA rod.velocity       -> monopod rod.velocity
  IEHA accumulator.pressure -> monopod accumulator.pressure

Schemes: `jacobi` (default) sets both FMUs' inputs from the outputs at t_n, then steps both:
libcosim's fixed-step algorithm does exactly this (all slaves step, then the connections are
transferred), so the SSP run of the same system can be compared tightly. `gauss-seidel` steps
the monopod first with the IEHA's outputs at t_n, then gives the IEHA the spring force at
t_n+1 for its step: the force the IEHA sees is then one step fresher.

The controller lives in the monopod FMU (so the SSP system is complete); this master only
chooses its mode (`controller.mode`) and uses its outputs. Driven by the contact, the body's
velocity, the rod position and Rp's pressure, with 12.5 ms smootherstep spool ramps (4
periods of the oil column, presets/README.md):
  touchdown -> stance going down (spool 0: no pump flow, the vents closed, the oil holds the rod)
  -> maximum compression (body velocity >= 0) -> push: spool to -0.95 Emax, chamber A fed,
     the rod extends 5 mm and compresses the spring further (Fig. 4.4, 4.7)
  -> hold (the small spool that feeds only the leakage) -> take-off
  -> spool over (storage.active holds the cylinder) -> retract 5 mm (B fed) -> idle (spool 0)
  -> storage strategy only: charge (storage.active, spool at +0.95 Emax: the pump refills Rp
     from Ratm) until Rp is back at 29 bar, in the idle flight phase (Fig. 4.8).

Three runs:
  passive  controller.mode = 0: the actuator held (storage.active, spool 0), the spring alone:
           the hops die out.
  normal   controller.mode = 1: push in stance, retract in flight, Rp only drawn.
  storage  controller.mode = 2: the same, plus charging Rp in the flight (Fig. 4.8-4.11).

It prints apex heights and compares shaft energy (`energy.shaft`: all of it, and the part
spent in the push and hold of the stance), the energy Rp gave (-integral of p_Rp dV_f) and
the accumulator's pressure, and writes monopod.png (and monopod.csv) into --out.
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
STEP = 1e-3  # s, the communication step
MODES = {"passive": 0, "normal": 1, "storage": 2}

# (from FMU, variable) -> (to FMU, variable)
CONNECTIONS = [
    ("monopod", "spring.force", "ieha", "load.force"),
    ("monopod", "spool.position", "ieha", "spool.position"),
    ("monopod", "storage.active", "ieha", "storage.active"),
    ("ieha", "rod.position", "monopod", "rod.position"),
    ("ieha", "rod.velocity", "monopod", "rod.velocity"),
    ("ieha", "accumulator.pressure", "monopod", "accumulator.pressure"),
]

RECORD = {
    "monopod": ["body.height", "body.velocity", "spring.length", "spring.force", "contact.force",
                "spool.position", "energy.mechanical", "foot.height"],
    "ieha": ["rod.position", "rod.velocity", "accumulator.pressure", "accumulator.volume",
             "cylinder.p_a", "cylinder.p_b", "energy.shaft", "power.shaft"],
}
RECORD_BOOL = {"monopod": ["storage.active", "contact.active"]}
RECORD_INT = {"monopod": ["controller.phase", "hop.count"]}


def ieha_preset():
    sys.path.insert(0, str(ROOT / "examples"))
    import parameter_sets

    return parameter_sets.start_values(parameter_sets.preset("monopod_leg"))


class Fmu:
    """One FMU2Slave with name-based access (fmpy's low-level API)."""

    def __init__(self, path, name, start_values):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        for key, value in start_values.items():
            self.set(key, value)

    def vr(self, name):
        return self.vars[name].valueReference

    def type(self, name):
        return self.vars[name].type

    def get(self, name):
        t = self.type(name)
        if t == "Real":
            return self.slave.getReal([self.vr(name)])[0]
        if t == "Boolean":
            return bool(self.slave.getBoolean([self.vr(name)])[0])
        return self.slave.getInteger([self.vr(name)])[0]

    def set(self, name, value):
        t = self.type(name)
        if t == "Real":
            self.slave.setReal([self.vr(name)], [float(value)])
        elif t == "Boolean":
            self.slave.setBoolean([self.vr(name)], [bool(value)])
        else:
            self.slave.setInteger([self.vr(name)], [int(value)])

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        import shutil

        shutil.rmtree(self.dir, ignore_errors=True)


def simulate(ieha_fmu, monopod_fmu, mode, stop_time, scheme="jacobi", step=STEP, monopod_start=None,
             ieha_start=None):
    """One coupled run; returns a dict of arrays sampled at the communication points."""
    if scheme not in ("jacobi", "gauss-seidel"):
        raise ValueError(f"unknown scheme {scheme}")
    fmus = {
        "ieha": Fmu(ieha_fmu, "ieha", {**ieha_preset(), **(ieha_start or {})}),
        "monopod": Fmu(monopod_fmu, "monopod", {"controller.mode": MODES[mode], **(monopod_start or {})}),
    }
    try:
        def transfer(source):
            for src, out, dst, inp in CONNECTIONS:
                if src == source:
                    fmus[dst].set(inp, fmus[src].get(out))

        # Initialization: the rod's initial motion into the monopod (whose initial state uses
        # it), then the monopod's initial outputs into the IEHA, as libcosim's initial
        # transfer does.
        transfer("ieha")
        fmus["monopod"].slave.exitInitializationMode()
        transfer("monopod")
        fmus["ieha"].slave.exitInitializationMode()

        n = int(round(stop_time / step))
        rec = {k: np.empty(n + 1) for fmu in (RECORD, RECORD_BOOL, RECORD_INT) for keys in fmu.values()
               for k in keys}
        rec["time"] = np.arange(n + 1) * step

        def record(i):
            for group in (RECORD, RECORD_BOOL, RECORD_INT):
                for f, keys in group.items():
                    for k in keys:
                        rec[k][i] = fmus[f].get(k)

        record(0)
        for i in range(n):
            t = i * step
            if scheme == "jacobi":
                transfer("ieha")
                transfer("monopod")
                fmus["ieha"].slave.doStep(t, step)
                fmus["monopod"].slave.doStep(t, step)
            else:
                transfer("ieha")
                fmus["monopod"].slave.doStep(t, step)
                transfer("monopod")
                fmus["ieha"].slave.doStep(t, step)
            record(i + 1)
        return rec
    finally:
        for f in fmus.values():
            f.close()


def apexes(r):
    """Apex heights of the body in flight: where its velocity turns from up to down."""
    v = r["body.velocity"]
    idx = np.nonzero((v[:-1] > 0) & (v[1:] <= 0) & (r["contact.active"][1:] < 0.5))[0] + 1
    return r["body.height"][idx], r["time"][idx]


def summary(name, r):
    """The numbers docs/examples.md and the tests quote for one run."""
    heights, times = apexes(r)
    # Apex above the touchdown height of the free leg with the rod at its start.
    return dict(
        name=name,
        apex=heights,
        apex_time=times,
        hops=int(r["hop.count"][-1]),
        shaft_energy=r["energy.shaft"][-1] - r["energy.shaft"][0],
        rp_start=r["accumulator.pressure"][0],
        rp_end=r["accumulator.pressure"][-1],
        rp_min=np.min(r["accumulator.pressure"]),
        rp_volume_change=r["accumulator.volume"][-1] - r["accumulator.volume"][0],
        peak_shaft_power=np.max(r["power.shaft"]),
        peak_contact_force=np.max(r["contact.force"]),
        rp_energy=rp_energy(r),
        push_shaft_energy=phase_energy(r, (2, 3)),
    )


def phase_energy(r, phases):
    """Shaft energy spent in the given controller phases (2 push, 3 hold: the stance's work),
    from energy.shaft's increments over the steps that end in them."""
    e, ph = r["energy.shaft"], r["controller.phase"]
    return float(np.sum(np.diff(e)[np.isin(ph[1:], phases)]))


def rp_energy(r):
    """Energy Rp gave to the fluid it let out, -integral of p_Rp dV_f (gauge pressure: the
    work above the atmospheric reservoir's); negative when the storage mode put more in."""
    p, v = r["accumulator.pressure"], r["accumulator.volume"]
    return -float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(v)))


def report(summaries, touchdown_height):
    print(f"{'run':8} {'hops':>4}  apex heights above touchdown [cm]")
    for s in summaries:
        apex = ", ".join(f"{(h - touchdown_height) * 100:.2f}" for h in s["apex"])
        print(f"{s['name']:8} {s['hops']:4d}  {apex}")
    print()
    print(f"{'run':8} {'shaft energy [J]':>17} {'from Rp [J]':>12} {'sum [J]':>8} {'push [J]':>9} {'Rp start [bar]':>15} {'Rp end [bar]':>13} {'Rp min [bar]':>13}"
          f" {'Rp volume change [cm3]':>23} {'peak shaft power [W]':>21} {'peak contact force [N]':>23}")
    for s in summaries:
        print(f"{s['name']:8} {s['shaft_energy']:17.3f} {s['rp_energy']:12.3f}"
              f" {s['shaft_energy'] + s['rp_energy']:8.3f} {s['push_shaft_energy']:9.3f} {s['rp_start'] / 1e5:15.2f} {s['rp_end'] / 1e5:13.2f}"
              f" {s['rp_min'] / 1e5:13.2f} {s['rp_volume_change'] * 1e6:23.3f} {s['peak_shaft_power']:21.1f}"
              f" {s['peak_contact_force']:23.1f}")


def plot(runs, out):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(6, 1, figsize=(9, 13), sharex=True)
    styles = {"passive": ("tab:gray", "--"), "normal": ("tab:blue", "-"), "storage": ("tab:red", "-")}
    for name, r in runs.items():
        c, ls = styles[name]
        t = r["time"]
        ax[0].plot(t, r["body.height"] * 100, color=c, ls=ls, label=name)
        ax[1].plot(t, r["spring.length"] * 100, color=c, ls=ls)
        ax[2].plot(t, r["rod.position"] * 1000, color=c, ls=ls)
        ax[3].plot(t, r["contact.force"], color=c, ls=ls)
        ax[4].plot(t, r["accumulator.pressure"] / 1e5, color=c, ls=ls)
        ax[5].plot(t, r["energy.shaft"], color=c, ls=ls)
    r = runs.get("storage")
    if r is not None:
        # Where the storage run is in storage mode (held or charging).
        ax[4].fill_between(r["time"], 0, 1, where=r["storage.active"] > 0.5, color="tab:red", alpha=0.12,
                           transform=ax[4].get_xaxis_transform(), label="storage.active (storage run)")
        ax[4].legend(loc="lower left", fontsize=8)
    labels = ["body height [cm]", "spring length [cm]", "rod position Y [mm]", "contact force [N]",
              "Rp pressure [bar]", "shaft energy [J]"]
    for a, label in zip(ax, labels):
        a.set_ylabel(label)
        a.grid(alpha=0.3)
    ax[0].legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle("Hopping monopod, IEHA (monopod_leg) co-simulated at 1 ms: passive, normal, storage")
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    fig.savefig(out / "monopod.png", dpi=90)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="Three runs (passive, normal, storage); see the module docstring.")
    parser.add_argument("--ieha", type=Path, default=ROOT / "target/fmu/ieha.fmu", help="the IEHA FMU")
    parser.add_argument("--monopod", type=Path, default=ROOT / "target/fmu/monopod.fmu", help="the monopod FMU")
    parser.add_argument("--out", type=Path, default=ROOT / "target/monopod", help="directory for monopod.png/.csv")
    parser.add_argument("--stop-time", type=float, default=3.0, help="seconds per run (default 3)")
    parser.add_argument("--scheme", choices=["jacobi", "gauss-seidel"], default="jacobi",
                        help="order of exchange (default jacobi, as libcosim)")
    parser.add_argument("--runs", nargs="+", choices=list(MODES), default=list(MODES), help="which runs")
    args = parser.parse_args(argv)
    for path in (args.ieha, args.monopod):
        if not path.is_file():
            sys.exit(f"{path} does not exist: run cargo xtask fmu first")
    runs = {m: simulate(args.ieha, args.monopod, m, args.stop_time, args.scheme) for m in args.runs}
    from fmpy import read_model_description

    md = {v.name: v for v in read_model_description(str(args.monopod)).modelVariables}
    touchdown = float(md["leg.rest_length"].start) + float(md["leg.offset"].start)
    summaries = [summary(name, r) for name, r in runs.items()]
    report(summaries, touchdown)
    plot(runs, args.out)
    with open(args.out / "monopod.csv", "w") as f:
        keys = [k for k in next(iter(runs.values())) if k != "time"]
        f.write(",".join(["run", "time", *keys]) + "\n")
        for name, r in runs.items():
            for i in range(len(r["time"])):
                f.write(",".join([name, f"{r['time'][i]:.6g}", *(f"{r[k][i]:.9g}" for k in keys)]) + "\n")
    print(f"\nwrote {args.out / 'monopod.png'} and {args.out / 'monopod.csv'}")


if __name__ == "__main__":
    main()
