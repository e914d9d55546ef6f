"""The hopping monopod in MuJoCo (examples/mujoco/hop.py): the IEHA FMU in kinematic mode
drives the rod joint of an MJCF model at a 1 ms coupling step, under the monopod FMU's hop
controller. Short runs (three or four hops): MuJoCo's ground is the monopod FMU's, the foot
leaves the ground and lands, the hops are sustained, the energy balance closes, and the run
agrees with the monopod FMU's co-simulation (examples/monopod.py) to the tolerances
docs/examples.md states.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples" / "mujoco"))
import hop  # noqa: E402
import hop_controller  # noqa: E402

HORIZON = 1.2  # s: three hops of 0.39 s


@pytest.fixture(scope="module")
def runs(fmu_path, monopod_fmu):
    out = {}
    for mode in ("passive", "storage"):
        out[mode] = hop.simulate(fmu_path, monopod_fmu, mode, HORIZON), hop.reference.simulate(fmu_path, monopod_fmu,
                                                                                               mode, HORIZON)
    return out


def test_the_ground_is_the_monopod_fmus():
    # The robot at rest on the ground: MuJoCo's contact, with the pair's solref, carries the
    # weight at the monopod FMU's 20 kN/m (to 2 %: the solver's regularisation is calibrated,
    # not exact).
    import mujoco

    model = hop.load_model()
    data = mujoco.MjData(model)
    data.qpos[model.joint("body_z").qposadr[0]] = 0.27
    mujoco.mj_step(model, data, nstep=60000)  # 6 s: the bounce on the ground has died out
    rows = [i for i in range(data.nefc) if data.efc_type[i] == int(mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS)]
    assert len(rows) == 1
    stiffness = data.efc_force[rows[0]] / -data.efc_pos[rows[0]]
    assert data.efc_force[rows[0]] == pytest.approx(6.0 * 9.81, rel=2e-3)
    assert stiffness == pytest.approx(20000.0, rel=0.02)


def test_the_foot_leaves_the_ground_and_lands(runs):
    r, _ = runs["storage"]
    contact = r["contact.active"] > 0.5
    takeoffs = np.count_nonzero(contact[:-1] & ~contact[1:])
    touchdowns = np.count_nonzero(~contact[:-1] & contact[1:])
    assert takeoffs >= 2 and touchdowns >= 3, (takeoffs, touchdowns)
    # The push sustains the hops (passive ones lose 1.4 cm a hop): each apex more than 5 cm
    # above touchdown, none below the last by more than 3 mm.
    apex = hop.summary(r)["apex"]
    assert len(apex) >= 3 and np.all(apex > 0.05), apex
    assert np.all(np.diff(apex) > -0.003), apex
    # Rp recharged in flight: back above 29 bar after each hop.
    assert r["accumulator.pressure"].max() > 29.1e5


def test_the_controller_runs_the_monopod_fmus_phases(runs):
    # The same phases in the same order as the monopod FMU's controller in its run.
    r, ref = runs["storage"]

    def sequence(phases):
        p = phases.astype(int)
        return [int(x) for i, x in enumerate(p) if i == 0 or x != p[i - 1]]

    expected = [hop_controller.FLIGHT, hop_controller.STANCE_DOWN, hop_controller.PUSH, hop_controller.HOLD,
                hop_controller.SPOOL_OVER, hop_controller.RETRACT, hop_controller.IDLE, hop_controller.CHARGE,
                hop_controller.IDLE, hop_controller.STANCE_DOWN]
    assert sequence(r["controller.phase"])[:10] == expected
    assert sequence(ref["controller.phase"])[:10] == expected


@pytest.mark.parametrize("mode", ["passive", "storage"])
def test_the_energy_balance_closes(runs, fmu_path, mode):
    # shaft = work on MuJoCo's rod joint + dissipated + stored (Rp's gas, the chambers' oil),
    # to the tolerance of tests/long_run.rs: (p_max/(2 beta) + 1e-4) of the shaft's
    # throughput, or 0.02 J in the passive run, whose shaft does no work (the FMU's
    # dissipation and the joint's work, each near 0.1 J, must then cancel).
    r, _ = runs[mode]
    e = hop.energy_balance(r, fmu_path)
    tolerance = max(e["tolerance"], 0.02)
    assert abs(e["residual"]) < tolerance, e
    if mode == "storage":
        # Not trivially: the joint's work and Rp's gas energy each exceed the tolerance.
        assert e["joint"] > 10 * tolerance and abs(e["gas"]) > tolerance, e
        # The exchange is consistent: MuJoCo's work on the joint is the FMU's on its rod
        # (trapezoidal at the coupling points) to the same tolerance.
        assert abs(e["joint"] - e["fmu_rod_work"]) < tolerance, e


def test_the_passive_hops_agree_with_the_monopod_fmu(runs):
    # The held actuator: only the ground, the spring and the oil column act. Apexes within
    # 1 mm (measured 0.6 mm: the ground's contact model, the 50 g foot), the period within
    # 1 % (measured 0.7 %).
    r, ref = runs["passive"]
    a, b = hop.summary(r), hop.summary(ref)
    n = min(len(a["apex"]), len(b["apex"]))
    assert n >= 3
    assert np.max(np.abs(a["apex"][:n] - b["apex"][:n])) < 1e-3, (a["apex"], b["apex"])
    assert a["period"] == pytest.approx(b["period"], rel=0.01)


def test_the_storage_hops_agree_with_the_monopod_fmu(runs):
    # The first apex within 3 mm (measured 2.0 mm), the first three within 7 mm (measured
    # 5.5 mm: MuJoCo's rod feels its weight and the body's acceleration, the monopod FMU's
    # does not, and its push does 9-12 % less work), the period within 3 % (measured
    # 1.5 % over these hops).
    r, ref = runs["storage"]
    a, b = hop.summary(r), hop.summary(ref)
    assert len(a["apex"]) >= 3 and len(b["apex"]) >= 3
    assert abs(a["apex"][0] - b["apex"][0]) < 3e-3, (a["apex"], b["apex"])
    assert np.max(np.abs(a["apex"][:3] - b["apex"][:3])) < 7e-3, (a["apex"], b["apex"])
    assert a["period"] == pytest.approx(b["period"], rel=0.03)
