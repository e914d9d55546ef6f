"""The biped's knee in MuJoCo (examples/mujoco/knee.py): the IEHA FMU in kinematic mode
drives the knee hinge of an MJCF shank through the slider-crank at a 1 ms coupling step,
over one gait cycle of examples/biped_knee.py (a swing with a knee strike, a stance locked
in storage mode). It tracks the gait, locks, recharges Rp, closes the energy balance, and
agrees with biped_knee.py's own host, which integrates the shank by hand.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT / "examples" / "mujoco"), str(ROOT / "examples")]
import biped_knee  # noqa: E402
import hop  # noqa: E402
import knee  # noqa: E402


@pytest.fixture(scope="module")
def runs(fmu_path):
    r, start = knee.simulate(fmu_path, cycles=1)
    return r, start, biped_knee.run(fmu_path, cycles=1)


def test_the_swing_tracks_the_gait_and_the_strike_locks_the_knee(runs):
    r, _, _ = runs
    s = knee.summary(r)
    # biped_knee.py's own test asks 1 degree (measured here 0.39); the peak is its 60.
    assert math.degrees(s["tracking"]) < 1.0, s
    assert math.degrees(s["peak"]) == pytest.approx(60.0, abs=1.0)
    assert s["strikes"] == 1
    # The knee stays at full extension through the stance (the lock, the extension stop and
    # gravity hold it). The strike runs into the soft stop (measured 0.27 degree); 20 ms
    # later it is within 0.01 degree.
    stance = np.nonzero(r["stance"] > 0.5)[0]
    assert len(stance) > 700
    assert np.max(np.abs(r["angle"][stance])) < math.radians(0.5)
    assert np.max(np.abs(r["angle"][stance[20:]])) < math.radians(0.01)


def test_the_stance_recharges_rp(runs):
    r, _, _ = runs
    s = knee.summary(r)
    # The swing draws Rp down (to 23.9 bar), the storage mode puts it back to its 28 bar
    # (biped_knee.py's tolerance: 0.05 bar).
    assert s["rp_min"] < 25e5
    assert s["rp_end"] == pytest.approx(s["rp_start"], abs=0.05e5)


def test_the_energy_balance_closes(runs, fmu_path):
    r, start, _ = runs
    e = hop.energy_balance(r, fmu_path, start)
    assert abs(e["residual"]) < e["tolerance"], e
    assert abs(e["joint"]) > 10 * e["tolerance"], e


def test_it_agrees_with_biped_knee_py(runs):
    # The same FMU, preset, gait and spool law; MuJoCo's shank against biped_knee.py's
    # semi-implicit Euler with the force held. The strike in the same 1 ms step, the angle
    # within 0.5 degree over the cycle (measured 0.27), the shaft energy within 5 %
    # (measured 1.7 % over two cycles).
    r, _, b = runs
    strikes = [x["time"][np.nonzero(np.diff(np.asarray(x["stance"], dtype=float)) > 0.5)[0] + 1] for x in (r, b)]
    assert len(strikes[0]) == len(strikes[1]) == 1
    assert abs(strikes[0][0] - strikes[1][0]) <= 1.5e-3, strikes
    n = min(len(r["angle"]), len(b["angle"]))
    assert np.max(np.abs(r["angle"][:n] - b["angle"][:n])) < math.radians(0.5)
    assert r["energy.shaft"][-1] == pytest.approx(b["energy.shaft"][-1], rel=0.05)
