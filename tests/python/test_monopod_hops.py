"""The hopping monopod co-simulated (examples/monopod.py): the IEHA FMU with the monopod_leg
preset, force-coupled at 1 ms to the monopod FMU and its hop controller, on a short horizon
(2.2 s, six hops). What must be true (thesis 4.2, presets/README.md):

- passive (actuator held): the ground's damper takes energy at every contact, nothing gives
  it back, so the apex heights fall hop after hop;
- normal: the push at maximum compression gives the energy back, the hops are sustained;
- storage: the same hops, and Rp recharged in flight keeps its pressure, where the normal
  mode draws it down by the gas law;
- energy: the storage run pays the shaft for the refill (more shaft energy in all), but its
  push, fed from a fuller Rp, costs the shaft less.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "examples"))
import monopod as master  # noqa: E402

HORIZON = 2.2  # s: six hops of 0.35 s


@pytest.fixture(scope="module")
def runs(fmu_path, monopod_fmu):
    return {mode: master.simulate(fmu_path, monopod_fmu, mode, HORIZON) for mode in master.MODES}


@pytest.fixture(scope="module")
def summaries(runs):
    return {mode: master.summary(mode, r) for mode, r in runs.items()}


def test_passive_hops_die_out(summaries):
    apex = summaries["passive"]["apex"]
    assert len(apex) >= 3
    assert np.all(np.diff(apex) < 0), apex
    touchdown = 0.3
    # Each hop loses a sizeable share of its height at the ground (28 % of a 6 cm hop's
    # energy, falling with the impact speed): after three hops less than half is left.
    assert apex[2] - touchdown < 0.5 * (apex[0] - touchdown)


@pytest.mark.parametrize("mode", ["normal", "storage"])
def test_the_ieha_sustains_the_hops(summaries, mode):
    apex = summaries[mode]["apex"]
    assert len(apex) >= 5, apex
    touchdown = 0.3
    first, last = apex[0] - touchdown, apex[-1] - touchdown
    # Sustained: the fifth and later apexes within 10 % of the first, where the passive
    # ones have lost more than half.
    assert abs(last / first - 1) < 0.10, apex
    assert summaries[mode]["hops"] >= 6


@pytest.mark.parametrize("mode", ["normal", "storage"])
def test_the_push_extends_the_rod_in_stance(runs, mode):
    r = runs[mode]
    pushing = r["controller.phase"] == 2
    assert np.any(pushing)
    # The rod extends (+Y, chamber A fed) while the spring is loaded.
    assert np.all(r["contact.active"][pushing] > 0.5)
    y = r["rod.position"]
    travel = max(np.ptp(y[i:i + 60]) for i in np.nonzero(np.diff(pushing.astype(int)) == 1)[0])
    assert 0.8 * 5e-3 < travel < 1.3 * 5e-3, travel


def test_storage_keeps_rp_up_normal_draws_it_down(fmu_path, summaries, defaults):
    preset = master.ieha_preset()
    p = {**defaults, **preset}
    normal, storage = summaries["normal"], summaries["storage"]
    # Normal: each hop draws ScylA push + ScylB retraction from Rp (the pump takes from Rp
    # both ways), so Rp's volume falls by about hops x 5 mm x (ScylA + ScylB) and its
    # pressure with the gas law.
    pushes = len(normal["apex"])
    swept = pushes * 5e-3 * (p["cylinder.area_a"] + p["cylinder.area_b"])
    assert abs(-normal["rp_volume_change"] / swept - 1) < 0.25, (normal["rp_volume_change"], swept)
    assert normal["rp_end"] < normal["rp_start"] - 3e5
    # Storage: refilled in each flight to controller.charge_pressure (29 bar): never below
    # a hop's draw from it, and back near 29 bar at the end.
    assert storage["rp_min"] > 27.5e5
    assert abs(storage["rp_end"] - 29e5) < 1.5e5
    assert abs(storage["rp_volume_change"]) < 0.2 * abs(normal["rp_volume_change"])


def test_energy_comparison(summaries):
    normal, storage, passive = summaries["normal"], summaries["storage"], summaries["passive"]
    # The held actuator does no work.
    assert abs(passive["shaft_energy"]) < 1e-6
    # Refilling Rp costs shaft energy, which the normal mode takes from Rp instead.
    assert storage["shaft_energy"] > normal["shaft_energy"]
    assert normal["rp_energy"] > storage["rp_energy"]
    # With Rp kept at 29 bar the shaft lifts the push's oil over a smaller pressure
    # difference (pA - p_Rp): the stance costs the motor less.
    assert storage["push_shaft_energy"] < normal["push_shaft_energy"]


# docs/examples.md, the monopod's 3 s runs (tests/README.md): the push costs the shaft
# "3.06 J against 3.98 J", "23 % less" with storage.
DOCS_HORIZON = 3.0
STORAGE_PUSH_SHAFT_ENERGY = 3.06
NORMAL_PUSH_SHAFT_ENERGY = 3.98
PUSH_SHAFT_SAVING = 0.23


def test_the_push_costs_the_shaft_what_the_docs_say(fmu_path, monopod_fmu):
    """The docs' figures, from the docs' 3 s runs. The run is deterministic (the same bits on
    every run of this binary), so the tolerance is the quoted precision: half the last
    quoted digit (0.005 J, half a percent)."""
    push = {mode: master.summary(mode, master.simulate(fmu_path, monopod_fmu, mode, DOCS_HORIZON))["push_shaft_energy"]
            for mode in ("normal", "storage")}
    assert abs(push["storage"] - STORAGE_PUSH_SHAFT_ENERGY) <= 0.005, push
    assert abs(push["normal"] - NORMAL_PUSH_SHAFT_ENERGY) <= 0.005, push
    assert abs(1 - push["storage"] / push["normal"] - PUSH_SHAFT_SAVING) <= 0.005, push


def test_jacobi_and_gauss_seidel_give_the_same_hops(fmu_path, monopod_fmu, summaries):
    """The exchange order changes the coupling by one step of the spring force on the rod
    (Jacobi: the IEHA sees F(t_n) over [t_n, t_n+1]; Gauss-Seidel, monopod first: F(t_n+1)).
    Lagging the force of the rod-on-spring mode (84 rad/s) by a 1 ms step feeds it energy,
    leading it takes some: the apexes drift apart by about 0.8 mm per hop, 1.3 % of a 6 cm
    hop, both sustained. Not rounding: the libcosim test tells the two apart."""
    gs = master.summary("gs", master.simulate(fmu_path, monopod_fmu, "normal", HORIZON, scheme="gauss-seidel"))
    j = summaries["normal"]
    n = min(len(gs["apex"]), len(j["apex"]))
    diff = np.abs(gs["apex"][:n] - j["apex"][:n])
    assert np.all(diff > 1e-5), diff
    assert np.all(diff < 1.5e-3 * np.arange(1, n + 1)), diff


@pytest.mark.parametrize("script, option", [("examples/monopod.py", "--ieha"),
                                            ("examples/monopod/run_libcosim.py", "--ieha"),
                                            ("examples/monopod/run_fmpy.py", "--ssp")])
def test_the_examples_explain_themselves(script, option):
    import subprocess

    run = subprocess.run([sys.executable, str(Path(master.ROOT) / script), "--help"], capture_output=True, text=True,
                         timeout=60)
    assert run.returncode == 0, run.stderr
    assert "usage:" in run.stdout and option in run.stdout
