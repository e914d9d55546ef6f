"""The monopod FMU (fmus/monopod) on its own: a valid FMU, and the mechanics its equations
say, with the rod held (inputs at 0) and the controller passive.

- Free flight: velocity Verlet is exact for a constant acceleration, so the body follows
  h0 + v0 t - g t^2/2 to rounding, with no spring force, until the free leg touches down.
- Static equilibrium: the body settles on the leg spring in series with the ground spring,
  compressed by M g / k_total with 1/k_total = 1/k + 1/k_c, and the spring carries M g.
- The contact is unilateral (the ground only pushes), and the ground's damper and the
  foot's exact integration never create energy.
"""

import math

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

OUT = ["body.height", "body.velocity", "spring.force", "spring.length", "contact.force", "contact.penetration",
       "contact.active", "energy.mechanical", "foot.height", "spool.position", "storage.active"]


@pytest.fixture(scope="module")
def start(monopod_fmu):
    """Start values of the parameters, as the packaged XML declares them."""
    md = read_model_description(str(monopod_fmu))
    return {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}


def run(monopod_fmu, stop_time, interval=1e-3, **start_values):
    return simulate_fmu(str(monopod_fmu), stop_time=stop_time, output_interval=interval,
                        start_values={"controller.mode": 0, **start_values}, output=OUT)


def test_validate_fmu_finds_no_problem(monopod_fmu):
    problems = validate_fmu(str(monopod_fmu))
    assert problems == [], "validate_fmu: " + "\n".join(problems)


def test_only_the_generic_layer_is_inside(monopod_fmu, tmp_path):
    """The binary exports the FMI functions and carries none of the IEHA's model: the layer
    needs nothing hydraulic (its variable names would be in the binary otherwise)."""
    import zipfile

    with zipfile.ZipFile(monopod_fmu) as z:
        binary = z.read("binaries/linux64/monopod.so")
    assert b"fmi2DoStep" in binary
    for name in (b"cylinder.area_a", b"accumulator.gas_volume", b"pump.pistons"):
        assert name not in binary, name


@pytest.mark.parametrize("v0", [0.0, 0.8])
def test_free_flight_is_ballistic(monopod_fmu, start, v0):
    h0, g = 0.5, start["gravity"]
    touchdown = start["leg.rest_length"] + start["leg.offset"]
    # Time to the touchdown height, h0 + v0 t - g t^2/2 = touchdown.
    t_td = (v0 + math.sqrt(v0 * v0 + 2 * g * (h0 - touchdown))) / g
    r = run(monopod_fmu, 0.9 * t_td, **{"body.initial_height": h0, "body.initial_velocity": v0})
    t = r["time"]
    assert np.max(np.abs(r["body.height"] - (h0 + v0 * t - g * t * t / 2))) < 1e-12
    assert np.max(np.abs(r["body.velocity"] - (v0 - g * t))) < 1e-12
    assert np.all(r["spring.force"] == 0) and not np.any(r["contact.active"])
    assert np.allclose(r["spring.length"], start["leg.rest_length"], rtol=0, atol=1e-15)
    # The foot hangs at the free leg's length below the body.
    assert np.allclose(r["foot.height"], r["body.height"] - touchdown, rtol=0, atol=1e-12)
    # And it does touch down once the leg reaches the ground.
    r = run(monopod_fmu, 1.1 * t_td, **{"body.initial_height": h0, "body.initial_velocity": v0})
    assert r["contact.active"][-1] and r["spring.force"][-1] > 0


@pytest.mark.parametrize("contact", [{}, {"contact.stiffness": 1e4, "contact.damping": 400.0, "leg.stiffness": 5000.0}])
def test_static_equilibrium_compresses_by_m_g_over_k_total(monopod_fmu, start, contact):
    p = {**start, **contact}
    touchdown = p["leg.rest_length"] + p["leg.offset"]
    # Released at rest with the leg just touching: it oscillates on the springs, the
    # ground's damper settles it.
    r = run(monopod_fmu, 8.0, 1e-2, **{"body.initial_height": touchdown, **contact})
    m, g, k, kc = p["body.mass"], p["gravity"], p["leg.stiffness"], p["contact.stiffness"]
    k_total = 1 / (1 / k + 1 / kc)
    compression = touchdown - r["body.height"][-1]
    assert abs(compression / (m * g / k_total) - 1) < 2e-3, f"{compression} vs {m * g / k_total}"
    assert abs(r["spring.force"][-1] / (m * g) - 1) < 2e-3
    # The ground carries its share: penetration M g / k_c; the leg spring the rest.
    assert abs(r["contact.penetration"][-1] / (m * g / kc) - 1) < 2e-3
    assert abs((p["leg.rest_length"] - r["spring.length"][-1]) / (m * g / k) - 1) < 2e-3
    # On the way it really moved (the check is not the initial state's).
    assert np.max(compression - (touchdown - r["body.height"])) > 0.5 * compression


def test_contact_is_unilateral_and_dissipative(monopod_fmu, start):
    """Drops from 6 cm and bounces on the held leg: the ground only pushes, the foot is
    massless (contact force = spring force), and the mechanical energy never rises (the
    ground's damper only takes; Verlet's O(h^2) energy error bounds the wiggle)."""
    r = run(monopod_fmu, 3.0, 1e-4)
    assert np.min(r["contact.force"]) >= 0
    assert np.array_equal(r["contact.force"], r["spring.force"])
    assert np.max(r["foot.height"][r["contact.active"]]) <= 0
    e = r["energy.mechanical"]
    assert np.max(np.diff(e)) < 1e-6 * e[0]
    # Most of the 6 cm drop's energy is gone after 3 s.
    m, g = start["body.mass"], start["gravity"]
    assert e[0] - e[-1] > 0.5 * m * g * 0.06
    # It bounced (several touchdowns), and lost energy at each contact.
    touchdowns = np.count_nonzero(np.diff(r["contact.active"].astype(int)) == 1)
    assert touchdowns >= 3


def test_passive_controller_holds_the_actuator(monopod_fmu):
    r = run(monopod_fmu, 0.5)
    assert np.all(r["storage.active"]) and np.all(r["spool.position"] == 0)


def test_fmu_manipulation_toolbox_check_passes(monopod_fmu, tmp_path):
    """`fmutool -check`, as test_validation.py runs it on the IEHA FMU."""
    import re
    import subprocess
    import sys
    from pathlib import Path

    fmutool = Path(sys.executable).with_name("fmutool")
    copy = tmp_path / "monopod.fmu"
    copy.write_bytes(monopod_fmu.read_bytes())
    run = subprocess.run([str(fmutool), "-input", str(copy), "-check"], capture_output=True, text=True, timeout=120)
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    assert "seems to be compliant with FMI-2.0" in log, log
    assert "No semantic error against the FMI-2 standard" in log, log
    assert [line for line in log.splitlines() if re.match(r"^(ERROR|WARNING)\b", line)] == [], log


def test_serialized_state_continues_bit_for_bit(monopod_fmu):
    """The FMU state holds the mechanics and the controller (phase, ramp, push origin): a
    state serialized mid-stance and restored into a fresh instance continues exactly."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(monopod_fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(monopod_fmu))
    reals = [vr[k] for k in ("body.height", "body.velocity", "spring.force", "spool.position")]

    def new():
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="monopod", instanceName="m")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.setInteger([vr["controller.mode"]], [1])
        s.exitInitializationMode()
        return s

    def advance(s, t0, n, rod_velocity):
        out = []
        for i in range(n):
            # A rod that moves, so the push and its ramps happen.
            s.setReal([vr["rod.velocity"], vr["rod.position"]], [rod_velocity, rod_velocity * i * 1e-3])
            s.doStep(t0 + i * 1e-3, 1e-3)
            out.append(s.getReal(reals) + s.getInteger([vr["controller.phase"]]))
        return np.array(out)

    a = new()
    advance(a, 0.0, 200, 0.0)
    blob = a.serializeFMUstate(a.getFMUstate())
    first = advance(a, 0.2, 150, 0.3)
    b = new()
    b.setFMUstate(b.deSerializeFMUstate(blob))
    second = advance(b, 0.2, 150, 0.3)
    assert np.array_equal(first, second)
    assert len(set(first[:, -1])) >= 2, "the controller changed phase in the continued run"
    for s in (a, b):
        s.terminate()
        s.freeInstance()


def test_undamped_ground_is_a_series_spring_and_keeps_the_energy(monopod_fmu, start):
    """contact.damping = 0, the stiff limit of the foot's equation (lambda = infinite): the
    ground is a spring in series with the leg, k_c p = k d at every instant, and nothing
    dissipates: the hops neither die nor grow (Verlet's energy error stays O(h^2), no drift)."""
    r = run(monopod_fmu, 3.0, 1e-3, **{"contact.damping": 0.0})
    kc = start["contact.stiffness"]
    on = r["contact.active"]
    assert np.count_nonzero(np.diff(on.astype(int)) == 1) >= 5
    assert np.allclose(kc * r["contact.penetration"][on], r["spring.force"][on], rtol=1e-9, atol=1e-9)
    assert np.all(r["contact.penetration"][~on] == 0)
    e = r["energy.mechanical"]
    # Measured 2.3e-7 of it at h = 0.1 ms, 8.8e-7 at 0.2 ms: second order, bounded.
    assert np.max(np.abs(e - e[0])) < 2e-6 * e[0], np.max(np.abs(e - e[0]))
