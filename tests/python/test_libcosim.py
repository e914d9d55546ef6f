"""The FMUs unchanged in libcosim (the Open Simulation Platform's co-simulation engine, PyPI
libcosimpy), against fmpy:

- the Fig. 2.9 step (IEHA alone, the fig_2_9 preset, X = -0.95 Emax at t = 0): libcosim's
  fixed-step algorithm and fmpy's simulate_fmu both call fmi2DoStep at 1 ms, which is the
  FMU's internal grid. Its results are deterministic on that grid whoever the master is
  (README, "Step size"), so the rod positions must agree to rounding: the only differences
  are how each master accumulates the communication points (libcosim in integer
  nanoseconds, fmpy in doubles), at the 1e-16 relative level. Tolerance 1e-12 m on a rod
  travelling 4 mm, while a one-step shift of the command would differ by
  v h = 2e-5 m (tested: the tolerance separates the two).
- the monopod system of examples/monopod/monopod.ssd (SSP 1.0, both FMUs, the IEHA preset
  as a parameter set, the hop controller in the monopod FMU): libcosim's hops against the
  Python master's with the same Jacobi exchange (libcosim steps every slave from the
  inputs transferred at t_n, then transfers the outputs at t_n+1). Same FMUs, same step,
  same order of exchange, same initial transfer: identical to rounding again, and in fact
  bit for bit (measured 0). That needs both FMUs to snap communication points onto their
  internal grid: libcosim passes step sizes computed from integer nanoseconds, off 1 ms in
  the last bit, and before the monopod snapped them its tiny remainder steps gave 1e-17 m
  differences that the controller's thresholds amplified to 2e-6 m of rod over 3 s. The
  tolerance is 1e-12 m (1e-12 bar for Rp): rounding, not coupling. The Gauss-Seidel order
  of the same master differs by about 1 mm per hop (test_monopod_hops.py), far outside it:
  the comparison does tell the exchange orders apart.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
sys.path.insert(0, str(ROOT / "examples" / "monopod"))
import monopod as master  # noqa: E402
import run_libcosim  # noqa: E402

pytest.importorskip("libcosimpy", reason="libcosimpy is in requirements.txt; cargo xtask fmu installs it")

STEP = 1e-3
FIG_2_9_TIME = 0.2


def libcosim_single(fmu, start, outputs, stop_time, step=STEP):
    """One FMU in a libcosim fixed-step execution with start values; outputs at every step."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(int(round(step * 1e9)))
    index = execution.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name="ieha"))
    variables = {v.name.decode(): v for v in execution.slave_variables(index)}
    refs = {name: v.reference for name, v in variables.items()}
    for name, value in start.items():
        # By the variable's type: value references are unique only per type.
        if CosimVariableType(variables[name].type) == CosimVariableType.INTEGER:
            execution.integer_initial_value(index, refs[name], int(value))
        else:
            execution.real_initial_value(index, refs[name], float(value))
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    n = int(round(stop_time / step))
    out = {k: np.empty(n) for k in outputs}
    for i in range(n):
        assert execution.step(1), execution.status()
        for k, v in zip(outputs, observer.last_real_values(index, [refs[k] for k in outputs])):
            out[k][i] = v
    out["time"] = (np.arange(n) + 1) * step
    return out


@pytest.fixture(scope="module")
def fig_2_9_runs(fmu_path, defaults):
    preset = json.loads((ROOT / "presets/fig_2_9.json").read_text())["start_values"]
    x = -0.95 * defaults["carriage.e_max"]
    start = {**preset, "spool.position": x}
    outputs = ["rod.position", "rod.velocity", "pump.flow"]
    fmpy_run = simulate_fmu(str(fmu_path), fmi_type="CoSimulation", stop_time=FIG_2_9_TIME, output_interval=STEP,
                            start_values=start, output=outputs)
    cosim_run = libcosim_single(fmu_path, start, outputs, FIG_2_9_TIME)
    return {**defaults, **preset}, fmpy_run, cosim_run


def test_fig_2_9_step_in_libcosim_matches_fmpy(fig_2_9_runs):
    p, f, c = fig_2_9_runs
    # fmpy's result starts with t = 0; libcosim's observer first reports after a step.
    assert np.allclose(f["time"][1:], c["time"], rtol=0, atol=1e-12)
    y_f, y_c = f["rod.position"][1:], c["rod.position"]
    assert np.max(np.abs(y_f - y_c)) < 1e-12, np.max(np.abs(y_f - y_c))
    # The run did the Fig. 2.9 step: the rod runs at the displacement flow over ScylA
    # (1.99 cm/s with N = 10), so a one-step shift would be v h, far above the tolerance.
    speed = p["pump.pistons"] * 2 * p["pump.piston_area"] * 0.95 * p["carriage.e_max"] * p["pump.speed"] / (
        2 * np.pi) / p["cylinder.area_a"]
    assert abs(np.mean(c["rod.velocity"][-50:]) / speed - 1) < 0.02
    assert speed * STEP > 1e4 * 1e-12


@pytest.fixture(scope="module")
def ssp_runs(fmu_path, monopod_fmu, tmp_path_factory):
    ssd = run_libcosim.system_with(fmu_path, monopod_fmu, tmp_path_factory.mktemp("ssp"))
    horizon = 1.5
    return {mode: (run_libcosim.run(ssd, horizon, mode), master.simulate(fmu_path, monopod_fmu, mode, horizon))
            for mode in ("storage", "normal")}


@pytest.mark.parametrize("mode", ["storage", "normal"])
def test_libcosim_runs_the_ssd_system_with_the_python_masters_hops(ssp_runs, mode):
    c, m = ssp_runs[mode]
    for key in ("body.height", "rod.position", "accumulator.pressure", "spool.position"):
        scale = {"accumulator.pressure": 1e5}.get(key, 1.0)
        diff = np.max(np.abs(c[key][1:] - m[key][1:])) / scale
        assert diff <= 1e-12, f"{key}: {diff}"
    assert np.array_equal(c["storage.active"][1:], m["storage.active"][1:])
    hc, hm = master.apexes(c)[0], master.apexes(m)[0]
    assert len(hc) == len(hm) >= 3
    assert np.max(np.abs(hc - hm)) <= 1e-12
    # And it hops: the IEHA (preset from the .ssd's parameter set) sustains them.
    assert hc[-1] - 0.3 > 0.9 * (hc[0] - 0.3)


def test_the_ssd_sets_the_ieha_preset(ssp_runs, fmu_path, monopod_fmu):
    """Without the .ssd's parameter set the IEHA would be Table 2.1's toe actuator (a 35 mm
    bore): the push could not move the rod 5 mm against the spring in the stance."""
    c, _ = ssp_runs["storage"]
    push = np.ptp(c["rod.position"][1:])
    assert 4e-3 < push < 7e-3, push


def test_the_ssd_is_the_python_masters_system(fmu_path, monopod_fmu):
    """monopod.ssd restates the preset and the connections: they must be presets/monopod_leg.json
    and examples/monopod.py's CONNECTIONS, and every connector a variable of its FMU with
    the matching causality (checked without libcosim)."""
    from lxml import etree

    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    doc = etree.parse(str(ROOT / "examples/monopod/monopod.ssd"))
    preset = json.loads((ROOT / "presets/monopod_leg.json").read_text())["start_values"]
    ieha = doc.find(".//ssd:Component[@name='ieha']", ns)
    values = {p.get("name"): float(p[0].get("value")) for p in ieha.iterfind(".//ssv:Parameter", ns)}
    assert values == {k: float(v) for k, v in preset.items()}
    connections = sorted((c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                         for c in doc.iterfind(".//ssd:Connection", ns))
    assert connections == sorted(master.CONNECTIONS)
    for component in doc.iterfind(".//ssd:Component", ns):
        from fmpy import read_model_description

        fmu = {"ieha": fmu_path, "monopod": monopod_fmu}[component.get("name")]
        assert component.get("source") == f"../../target/fmu/{component.get('name')}.fmu"
        names = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
        for connector in component.iterfind(".//ssd:Connector", ns):
            assert names[connector.get("name")].causality == connector.get("kind"), connector.get("name")


def test_the_ssd_validates_against_the_ssp_1_0_schema():
    """SSP 1.0's normative XSD, as fmpy ships it (fmpy/ssp/schema)."""
    import os

    import fmpy
    from lxml import etree

    schema_dir = Path(os.path.dirname(fmpy.__file__)) / "ssp" / "schema"
    schema = etree.XMLSchema(etree.parse(str(schema_dir / "SystemStructureDescription.xsd")))
    ok = schema.validate(etree.parse(str(ROOT / "examples/monopod/monopod.ssd")))
    assert ok, [(e.line, e.message) for e in schema.error_log]
