#!/usr/bin/env python3
"""The knee of the biped of thesis section 4.3 in MuJoCo (examples/mujoco/knee.xml): the
IEHA FMU (preset presets/biped_knee.ssv, kinematic mode) drives the knee hinge through the
slider-crank of examples/biped_knee.py, coupled at 1 ms by the monopod's coupling step
(hop.py: the FMU's linear model integrated by MuJoCo, steps retaken where it misses). The
gait is biped_knee.py's: a ballistic swing with a knee strike, then a stance with the knee
locked (MuJoCo's equality "lock") and the actuator in storage mode, the pump putting back
into Rp what the swing drew.

    .venv/bin/python -m examples.mujoco.knee [--cycles 2] [--plot DIR]
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path[:0] = [str(HERE), str(ROOT / "examples")]
import biped_knee as knee  # noqa: E402  (the geometry, the gait, the preset)
import hop  # noqa: E402  (the coupling step)

MODEL = HERE / "knee.xml"
OUTPUTS = ["rod.force", "cylinder.p_a", "cylinder.p_b", "accumulator.pressure", "accumulator.volume",
           "energy.shaft", "energy.dissipated", "energy.hydraulic", "power.shaft"]
KEYS = ["time", "angle", "wanted", "stance", "storage.active", "spool.position", "rod.position", "work.joint",
        "work.fmu", "tries"]


class Knee(hop.Coupled):
    """The shank on its hinge; the rod where the slider-crank puts it."""

    def __init__(self, model, step):
        super().__init__(model, step, "knee")
        self.mj.mj_forward(model, self.data)

    def angle(self):
        return float(self.data.qpos[self.joint])

    def angular_rate(self):
        return float(self.data.qvel[self.model.joint("knee").dofadr[0]])

    def y(self):
        return knee.rod_position(self.angle())

    def gear(self):
        return knee.moment_arm(self.angle())

    def lock(self, on):
        self.data.eq_active[0] = on


class Host:
    """biped_knee.py's host controller (its `run` has it inline, so it is copied): the swing
    servo with feedforward, angle and pressure feedback and the distributor guard; in stance
    the knee locked and Rp recharged in storage mode. Phases are events: the swing starts at
    0, ends at the knee strike (back at full extension after the push), the stance lasts
    knee.STANCE from there."""

    def __init__(self, p):
        self.p = p
        self.stance, self.swing_start, self.phase_end = False, 0.0, None
        self.flow_per_e = 2 * p["pump.pistons"] * p["pump.piston_area"] * p["pump.speed"] / (2 * math.pi)

    def command(self, t, h, leg, out, v_rp0):
        """The spool and storage.active for the step from t, from the FMU's outputs `out` at t."""
        p, e_max = self.p, self.p["carriage.e_max"]
        if self.stance and t + h > self.phase_end + 1e-9:
            self.stance, self.swing_start = False, t
            leg.lock(False)
        if self.stance:
            left = max(self.phase_end - t - knee.CHARGE_MARGIN, h)
            e = min(0.95 * e_max, max(0.0, v_rp0 - out["accumulator.volume"]) / left / self.flow_per_e)
            return (-e if out["accumulator.pressure"] < p["pump.supply_pressure"] else 0.0), True
        wanted, wanted_rate, wanted_acc, _, _ = knee.gait(t + h - self.swing_start)
        force = (knee.INERTIA * wanted_acc - knee.gravity_torque(wanted)) / knee.moment_arm(wanted)
        forward = knee.moment_arm(wanted) * wanted_rate >= 0
        need = force / p["cylinder.area_a"] if forward else -force / p["cylinder.area_b"]
        angle, rate = leg.angle(), leg.angular_rate()
        v = knee.moment_arm(angle) * (wanted_rate + (wanted - angle) / knee.SERVO_TIME)
        if v >= 0:
            v -= knee.PRESSURE_GAIN * (out["cylinder.p_a"] - need) / p["cylinder.area_a"]
        else:
            v += knee.PRESSURE_GAIN * (out["cylinder.p_b"] - need) / p["cylinder.area_b"]
        e = v * (p["cylinder.area_a"] if v >= 0 else p["cylinder.area_b"]) / self.flow_per_e
        x = min(e_max, max(-e_max, -e))
        if rate > knee.RATE_EPS:
            x = min(x, -knee.GUARD * e_max)
        elif rate < -knee.RATE_EPS:
            x = max(x, knee.GUARD * e_max)
        return x, False

    @staticmethod
    def after_substep(host, leg):
        """The knee strike: back at full extension after the push, the lock engages."""
        t = leg.data.time
        if not host.stance and leg.angle() <= 1e-4 and t - host.swing_start > knee.PUSH:
            host.stance, host.phase_end = True, t + knee.STANCE
            leg.lock(True)


def simulate(ieha_fmu, cycles=2, step=hop.STEP, progress=False):
    """One run over `cycles` gait cycles; a dict of arrays at the coupling points."""
    import mujoco

    model = mujoco.MjModel.from_xml_path(str(MODEL))
    leg = Knee(model, step)
    start = {**knee.load_preset(), "load.mode": 1, "load.position": leg.y()}
    ieha = hop.reference.Fmu(ieha_fmu, "knee", start)
    from fmpy import read_model_description

    host = Host(knee.parameters(read_model_description(str(ieha_fmu)), start))
    try:
        ieha.slave.exitInitializationMode()
        n = int(round(cycles * knee.cycle_time() / step))
        rec = {k: np.zeros(n + 1) for k in KEYS + OUTPUTS}
        linear = (ieha.get("rod.force"), 0.0, hop.initial_stiffness(ieha, step, leg.y()))
        v_rp0, tries, bar = ieha.get("accumulator.volume"), 0, hop.Progress(n if progress else 0)
        for i in range(n + 1):
            t = i * step
            out = {k: ieha.get(k) for k in OUTPUTS}
            record(rec, i, t, leg, host, out, tries)
            if i == n:
                break
            x, active = host.command(t, step, leg, out, v_rp0)
            rec["spool.position"][i + 1], rec["storage.active"][i + 1] = x, active
            ieha.set("spool.position", x)
            ieha.set("storage.active", active)
            y0, previous = leg.y(), linear[0]
            host, linear, tries = hop.coupling_step(leg, ieha, host, t, step, linear, host.after_substep)
            rec["work.fmu"][i + 1] = rec["work.fmu"][i] + 0.5 * (previous + linear[0]) * (leg.y() - y0)
            bar.update(i + 1)
        bar.close()
        return rec, start
    finally:
        ieha.close()


def record(rec, i, t, leg, host, out, tries):
    rec["time"][i] = t
    rec["angle"][i] = leg.angle()
    rec["wanted"][i] = np.nan if host.stance else knee.gait(t - host.swing_start)[0]
    rec["stance"][i] = host.stance
    rec["rod.position"][i] = leg.y()
    rec["work.joint"][i] = leg.work
    rec["tries"][i] = tries
    for k, v in out.items():
        rec[k][i] = v


def summary(r):
    swing = r["stance"] < 0.5
    return dict(tracking=float(np.nanmax(np.abs(r["angle"][swing] - r["wanted"][swing]))),
                peak=float(np.max(r["angle"])), strikes=int(np.count_nonzero(np.diff(r["stance"]) > 0.5)),
                rp_start=r["accumulator.pressure"][0], rp_end=r["accumulator.pressure"][-1],
                rp_min=float(np.min(r["accumulator.pressure"])))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--ieha", type=Path, default=ROOT / "target/fmu/ieha.fmu", help="the IEHA FMU")
    parser.add_argument("--cycles", type=int, default=2, help="gait cycles (default 2)")
    parser.add_argument("--plot", type=Path, metavar="DIR",
                        help="write mujoco_knee.png (with biped_knee.py's run of the same cycles)")
    parser.add_argument("--animate", type=Path, metavar="GIF",
                        help="render the run with MuJoCo's offscreen renderer (set MUJOCO_GL=egl without a display)")
    args = parser.parse_args(argv)
    if not args.ieha.is_file():
        sys.exit(f"{args.ieha} does not exist: run cargo xtask fmu first")
    r, start = simulate(args.ieha, args.cycles, progress=True)
    s = summary(r)
    print(f"MuJoCo knee, {args.cycles} cycles: {s['strikes']} knee strikes, peak flexion "
          f"{math.degrees(s['peak']):.1f} deg, swing tracking within {math.degrees(s['tracking']):.2f} deg; "
          f"Rp {s['rp_start'] / 1e5:.2f} -> {s['rp_end'] / 1e5:.2f} bar (min {s['rp_min'] / 1e5:.2f})")
    e = hop.energy_balance(r, args.ieha, start)
    print("energy [J]: shaft {shaft:.4f} = joint {joint:.4f} + dissipated {dissipated:.4f} + stored {stored:.4f};"
          " residual {residual:.2e} (tolerance {tolerance:.2e})".format(**e))
    import plots

    if args.plot:
        # biped_knee.run's last step would pass its stopTime by rounding: stop on the grid.
        ref = knee.run(args.ieha, stop_time=math.floor(r["time"][-1] / hop.STEP) * hop.STEP)
        plots.plot_knee(r, ref, args.plot)
        print(f"wrote {args.plot / 'mujoco_knee.png'}")
    if args.animate:
        import mujoco

        frames = plots.animate(r, mujoco.MjModel.from_xml_path(str(MODEL)), args.animate, {"knee": "angle"})
        print(f"wrote {args.animate} ({frames} frames)")


if __name__ == "__main__":
    main()
