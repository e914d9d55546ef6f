#!/usr/bin/env python3
"""The hopping monopod of thesis section 4.2 in MuJoCo, its leg actuator the IEHA FMU
(target/fmu/ieha.fmu, preset presets/monopod_leg.ssv) in kinematic mode, through fmpy's
FMU2Slave, coupled at 1 ms.

The model, examples/mujoco/monopod.xml, is the monopod FMU's robot (fmus/monopod) in a
multibody engine: a body on a vertical slide, the rod on a prismatic joint below it (the
cylinder is fixed to the body and pushes the rod coaxially, a lever ratio of 1), the leg
spring from the rod to a 50 g foot, MuJoCo's soft contact as the ground (20 kN/m,
500 N.s/m), gravity. The hop controller is the monopod FMU's (hop_controller.py), run after
every MuJoCo step on what MuJoCo senses, with the monopod FMU's parameters.

Each coupling step [t_n, t_n + h] (h = 1 ms):
  1. the controller's spool.position and storage.active at t_n go to the FMU (held);
  2. MuJoCo takes 10 steps of 0.1 ms with the actuator force F_n + R_n (t - t_n) + K_n (Y - Y_n),
     the FMU's linear model at t_n: its rod.force F_n, its stiffness K_n = d rod.force / d Y
     and the force's rate R_n at a fixed rod (the pump's flow into the held oil). The oil
     column is stiff (2e6-7e6 N/m on the 0.5 kg rod: up to 3700 rad/s, faster than the
     coupling can carry); MuJoCo's implicit integrator takes it at the step's end (as the
     FMU's own implicit solver does), so its ringing is damped instead of exchanged;
  3. the FMU gets load.position = Y_n and load.velocity = (Y_n+1 - Y_n)/h, the mean velocity
     of MuJoCo's joint over the step, and steps: rod.force = F_n+1. A second step from the
     same FMU state (fmi2GetFMUstate/fmi2SetFMUstate) with the velocity 1e-3 m/s higher gives
     K_n+1 by difference; fmi2GetRealOutputDerivatives gives R_n+1;
  4. where F_n+1 misses the model's force at the step's end by more than 1 N (a chamber that
     cavitates or refills within the step: the stiffness jumps), MuJoCo and the FMU go back to
     t_n and take the step again with the stiffness that joins them, up to 4 times.
The work of the actuator on MuJoCo's joint, the FMU's energy.shaft and energy.dissipated and
the energy stored in Rp's gas and the chambers' oil give the energy balance.

    .venv/bin/python -m examples.mujoco.hop [--mode storage] [--stop-time 3] [--plot docs]
"""

import argparse
import copy
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path[:0] = [str(HERE), str(ROOT / "examples")]
import biped_knee  # noqa: E402  (examples/biped_knee.py: gas_energy, parameters)
import hop_controller  # noqa: E402
import monopod as reference  # noqa: E402  (examples/monopod.py: the Fmu wrapper, apexes)

MODEL = HERE / "monopod.xml"
STEP = 1e-3  # s, the coupling step
PROBE = 1e-3  # m/s, the velocity step of the stiffness's difference quotient
TOLERANCE = 1.0  # N, the largest miss of the FMU's force at a step's end by the model's
ITERATIONS = 8  # tries of a coupling step at most
RAMP = False  # give the FMU the rod's velocity and acceleration instead of its mean velocity
TOUCHDOWN = 0.3  # m, body height at touchdown with Y = 0: leg.rest_length + leg.offset
MODES = reference.MODES
KEYS = ["time", "body.height", "body.velocity", "rod.position", "spring.compression", "contact.force",
        "contact.active", "spool.position", "storage.active", "controller.phase", "hop.count", "stiffness",
        "work.joint", "work.fmu", "tries"]
RECORD = ["rod.force", "cylinder.p_a", "cylinder.p_b", "accumulator.pressure", "accumulator.volume",
          "energy.shaft", "energy.dissipated", "energy.hydraulic", "power.shaft"]


def load_model(step=STEP, rod_mass=None):
    """The MJCF model, its MuJoCo step a divisor of the coupling step; `rod_mass` [kg] moves
    mass between the rod and the body (the robot's total stays 6 kg)."""
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(MODEL))
    model.opt.timestep = step / max(1, round(step / model.opt.timestep))
    if rod_mass is not None:
        rod, body = model.body("rod").id, model.body("body").id
        model.body_mass[body] += model.body_mass[rod] - rod_mass
        model.body_mass[rod] = rod_mass
    return model


class Coupled:
    """A MuJoCo model with one joint driven by the FMU's rod through the actuator "ieha"
    (gear: the rod's travel per unit of the joint, 1 for a slide along the rod): the linear
    model of the force over a coupling step, the actuator's work, and the state to go back to.
    A subclass gives y(), the rod position where the joint is."""

    def __init__(self, model, step, joint):
        import mujoco

        self.mj = mujoco
        self.model, self.data = model, mujoco.MjData(model)
        self.joint = model.joint(joint).qposadr[0]  # the joint the actuator drives
        self.joint_id = model.joint(joint).id
        self.work = 0.0  # J, the actuator's work on the rod
        self.substeps = max(1, round(step / model.opt.timestep))
        self.saved = mujoco.MjData(model)

    def save(self):
        """The state (MuJoCo's data and the work so far), for restore()."""
        self.mj.mj_copyData(self.saved, self.model, self.data)
        return self.saved, self.work

    def restore(self, saved):
        data, self.work = saved
        self.mj.mj_copyData(self.data, self.model, data)

    def gear(self):
        return 1.0

    def rod_rate(self):
        """dY/dt: gear times the joint's velocity."""
        return self.model.actuator_gear[0, 0] * self.data.qvel[self.model.jnt_dofadr[self.joint_id]]

    def length(self):
        """The actuator's length, gear q: the rod's travel in the linear model."""
        return self.model.actuator_gear[0, 0] * self.data.qpos[self.joint]

    def set_force(self, force, rate, stiffness):
        """The rod force over the coming steps, the FMU's linear model about now:
        F + rate (t - t_now) + K (Y - Y_now), with Y - Y_now = gear (q - q_now)."""
        self.force, self.rate, self.stiffness = force, rate, stiffness
        self.model.actuator_gear[0, 0] = self.gear()
        self.t0, self.length0 = self.data.time, self.length()
        h = self.model.opt.timestep
        # biasprm[2] = K h: MuJoCo's implicit integrator then takes the stiffness at the
        # step's end (implicit Euler), as the FMU's own solver does: the rod's mode on the
        # oil column (2000-3700 rad/s) is damped, not left ringing faster than the coupling.
        self.model.actuator_biasprm[0, 1:3] = stiffness, stiffness * h

    def step(self):
        before, h = self.y(), self.model.opt.timestep
        end = self.data.time + h - self.t0
        self.data.ctrl[0] = self.force + self.rate * end - self.stiffness * self.length0
        self.mj.mj_step(self.model, self.data)
        # The force the implicit step applied: the model's at the step's end position.
        applied = self.data.ctrl[0] + self.stiffness * self.length()
        self.work += applied * (self.y() - before)


class Leg(Coupled):
    """MuJoCo's monopod: the joints' addresses and what the controller senses."""

    def __init__(self, model, initial_height, step):
        super().__init__(model, step, "rod")
        self.body = model.joint("body_z").qposadr[0]
        self.rod = model.joint("rod").qposadr[0]
        self.spring = model.joint("spring").qposadr[0]
        self.rod_dof = model.joint("rod").dofadr[0]
        self.body_dof = model.joint("body_z").dofadr[0]
        self.data.qpos[self.body] = initial_height
        self.mj.mj_forward(model, self.data)

    def body_velocity(self):
        return self.data.qvel[self.body_dof]

    def y(self):
        return self.data.qpos[self.rod]

    def contact(self):
        """The foot touches the ground (the foot has a mass, so the spring can be compressed
        in flight as well: the monopod FMU's test of a compressed spring would not do)."""
        return self.data.ncon > 0

    def contact_force(self):
        contact = int(self.mj.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)
        return float(sum(self.data.efc_force[i] for i in range(self.data.nefc) if self.data.efc_type[i] == contact))


def ieha_start():
    return {**reference.ieha_preset(), "load.mode": 1}


def ieha_step(ieha, t, step, y0, velocity, stiff, acceleration=None):
    """One FMU step with the rod from y0 at `velocity`. Returns rod.force at its end, and,
    with `stiff`, the FMU's linear model there: the stiffness K = d rod.force / d Y (from a
    probe step at a velocity PROBE higher, from the same FMU state) and the force's rate at
    a fixed rod, d rod.force/dt - K velocity (the pump's flow into the held chambers)."""
    ieha.set("load.position", y0)
    probe = None

    def move(v):
        ieha.set("load.velocity", v)
        if acceleration is not None:
            ieha.slave.setRealInputDerivatives([ieha.vr("load.velocity")], [1], [acceleration])

    if stiff:
        state = ieha.slave.getFMUState()
        move(velocity + PROBE)
        ieha.slave.doStep(t, step)
        probe = ieha.get("rod.force")
        ieha.slave.setFMUState(state)
        ieha.slave.freeFMUState(state)
    move(velocity)
    ieha.slave.doStep(t, step)
    force = ieha.get("rod.force")
    if probe is None:
        return force, 0.0, 0.0
    stiffness = (probe - force) / (PROBE * step)
    end_velocity = velocity + (acceleration or 0.0) * step
    rate = ieha.slave.getRealOutputDerivatives([ieha.vr("rod.force")], [1])[0] - stiffness * end_velocity
    return force, rate, stiffness


def simulate(ieha_fmu, monopod_fmu, mode="storage", stop_time=3.0, step=STEP, stiff=True, iterations=ITERATIONS,
             rod_mass=None, progress=False):
    """One run; returns a dict of arrays at the coupling points. `stiff` False holds the force
    over the step without the FMU's linear model; `iterations` 1 takes each step once."""
    par = hop_controller.parameters(monopod_fmu, MODES[mode])
    from fmpy import read_model_description

    start = {v.name: float(v.start) for v in read_model_description(str(monopod_fmu)).modelVariables
             if v.start is not None and v.type == "Real"}
    leg = Leg(load_model(step, rod_mass), start["body.initial_height"], step)
    ieha = reference.Fmu(ieha_fmu, "ieha", {**ieha_start(), "load.position": leg.y()})
    try:
        ieha.slave.exitInitializationMode()
        ctl = hop_controller.HopController(par, leg.contact(), leg.y())
        n = int(round(stop_time / step))
        rec = {k: np.zeros(n + 1) for k in KEYS + RECORD}
        model = (ieha.get("rod.force"), 0.0, initial_stiffness(ieha, step, leg.y()) if stiff else 0.0)
        work_fmu, velocity, tries = 0.0, 0.0, 0
        bar = Progress(n if progress else 0)
        for i in range(n + 1):
            t = i * step
            record(rec, i, t, leg, ieha, ctl, model[2], work_fmu, tries)
            if i == n:
                break
            ieha.set("spool.position", ctl.spool.value(t))
            ieha.set("storage.active", ctl.storage)
            y0, previous = leg.y(), model[0]
            sense = monopod_sense(velocity, rec["accumulator.pressure"][i])
            ctl, model, tries = coupling_step(leg, ieha, ctl, t, step, model, sense, stiff, iterations)
            velocity = (leg.y() - y0) / step
            work_fmu += 0.5 * (previous + model[0]) * (leg.y() - y0)
            bar.update(i + 1)
        bar.close()
        return rec
    finally:
        ieha.close()


def coupling_step(leg, ieha, ctl, t, step, model, after_substep, stiff=True, iterations=ITERATIONS):
    """One coupling step from t: MuJoCo with the FMU's linear model `model` (force, rate,
    stiffness), then the FMU with MuJoCo's motion. Where the FMU's force at the end misses
    the model's by more than TOLERANCE, both go back to t and take the step again with another
    stiffness (a secant, or regula falsi once the miss has changed sign), up to `iterations`
    times. `after_substep(ctl, leg)` runs after every MuJoCo step (the controller's events).
    Returns the controller, the FMU's model at the end and the number of tries."""
    force, rate, stiffness = model
    saved = leg.save() if iterations > 1 else None
    state = ieha.slave.getFMUState() if iterations > 1 else None
    start_ctl = copy.deepcopy(ctl) if iterations > 1 else ctl
    tried = Bracket()
    try:
        for tries in range(1, iterations + 1):
            if tries > 1:
                leg.restore(saved)
                ieha.slave.setFMUState(state)
                ctl = copy.deepcopy(start_ctl)
            y0, v0 = leg.y(), leg.rod_rate()
            leg.set_force(force, rate, stiffness)
            for _ in range(leg.substeps):
                leg.step()
                after_substep(ctl, leg)
            moved = leg.y() - y0
            if RAMP:
                # The rod's velocity at the step's start and the acceleration that ends it
                # where MuJoCo's joint is (the FMU's rod on a parabola instead of a line).
                end = ieha_step(ieha, t, step, y0, v0, stiff, 2.0 * (moved - v0 * step) / step**2)
            else:
                end = ieha_step(ieha, t, step, y0, moved / step, stiff)
            miss = end[0] - (force + rate * step + stiffness * moved)
            if not stiff or abs(miss) <= TOLERANCE or abs(moved) < 1e-9:
                break
            if miss / moved > 0.0 and tried.low is None and tried.high is None:
                # A stiffer oil would not join them (the chamber fills or empties at a fixed
                # rod): the miss is in the force's rate.
                rate += miss / step
            else:
                stiffness = tried.next(stiffness, miss, stiffness + miss / moved)
        return ctl, end, tries
    finally:
        if state is not None:
            ieha.slave.freeFMUState(state)


def monopod_sense(rod_velocity, rp):
    """The hop controller after each MuJoCo step: the contact, the rod and the body from
    MuJoCo, the rod's mean velocity over the last coupling step and Rp's pressure at its end
    (the monopod FMU sees the IEHA's outputs of the last communication point)."""
    return lambda ctl, leg: ctl.update(leg.data.time, leg.contact(), leg.y(), rod_velocity, leg.body_velocity(), rp)


class Bracket:
    """The stiffness to try next: the secant's, until two tries miss on either side; then
    the regula falsi (Illinois) between them, the miss being continuous in the stiffness."""

    def __init__(self):
        self.low = self.high = None  # (stiffness, miss) with miss < 0, > 0
        self.side = 0

    def next(self, stiffness, miss, secant):
        side = 1 if miss > 0 else -1
        if side > 0:
            self.high = (stiffness, miss)
        else:
            self.low = (stiffness, miss)
        if self.low is None or self.high is None:
            return min(secant, 0.0)
        (k0, m0), (k1, m1) = self.low, self.high
        if side == self.side:
            # Illinois: halve the miss of the end kept twice, so both ends move.
            if side > 0:
                m0 *= 0.5
                self.low = (k0, m0)
            else:
                m1 *= 0.5
                self.high = (k1, m1)
        self.side = side
        return k0 - m0 * (k1 - k0) / (m1 - m0)


def initial_stiffness(ieha, step, y):
    """The stiffness at the start, from two trial steps (at rest and at PROBE) that leave the
    FMU's state as it was."""
    state = ieha.slave.getFMUState()
    forces = []
    for velocity in (0.0, PROBE):
        ieha.set("load.position", y)
        ieha.set("load.velocity", velocity)
        ieha.slave.doStep(0.0, step)
        forces.append(ieha.get("rod.force"))
        ieha.slave.setFMUState(state)
    ieha.slave.freeFMUState(state)
    return (forces[1] - forces[0]) / (PROBE * step)


def record(rec, i, t, leg, ieha, ctl, stiffness, work_fmu, tries):
    d = leg.data
    rec["time"][i] = t
    rec["body.height"][i] = d.qpos[leg.body]
    rec["body.velocity"][i] = d.qvel[leg.body_dof]
    rec["rod.position"][i] = leg.y()
    rec["spring.compression"][i] = d.qpos[leg.spring]
    rec["contact.force"][i] = leg.contact_force()
    rec["contact.active"][i] = leg.contact()
    rec["spool.position"][i] = ctl.spool.value(t)
    rec["storage.active"][i] = ctl.storage
    rec["controller.phase"][i] = ctl.phase
    rec["hop.count"][i] = ctl.hops
    rec["stiffness"][i] = stiffness
    rec["work.joint"][i] = leg.work
    rec["work.fmu"][i] = work_fmu
    rec["tries"][i] = tries
    for k in RECORD:
        rec[k][i] = ieha.get(k)



class Progress:
    """A one-line progress bar on stderr for `total` steps (none for 0)."""

    def __init__(self, total):
        self.total, self.shown = total, -1

    def update(self, done):
        if self.total and (percent := 100 * done // self.total) != self.shown:
            self.shown = percent
            bar = "#" * (percent // 4)
            print(f"\r[{bar:25}] {percent:3d} %", end="", file=sys.stderr, flush=True)

    def close(self):
        if self.total:
            print(file=sys.stderr)


def apexes(r):
    """Apex heights [m] and times [s] of the body in flight."""
    return reference.apexes(r)


def period(times):
    """Mean time between apexes [s]."""
    return float(np.mean(np.diff(times))) if len(times) > 1 else math.nan


def energy_balance(r, ieha_fmu, start=None):
    """The energy account of a run [J]: shaft = work on the joint + dissipated + stored (Rp's
    gas and the oil of the chambers), its residual, and the tolerance of tests/long_run.rs
    ((p_max/(2 beta) + 1e-4) of the energy through the shaft). `start`: the FMU's start
    values (default the monopod preset's)."""
    from fmpy import read_model_description

    p = biped_knee.parameters(read_model_description(str(ieha_fmu)), ieha_start() if start is None else start)
    beta, half = p["fluid.bulk_modulus"], 0.5 * p["cylinder.stroke"]
    y = r["rod.position"]
    va = p["cylinder.dead_volume"] + p["cylinder.area_a"] * (half + y)
    vb = p["cylinder.dead_volume"] + p["cylinder.area_b"] * (half - y)
    oil = (va * r["cylinder.p_a"] ** 2 + vb * r["cylinder.p_b"] ** 2) / (2 * beta)
    gas = biped_knee.gas_energy(p, r["accumulator.volume"])
    stored_series = (gas - gas[0]) + (oil - oil[0])
    stored = float(stored_series[-1])

    def change(name):
        return float(r[name][-1] - r[name][0])

    def since_start(name):
        return r[name] - r[name][0]

    shaft, dissipated, joint, fmu = change("energy.shaft"), change("energy.dissipated"), change("work.joint"), \
        change("work.fmu")
    throughput = float(np.sum(np.abs(r["power.shaft"][1:]) * np.diff(r["time"])))
    p_max = float(np.max(np.abs([r["cylinder.p_a"], r["cylinder.p_b"], r["accumulator.pressure"]])))
    return dict(shaft=shaft, joint=joint, fmu_rod_work=fmu, dissipated=dissipated, gas=float(gas[-1] - gas[0]),
                oil=float(oil[-1] - oil[0]), stored=stored, residual=shaft - (joint + dissipated + stored),
                tolerance=(p_max / (2 * beta) + 1e-4) * throughput, throughput=throughput, stored_series=stored_series,
                residual_series=since_start("energy.shaft") - (since_start("work.joint")
                                                               + since_start("energy.dissipated") + stored_series))


def summary(r):
    heights, times = apexes(r)
    return dict(apex=heights - TOUCHDOWN, apex_time=times, period=period(times), hops=int(r["hop.count"][-1]),
                rp_end=r["accumulator.pressure"][-1], rp_min=float(np.min(r["accumulator.pressure"])))


def compare(ieha_fmu, monopod_fmu, mode, stop_time, r=None):
    """This run and the monopod FMU's (examples/monopod.py, Jacobi): apexes [m], periods [s]."""
    r = r if r is not None else simulate(ieha_fmu, monopod_fmu, mode, stop_time)
    ref = reference.simulate(ieha_fmu, monopod_fmu, mode, stop_time)
    a, b = summary(r), summary(ref)
    n = min(len(a["apex"]), len(b["apex"]))
    difference = float(np.max(np.abs(a["apex"][:n] - b["apex"][:n]))) if n else math.nan
    return dict(mujoco=a, monopod=b, apex_difference=difference,
                period_difference=a["period"] - b["period"]), r, ref


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--ieha", type=Path, default=ROOT / "target/fmu/ieha.fmu", help="the IEHA FMU")
    parser.add_argument("--monopod", type=Path, default=ROOT / "target/fmu/monopod.fmu",
                        help="the monopod FMU (its controller parameters, and the comparison)")
    parser.add_argument("--mode", choices=list(MODES), default="storage", help="hop controller (default storage)")
    parser.add_argument("--stop-time", type=float, default=3.0, help="seconds (default 3)")
    parser.add_argument("--step", type=float, default=STEP, help="coupling step [s] (default 1e-3)")
    parser.add_argument("--compare", action="store_true", help="also run the monopod FMU and compare")
    parser.add_argument("--ramp", action="store_true",
                        help="give the FMU the rod's velocity with its acceleration as input derivative, not the mean"
                             " velocity")
    parser.add_argument("--plot", type=Path, metavar="DIR", help="write mujoco_hop.png and mujoco_hop_energy.png")
    parser.add_argument("--animate", type=Path, metavar="GIF",
                        help="render the run with MuJoCo's offscreen renderer (set MUJOCO_GL=egl without a display)")
    args = parser.parse_args(argv)
    for path in (args.ieha, args.monopod):
        if not path.is_file():
            sys.exit(f"{path} does not exist: run cargo xtask fmu first")
    global RAMP
    RAMP = args.ramp
    r = simulate(args.ieha, args.monopod, args.mode, args.stop_time, args.step, progress=True)
    s = summary(r)
    print(f"MuJoCo {args.mode}: {s['hops']} hops, apex heights above touchdown [cm]:",
          ", ".join(f"{h * 100:.2f}" for h in s["apex"]))
    print(f"period {s['period'] * 1e3:.1f} ms; Rp {s['rp_min'] / 1e5:.2f} bar at least, {s['rp_end'] / 1e5:.2f} at the end")
    e = energy_balance(r, args.ieha)
    print("energy [J]: shaft {shaft:.4f} = joint {joint:.4f} + dissipated {dissipated:.4f} + stored {stored:.4f}"
          " (gas {gas:.4f}, oil {oil:.4f}); residual {residual:.2e} (tolerance {tolerance:.2e}); the FMU's rod"
          " work {fmu_rod_work:.4f}".format(**e))
    ref = None
    if args.compare:
        c, _, ref = compare(args.ieha, args.monopod, args.mode, args.stop_time, r)
        print("monopod FMU apex heights [cm]:", ", ".join(f"{h * 100:.2f}" for h in c["monopod"]["apex"]))
        print(f"largest apex difference {c['apex_difference'] * 1e3:.2f} mm; period {c['monopod']['period'] * 1e3:.1f}"
              f" ms, difference {c['period_difference'] * 1e3:.2f} ms")
    if args.plot:
        import plots

        plots.plot(r, ref, e, args.plot)
        print(f"wrote {args.plot / 'mujoco_hop.png'} and {args.plot / 'mujoco_hop_energy.png'}")
    if args.animate:
        import plots

        frames = plots.animate(r, load_model(args.step), args.animate)
        print(f"wrote {args.animate} ({frames} frames)")


if __name__ == "__main__":
    main()
