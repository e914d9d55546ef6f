"""Design sweeps on Dask (ieha_sweep): a small grid of both studies on a 2-worker LocalCluster,
checked against the physics of chapter 3 and the equations of the averaged model, one point
that fails on purpose, and the CLI against the same cluster."""

import csv
import math
import os
import re
import subprocess
import sys

import pytest

from ieha_support import REPOSITORY

sys.path.insert(0, str(REPOSITORY))
from ieha_sweep import __main__ as cli  # noqa: E402
from ieha_sweep import runner, studies  # noqa: E402

# Under `cargo xtask memcheck` (valgrind, --trace-children=no) the FMU runs in the Dask
# worker processes, which valgrind does not trace: the traced process would check only
# Dask's event loop, slowly. Valgrind marks its client's environment with these two.
pytestmark = pytest.mark.skipif(
    os.environ.get("GLIBCXX_FORCE_NEW") == "1" and os.environ.get("GLIBCPP_FORCE_NEW") == "1",
    reason="under valgrind: the sweep's FMU runs are in untraced worker processes",
)

CLEARANCES = [6e-6, 8e-6, 10e-6]
PRESSURES = [2e6, 5e6]


@pytest.fixture(scope="module")
def client():
    with runner.dask_client(workers=2) as c:
        yield c


@pytest.fixture(scope="module")
def sweep(client, fmu_path, tmp_path_factory):
    # Short horizons: the efficiency bench averages one revolution after 20 ms.
    eff = studies.efficiency_points(fmu_path, CLEARANCES, PRESSURES, revolutions=1, settle=0.02)
    speed_avg = studies.speed_map_points(fmu_path, [0.5, 1.0], [0.0], pump_model=0, stop_time=0.15)
    speed_pistons = studies.speed_map_points(fmu_path, [1.0], [0.0], pump_model=1, stop_time=0.15)
    # Explicit RK4 at 0.1 ms diverges on the stiff carriage within a few ms: the FMU returns
    # fmi2Discard, which must come back as an error row.
    failing = studies.speed_map_points(fmu_path, [1.0], [0.0], pump_model=0, stop_time=0.05,
                                       extra={"solver.method": 1, "solver.step": 1e-4})
    failing[0]["labels"]["study"] = "failing"
    points = eff + speed_avg + speed_pistons + failing
    for i, p in enumerate(points):
        p["index"] = i
    rows, elapsed = runner.run_sweep(client, fmu_path, points, progress=False)
    studies.derive_efficiency([r for r in rows if r["study"] == "efficiency"])
    studies.derive_speed_map([r for r in rows if r["study"] == "speed-map"])
    out = tmp_path_factory.mktemp("sweep")
    table = runner.write_table(rows, out, "small")[0]
    return {"points": points, "rows": rows, "csv": table, "elapsed": elapsed}


def by(rows, study):
    return [r for r in rows if r["study"] == study]


def efficiency(rows, cl, p):
    (r,) = [r for r in by(rows, "efficiency") if r["clearance_m"] == cl and r["output_pressure_pa"] == p]
    assert r["status"] == "ok", r["error"]
    return r


def test_every_point_ran_once_in_its_own_process_pool(sweep):
    rows = sweep["rows"]
    assert [r["index"] for r in rows] == list(range(len(sweep["points"])))
    assert all(r["status"] == "ok" for r in rows if r["study"] != "failing"), [r["error"] for r in rows]
    # two worker processes shared the work
    assert len({r["pid"] for r in rows if "pid" in r}) == 2


def test_each_worker_instantiates_once_and_resets_between_points(sweep):
    # A new instance only for a worker's first point and after the failing point (which
    # frees its instance): the other points ran on a reset instance.
    rows = sweep["rows"]
    firsts = [r for r in rows if r["instance_run"] == 1]
    assert len(firsts) <= 2 + len(by(rows, "failing")), firsts
    assert max(r["instance_run"] for r in rows) >= len(rows) // 4, [(r["pid"], r["instance_run"]) for r in rows]


def test_the_failing_point_is_an_error_row(sweep):
    (r,) = by(sweep["rows"], "failing")
    assert r["status"] == "error"
    # fmpy raises on fmi2Discard; the row carries that and what the FMU logged
    assert "Discard" in r["error"] or "discard" in r["error"], r["error"]
    assert "FMU log" in r["error"], r["error"]


def test_the_csv_has_every_grid_point(sweep):
    with open(sweep["csv"]) as f:
        table = list(csv.DictReader(f))
    assert [int(r["index"]) for r in table] == list(range(len(sweep["points"])))
    assert [r["status"] for r in table].count("error") == 1
    assert {(float(r["clearance_m"]), float(r["output_pressure_pa"])) for r in table if r["study"] == "efficiency"} == {
        (cl, p) for cl in CLEARANCES for p in PRESSURES}
    for r in table:
        if r["study"] == "efficiency":
            assert 0 < float(r["volumetric_efficiency"]) < 1


def test_the_dead_weight_holds_the_output_pressure(sweep):
    # Mean pA*ScylA = F (chamber B vented wide): the bench's pressure is the one asked for,
    # within the small back pressure of B and the ringing of the load over the window.
    for r in by(sweep["rows"], "efficiency"):
        assert r["mean.cylinder.p_a"] == pytest.approx(r["output_pressure_pa"], rel=0.02)


def test_efficiency_falls_with_clearance_and_pressure(sweep):
    rows = sweep["rows"]
    for p in PRESSURES:
        etas = [efficiency(rows, cl, p)["volumetric_efficiency"] for cl in CLEARANCES]
        assert all(a > b for a, b in zip(etas, etas[1:])), (p, etas)
    for cl in CLEARANCES:
        etas = [efficiency(rows, cl, p)["volumetric_efficiency"] for p in PRESSURES]
        assert all(a > b for a, b in zip(etas, etas[1:])), (cl, etas)


def test_fig_3_4_calibration_and_prediction(sweep):
    # Thesis Fig. 3.4 at 50 bar, read off a plot (+/-3 points). 10 um, about 80 %: the
    # calibration point of fluid.viscosity, so this checks the FMU's pump against the
    # derivation. 8 um, about 90 %: the prediction.
    assert efficiency(sweep["rows"], 10e-6, 5e6)["volumetric_efficiency"] == pytest.approx(0.80, abs=0.03)
    assert efficiency(sweep["rows"], 8e-6, 5e6)["volumetric_efficiency"] == pytest.approx(0.90, abs=0.03)


def compression_loss(r, defaults):
    """The part of the loss that is not leakage: each piston's dead volume V0 is compressed
    from the intake's 0 Pa to p_out once a revolution, V0 p / beta of each stroke 2 Sp E."""
    return defaults["pump.dead_volume"] * r["mean.cylinder.p_a"] / defaults["fluid.bulk_modulus"] / (
        2 * r["pump.piston_area"] * abs(r["mean.carriage.eccentricity"]))


def test_loss_follows_the_cube_of_the_clearance(sweep, defaults):
    # Laminar annular leak (3.2): Q ~ cl^3 dp. At equal pressure, (1 - eta1)/(1 - eta2) =
    # (cl1/cl2)^3 for the leak part of the loss. The loss also holds the compression of the
    # dead volumes (not cubic: 0.5 % of the flow at 50 bar, 0.2 % at 20 bar), which raises
    # the raw 8/10 um ratio by about 3.5 %: it must be within 5 % of the cube. Then, with that
    # term computed from the parameters and the dead weight's pressures (they differ by up to
    # 1 % between runs) taken into account, eta at the smaller clearance predicted from the
    # larger one by the cube law must match to 1.5e-3: what is neither leak nor compression
    # in these short runs is below 8e-4 of the flow (the 10 kg load still settling). A square
    # law misses the 6/10 um case by 1e-2, a linear one by far more.
    rows = sweep["rows"]
    for p in PRESSURES:
        r2 = efficiency(rows, 10e-6, p)
        for cl1 in (6e-6, 8e-6):
            r1 = efficiency(rows, cl1, p)
            cube = (cl1 / 10e-6) ** 3
            if cl1 == 8e-6:
                raw = (1 - r1["volumetric_efficiency"]) / (1 - r2["volumetric_efficiency"])
                assert raw == pytest.approx(cube, rel=0.05), (p, raw, cube)
            leak2 = 1 - r2["volumetric_efficiency"] - compression_loss(r2, defaults)
            leak1 = cube * leak2 * r1["mean.cylinder.p_a"] / r2["mean.cylinder.p_a"]
            predicted = 1 - leak1 - compression_loss(r1, defaults)
            assert r1["volumetric_efficiency"] == pytest.approx(predicted, abs=1.5e-3), (p, cl1)


def test_rod_speed_is_flow_over_area_at_zero_load(sweep):
    # (2.9) and (2.25): v = 2 N Sp |E| f / ScylA. The averaged pump is an ideal flow source:
    # only the cylinder leak k (pA - pB) (1e-13 x 2 bar: 0.1 % of the flow) and the last of
    # the 10 kg load's acceleration separate them.
    for r in by(sweep["rows"], "speed-map"):
        assert r["status"] == "ok", r["error"]
        v = r["mean.rod.velocity"]
        ideal = 2 * r["pump.pistons"] * r["pump.piston_area"] * abs(r["mean.carriage.eccentricity"]) * (
            r["pump.speed"] / (2 * math.pi)) / r["cylinder.area_a"]
        assert r["ideal_speed_ms"] == pytest.approx(ideal, rel=1e-12)
        if r["model_pump"] == 0:
            assert v == pytest.approx(ideal, rel=0.005)
        else:
            # per-piston pump: the rod takes what the pump delivers (0.5 %), and the pump
            # delivers the geometric flow (2.9) less the leak past its pistons (3.2)
            flow, leak = r["mean.pump.flow"], r["mean.pump.leakage"]
            assert v * r["cylinder.area_a"] == pytest.approx(flow, rel=0.005)
            assert flow + leak == pytest.approx(ideal * r["cylinder.area_a"], rel=0.005)
            # the leak is linear in the delivery pressure, 20 % of the flow at 50 bar (Fig. 3.4):
            # about 1.6 % at the ~3.9 bar a free rod works at behind the vent
            assert v == pytest.approx(ideal, rel=0.025)
    # and the speed scales with the eccentricity
    avg = {r["eccentricity_fraction"]: r["mean.rod.velocity"] for r in by(sweep["rows"], "speed-map") if r["model_pump"] == 0}
    assert avg[0.5] / avg[1.0] == pytest.approx(0.5, rel=0.01)


def test_cli_on_an_existing_scheduler(client, fmu_path, tmp_path):
    # The --scheduler path, on the fixture's cluster: a 2-point efficiency grid, its table and plot.
    code = cli.main(["efficiency", "--fmu", str(fmu_path), "--scheduler", client.scheduler.address,
                     "--clearance", "8e-6,10e-6", "--pressure", "3e6", "--revolutions", "1", "--settle", "0.01",
                     "--out", str(tmp_path), "--no-progress"])
    assert code == 0
    with open(tmp_path / "efficiency.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 2 and all(r["status"] == "ok" for r in table), table
    assert (tmp_path / "efficiency.png").stat().st_size > 10_000


def test_cli_without_a_terminal_prints_progress_lines_and_exits_cleanly(fmu_path, tmp_path):
    # stdout and stderr are pipes, as in a log or CI: progress comes as plain lines (the last
    # one when every point is done), and the LocalCluster of the run shuts down without a
    # word on stderr. A subprocess, so that the CLI starts and closes its own cluster.
    done = subprocess.run(
        [sys.executable, "-m", "ieha_sweep", "speed-map", "--fmu", str(fmu_path), "--workers", "2",
         "--eccentricity", "0.5,1.0", "--force", "0", "--pump", "averaged", "--stop-time", "0.1", "--window", "0.02",
         "--progress-every", "0.2", "--out", str(tmp_path)],
        cwd=REPOSITORY, capture_output=True, text=True, timeout=600)  # a generous bound: a run takes ~10 s
    assert done.returncode == 0, done.stdout + done.stderr
    progress = [line for line in done.stdout.splitlines() if re.fullmatch(r"\d/2 points done, [\d.]+ s", line)]
    assert progress and progress[-1].startswith("2/2 "), done.stdout
    assert "|" not in done.stdout.split("\n", 1)[0] and "\r" not in done.stdout  # no text bar
    for word in ("Traceback", "ERROR", "already in use"):
        assert word not in done.stderr, done.stderr
    assert (tmp_path / "speed_map.csv").is_file()


def test_cli_help(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--help"])
    assert e.value.code == 0
    assert "speed-map" in capsys.readouterr().out


def test_the_task_needs_no_ieha_sweep_on_the_other_side(tmp_path):
    # A remote scheduler unpickles the task graph and a remote worker runs it without this
    # package: the task function must unpickle (through distributed's own pickler) in a
    # Python that cannot import ieha_sweep.
    import subprocess

    from distributed.protocol import pickle as dask_pickle

    from ieha_sweep.worker import run_point

    payload = tmp_path / "task.pickle"
    # inside a container, as in a task graph (a module function alone on top would be
    # cloudpickled anyway: distributed checks the top object's module only)
    payload.write_bytes(dask_pickle.dumps([runner._ByValue(run_point)]))
    probe = ("import pickle, sys\n"
             "try:\n    import ieha_sweep\n    sys.exit('ieha_sweep is importable here: no test')\n"
             "except ImportError:\n    pass\n"
             f"(f,) = pickle.loads(open({str(payload)!r}, 'rb').read())\n"
             "print(f.__name__)\n")
    done = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, capture_output=True, text=True,
                          env={"PATH": os.environ.get("PATH", "")})
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "run_point"
