"""The biped knee example (examples/biped_knee.py) on one gait cycle: swing in normal mode,
stance with the knee locked in storage mode, kinematic coupling at 1 kHz.

Two runs of the example's own co-simulation: the thesis' storage strategy, and the same knee
with Rp at atmosphere and storage never active (the conventional pump of Fig. 4.11's
reference). The expected values come from the model's equations and the runs' parameters,
never from a copy of a run."""

import math
import sys

import numpy as np
import pytest

from ieha_support import REPOSITORY
from test_presets import held_chambers_exchange_only_leakage, liquid_content

sys.path.insert(0, str(REPOSITORY / "examples"))
import biped_knee as knee  # noqa: E402


def stop_time():
    # One swing and the stance after it, less 50 ms: the charge of Rp ends CHARGE_MARGIN
    # (0.1 s) before the stance does, and the next swing has not begun.
    return knee.swing_time() + knee.STANCE - 0.05


@pytest.fixture(scope="module")
def runs(fmu_path):
    preset = knee.load_preset()
    storage = knee.run(fmu_path, storage=True, stop_time=stop_time())
    atmosphere = knee.run(fmu_path, storage=False, stop_time=stop_time(),
                          start_values={**preset, "pump.supply_pressure": 0.0, "accumulator.precharge_pressure": 0.0})
    return storage, atmosphere


def full_flow(p):
    """Pump flow (2.9) at 0.95 Emax, the most the storage charge asks for."""
    return 2 * p["pump.pistons"] * p["pump.piston_area"] * 0.95 * p["carriage.e_max"] * p["pump.speed"] / (2 * math.pi)


def test_the_cycle_has_a_swing_then_a_locked_stance(runs):
    r, _ = runs
    stance = r["stance"]
    assert not stance[0] and stance[-1]
    # One switch from swing to stance, and storage exactly in the stance.
    assert np.count_nonzero(np.diff(stance.astype(int)) != 0) == 1
    assert np.array_equal(r["storage"], stance)
    assert math.degrees(np.max(r["angle"])) == pytest.approx(60.0, abs=1.0)


def test_knee_tracks_the_gait_in_swing(runs):
    # Tolerance 1 degree. The averaged pump delivers exactly the commanded flow, so the
    # error comes from (a) the oil compressed by the working pressure, V_A p/beta = 0.45 cm3 x
    # 36 bar / 800 MPa = 2e-9 m3, 0.05 mm of rod, 0.1 degree; (b) the one-step lag of the
    # coupling, the peak knee rate times h = 8.8 rad/s x 1 ms = 0.5 degree; (c) forces the
    # wanted motion leaves out (vent back-pressure, cavitation in the fed chamber, a few N).
    # Their sum is about 0.6 degree; 1 degree leaves room for (c).
    r, _ = runs
    swing = ~r["stance"]
    error = np.max(np.abs(r["angle"] - r["wanted"])[swing])
    assert math.degrees(error) < 1.0, f"swing tracking error {math.degrees(error):.2f} deg"


def test_in_stance_the_rod_is_held_and_rp_recharges(runs):
    r, _ = runs
    p, stance = r["params"], r["stance"]
    # The host's lock holds the knee; the FMU's rod follows it exactly (kinematic coupling).
    assert np.max(np.abs(r["rod.velocity"][stance])) < 1e-12
    assert np.ptp(r["rod.position"][stance]) < 1e-12
    # Storage mode blocks both ports: the chambers only exchange their leakage (2 % of the
    # leaked volume: the trapezoidal sum of the leak over 1 ms samples).
    assert held_chambers_exchange_only_leakage(p, r, stance) < 0.02
    # The pump moves fluid into Rp: its pressure never falls in stance and rises by what the
    # swing took out of it (to the one-step overshoot of the stop, see the next test).
    rp = r["accumulator.pressure"][stance]
    assert np.all(np.diff(rp) >= -1.0)
    drop = r["accumulator.pressure"][0] - rp[0]
    assert drop > 1e5, "the swing should draw Rp down by bars"
    assert rp[-1] - rp[0] == pytest.approx(drop, rel=0.02)


def test_rp_returns_to_its_start_over_the_cycle(runs):
    r, _ = runs
    p = r["params"]
    v, pr = r["accumulator.volume"], r["accumulator.pressure"]
    # The charge stops at the first step that reaches the start pressure, so it overshoots by
    # at most one step of the charging flow (at most the full flow), Q h, and the pressure by
    # dp/dV Q h, dp/dV = n p_abs/(V0 - Vf) of the polytropic law.
    dv = full_flow(p) * knee.H
    p_abs = pr[0] + p["fluid.atmospheric_pressure"]
    dp = p["accumulator.polytropic_exponent"] * p_abs / (p["accumulator.gas_volume"] - v[0]) * dv
    # The swing drew a swept volume of fluid; all of it came back.
    assert v[0] - np.min(v) > 3e-6
    assert abs(v[-1] - v[0]) <= dv
    assert abs(pr[-1] - pr[0]) <= dp


def test_fluid_is_conserved(runs):
    # Rp + Ratm + the liquid held by both cylinder chambers (V h(p), the model's
    # mass-conserving chamber law with its cavitation term) stays constant: every path (pump,
    # vents, relief valves, leakage) goes between these four. Tolerance 1e-6 of the volume
    # the cycle moved: the integration of stiff chambers at the solver tolerance.
    for r in runs:
        p = r["params"]
        half = p["cylinder.stroke"] / 2
        y = r["rod.position"]
        cyl = (p["cylinder.dead_volume"] + p["cylinder.area_a"] * (half + y)) * liquid_content(p, r["cylinder.p_a"])
        cyl += (p["cylinder.dead_volume"] + p["cylinder.area_b"] * (half - y)) * liquid_content(p, r["cylinder.p_b"])
        total = r["accumulator.volume"] + r["reservoir.volume"] + cyl
        moved = np.sum(np.abs(np.diff(r["reservoir.volume"])))
        assert moved > 1e-6
        assert np.max(np.abs(total - total[0])) <= 1e-6 * moved


def push(r):
    """The samples of the flexion push (swing time below knee.PUSH)."""
    return r["time"] <= knee.PUSH


def interval_energy(r, power, mask):
    e = 0.5 * (power[1:] + power[:-1]) * np.diff(r["time"])
    return float(np.sum(e[mask[1:]]))


def test_storage_cuts_the_shaft_energy_of_the_push(runs):
    # Fig. 4.11: with Rp charged the pump lifts the oil only from p_Rp to p_fed, so the push
    # costs less shaft energy by about int |Q| min(p_Rp, p_fed) dt; the piston friction (at
    # Rp's pressure on the intake side) gives some of that back.
    storage, atmosphere = runs
    m = push(storage)
    e_storage = interval_energy(storage, storage["power.shaft"], m)
    e_atmosphere = interval_energy(atmosphere, atmosphere["power.shaft"], push(atmosphere))
    supplied = np.abs(storage["pump.flow"]) * np.minimum(storage["accumulator.pressure"],
                                                          np.maximum(knee.fed_pressure(storage), 0.0))
    rp_part = interval_energy(storage, supplied, m)
    assert e_atmosphere > 0.2, "the push should need shaft energy"
    assert e_storage < e_atmosphere - 0.5 * rp_part
    assert rp_part > 0.5 * e_atmosphere


def test_storage_saves_no_shaft_energy_over_a_cycle(runs):
    # Over a cycle that puts Rp back where it started, the ideal pump's pressure work on Rp
    # cancels: what the stance stores, the swing takes out (regenerated through the shaft
    # where the motion needs less than p_Rp). So the storage run cannot use less shaft energy
    # than the conventional one; it uses more by its extra losses, mostly piston friction
    # (the reduced friction law of chapter 3 loads the pistons with Rp's pressure).
    storage, atmosphere = runs

    def parts(r):
        def change(name):
            return r[name][-1] - r[name][0]

        friction = interval_energy(r, r["pump.friction_power"], np.ones_like(r["time"], dtype=bool))
        gas = knee.gas_energy(r["params"], r["accumulator.volume"])
        return change("energy.shaft"), change("energy.hydraulic"), change("energy.dissipated"), gas[-1] - gas[0], friction

    s_shaft, s_hyd, s_diss, s_gas, s_fr = parts(storage)
    a_shaft, a_hyd, a_diss, a_gas, a_fr = parts(atmosphere)
    extra = s_shaft - a_shaft
    assert extra > 0, (s_shaft, a_shaft)
    # The extra shaft energy is lost, not stored or given to the knee: it equals the extra
    # dissipation plus the differences of the work into the cylinder and of Rp's gas energy
    # (to 10 % + 0.05 J, the terms the two runs' balances share, such as the host's work on
    # the oil, cancel only roughly), and the piston friction is most of it.
    assert abs(extra - ((s_diss - a_diss) + (s_hyd - a_hyd) + (s_gas - a_gas))) <= 0.1 * extra + 0.05
    assert s_fr - a_fr > 0.8 * extra


def test_a_stop_time_off_the_step_grid_ends_on_the_last_whole_step(fmu_path):
    """10.6 ms at 1 ms steps: ten whole steps; an eleventh would pass the stop time the FMU was
    given (fmi2Error)."""
    run = knee.run(fmu_path, stop_time=0.0106)
    assert len(run["time"]) == 11 and run["time"][-1] == pytest.approx(0.010, abs=1e-12)
