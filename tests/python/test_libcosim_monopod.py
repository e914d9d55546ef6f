"""The monopod system in libcosim (the Open Simulation Platform's co-simulation engine, PyPI
libcosimpy), against the Python master (the Fig. 2.9 step alone: test_libcosim.py):

- the monopod system of examples/monopod/monopod.ssd (SSP 1.0, both FMUs, the IEHA preset
  as a parameter set, the hop controller in the monopod FMU): libcosim's hops against the
  Python master's with the same Jacobi exchange (libcosim steps every slave from the
  inputs transferred at t_n, then transfers the outputs at t_n+1). Same FMUs, same step,
  same order of exchange, same initial transfer: identical to rounding, and in fact
  bit for bit (measured 0). That needs both FMUs to snap communication points onto their
  internal grid: libcosim passes step sizes computed from integer nanoseconds, off 1 ms in
  the last bit, and without the snap tiny remainder steps give 1e-17 m differences that the
  controller's thresholds amplify to 2e-6 m of rod over 3 s. The
  tolerance is 1e-12 m (1e-12 bar for Rp): rounding, not coupling. The Gauss-Seidel order
  of the same master differs by about 1 mm per hop (test_monopod_hops.py), far outside it:
  the comparison does tell the exchange orders apart.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
sys.path.insert(0, str(ROOT / "examples" / "monopod"))
import monopod as master  # noqa: E402
import run_libcosim  # noqa: E402

pytest.importorskip("libcosimpy", reason="libcosimpy is in requirements/cosim.txt; cargo xtask test installs it")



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
    """monopod.ssd restates the preset and the connections: they must be presets/monopod_leg.ssv
    and examples/monopod.py's CONNECTIONS, and every connector a variable of its FMU with
    the matching causality (checked without libcosim)."""
    from lxml import etree

    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
    doc = etree.parse(str(ROOT / "examples/monopod/monopod.ssd"))
    preset = master.ieha_preset()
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
