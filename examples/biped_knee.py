"""Knee actuator of the planar biped (thesis 4.3, Fig. 4.19-4.22) over several gait cycles.

A co-simulation master in Python (fmpy) couples the IEHA FMU with the knee parameter set
(presets/biped_knee.ssv) to a shank model, at 1 kHz, kinematically (load.mode = 1): the host
integrates the shank, gives the FMU the rod's position and its mean velocity over the coming
step, and applies the rod force back on the joint through the actuator geometry.

Gait (synthetic, computed, not measured data): a "ballistic" swing (Mochon and McMahon,
"Ballistic walking", J. Biomech. 13, 1980: the swing leg moves mostly as a passive pendulum)
with a knee strike (McGeer, "Passive walking with knees", IEEE ICRA 1990: the knee extends
passively and locks at full extension). The actuator pushes the knee into flexion with a
torque pulse tau0 sin^2(pi t/0.11 s), tau0 set so that the shank, coasting under gravity,
peaks at 60 degrees of flexion (tau0 = 4.2 N.m); it falls back and strikes full extension
after 0.55 s, where the knee lock engages for a stance of 0.78 s (the C host's) in storage
mode: the pump puts back into Rp what the swing drew, spread over the stance, up to Rp's
start pressure. The controller commands the pump flow of the wanted rod speed, corrects the
angle error over 20 ms and damps the oil column with a pressure feedback. The wanted angle
is this motion of the host's own shank model (1.0 kg, 0.034 kg.m2, 0.158 kg.m, thigh
vertical). Why not the C host's smootherstep swing (60 degrees in 0.25 s, back in 0.27 s):
its decelerations (97 rad/s2) need the rod to be braked, and this circuit cannot brake. The
pump is a flow source behind an ideal passive distributor that switches with sign(E): it can
push the rod away from the fed chamber, but an overrunning load only meets the vent orifice
of the other chamber (0.07 bar here), and a spool reversed while the rod moves compresses
the newly fed chamber into its relief valve (100 bar) and chatters (9 degrees of error,
100 bar spikes). A published human curve (Winter's normative knee flexion) has the same
decelerations, and 15-20 degrees of stance flexion the thesis' locked stance knee does not
have.

Geometry: a cylinder pivoted on the thigh 20 cm above the knee, its rod pinned to a 3.2 cm
crank on the shank (a slider-crank, not r*angle): L = sqrt(a^2 + b^2 - 2ab cos(psi0 + q)),
moment arm dL/dq = ab sin(psi)/L, 2.55-3.2 cm over the gait (3.0 cm on average, the preset's
lever arm), mid-stroke at 30 degrees of flexion.

Runs: storage (as the thesis), no storage (storage never active: Rp drains), and Rp at
atmosphere (no accumulator charge, storage never active: a conventional pump, Fig. 4.11's
reference). Writes biped_knee_gait.png (Fig. 4.21-4.22 panels) and biped_knee_energy.png
into --out and prints the numbers.

    .venv/bin/python examples/biped_knee.py --fmu target/fmu/ieha.fmu --cycles 4 --out target/knee
"""

import argparse
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

import parameter_sets  # examples/parameter_sets.py, beside this file

REPOSITORY = Path(__file__).resolve().parents[1]
PRESET = REPOSITORY / "presets" / "biped_knee.ssv"

# --- the robot: shank and foot of the ~1 m biped the preset is sized for (presets/README.md)
SHANK_MASS, SHANK_COM = 0.7, 0.11  # kg, m from the knee
FOOT_MASS, FOOT_DISTANCE = 0.3, 0.27  # kg, m from the knee
INERTIA = 0.034  # kg.m2 about the knee (presets/README.md: 0.7 (0.11^2 + 0.25^2/12) + 0.3 0.27^2)
MASS_MOMENT = SHANK_MASS * SHANK_COM + FOOT_MASS * FOOT_DISTANCE  # kg.m, 0.158
G = 9.81

# --- the actuator geometry (slider-crank) -----------------------------------------------------
PIVOT = 0.20  # m, cylinder pivot on the thigh, from the knee
CRANK = 0.032  # m, rod eye on the shank, from the knee
PSI0 = math.radians(60.0)  # angle pivot-knee-eye at full extension (q = 0)
CENTRE = math.radians(30.0)  # knee angle at mid-stroke (psi = 90 degrees there)

# --- the gait ----------------------------------------------------------------------------------
FLEXION = math.radians(60.0)  # peak knee flexion of the swing
PUSH = 0.11  # s, duration of the flexion torque pulse (peak about the preset's 4.28 N.m)
STANCE = 0.78  # s, knee locked (the C host's stance)
SERVO_TIME = 0.02  # s, the proportional correction of the angle error
H = 1e-3  # s, communication step (1 kHz)
GUARD = 0.02  # fraction of Emax: the ideal distributor's vents open above 1 % of Emax
RATE_EPS = 0.05  # rad/s: below it the knee counts as at rest (either chamber may be fed)
CHARGE_MARGIN = 0.1  # s: the charge ends this long before the stance does
PRESSURE_GAIN = 2e-13  # m3/(s.Pa): beta*gain/V_A = 360 1/s, above the oil column's 175-280 rad/s

OUTPUTS = [
    "rod.position", "rod.velocity", "rod.force", "cylinder.p_a", "cylinder.p_b",
    "accumulator.pressure", "accumulator.volume", "reservoir.volume", "pump.flow",
    "power.shaft", "energy.shaft", "energy.hydraulic", "energy.dissipated",
    "distributor.position", "carriage.eccentricity", "pump.friction_power",
]


def cylinder_length(q):
    """Cylinder length [m] at knee flexion q [rad] (law of cosines)."""
    psi = PSI0 + q
    return math.sqrt(PIVOT**2 + CRANK**2 - 2 * PIVOT * CRANK * math.cos(psi))


def moment_arm(q):
    """dL/dq [m]: the rod force's arm about the knee (the rod pushes the knee into flexion)."""
    return PIVOT * CRANK * math.sin(PSI0 + q) / cylinder_length(q)


def rod_position(q):
    """Rod position Y from mid-stroke [m]: +Y (chamber A) flexes the knee."""
    return cylinder_length(q) - cylinder_length(CENTRE)


def gravity_torque(q):
    """Gravity on shank and foot about the knee, thigh vertical (hip motion not modelled)."""
    return -MASS_MOMENT * G * math.sin(q)


def _swing(tau0, dt):
    """The shank under the push pulse of amplitude tau0 and gravity, from rest at full
    extension until it is back there (RK4 on dt): arrays t, angle, rate, acceleration, torque."""

    def torque(t):
        return tau0 * math.sin(math.pi * t / PUSH) ** 2 if t < PUSH else 0.0

    def f(t, q, w):
        return w, (torque(t) + gravity_torque(q)) / INERTIA

    t, q, w = 0.0, 0.0, 0.0
    rows = [(0.0, 0.0, 0.0, 0.0, 0.0)]
    while True:
        k1 = f(t, q, w)
        k2 = f(t + dt / 2, q + dt / 2 * k1[0], w + dt / 2 * k1[1])
        k3 = f(t + dt / 2, q + dt / 2 * k2[0], w + dt / 2 * k2[1])
        k4 = f(t + dt, q + dt * k3[0], w + dt * k3[1])
        q += dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        w += dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        t += dt
        if (q <= 0.0 and t > PUSH) or q > math.pi / 2 or t > 2.0:
            break  # back at full extension (or, while bisecting, far past the peak)
        rows.append((t, q, w, f(t, q, w)[1], torque(t)))
    return [np.array(c) for c in zip(*rows)]


_SWING = {}


def swing_reference(dt=1e-4):
    """The wanted swing: tau0 bisected so that the peak flexion is FLEXION (to 1e-6 rad)."""
    if dt not in _SWING:
        lo, hi = 0.0, 10.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.max(_swing(mid, 1e-3)[1]) < FLEXION else (lo, mid)
        _SWING[dt] = (0.5 * (lo + hi), _swing(0.5 * (lo + hi), dt))
    return _SWING[dt]


def swing_time():
    """Duration of the swing: push, coast, fall back to the knee strike."""
    _, (t, *_rest) = swing_reference()
    return float(t[-1])


def cycle_time():
    return swing_time() + STANCE


def gait(t):
    """Wanted knee flexion [rad], rate, acceleration, push torque at the time t since the swing
    began, and True once the wanted swing is over (the wanted knee back at full extension)."""
    _, (ts, q, w, a, tau) = swing_reference()
    tc = t
    if tc >= ts[-1]:
        return 0.0, 0.0, 0.0, 0.0, True
    return (float(np.interp(tc, ts, q)), float(np.interp(tc, ts, w)), float(np.interp(tc, ts, a)),
            float(np.interp(tc, ts, tau)), False)


def load_preset():
    return parameter_sets.start_values(PRESET)


def parameters(model_description, start_values):
    """Every parameter's value in a run: the XML's start values overridden by start_values."""
    out = {}
    for v in model_description.modelVariables:
        if v.causality == "parameter":
            out[v.name] = int(v.start) if v.type == "Integer" else float(v.start)
    out.update(start_values)
    return out


def run(fmu, cycles=4, storage=True, start_values=None, h=H, stop_time=None):
    """One co-simulation of the knee over `cycles` gait cycles (or up to stop_time).

    storage: True puts the actuator in storage mode through every stance (the thesis'
    strategy); False keeps it in normal mode (the knee is still locked in stance).
    start_values: the parameter set (default presets/biped_knee.ssv).
    Returns a dict of numpy arrays at the communication points (t = 0, h, 2h, ...): the FMU's
    OUTPUTS, the host's 'time', 'angle', 'wanted', 'wanted_rate', 'stance' (the step that
    ended at the sample ran with the knee locked), 'storage' (it ran in storage mode),
    'spool', 'needed_pressure', and 'params' (every parameter's value)."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    start_values = load_preset() if start_values is None else start_values
    md = read_model_description(str(fmu))
    p = parameters(md, start_values)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(str(fmu), tempfile.mkdtemp(prefix="ieha_knee_"))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="knee")
    stop_time = cycles * cycle_time() if stop_time is None else stop_time
    # Whole steps that end by the stop time (a partial last step would pass it).
    steps = int(math.floor(stop_time / h + 1e-9))
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0, stopTime=stop_time)
        slave.enterInitializationMode()
        slave.setInteger([vr["load.mode"]], [1])
        for name, value in start_values.items():
            slave.setReal([vr[name]], [float(value)])
        angle, rate = 0.0, 0.0
        # The rod starts where the host's knee is; load.position is read at initialization.
        slave.setReal([vr["load.position"], vr["load.velocity"]], [rod_position(angle), 0.0])
        slave.exitInitializationMode()

        out_refs = [vr[n] for n in OUTPUTS]
        in_refs = [vr["spool.position"], vr["load.position"], vr["load.velocity"]]
        storage_ref = vr["storage.active"]
        e_max = p["carriage.e_max"]
        # Pump flow per metre of eccentricity (2.9): Q = 2 N Sp E f.
        flow_per_e = 2 * p["pump.pistons"] * p["pump.piston_area"] * p["pump.speed"] / (2 * math.pi)
        area_a, area_b = p["cylinder.area_a"], p["cylinder.area_b"]
        rp_target = p["pump.supply_pressure"]

        rows = [slave.getReal(out_refs)]
        host = {k: [] for k in ("angle", "wanted", "wanted_rate", "stance", "storage", "spool", "needed_pressure")}

        def needed(tau_s):
            """The wanted motion at swing time tau_s, and the pressure it needs in the chamber
            that drives it: the inverse dynamics torque over the moment arm, over ScylA for
            +Y (flexing), ScylB for -Y."""
            wanted, wanted_rate, wanted_acc, _, _ = gait(tau_s)
            force = (INERTIA * wanted_acc - gravity_torque(wanted)) / moment_arm(wanted)
            rod_speed = moment_arm(wanted) * wanted_rate
            return wanted, wanted_rate, (force / area_a if rod_speed >= 0 else -force / area_b)

        def record(angle, x, stance, active, tau_s):
            wanted, wanted_rate, need = (0.0, 0.0, np.nan) if stance else needed(tau_s)
            for key, value in (("angle", angle), ("wanted", wanted), ("wanted_rate", wanted_rate),
                               ("stance", stance), ("storage", active), ("spool", x), ("needed_pressure", need)):
                host[key].append(value)

        record(angle, 0.0, False, False, 0.0)
        force = rows[0][OUTPUTS.index("rod.force")]
        rp = rows[0][OUTPUTS.index("accumulator.pressure")]
        v_rp0 = v_rp = rows[0][OUTPUTS.index("accumulator.volume")]
        p_a, p_b = rows[0][OUTPUTS.index("cylinder.p_a")], rows[0][OUTPUTS.index("cylinder.p_b")]
        # The host's phases are events, as on a robot: the swing starts at time 0 and ends at
        # the knee strike (the knee back at full extension after the push), the stance lasts
        # STANCE from there. tau_s: time since the swing began, phase_end: end of the stance.
        stance, swing_start, phase_end = False, 0.0, None
        for k in range(steps):
            t = k * h
            if stance and t + h > phase_end + 1e-9:
                stance, swing_start = False, t
            tau_s = t + h - swing_start
            locked = stance  # the phase this step runs in (a knee strike ends a swing step)
            active = False
            if stance:
                # In stance the storage mode puts back into Rp what the swing drew, spread
                # over the stance (less pump power than a full-eccentricity charge), and stops
                # at Rp's start pressure; without storage the spool rests at null.
                active = storage
                left = max(phase_end - t - CHARGE_MARGIN, h)
                e = min(0.95 * e_max, max(0.0, v_rp0 - v_rp) / left / flow_per_e)
                x = -e if (storage and rp < rp_target) else 0.0
            else:
                wanted, wanted_rate, need = needed(tau_s)
                # The spool: feedforward of the wanted rod speed plus a correction of the
                # angle error, as pump flow E = Q/(2 N Sp f); X = -E for a rod moving towards
                # +Y. Pressure feedback (a virtual leak PRESSURE_GAIN*(p_fed - p_needed)) damps
                # the oil column, which the averaged pump, without leakage, leaves ringing.
                v = moment_arm(angle) * (wanted_rate + (wanted - angle) / SERVO_TIME)
                v -= PRESSURE_GAIN * (p_a - need) / area_a if v >= 0 else -PRESSURE_GAIN * (p_b - need) / area_b
                e = v * (area_a if v >= 0 else area_b) / flow_per_e
                x = min(e_max, max(-e_max, -e))
                # Never feed the chamber the rod is moving into: the ideal passive distributor
                # switches with sign(E) and the pump is a flow source, so that chamber would be
                # compressed into its relief valve (100 bar) and the distributor would chatter.
                # While the knee moves, keep at least GUARD*Emax feeding the chamber it moves
                # away from, so the other chamber vents: decelerations are then passive.
                if rate > RATE_EPS:
                    x = min(x, -GUARD * e_max)
                elif rate < -RATE_EPS:
                    x = max(x, GUARD * e_max)
            # The host steps its shank first with the force of the last communication point
            # (semi-implicit Euler); the knee lock holds it through the stance.
            old = angle
            if not stance:
                torque = moment_arm(angle) * force + gravity_torque(angle)
                rate += h * torque / INERTIA
                angle += h * rate
                if angle <= 0.0 and tau_s > PUSH:
                    # Knee strike: full extension, the lock engages (plastic, no rebound).
                    angle, rate = 0.0, 0.0
                    stance, phase_end = True, t + h + STANCE
                elif angle < 0.0:
                    angle, rate = 0.0, 0.0  # the extension stop
            # Kinematic coupling: the rod where the knee is, at the mean velocity over the
            # coming step (docs/fmi.md: an O(h) coupling error otherwise).
            y0, y1 = rod_position(old), rod_position(angle)
            slave.setReal(in_refs, [x, y0, (y1 - y0) / h])
            slave.setBoolean([storage_ref], [active])
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            row = slave.getReal(out_refs)
            rows.append(row)
            force = row[OUTPUTS.index("rod.force")]
            rp = row[OUTPUTS.index("accumulator.pressure")]
            v_rp = row[OUTPUTS.index("accumulator.volume")]
            p_a, p_b = row[OUTPUTS.index("cylinder.p_a")], row[OUTPUTS.index("cylinder.p_b")]
            record(angle, x, locked, active, tau_s)
        slave.terminate()
    finally:
        slave.freeInstance()
        shutil.rmtree(unzipdir, ignore_errors=True)
    data = np.array(rows)
    result = {name: data[:, i] for i, name in enumerate(OUTPUTS)}
    result.update({k: np.array(v) for k, v in host.items()})
    result["time"] = h * np.arange(steps + 1)
    result["params"] = p
    return result


# --- analysis ----------------------------------------------------------------------------------


def fed_pressure(r):
    """Pressure of the chamber the pump feeds: A while the distributor position is -1 (E < 0),
    B while +1 (E > 0), 0 when closed (storage mode)."""
    s = r["distributor.position"]
    return np.where(s < 0, r["cylinder.p_a"], np.where(s > 0, r["cylinder.p_b"], 0.0))


def swing_mask(r):
    return ~r["stance"].astype(bool)


def rp_share(r, mask=None):
    """Fraction of the working pressure Rp supplies, flow-weighted over `mask` (default the
    swing): int |Q| min(p_Rp, p_fed) / int |Q| p_fed over the samples where p_fed > 0. The
    pump lifts the oil from p_Rp to p_fed; the rest comes from the accumulator."""
    mask = swing_mask(r) if mask is None else mask
    q, pf, prp = np.abs(r["pump.flow"]), fed_pressure(r), r["accumulator.pressure"]
    m = mask & (pf > 0)
    return float(np.sum(q[m] * np.minimum(prp[m], pf[m])) / np.sum(q[m] * pf[m]))


def gas_energy(p, volume):
    """Energy [J] stored in Rp's gas when it holds the fluid volume `volume`, relative to the
    empty accumulator: the polytropic compression work int (p_abs - p_atm) dVf (gauge, as the
    pump does it against Ratm)."""
    p_atm, v0, n = p["fluid.atmospheric_pressure"], p["accumulator.gas_volume"], p["accumulator.polytropic_exponent"]
    p0 = p["accumulator.precharge_pressure"] + p_atm
    gas = v0 - np.asarray(volume)
    work_abs = p0 * v0**n * (gas ** (1 - n) - v0 ** (1 - n)) / (n - 1)
    return work_abs - p_atm * np.asarray(volume)


def summary(r):
    """The numbers docs/examples.md quotes for one run."""
    p, t = r["params"], r["time"]
    swing = swing_mask(r)
    ps = r["power.shaft"]
    dt = np.diff(t)
    # Energies per interval, attributed to the phase at the interval's end.
    e_int = 0.5 * (ps[1:] + ps[:-1]) * dt
    phase_swing = swing[1:]
    stored = gas_energy(p, r["accumulator.volume"])
    return {
        "shaft_energy": float(r["energy.shaft"][-1] - r["energy.shaft"][0]),
        "shaft_energy_swing": float(np.sum(e_int[phase_swing])),
        "shaft_energy_stance": float(np.sum(e_int[~phase_swing])),
        "shaft_energy_positive": float(np.sum(np.maximum(e_int, 0.0))),
        "peak_shaft_power": float(np.max(ps)),
        "gas_energy_change": float(stored[-1] - stored[0]),
        "rp_share": rp_share(r),
        # Fig. 4.11's view: Rp's pressure over the fed chamber's where the swing needs most.
        "rp_share_peak": float(r["accumulator.pressure"][np.argmax(np.where(swing, fed_pressure(r), -np.inf))]
                               / np.max(fed_pressure(r)[swing])),
        "rp_start": float(r["accumulator.pressure"][0]),
        "rp_end": float(r["accumulator.pressure"][-1]),
        "rp_min": float(np.min(r["accumulator.pressure"])),
        "tracking_error_swing": float(np.max(np.abs(r["angle"] - r["wanted"])[swing])),
        "peak_fed_pressure": float(np.max(fed_pressure(r)[swing])),
        "peak_needed_pressure": float(np.nanmax(r["needed_pressure"])),
    }


# --- plots -------------------------------------------------------------------------------------


def plot_gait(r, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = r["time"]
    fig, ax = plt.subplots(5, 1, figsize=(10, 12), sharex=True)
    ax[0].plot(t, np.degrees(r["wanted"]), "k--", label="wanted (gait)")
    ax[0].plot(t, np.degrees(r["angle"]), label="actual")
    ax[0].set_ylabel("knee flexion [deg]")
    ax[0].legend(loc="upper right")
    ax[1].step(t, np.where(r["storage"], 1, -1), where="post")
    ax[1].set_yticks([-1, 1], ["normal (-1)", "storage (+1)"])
    ax[1].set_ylabel("mode ST")
    ax[2].plot(t, r["accumulator.volume"] * 1e6)
    ax[2].set_ylabel("fluid in Rp [cm3]")
    ax[3].plot(t, r["accumulator.pressure"] / 1e5, label="Rp")
    ax[3].plot(t, r["needed_pressure"] / 1e5, "k--", lw=1, label="needed by the gait (torque / arm / area)")
    area = np.where(r["distributor.position"] <= 0, r["params"]["cylinder.area_a"], r["params"]["cylinder.area_b"])
    sign = np.where(r["distributor.position"] <= 0, 1.0, -1.0)
    needed_fmu = np.where(r["stance"], np.nan, sign * r["rod.force"] / area)
    ax[3].plot(t, needed_fmu / 1e5, lw=0.8, label="rod force / fed area (FMU)")
    ax[3].set_ylabel("pressure [bar]")
    ax[3].set_ylim(-20, 60)
    ax[3].legend(loc="upper right", fontsize=8)
    ax[4].plot(t, r["power.shaft"], label="shaft power")
    ax4 = ax[4].twinx()
    ax4.plot(t, r["energy.shaft"], "C1", label="shaft energy")
    ax[4].set_ylabel("shaft power [W]")
    ax4.set_ylabel("shaft energy [J]", color="C1")
    ax[4].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_energy(runs, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for name, r in runs.items():
        ax[0].plot(r["time"], r["energy.shaft"], label=name)
        ax[1].plot(r["time"], r["accumulator.pressure"] / 1e5, label=name)
    ax[0].set_ylabel("shaft energy [J]")
    ax[1].set_ylabel("Rp pressure [bar]")
    ax[1].set_xlabel("time [s]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0], epilog=__doc__.split("\n\n", 1)[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmu", default=str(REPOSITORY / "target" / "fmu" / "ieha.fmu"), help="the IEHA FMU")
    parser.add_argument("--cycles", type=int, default=4, help="gait cycles of 1.3 s (default 4)")
    parser.add_argument("--out", default=".", help="directory for the PNG files")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    preset = load_preset()
    runs = {
        "storage in stance": run(args.fmu, args.cycles, storage=True),
        "no storage (Rp drains)": run(args.fmu, args.cycles, storage=False),
        "Rp at atmosphere, no storage": run(
            args.fmu, args.cycles, storage=False,
            start_values={**preset, "pump.supply_pressure": 0.0, "accumulator.precharge_pressure": 0.0}),
    }
    plot_gait(runs["storage in stance"], out / "biped_knee_gait.png",
              f"Biped knee, {args.cycles} gait cycles, storage mode in stance (Fig. 4.21-4.22)")
    plot_energy(runs, out / "biped_knee_energy.png")
    sums = {name: summary(r) for name, r in runs.items()}
    for name, s in sums.items():
        print(f"{name}: shaft energy {s['shaft_energy']:.2f} J (swing {s['shaft_energy_swing']:.2f} J, stance "
              f"{s['shaft_energy_stance']:.2f} J, positive part {s['shaft_energy_positive']:.2f} J), peak shaft "
              f"power {s['peak_shaft_power']:.1f} W, gas energy of Rp {s['gas_energy_change']:+.2f} J; Rp "
              f"{s['rp_start'] / 1e5:.2f} -> {s['rp_end'] / 1e5:.2f} bar (min {s['rp_min'] / 1e5:.2f}); Rp supplies "
              f"{100 * s['rp_share']:.1f} % of the fed pressure in swing (peak fed {s['peak_fed_pressure'] / 1e5:.1f} "
              f"bar, needed {s['peak_needed_pressure'] / 1e5:.1f} bar); swing tracking error "
              f"{math.degrees(s['tracking_error_swing']):.2f} deg")
    st, ns, atm = sums["storage in stance"], sums["no storage (Rp drains)"], sums["Rp at atmosphere, no storage"]
    print(f"shaft energy saved by storage: {ns['shaft_energy'] - st['shaft_energy']:+.2f} J against no storage "
          f"(which spent {-ns['gas_energy_change']:.2f} J of Rp's gas energy), "
          f"{atm['shaft_energy'] - st['shaft_energy']:+.2f} J against Rp at atmosphere; swing shaft energy "
          f"{st['shaft_energy_swing']:.2f} J against {atm['shaft_energy_swing']:.2f} J; peak shaft power "
          f"{st['peak_shaft_power']:.1f} W against {atm['peak_shaft_power']:.1f} W; at the peak fed pressure "
          f"({st['peak_fed_pressure'] / 1e5:.1f} bar) Rp supplies {100 * st['rp_share_peak']:.1f} %")
    print(f"wrote {out / 'biped_knee_gait.png'} and {out / 'biped_knee_energy.png'}")


if __name__ == "__main__":
    main()
