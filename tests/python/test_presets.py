"""The parameter sets of presets/: toe actuator (Table 2.1), the Fig. 2.9 set, the monopod leg
actuator and the biped knee actuator (thesis chapter 4, reconstructed; presets/README.md gives
the sizing).

Every preset is an SSP 1.0 parameter file (presets/NAME.ssv, read by fmpy's read_ssv through
examples/parameter_sets.py): a description, the source it comes from as an annotation, and
the start values, SI values of parameters of the packaged modelDescription.xml, applied by
fmpy (simulate_fmu(..., start_values=...)) or by its command line (--start-values).

Expected values are derived from the equations and from the preset's own parameters (the
packaged defaults overridden by the preset), never copied from a run:
  pump flow (2.9)        Q = 2*N*Sp*|E|*f, f = omega/(2*pi)
  free or loaded rod     steady Y' = (Q - k*(pA - pB))/ScylA with chamber A fed (E < 0)
  vent (2.41)            the unfed chamber's pressure p = rho/2*(q/(Cd*pi*r^2))^2
  force balance (2.25)   pA*ScylA = F + pB*ScylB at constant speed
  accumulator            (p + p_atm)*(V0 - Vf)^n = (p0 + p_atm)*V0^n; dVf/dt = -Q (normal),
                         +Q (storage); the pump draws from Rp, so Rp supplies the share
                         p_Rp/pA of the working pressure and the shaft power is at least
                         |Q|*(pA - p_Rp) (equal for the ideal pump; its losses add)
Scenario runs give the spool as smootherstep ramps over 4 periods of the oil column (the rod
mass on chamber A's oil): the small, stiff chambers of the monopod and knee sets ring at a
step with +/- v*sqrt(beta*m/V), which would drive a chamber to vacuum (the cavitation law
of the cylinder chambers holds it there; presets/README.md, "Limits of the model").
The robot-level numbers of the monopod and the knee (body mass, spring, hop height, knee
inertia, lever arm, gait timing) are the design assumptions of presets/README.md; the
`..._agrees_with_its_sizing` tests check the preset files against that arithmetic (no FMU),
the scenario runs check that the FMU does what it assumes.
"""

import math
import subprocess
import sys

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from ieha_support import REPOSITORY, OK

sys.path.insert(0, str(REPOSITORY / "examples"))
import parameter_sets  # noqa: E402

PRESETS = REPOSITORY / "presets"
NAMES = ("toe_table_2_1", "fig_2_9", "monopod_leg", "biped_knee")
G = 9.81
X_FRACTION = 0.95  # the spool command of Fig. 2.9 and of every full-speed phase, X = 0.95*Emax
# Spool ramps while the cylinder is held (storage mode): the carriage follows in 1 ms and
# nothing moves, so they need not be slow.
STORAGE_RAMP = 0.01


def load(name):
    """The preset as {"description", "source", "start_values"}, read from its .ssv."""
    path = parameter_sets.preset(name)
    return {"description": parameter_sets.description(path), "source": parameter_sets.source(path),
            "start_values": parameter_sets.start_values(path)}


@pytest.fixture(scope="module")
def presets():
    return {name: load(name) for name in NAMES}


def parameters(defaults, preset):
    """The parameter values a run with `preset` has: the packaged defaults, overridden."""
    return {**defaults, **preset["start_values"]}


# --- the model's equations ---------------------------------------------------------------


def flow(p, x_fraction=X_FRACTION):
    """(2.9) at E = x_fraction*Emax."""
    e = x_fraction * p["carriage.e_max"]
    return 2 * p["pump.pistons"] * p["pump.piston_area"] * e * p["pump.speed"] / (2 * math.pi)


def vent_pressure(p, q):
    """(2.41) turned around: the gauge pressure that pushes q through the vent orifice."""
    area = math.pi * p["cylinder.vent_radius"] ** 2
    return 0.5 * p["fluid.density"] * (q / (p["cylinder.vent_discharge_coefficient"] * area)) ** 2


def push_force(p, pressure, x_fraction=X_FRACTION):
    """Force on the rod with chamber A at `pressure` at the steady speed Q/ScylA, chamber B
    venting ScylB*v through (2.41): pA*ScylA - pB*ScylB."""
    v = flow(p, x_fraction) / p["cylinder.area_a"]
    return pressure * p["cylinder.area_a"] - vent_pressure(p, p["cylinder.area_b"] * v) * p["cylinder.area_b"]


def accumulator_pressure(p, vf):
    """Gauge pressure of Rp holding the fluid volume vf (polytropic law)."""
    p_atm, v0 = p["fluid.atmospheric_pressure"], p["accumulator.gas_volume"]
    n = p["accumulator.polytropic_exponent"]
    return (p["accumulator.precharge_pressure"] + p_atm) * (v0 / (v0 - vf)) ** n - p_atm


def accumulator_volume(p, pressure):
    """Fluid volume of Rp at the gauge pressure `pressure` (the inverse)."""
    p_atm = p["fluid.atmospheric_pressure"]
    ratio = (p["accumulator.precharge_pressure"] + p_atm) / (pressure + p_atm)
    return p["accumulator.gas_volume"] * (1 - ratio ** (1 / p["accumulator.polytropic_exponent"]))


def oil_column_period(p):
    """Period of the rod mass on the oil spring of chamber A at mid-stroke,
    2*pi*sqrt(m*VA/(beta*ScylA^2)): the time scale a spool command must be slower than."""
    a = p["cylinder.area_a"]
    va = p["cylinder.dead_volume"] + a * p["cylinder.stroke"] / 2
    return 2 * math.pi * math.sqrt(p["load.mass"] * va / (p["fluid.bulk_modulus"] * a * a))


def smootherstep(duration, start, end):
    """x(t) from start to end in `duration` by 6s^5 - 15s^4 + 10s^3: zero rate, acceleration
    and (at the ends) jerk, so it excites the oil column least. A step if duration is 0."""

    def x(t):
        s = 1.0 if duration <= 0 else min(max(t / duration, 0.0), 1.0)
        return start + (end - start) * s**3 * (10 - 15 * s + 6 * s * s)

    return x


def const(value):
    return lambda t: value


# --- format and names ----------------------------------------------------------------------


def test_every_set_has_a_file_and_nothing_else_is_there():
    files = {p.stem for p in PRESETS.glob("*.ssv")}
    assert files == set(NAMES), f"presets/ holds {sorted(files)}"
    # One source of each set: no second copy in another format.
    assert {p.name for p in PRESETS.iterdir()} == {f"{n}.ssv" for n in NAMES} | {"README.md"}


@pytest.mark.parametrize("name", NAMES)
def test_format(name):
    """An SSP 1.0 ParameterSet named as its file (read_ssv validates it against the SSP 1.0
    schema), with its description and source, and every Real in the unit the XML declares."""
    from fmpy.ssp.ssd import read_ssv

    preset = load(name)
    assert isinstance(preset["description"], str) and len(preset["description"]) > 40
    assert isinstance(preset["source"], str) and preset["source"]
    assert read_ssv(str(parameter_sets.preset(name))).name == name


@pytest.mark.parametrize("name", NAMES)
def test_every_real_carries_the_unit_of_the_xml(name, variables):
    from fmpy.ssp.ssd import read_ssv
    from lxml import etree

    root = etree.parse(str(parameter_sets.preset(name))).getroot()
    defined = {u.get("name") for u in root.iterfind(f"{{{parameter_sets.SSV}}}Units/{{{parameter_sets.SSC}}}Unit")}
    for p in read_ssv(str(parameter_sets.preset(name))).parameters:
        assert p.type == variables[p.name].type, f"{name}: {p.name} is a {p.type}"
        if p.type == "Real":
            v = variables[p.name]
            declared = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
            assert p.unit == declared, f"{name}: {p.name} in {p.unit}, the XML in {declared}"
            assert p.unit in defined, f"{name}: the unit {p.unit} is not in the file's Units"


@pytest.mark.parametrize("name", NAMES)
def test_names_are_parameters_with_values_in_their_declared_range(name, variables, defaults):
    for key, value in load(name)["start_values"].items():
        assert key in variables, f"{name}: {key} is not a variable of the FMU"
        v = variables[key]
        assert v.causality == "parameter", f"{name}: {key} is a {v.causality}, not a parameter"
        if v.type == "Integer":
            assert isinstance(value, int) and not isinstance(value, bool), f"{name}: {key} = {value!r}"
        elif v.type == "Real":
            assert isinstance(value, (int, float)) and not isinstance(value, bool), f"{name}: {key}"
            assert math.isfinite(value)
        else:
            pytest.fail(f"{name}: {key} has type {v.type}")
        if v.min is not None:
            assert value >= float(v.min), f"{name}: {key} = {value} below its min {v.min}"
        if v.max is not None:
            assert value <= float(v.max), f"{name}: {key} = {value} above its max {v.max}"
        # Only what differs from the defaults belongs in a preset.
        assert value != defaults[key], f"{name}: {key} = {value} is the default: leave it out"


@pytest.mark.parametrize("name", NAMES)
def test_the_fmu_accepts_the_set_and_reads_it_back(name, make_slave, variables):
    preset = load(name)
    s = make_slave(name)
    s.initialize(preset["start_values"])  # asserts every setter returned OK
    assert not s.errors(), s.log_text()
    for key, value in preset["start_values"].items():
        if variables[key].type == "Integer":
            (got,) = s.fmu.getInteger(s.vrs([key]))
        else:
            (got,) = s.get_reals([key])
        assert got == value, f"{key}: the FMU holds {got}, the preset says {value}"


# --- every set runs under fmpy --------------------------------------------------------------

# The command of the run test: spool X = -fraction*Emax (chamber A fed, the rod to +Y), as a
# smootherstep of `ramp` periods of the oil column (0: the step of Fig. 2.9), from the rod
# position `start` (a fraction of the half stroke), for as long as the stroke allows.
RUNS = {
    "toe_table_2_1": dict(fraction=0.95, ramp=0, start=0.0, stop=0.3),
    "fig_2_9": dict(fraction=0.95, ramp=0, start=0.0, stop=0.3),
    # Small, stiff chambers: a step would ring the oil column with +/- v*sqrt(beta*m/V)
    # (48 bar for the monopod, about 400 bar for the knee) and take chamber A to vacuum;
    # a smootherstep over 4 periods leaves a ring far below 1 bar.
    "monopod_leg": dict(fraction=0.95, ramp=4, start=-0.95, stop=None),
    "biped_knee": dict(fraction=0.5, ramp=4, start=-0.95, stop=None),
}
RUN_OUTPUTS = ["rod.position", "rod.velocity", "cylinder.p_a", "cylinder.p_b", "pump.flow",
               "carriage.eccentricity"]


@pytest.mark.parametrize("name", NAMES)
def test_each_set_initializes_and_runs_with_fmpy(name, fmu_path, defaults):
    preset = load(name)
    p = parameters(defaults, preset)
    run = RUNS[name]
    ramp = run["ramp"] * oil_column_period(p)
    q = flow(p, run["fraction"])
    v = q / p["cylinder.area_a"]
    half = p["cylinder.stroke"] / 2
    y0 = run["start"] * half
    # Run until the rod is 90 % of the way to the stop (a flow source against an end stop
    # builds pressure until the relief valves open, at cylinder.relief_pressure), at most
    # `stop`.
    reach = (0.9 * half - y0) / v + ramp / 2
    stop = min(run["stop"] or reach, reach)
    assert stop > ramp + 0.02, "the stroke must leave a steady part"
    h = 1e-4
    x = -run["fraction"] * p["carriage.e_max"]
    t = np.arange(0.0, stop + h / 2, h)
    command = np.vectorize(smootherstep(ramp, 0.0, x))(t) if ramp > 0 else np.full_like(t, x)
    signals = np.array(list(zip(t, command)), dtype=[("time", np.double), ("spool.position", np.double)])
    start_values = dict(preset["start_values"])
    if y0 != 0.0:
        start_values["cylinder.initial_position"] = y0
    result = simulate_fmu(
        str(fmu_path),
        fmi_type="CoSimulation",
        start_values=start_values,
        input=signals,
        stop_time=stop,
        output_interval=h,
        output=RUN_OUTPUTS,
    )
    for key in RUN_OUTPUTS:
        assert np.all(np.isfinite(result[key])), key
    # Physical all the way: no chamber down at vacuum (where the cavitation law would hold
    # it), the rod inside its stroke, moving to +Y.
    p_vacuum = -p["fluid.atmospheric_pressure"]
    for key in ("cylinder.p_a", "cylinder.p_b"):
        assert np.min(result[key]) > p_vacuum, f"{key} reaches {np.min(result[key]) / 1e5:.2f} bar"
    assert np.all(np.abs(result["rod.position"]) < half)
    assert result["rod.position"][-1] > y0
    # Steady speed over the last 20 ms: (Q - k*(pA - pB))/ScylA (2.9), (2.26). 2 %: what is
    # left of the oil-column ring after the ramp averages out over the window (a few tenths
    # of a percent), the leakage is taken into account.
    w = result["time"] >= result["time"][-1] - 0.02
    dp = np.mean(result["cylinder.p_a"][w] - result["cylinder.p_b"][w])
    expected = (q - p["cylinder.leakage_coefficient"] * dp) / p["cylinder.area_a"]
    speed = np.mean(result["rod.velocity"][w])
    assert abs(speed / expected - 1) < 0.02, f"{name}: steady speed {speed:.4g} m/s, expected {expected:.4g}"


def test_the_fmpy_command_line_applies_a_preset(fmu_path, defaults, tmp_path):
    """The command-line equivalent of presets/README.md: --start-values name value ...
    (fmpy converts the strings to the variables' types)."""
    preset = load("fig_2_9")
    p = parameters(defaults, preset)
    x = -X_FRACTION * p["carriage.e_max"]
    pairs = [str(item) for key, value in preset["start_values"].items() for item in (key, value)]
    out = tmp_path / "fig_2_9.csv"
    cmd = [sys.executable, "-m", "fmpy.cli", "simulate", str(fmu_path), "--interface-type", "CoSimulation",
           "--stop-time", "0.2", "--output-interval", "1e-3",
           "--start-values", *pairs, "spool.position", str(x),
           "--output-variables", "rod.velocity", "pump.flow", "--output-file", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    result = read_csv(str(out))
    # N = 10 halves the flow of Table 2.1: the preset was applied.
    assert abs(result["pump.flow"][-1] / flow(p) - 1) < 0.01
    assert abs(result["rod.velocity"][-1] / (flow(p) / p["cylinder.area_a"]) - 1) < 0.02


# --- toe actuator: Table 2.1 -------------------------------------------------------------

# Thesis Table 2.1 in SI (Ps, r_tig, m_carr, Scarr, Emax, Vcarr, beta, C, rho, omega, Prp,
# N, Sp, load m, ScylA, ScylB, stroke).
TABLE_2_1 = {
    "valve.supply_pressure": 10e5,
    "valve.radius": 0.25e-2,
    "carriage.mass": 0.091,
    "carriage.area": 1.644e-4,
    "carriage.e_max": 0.05e-2,
    "carriage.volume": 0.0822e-6,
    "fluid.bulk_modulus": 800e6,
    "valve.discharge_coefficient": 0.62,
    "fluid.density": 850.0,
    "pump.speed": 3000 * 2 * math.pi / 60,
    "pump.supply_pressure": 1e6,
    "pump.pistons": 20,
    "pump.piston_area": 0.197e-4,
    "load.mass": 10.0,
    "cylinder.area_a": 4.7124e-4,
    "cylinder.area_b": 9.6211e-4,
    "cylinder.stroke": 0.58,
}


def test_the_toe_set_is_the_default_and_the_default_is_table_2_1(defaults):
    assert load("toe_table_2_1")["start_values"] == {}
    for key, value in TABLE_2_1.items():
        assert math.isclose(defaults[key], value, rel_tol=1e-12), f"{key}: {defaults[key]}, Table 2.1: {value}"
    # The free rod of Fig. 2.9 with Table 2.1: Q/ScylA = 3.97 cm/s.
    assert abs(flow(defaults) / defaults["cylinder.area_a"] - 0.0397) < 0.0001


# --- Fig. 2.9 ------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fig_2_9_run(make_module_slave, defaults):
    p = parameters(defaults, load("fig_2_9"))
    s = make_module_slave("fig_2_9_preset")
    outputs = ["rod.velocity", "cylinder.p_a", "cylinder.p_b", "pump.flow", "rod.force"]
    r = s.simulate(0.2, 1e-4, outputs, start_values={**load("fig_2_9")["start_values"],
                                                     "spool.position": -X_FRACTION * p["carriage.e_max"]})
    assert not s.errors(), s.log_text()
    return p, r


def test_fig_2_9_set_steady_speed_is_q_over_scyla(fig_2_9_run):
    p, r = fig_2_9_run
    w = r["time"] >= 0.15
    speed = np.mean(r["rod.velocity"][w])
    expected = flow(p) / p["cylinder.area_a"]  # leakage: 1e-13*0.44 bar, 2e-5 of Q
    assert abs(speed / expected - 1) < 0.02, f"{speed} vs {expected}"
    # That is 1.99 cm/s; the thesis reads about 2.2 cm/s off Fig. 2.9 (10 % more:
    # the averaged model is exactly Q/ScylA; the thesis' Simulink model is not).
    assert abs(expected - 0.0199) < 0.0001
    assert abs(speed / 0.022 - 1) < 0.12
    # Half the flow of Table 2.1 (N = 10 instead of 20): 0.56 l/min.
    assert abs(np.mean(r["pump.flow"][w]) * 6e4 - 0.561) < 0.01


def test_fig_2_9_set_residual_pressure_difference_is_0_45_bar(fig_2_9_run):
    p, r = fig_2_9_run
    w = r["time"] >= 0.15
    sa, sb = p["cylinder.area_a"], p["cylinder.area_b"]
    v = np.mean(r["rod.velocity"][w])
    pb_expected = vent_pressure(p, sb * v)
    dp_expected = pb_expected * (sb / sa - 1)  # pA*ScylA = pB*ScylB
    pa, pb = np.mean(r["cylinder.p_a"][w]), np.mean(r["cylinder.p_b"][w])
    assert abs(pb / pb_expected - 1) < 0.02
    assert abs((pa - pb) / dp_expected - 1) < 0.02
    # The thesis' 0.45 bar, which the vent radius was chosen for (0.99 mm rounds it to 0.44).
    assert abs((pa - pb) / 0.45e5 - 1) < 0.03, f"pA - pB = {(pa - pb) / 1e5:.3f} bar"


# --- scenarios with time-varying inputs -----------------------------------------------------

SCENARIO_OUTPUTS = [
    "rod.position", "rod.velocity", "cylinder.p_a", "cylinder.p_b", "pump.flow", "power.shaft",
    "accumulator.pressure", "accumulator.volume", "reservoir.volume", "carriage.eccentricity",
]


def run_phases(slave, start_values, phases, h=1e-4):
    """Initializes with `start_values`, then runs the phases (duration, spool(t), force(t),
    storage) in communication steps of h, t counted from each phase's start. Returns the
    outputs as arrays, with 'time' and 'phase' (the index of the phase of each sample; the
    initial sample belongs to phase 0) and the phase boundaries 'marks'."""
    slave.initialize(start_values)
    refs = slave.vrs(SCENARIO_OUTPUTS)
    rows, times, phase_of = [slave.fmu.getReal(refs)], [0.0], [0]
    t, marks = 0.0, [0.0]
    for k, (duration, spool, force, storage) in enumerate(phases):
        n = int(round(duration / h))
        t0 = t
        for i in range(n):
            inputs = (("spool.position", spool(t - t0)), ("load.force", force(t - t0)), ("storage.active", storage))
            for key, value in inputs:
                assert slave.set_value(key, value) == OK, slave.log_text()
            status = slave.do_step(t, h)
            assert status == OK, f"phase {k}, fmi2DoStep({t:.5f}, {h}) returned {status}:\n{slave.log_text()}"
            t += h
            rows.append(slave.fmu.getReal(refs))
            times.append(t)
            phase_of.append(k)
        marks.append(t)
    data = np.array(rows)
    out = {key: data[:, i] for i, key in enumerate(SCENARIO_OUTPUTS)}
    out.update(time=np.array(times), phase=np.array(phase_of), marks=marks)
    return out


def at(r, time):
    """Index of the sample at `time`."""
    return int(np.argmin(np.abs(r["time"] - time)))


# --- monopod leg actuator -----------------------------------------------------------------

# The hopping monopod the preset is sized for (presets/README.md).
MONOPOD = dict(
    body_mass=6.0,  # kg
    spring=3500.0,  # N/m, the leg spring in series with the actuator
    hop=0.06,  # m, apex height above touchdown
    push=0.005,  # m, the actuator's extension per hop at maximum compression (and retraction in flight)
    working_pressure=29e5 / 0.67,  # Pa: Rp at 29 bar supplies 67 % of it (Fig. 4.11)
)


def monopod_hop(m=MONOPOD):
    """Spring-mass stance and ballistic flight: (peak spring force with the push, stance
    time, flight time)."""
    omega = math.sqrt(m["spring"] / m["body_mass"])
    static = m["body_mass"] * G / m["spring"]
    touchdown = math.sqrt(2 * G * m["hop"])
    compression = static + math.hypot(static, touchdown / omega)
    return m["spring"] * (compression + m["push"]), math.pi / omega, 2 * touchdown / G


def test_monopod_preset_agrees_with_its_sizing(defaults):
    """A consistency check of presets/monopod_leg.ssv against the sizing arithmetic of
    presets/README.md (MONOPOD above): no FMU runs here. The runs below check that the FMU
    does what this arithmetic assumes (the push's speed and pressure, Rp's draw)."""
    p = parameters(defaults, load("monopod_leg"))
    m = MONOPOD
    peak, stance, flight = monopod_hop()
    a, b, q = p["cylinder.area_a"], p["cylinder.area_b"], flow(p)
    ramp = 4 * oil_column_period(p)
    # Force: at the working pressure the actuator out-pushes the spring at its peak.
    force = push_force(p, m["working_pressure"])
    assert force >= peak, f"{force:.1f} N at {m['working_pressure'] / 1e5:.1f} bar < the spring's {peak:.1f} N"
    assert force <= 1.1 * peak, "and is not oversized by more than 10 %"
    # Time: the push (with its ramps) fits in the compressed half of the stance; swinging
    # the spool over (held), the retraction and the storage of what the hop drew fit in the
    # flight (ramps of 4 oil-column periods, 8 for stopping the free foot).
    push_time = m["push"] / (q / a) + ramp
    assert push_time <= stance / 2, f"push {push_time * 1e3:.1f} ms, stance {stance * 1e3:.1f} ms"
    drawn = m["push"] * (a + b)  # Rp feeds the pump in both directions
    flight_work = ramp + (m["push"] / (q / b) + 1.5 * ramp) + (drawn / q + STORAGE_RAMP)
    assert flight_work <= flight, f"{flight_work * 1e3:.1f} ms of work in a {flight * 1e3:.1f} ms flight"
    # Rp: charged to 29 bar (Fig. 4.11; 67 % of the working pressure, which is defined by
    # it), a hop's draw keeps it at 28-29 bar (quasi-constant pressure as long as the fluid
    # volume is, Resume) ...
    p0 = p["pump.supply_pressure"]
    assert p0 == 29e5 and p0 >= p["accumulator.precharge_pressure"]
    v0 = accumulator_volume(p, p0)
    assert accumulator_pressure(p, v0 - drawn) >= 27.8e5
    # ... and, with no storage at all, would still feed the hops for several seconds.
    hops = v0 / drawn
    assert hops * (stance + flight) > 5.0, f"{hops:.1f} hops"
    # The stroke holds the push and retraction with room for the hop-height control.
    assert p["cylinder.stroke"] >= 4 * m["push"]


@pytest.fixture(scope="module")
def monopod_push(make_module_slave, defaults):
    """The push at maximum compression, from mid-stroke - 1.9 cm: the spring force rises with
    the spool's smootherstep to the working load (43.3 bar needed in chamber A), then holds
    for 60 ms."""
    preset = load("monopod_leg")
    p = parameters(defaults, preset)
    ramp = 4 * oil_column_period(p)
    x = -X_FRACTION * p["carriage.e_max"]
    force = push_force(p, MONOPOD["working_pressure"])
    phases = [(ramp, smootherstep(ramp, 0.0, x), smootherstep(ramp, 0.0, force), False),
              (0.06, const(x), const(force), False)]
    s = make_module_slave("monopod_push")
    r = run_phases(s, {**preset["start_values"], "cylinder.initial_position": -0.019}, phases)
    assert not s.errors(), s.log_text()
    return p, force, r


def test_monopod_push_runs_at_q_over_scyla_against_the_spring(monopod_push):
    p, force, r = monopod_push
    a, b = p["cylinder.area_a"], p["cylinder.area_b"]
    w = r["phase"] == 1
    w &= r["time"] >= r["marks"][1] + 0.01  # 3 oil-column periods after the ramp
    pa, pb = np.mean(r["cylinder.p_a"][w]), np.mean(r["cylinder.p_b"][w])
    speed = np.mean(r["rod.velocity"][w])
    expected = (flow(p) - p["cylinder.leakage_coefficient"] * (pa - pb)) / a
    assert abs(speed / expected - 1) < 0.02, f"{speed} vs {expected}"
    # Vent (2.41) on B and the force balance: pA*ScylA = F + pB*ScylB.
    assert abs(pb / vent_pressure(p, b * speed) - 1) < 0.03
    assert abs(pa / ((force + pb * b) / a) - 1) < 0.01
    assert abs(pa / MONOPOD["working_pressure"] - 1) < 0.01


def test_monopod_push_draws_rp_down_its_gas_law_and_the_shaft_adds_the_rest(monopod_push):
    p, force, r = monopod_push
    w = r["time"] >= r["marks"][1]
    q, pa, p_rp = r["pump.flow"][w], r["cylinder.p_a"][w], r["accumulator.pressure"][w]
    # The pump draws from Rp, so the shaft lifts the oil only from p_Rp to pA: Rp supplies
    # the share p_Rp/pA of the pressure. The shaft power is at least |Q|*(pA - p_Rp) (equal
    # for the ideal pump; the pump's losses add to it) and far below the |Q|*pA of lifting
    # from the atmosphere.
    share = p_rp / pa
    shaft = r["power.shaft"][w]
    assert np.all(shaft >= q * (pa - p_rp) * (1 - 1e-9))
    assert np.all(shaft < q * pa)
    # Rp follows its gas law as the pump draws from it ...
    vf = r["accumulator.volume"][w]
    assert np.allclose(p_rp, [accumulator_pressure(p, v) for v in vf], rtol=1e-9)
    # ... and what it gives is what the pump delivered (dVf/dt = -Q): Rp's pressure course is
    # the gas law of the pump's own flow, which neither the working pressure nor Rp's charge
    # fixes. Tolerance 1e-4 of the drawn volume: the trapezoidal rule on the 0.1 ms samples of
    # the flow, which is (2.9) of E and constant once E has settled on the held spool (0.1 %
    # of Rp's draw would be a leak or a makeup flow the bookkeeping misses).
    t = r["time"][w]
    pumped = np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(t))])
    given = vf[0] - vf
    assert given[-1] > 0
    assert np.max(np.abs(given - pumped)) < 1e-4 * given[-1], f"Rp gave {given[-1]:.4g} m3, the pump {pumped[-1]:.4g}"
    # Consistency, not a result: MONOPOD's working pressure is 29 bar / 0.67, so with Rp at
    # its charged 29 bar a share of 67 % at the start only says that the push built the
    # pressure it was sized for (also test_monopod_push_runs_at_q_over_scyla_against_the_spring).
    # Over the push Rp falls by the gas law: over the 5 mm push of a hop by 0.5 bar, 1.2 % of
    # the share; the 2 % tolerance covers that and the ramp's draw.
    first = slice(0, int(0.005 / 1e-4))
    assert abs(np.mean(share[first]) - 0.67) < 0.02, f"share {np.mean(share[first]):.3f}"
    p0 = p["pump.supply_pressure"]
    drop = p0 - accumulator_pressure(p, accumulator_volume(p, p0) - MONOPOD["push"] * p["cylinder.area_a"])
    assert drop / MONOPOD["working_pressure"] < 0.015


def liquid_content(p, pressure):
    """The model's liquid per unit volume at the gauge `pressure` (src/model/fluid.rs,
    Fluid::content): oil of bulk modulus beta with a volume fraction alpha of free air at
    atmospheric pressure, isothermal: (1 + p/beta)/(1 + alpha*p_atm/p_abs)."""
    beta, alpha, p_atm = p["fluid.bulk_modulus"], p["fluid.air_fraction"], p["fluid.atmospheric_pressure"]
    p_abs = np.maximum(np.asarray(pressure) + p_atm, 1e-9 * p_atm)
    return (1 + (p_abs - p_atm) / beta) / (1 + alpha * p_atm / p_abs)


def held_chambers_exchange_only_leakage(p, r, mask):
    """In storage mode the active distributor blocks both ports: the liquid of each chamber,
    V*h(p) at atmospheric density (2.26 in the model's mass-conserving form, with its
    cavitation law h), changes only by the leakage k*(pA - pB) from A to B. Returns the largest
    mismatch over `mask` (a contiguous run of samples) as a fraction of the volume that leaked
    (or of 1e-12 m3 if that is smaller)."""
    idx = np.nonzero(mask)[0]
    y, pa, pb, t = (r[key][idx] for key in ("rod.position", "cylinder.p_a", "cylinder.p_b", "time"))
    half, beta, k = p["cylinder.stroke"] / 2, p["fluid.bulk_modulus"], p["cylinder.leakage_coefficient"]
    content_a = (p["cylinder.dead_volume"] + p["cylinder.area_a"] * (half + y)) * liquid_content(p, pa)
    content_b = (p["cylinder.dead_volume"] + p["cylinder.area_b"] * (half - y)) * liquid_content(p, pb)
    leak = k * (pa - pb)
    leaked = np.concatenate([[0.0], np.cumsum(0.5 * (leak[1:] + leak[:-1]) * np.diff(t))])
    scale = max(np.max(np.abs(leaked)), 1e-12)
    mismatch_a = np.max(np.abs(content_a - content_a[0] + leaked))
    mismatch_b = np.max(np.abs(content_b - content_b[0] - leaked))
    return max(mismatch_a, mismatch_b) / scale


@pytest.fixture(scope="module")
def monopod_cycle(make_module_slave, defaults):
    """One hop of the actuator, from mid-stroke: push 5 mm against the spring (A fed), slow
    down under the spring force to the hold flow (the pump feeds only the leakage), the
    spring unloads as the foot leaves the ground; in flight the actuator is held (storage
    mode) while the spool swings to the other side, retracts 5 mm (B fed, free foot: in
    free fall the foot weighs nothing relative to the body), stops, and the storage mode
    puts back into Rp what the hop drew. Commands are smootherstep ramps of 4 oil-column
    periods (8 for the stop of the free foot and the unloading). The storage time is the
    volume Rp lost, measured in a first run, over the pump flow (2.9)."""
    preset = load("monopod_leg")
    p = parameters(defaults, preset)
    a, b, q = p["cylinder.area_a"], p["cylinder.area_b"], flow(p)
    e_max = p["carriage.e_max"]
    ramp = 4 * oil_column_period(p)
    x = X_FRACTION * e_max
    force = push_force(p, MONOPOD["working_pressure"])
    x_hold = p["cylinder.leakage_coefficient"] * (force / a) / (flow(p, 1.0) / e_max)
    x_small = 0.02 * x
    d = MONOPOD["push"]
    hop = [
        (ramp, smootherstep(ramp, 0.0, -x), smootherstep(ramp, 0.0, force), False),  # 0 push
        (d / (q / a) - ramp, const(-x), const(force), False),  # 1 (the ramps and this: 5 mm)
        (ramp, smootherstep(ramp, -x, -x_hold), const(force), False),  # 2 stop under the spring
        (2 * ramp, const(-x_hold), smootherstep(2 * ramp, force, 0.0), False),  # 3 take-off
        (ramp, smootherstep(ramp, -x_hold, x_small), const(0.0), True),  # 4 held, spool over
        (ramp, smootherstep(ramp, x_small, x), const(0.0), False),  # 5 retract
        (d / (q / b) - 1.5 * ramp, const(x), const(0.0), False),  # 6 (5 mm with 5 and 7)
        (2 * ramp, smootherstep(2 * ramp, x, 0.0), const(0.0), False),  # 7 stop the foot
    ]
    s = make_module_slave("monopod_hop")
    first = run_phases(s, preset["start_values"], hop)
    assert not s.errors(), s.log_text()
    s.free()
    drawn = first["accumulator.volume"][0] - first["accumulator.volume"][-1]
    hold = drawn / q - STORAGE_RAMP  # the two ramps of the storage phase count half each
    storage = [
        (STORAGE_RAMP, smootherstep(STORAGE_RAMP, 0.0, x), const(0.0), True),
        (hold, const(x), const(0.0), True),
        (STORAGE_RAMP, smootherstep(STORAGE_RAMP, x, 0.0), const(0.0), True),
        (0.005, const(0.0), const(0.0), True),
    ]
    s = make_module_slave("monopod_hop_and_storage")
    r = run_phases(s, preset["start_values"], hop + storage)
    assert not s.errors(), s.log_text()
    return p, drawn, len(hop), r


def test_monopod_hop_draws_what_push_and_retraction_sweep(monopod_cycle):
    p, drawn, n_hop, r = monopod_cycle
    a, b = p["cylinder.area_a"], p["cylinder.area_b"]
    y = r["rod.position"]
    push_end, retract_start, end = (at(r, r["marks"][i]) for i in (3, 5, n_hop))
    # The push went 5 mm out (the carriage's lag and the oil compressed to 43 bar: 0.2 mm),
    # the retraction brought it back.
    assert abs(y[push_end] - y[0] - MONOPOD["push"]) < 0.2e-3
    assert abs(y[end] - y[0]) < 0.3e-3
    # No chamber below vacuum through the hop.
    for key in ("cylinder.p_a", "cylinder.p_b"):
        assert np.min(r[key]) > -p["fluid.atmospheric_pressure"], key
    # The pump took from Rp what the chambers swept, ScylA*push + ScylB*retraction, plus the
    # leakage and the oil compressed to 43 bar (1-2 % here).
    swept = a * (y[retract_start] - y[0]) + b * (y[retract_start] - y[end])
    assert abs(drawn / swept - 1) < 0.03, f"{drawn:.4e} m3 vs {swept:.4e} m3"
    # Rp stays at 28-29 bar through the hop ("quasi-constant"), as the gas law says.
    v0 = r["accumulator.volume"][0]
    assert math.isclose(np.min(r["accumulator.pressure"]), accumulator_pressure(p, v0 - drawn), rel_tol=1e-6)
    assert np.min(r["accumulator.pressure"]) > 27.8e5


def test_monopod_storage_in_flight_recharges_rp_to_29_bar(monopod_cycle):
    p, drawn, n_hop, r = monopod_cycle
    end = at(r, r["marks"][-1])
    # The cylinder is held while the pump charges Rp from Ratm: only the leakage moves
    # fluid between its chambers.
    storing = r["phase"] >= n_hop
    assert held_chambers_exchange_only_leakage(p, r, storing) < 0.02
    assert np.ptp(r["rod.position"][storing]) < 0.01e-3
    # Back to the charged state: the volume (to the carriage's sub-millisecond lag and the
    # 0.1 ms sampling of the ramps: 0.5 %) and so the pressure.
    v0 = r["accumulator.volume"][0]
    assert abs(r["accumulator.volume"][end] - v0) < 0.005 * drawn
    assert abs(r["accumulator.pressure"][end] - 29e5) < 0.05e5
    # Fluid went from Ratm back to Rp: what the hop vented to Ratm, it takes back.
    assert abs(r["reservoir.volume"][end] - r["reservoir.volume"][0]) < 0.03 * drawn
    # And the flight's work (spool over, retraction, storage) fits in the flight of the hop.
    _, _, flight = monopod_hop()
    flight_work = r["marks"][-2] - r["marks"][4]
    assert flight_work < flight, f"{flight_work * 1e3:.1f} ms of flight work, {flight * 1e3:.1f} ms flight"


# --- biped knee actuator --------------------------------------------------------------------

# The knee of the ~1 m planar biped the preset is sized for (presets/README.md).
KNEE = dict(
    shank_mass=0.7, shank_length=0.25, shank_com=0.11,  # kg, m, m from the knee
    foot_mass=0.3, foot_distance=0.27,  # kg, m from the knee
    lever=0.03,  # m, moment arm of the rod about the knee
    knee_range=math.radians(70),  # full range: the stroke
    swing_angle=math.radians(60),  # flexion, then extension, in the swing
    flexion_time=0.25, extension_time=0.27, stance_time=0.78,  # s
    shank_angle=math.radians(40),  # largest shank angle from the vertical in the swing
    working_pressure=42e5,  # Pa, the rated pressure; Rp at 28 bar supplies 67 % of it
    rp_pressure=28e5,  # Pa, Fig. 4.18
)


def knee_inertia(k=KNEE):
    shank = k["shank_mass"] * (k["shank_com"] ** 2 + k["shank_length"] ** 2 / 12)
    return shank + k["foot_mass"] * k["foot_distance"] ** 2


def test_knee_preset_agrees_with_its_sizing(defaults):
    """A consistency check of presets/biped_knee.ssv against the sizing arithmetic of
    presets/README.md (KNEE above): no FMU runs here; knee_cycle below runs it."""
    p = parameters(defaults, load("biped_knee"))
    k = KNEE
    a, b, q, r = p["cylinder.area_a"], p["cylinder.area_b"], flow(p), k["lever"]
    inertia = knee_inertia()
    # The rod carries the shank's inertia through the lever: m = I/r^2.
    assert abs(p["load.mass"] / (inertia / r**2) - 1) < 0.01
    # Flexion (chamber A, +Y) lifts and accelerates the shank: a smootherstep of 60 degrees
    # in 0.25 s peaks at 5.77*angle/T^2 = 97 rad/s2; gravity adds at most (sum m*l)*g*sin.
    alpha = 10 / math.sqrt(3) * k["swing_angle"] / k["flexion_time"] ** 2
    moment = k["shank_mass"] * k["shank_com"] + k["foot_mass"] * k["foot_distance"]
    gravity = moment * G * math.sin(k["shank_angle"])
    torque = inertia * alpha + gravity
    speed_needed = 1.875 * k["swing_angle"] / k["flexion_time"]  # peak of the smootherstep
    fraction = speed_needed * r / (q / a) * X_FRACTION  # eccentricity fraction for that speed
    capability = push_force(p, k["working_pressure"], fraction) * r
    assert capability >= torque, f"{capability:.2f} N.m at {k['working_pressure'] / 1e5} bar < {torque:.2f}"
    assert capability <= 1.25 * torque, "and is not oversized by more than 25 %"
    # Speeds at full eccentricity: flexion through A, extension through the larger B.
    assert (q / a) / r >= speed_needed
    assert (q / b) / r >= 1.875 * k["swing_angle"] / k["extension_time"]
    # The stroke spans the knee's range.
    assert k["knee_range"] * r <= p["cylinder.stroke"]
    # Storage: the stance (knee blocked) puts back what the swing drew, both directions.
    drawn = k["swing_angle"] * r * (a + b)
    assert drawn / q + STORAGE_RAMP <= k["stance_time"] / 2
    # Rp charged to 28 bar (Fig. 4.18), 2/3 of the rated pressure; over a swing it stays
    # above the precharge (the gas law) and above half the rated pressure.
    p0 = p["pump.supply_pressure"]
    assert p0 == k["rp_pressure"]
    after_swing = accumulator_pressure(p, accumulator_volume(p, p0) - drawn)
    assert p["accumulator.precharge_pressure"] < after_swing and after_swing > 0.5 * k["working_pressure"]


@pytest.fixture(scope="module")
def knee_cycle(make_module_slave, defaults):
    """Swing then stance, from mid-stroke - 1.9 cm: the knee flexes (chamber A fed at the
    swing's speed) against the rated load, 42 bar in A; it stops under that load, the
    pump holding it against the leakage; at heel strike the knee lock takes the load (a
    blocked asymmetric cylinder cannot hold it by itself: its internal leakage would pull
    chamber B below vacuum) and the storage mode blocks the cylinder; in the stance the
    pump puts back into Rp what the swing took. Ramps: 0.1 s up (the load keeps A far
    above vacuum), 0.2 s down (the load decelerates the 38 kg at up to 4.3 m/s2; the ramp
    asks for at most half)."""
    preset = load("biped_knee")
    p = parameters(defaults, preset)
    a, b = p["cylinder.area_a"], p["cylinder.area_b"]
    e_max, k_leak = p["carriage.e_max"], p["cylinder.leakage_coefficient"]
    fraction = 0.4 * X_FRACTION
    x = fraction * e_max
    force = push_force(p, KNEE["working_pressure"], fraction)
    # The pump holds the loaded rod at rest by feeding the leakage k*pA, pA = F/ScylA.
    x_hold = k_leak * (force / a) / (flow(p, 1.0) / e_max)
    up, down = 0.1, 0.2
    swing = [
        (up, smootherstep(up, 0.0, -x), smootherstep(up, 0.0, force), False),
        (0.03, const(-x), const(force), False),
        (down, smootherstep(down, -x, -x_hold), const(force), False),
        (0.1, const(-x_hold), const(force), False),
        # Heel strike: the knee lock takes the load, the hold flow follows the leakage down.
        (0.2, smootherstep(0.2, -x_hold, 0.0), smootherstep(0.2, force, 0.0), False),
    ]
    start = {**preset["start_values"], "cylinder.initial_position": -0.019}
    s = make_module_slave("knee_swing")
    first = run_phases(s, start, swing)
    assert not s.errors(), s.log_text()
    s.free()
    drawn = first["accumulator.volume"][0] - first["accumulator.volume"][-1]
    ramp = STORAGE_RAMP
    xs = X_FRACTION * e_max
    stance = [
        (ramp, smootherstep(ramp, 0.0, -xs), const(0.0), True),
        (drawn / flow(p) - ramp, const(-xs), const(0.0), True),
        (ramp, smootherstep(ramp, -xs, 0.0), const(0.0), True),
        (0.005, const(0.0), const(0.0), True),
    ]
    s = make_module_slave("knee_swing_and_stance")
    r = run_phases(s, start, swing + stance)
    assert not s.errors(), s.log_text()
    return p, force, drawn, len(swing), r


def test_knee_swing_builds_its_42_bar_and_the_shaft_adds_only_what_rp_does_not(knee_cycle):
    p, force, drawn, n_swing, r = knee_cycle
    a, b = p["cylinder.area_a"], p["cylinder.area_b"]
    # The 30 ms at the swing's speed: the force balance and the share.
    w = r["phase"] == 1
    pa, pb = np.mean(r["cylinder.p_a"][w]), np.mean(r["cylinder.p_b"][w])
    # pA*ScylA = F + pB*ScylB + m*Y''; the oil column (36 ms) still rings a little after
    # the 0.1 s ramp: 3 % on the mean over 30 ms.
    assert abs(pa / ((force + pb * b) / a) - 1) < 0.03, f"pA = {pa / 1e5:.2f} bar"
    q, pa, p_rp = r["pump.flow"][w], r["cylinder.p_a"][w], r["accumulator.pressure"][w]
    share = p_rp / pa
    assert np.all(r["power.shaft"][w] >= q * (pa - p_rp) * (1 - 1e-9))
    # Consistency, not a result: KNEE's rated 42 bar is 28 bar / 0.67, so the share only says
    # the swing built that pressure. Rp has given the ramp's ScylA*Y' already (0.9 bar less):
    # about 65 %.
    assert abs(np.mean(share) - 0.67) < 0.04, f"share {np.mean(share):.3f}"
    # At the swing's speed the needed pressure is above Rp's: the pump adds pressure (the
    # passive distributor of 2.6.3.1 needs that to switch the right way; while the load
    # decelerates the rod it falls below, which only the ideal distributor tolerates).
    assert np.all(r["cylinder.p_a"][w] > r["accumulator.pressure"][w])


def test_knee_is_held_in_stance_and_storage_recharges_rp(knee_cycle):
    p, force, drawn, n_swing, r = knee_cycle
    # Stopped under the load: the hold flow balances the leakage, the rod rests.
    settle = r["phase"] == 3
    assert np.max(np.abs(r["rod.velocity"][settle])) < 1e-3
    # As the lock takes the load, chamber A's oil relaxes from 42 bar: the rod gives
    # V_A*pA/(beta*ScylA) = 0.2 mm (0.4 degree of knee).
    y = r["rod.position"]
    i0, i1 = at(r, r["marks"][n_swing - 1]), at(r, r["marks"][n_swing])
    va = p["cylinder.dead_volume"] + p["cylinder.area_a"] * (p["cylinder.stroke"] / 2 + y[i0])
    relax = va * r["cylinder.p_a"][i0] / (p["fluid.bulk_modulus"] * p["cylinder.area_a"])
    assert abs((y[i1] - y[i0]) / relax - 1) < 0.25, f"{(y[i1] - y[i0]) * 1e3:.3f} mm vs {relax * 1e3:.3f} mm"
    # Blocked in the stance (storage mode): only the leakage moves fluid between the
    # chambers, and the rod stays put.
    stance = r["phase"] >= n_swing
    assert held_chambers_exchange_only_leakage(p, r, stance) < 0.02
    assert np.ptp(y[stance]) < 0.01e-3
    for key in ("cylinder.p_a", "cylinder.p_b"):
        assert np.min(r[key]) > -p["fluid.atmospheric_pressure"], key
    # The swing drew from Rp what chamber A swept, ScylA times the flexion stroke, plus
    # what leaked to B (k*pA, 4 % here: the pump feeds it while it holds the load) and the
    # oil compressed to 42 bar (2.26).
    swing = r["phase"] < n_swing - 1
    i_end = at(r, r["marks"][n_swing - 1])
    t, pa, pb = r["time"][swing], r["cylinder.p_a"][swing], r["cylinder.p_b"][swing]
    leak = p["cylinder.leakage_coefficient"] * (pa - pb)
    leaked = np.sum(0.5 * (leak[1:] + leak[:-1]) * np.diff(t))
    va = p["cylinder.dead_volume"] + p["cylinder.area_a"] * (p["cylinder.stroke"] / 2 + y[i_end])
    compressed = va * r["cylinder.p_a"][i_end] / p["fluid.bulk_modulus"]
    expected = p["cylinder.area_a"] * (y[i_end] - y[0]) + leaked + compressed
    assert abs(drawn / expected - 1) < 0.01, f"{drawn:.4e} m3 vs {expected:.4e} m3"
    # The stance puts it back, to the charged 28 bar, in a fraction of the 0.78 s stance.
    end = at(r, r["marks"][-1])
    assert abs(r["accumulator.volume"][end] - r["accumulator.volume"][0]) < 0.005 * drawn
    assert abs(r["accumulator.pressure"][end] - KNEE["rp_pressure"]) < 0.05e5
    storage_time = r["marks"][-2] - r["marks"][n_swing]
    assert storage_time < KNEE["stance_time"] / 2
    # During the charge the pump lifts the oil from Ratm to p_Rp: at least |Q|*p_Rp.
    charging = (r["phase"] == n_swing + 1)
    lift = r["pump.flow"][charging] * r["accumulator.pressure"][charging]
    assert np.all(r["power.shaft"][charging] >= lift * (1 - 1e-9))
