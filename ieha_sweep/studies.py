"""The two studies of thesis chapter 3: grid points (what each FMU run is) and what is derived
from the averaged outputs (efficiencies, speeds), and their plots.

(a) efficiency: the per-piston pump (model.pump = 1) at full eccentricity (spool at -Emax)
    delivering into cylinder chamber A against a dead-weight load: load.force = p_out*ScylA
    holds chamber A at p_out on average (the vent of chamber B opened wide, 5 mm, so pB ~ 0
    and no friction: the mean force balance is pA*ScylA = F exactly once the rod moves at a
    steady speed), Rp at atmosphere so the intake is at 0 Pa gauge: the FMU version of the
    pump bench of Fig. 3.4 (tools/pump-bench holds the lines at 0 Pa and p_out). The
    rod starts 1 cm from its A-end stop so chamber A is small and stiff: pressure builds in a
    few ms. Volumetric efficiency = mean pump.flow / (2 N Sp |E| f), E the measured
    eccentricity, f = pump.speed / 2pi; also the efficiency seen at the rod, v ScylA / ideal
    (it adds the distributor's gap leak and the cylinder leak).
(b) speed-map: the actuator as built (Table 2.1, chamber B vented through its 1 mm orifice),
    Rp at atmosphere, spool at -x Emax (E follows X), a constant load force: the mean rod
    speed, the volumetric efficiency v ScylA / (2 N Sp |E| f) and the overall efficiency
    F v / P_shaft.
"""

import math

from fmpy import read_model_description

ATMOSPHERE = {"pump.supply_pressure": 0.0, "accumulator.precharge_pressure": 0.0}
REVOLUTION_READS = ["pump.pistons", "pump.piston_area", "pump.speed", "cylinder.area_a", "cylinder.area_b"]


def defaults(fmu_path):
    md = read_model_description(str(fmu_path))
    out = {}
    for v in md.modelVariables:
        if v.causality == "parameter" and v.start is not None:
            out[v.name] = int(v.start) if v.type == "Integer" else float(v.start) if v.type == "Real" else v.start
    return out


def revolution(d):
    return 2 * math.pi / d["pump.speed"]


def ripple_free_step(d, extra):
    """Communication step for the per-piston pump: a revolution in 2N+1 steps. The delivered
    flow ripples at N f (N even) or 2 N f; sampled at 1 ms = 1/(N f) for N = 20 every sample
    would see the same phase of the ripple and bias the mean (0.8 % seen). With 2N+1 samples
    a revolution, no harmonic below the (2N+1)-th of the shaft aliases onto the mean."""
    n = int((extra or {}).get("pump.pistons", d["pump.pistons"]))
    return revolution(d) / (2 * n + 1), 2 * n + 1


def efficiency_points(fmu_path, clearances, pressures, revolutions=2, settle=0.06, extra=None):
    """Grid clearance x output pressure. Averages over `revolutions` whole shaft revolutions
    after about `settle` seconds: E is at its stop and chamber A at pressure within 5 ms; the
    10 kg dead weight rings on the oil spring of chamber A (260 Hz) for some 60 ms, but its
    mean is already within 0.1 % of the settled efficiency after 20 ms (seen at 10 um, 50 bar)."""
    d = defaults(fmu_path)
    d.update({k: v for k, v in (extra or {}).items() if k in d})
    step, per_rev = ripple_free_step(d, extra)
    window = revolutions * revolution(d)
    stop = (math.ceil(settle / step) + revolutions * per_rev) * step
    points = []
    for cl in clearances:
        for p in pressures:
            start = {
                "model.pump": 1,
                "pump.clearance": cl,
                "spool.position": -d["carriage.e_max"],
                "load.force": p * d["cylinder.area_a"],
                "cylinder.vent_radius": 5e-3,
                "cylinder.initial_position": -0.5 * d["cylinder.stroke"] + 0.01,
                # the relief valves stay shut above the bench's pressure
                "cylinder.relief_pressure": max(d["cylinder.relief_pressure"], 2 * p),
                **ATMOSPHERE,
                **(extra or {}),
            }
            points.append({
                "index": len(points),
                "labels": {"study": "efficiency", "clearance_m": cl, "output_pressure_pa": p},
                "start": start,
                "stop_time": stop,
                "step": step,
                "window": window,
                "outputs": ["pump.flow", "carriage.eccentricity", "cylinder.p_a", "cylinder.p_b", "rod.velocity",
                            "pump.leakage", "pump.friction_power", "power.shaft"],
                "read": REVOLUTION_READS,
            })
    return points


def ideal_flow(row):
    """2 N Sp |E| f (2.9), from the parameters the FMU reports and the mean eccentricity."""
    return 2 * row["pump.pistons"] * row["pump.piston_area"] * abs(row["mean.carriage.eccentricity"]) * row["pump.speed"] / (2 * math.pi)


def derive_efficiency(rows):
    for r in rows:
        if r.get("status") != "ok":
            continue
        q = ideal_flow(r)
        r["ideal_flow_m3s"] = q
        r["volumetric_efficiency"] = r["mean.pump.flow"] / q
        r["rod_efficiency"] = r["mean.rod.velocity"] * r["cylinder.area_a"] / q
    return rows


def speed_map_points(fmu_path, fractions, forces, pump_model=1, stop_time=0.2, window=0.04, step=1e-3, extra=None):
    """Grid eccentricity (spool at -fraction*Emax) x load force. The 10 kg load settles to its
    speed within about 0.1 s; the mean is taken over the last `window` seconds."""
    d = defaults(fmu_path)
    d.update({k: v for k, v in (extra or {}).items() if k in d})
    if pump_model == 1:
        # whole revolutions sampled without aliasing the piston ripple
        step, per_rev = ripple_free_step(d, extra)
        revs = max(1, round(window / revolution(d)))
        window = revs * per_rev * step
        stop_time = max(math.ceil(stop_time / step), revs * per_rev) * step
    points = []
    for x in fractions:
        for force in forces:
            start = {
                "model.pump": pump_model,
                "spool.position": -x * d["carriage.e_max"],
                "load.force": force,
                "cylinder.initial_position": -0.2,
                **ATMOSPHERE,
                **(extra or {}),
            }
            points.append({
                "index": len(points),
                "labels": {"study": "speed-map", "eccentricity_fraction": x, "load_force_n": force,
                           "model_pump": pump_model},
                "start": start,
                "stop_time": stop_time,
                "step": step,
                "window": window,
                "outputs": ["rod.velocity", "pump.flow", "carriage.eccentricity", "cylinder.p_a", "cylinder.p_b",
                            "rod.force", "power.shaft", "pump.leakage"],
                "read": REVOLUTION_READS,
            })
    return points


def derive_speed_map(rows):
    for r in rows:
        if r.get("status") != "ok":
            continue
        q = ideal_flow(r)
        v = r["mean.rod.velocity"]
        r["ideal_flow_m3s"] = q
        r["ideal_speed_ms"] = q / r["cylinder.area_a"]
        r["volumetric_efficiency"] = v * r["cylinder.area_a"] / q if q > 0 else math.nan
        shaft = r["mean.power.shaft"]
        r["overall_efficiency"] = r["load_force_n"] * v / shaft if shaft > 0 else math.nan
    return rows


# -- plots ------------------------------------------------------------------------------


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_efficiency(rows, path):
    plt = _plt()
    ok = [r for r in rows if r.get("status") == "ok"]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    for cl in sorted({r["clearance_m"] for r in ok}):
        pts = sorted((r for r in ok if r["clearance_m"] == cl), key=lambda r: r["output_pressure_pa"])
        ax[0].plot([r["mean.cylinder.p_a"] / 1e5 for r in pts], [100 * r["volumetric_efficiency"] for r in pts],
                   marker="o", ms=3, label=f"cl = {cl * 1e6:.3g} um")
    ax[0].axhline(80, color="grey", ls=":")
    ax[0].axhline(90, color="grey", ls=":")
    ax[0].set_xlabel("output pressure (mean cylinder.p_a) [bar]")
    ax[0].set_ylabel("volumetric efficiency [%]")
    ax[0].set_title("Fig. 3.4 on the FMU: per-piston pump, Emax, 3000 rpm\n(thesis: ~80 % at 10 um, ~90 % at 8 um, 50 bar)")
    ax[0].legend(fontsize=8)
    # Leak per unit pressure against clearance, log-log: the cube law is a slope of 3.
    for p in sorted({r["output_pressure_pa"] for r in ok}):
        pts = sorted((r for r in ok if r["output_pressure_pa"] == p and r["volumetric_efficiency"] < 1),
                     key=lambda r: r["clearance_m"])
        if len(pts) >= 2:
            ax[1].loglog([r["clearance_m"] * 1e6 for r in pts], [1 - r["volumetric_efficiency"] for r in pts],
                         marker="o", ms=3, label=f"{p / 1e5:.0f} bar")
    cls = sorted({r["clearance_m"] for r in ok})
    if len(cls) >= 2:
        ref = [r for r in ok if r["clearance_m"] == cls[-1]]
        if ref:
            top = max(ref, key=lambda r: r["output_pressure_pa"])
            c0, l0 = cls[-1], 1 - top["volumetric_efficiency"]
            ax[1].loglog([c * 1e6 for c in cls], [l0 * (c / c0) ** 3 for c in cls], "k--", lw=1, label="cl^3")
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    ax[1].set_xticks([c * 1e6 for c in cls])
    ax[1].xaxis.set_major_formatter(ScalarFormatter())
    ax[1].xaxis.set_minor_formatter(NullFormatter())
    ax[1].set_xlabel("clearance [um]")
    ax[1].set_ylabel("1 - efficiency (loss)")
    ax[1].set_title("volumetric loss against clearance (slope 3: leak ~ cl^3)")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.title.set_fontsize(9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_speed_map(rows, path):
    plt = _plt()
    import numpy as np

    ok = [r for r in rows if r.get("status") == "ok"]
    xs = sorted({r["eccentricity_fraction"] for r in rows})
    fs = sorted({r["load_force_n"] for r in rows})
    grids = {k: np.full((len(fs), len(xs)), np.nan) for k in ("speed", "eta_v", "eta")}
    for r in ok:
        i, j = fs.index(r["load_force_n"]), xs.index(r["eccentricity_fraction"])
        grids["speed"][i, j] = r["mean.rod.velocity"] * 100
        grids["eta_v"][i, j] = r["volumetric_efficiency"] * 100
        grids["eta"][i, j] = r["overall_efficiency"] * 100
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    titles = {"speed": "rod speed [cm/s]", "eta_v": "volumetric efficiency v ScylA / (2 N Sp E f) [%]",
              "eta": "overall efficiency F v / P_shaft [%]"}
    for a, key in zip(ax, ("speed", "eta_v", "eta")):
        z = grids[key]
        if np.isfinite(z).sum() >= 4 and len(xs) >= 2 and len(fs) >= 2:
            cs = a.contourf(xs, fs, z, levels=12)
            a.contour(xs, fs, z, levels=cs.levels, colors="k", linewidths=0.3)
            fig.colorbar(cs, ax=a)
        else:
            a.scatter([r["eccentricity_fraction"] for r in ok], [r["load_force_n"] for r in ok])
        failed = [r for r in rows if r.get("status") != "ok"]
        if failed:
            a.plot([r["eccentricity_fraction"] for r in failed], [r["load_force_n"] for r in failed], "rx", label="failed")
        a.set_xlabel("eccentricity |E| / Emax (spool at -x Emax)")
        a.set_ylabel("load force [N]")
        a.set_title(titles[key], fontsize=9)
    pump = {0: "averaged pump", 1: "per-piston pump"}.get(ok[0]["model_pump"] if ok else None, "")
    fig.suptitle(f"Rod speed / efficiency map over eccentricity x load ({pump}, Table 2.1, Rp at atmosphere)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
