"""The packaged monopod system, target/fmu/monopod.ssp (SSP 1.0: examples/monopod/SystemStructure.ssd,
both FMUs, the monopod_leg preset and the hop controller's parameter file, packed by
`cargo xtask fmu`), in libcosim (the Open Simulation Platform's co-simulation engine, PyPI
libcosimpy), in fmpy's simulate_ssp, and against the Python master (the Fig. 2.9 step alone:
test_libcosim.py).

- libcosim against the Python master with the same Jacobi exchange (libcosim steps every
  slave from the inputs transferred at t_n, then transfers the outputs at t_n+1). Same FMUs,
  same step, same order of exchange, same initial transfer: identical to rounding, and in
  fact bit for bit (measured 0). That needs both FMUs to snap communication points onto their
  internal grid: libcosim passes step sizes computed from integer nanoseconds, off 1 ms in
  the last bit, and without the snap tiny remainder steps give 1e-17 m differences that the
  controller's thresholds amplify to 2e-6 m of rod over 3 s. The tolerance is 1e-12 m
  (1e-12 bar for Rp): rounding, not coupling. The Gauss-Seidel order of the same master
  differs by about 1 mm per hop (test_monopod_hops.py), far outside it: the comparison does
  tell the exchange orders apart.
- fmpy's simulate_ssp against libcosim, both on the .ssp alone (examples/monopod/run_fmpy.py
  passes the archive's own parameter files: simulate_ssp applies no binding by itself). Also
  Jacobi, but its connectors start at 0 where libcosim transfers the initial outputs: in the
  first step the monopod's controller sees Rp at 0 bar instead of 29 bar and commands a spool
  1.6e-6 m off for a few steps, which leaves Rp up to 0.0007 bar apart over 1.5 s (measured)
  and the apexes 1e-15 m apart. Tolerances: Rp to 0.01 bar, 1/100 of what one hop draws from
  it (29 to 27.9 bar), and the apexes to 1e-6 m, 1/800 of the Gauss-Seidel difference above.
  Without the parameter files Rp would start at the default 10 bar, not 29.
"""

import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
sys.path.insert(0, str(ROOT / "examples" / "monopod"))
import monopod as master  # noqa: E402
import run_fmpy  # noqa: E402
import run_libcosim  # noqa: E402

# libcosimpy is pinned in requirements/cosim.txt: a missing package fails here, it is not skipped.
import libcosimpy  # noqa: E402, F401

NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
      "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
RESOURCES = {"resources/ieha.fmu": None, "resources/monopod.fmu": None,
             "resources/monopod_leg.ssv": ROOT / "presets/monopod_leg.ssv",
             "resources/hop_controller.ssv": ROOT / "examples/monopod/hop_controller.ssv"}
HORIZON = 1.5


@pytest.fixture(scope="module")
def ssd(monopod_ssp):
    from lxml import etree

    with zipfile.ZipFile(monopod_ssp) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


@pytest.fixture(scope="module")
def ssp_runs(fmu_path, monopod_fmu, monopod_ssp):
    return {mode: (run_libcosim.run(monopod_ssp, HORIZON, mode), master.simulate(fmu_path, monopod_fmu, mode, HORIZON))
            for mode in ("storage", "normal")}


def test_the_ssp_holds_the_fmus_under_test_and_the_presets(monopod_ssp, fmu_path, monopod_fmu):
    """The layout SSP 1.0 asks for (SystemStructure.ssd at the root), the FMUs the other
    tests run (byte for byte), and the parameter files of the repository."""
    with zipfile.ZipFile(monopod_ssp) as z:
        assert z.namelist() == ["SystemStructure.ssd", *RESOURCES]
        for name, source in {**RESOURCES, "resources/ieha.fmu": fmu_path, "resources/monopod.fmu": monopod_fmu}.items():
            assert z.read(name) == Path(source).read_bytes(), f"{name} is not {source}: run cargo xtask fmu"


def test_the_system_names_only_files_of_the_archive(ssd):
    sources = [e.get("source") for e in ssd.iter() if e.get("source") is not None]
    assert sorted(sources) == sorted(RESOURCES)
    # Parameters come from the parameter files alone: fmpy ignores inline values silently.
    assert not ssd.findall(".//ssd:ParameterValues", NS)


@pytest.mark.parametrize("mode", ["storage", "normal"])
def test_libcosim_runs_the_ssp_with_the_python_masters_hops(ssp_runs, mode):
    c, m = ssp_runs[mode]
    for key in ("body.height", "rod.position", "accumulator.pressure", "spool.position"):
        scale = {"accumulator.pressure": 1e5}.get(key, 1.0)
        diff = np.max(np.abs(c[key][1:] - m[key][1:])) / scale
        assert diff <= 1e-12, f"{key}: {diff}"
    assert np.array_equal(c["storage.active"][1:], m["storage.active"][1:])
    hc, hm = master.apexes(c)[0], master.apexes(m)[0]
    assert len(hc) == len(hm) >= 3
    assert np.max(np.abs(hc - hm)) <= 1e-12
    # And it hops: the IEHA (preset from the bound .ssv) sustains them.
    assert hc[-1] - 0.3 > 0.9 * (hc[0] - 0.3)


def test_the_ssp_sets_the_ieha_preset(ssp_runs):
    """Without the bound preset the IEHA would be Table 2.1's toe actuator (a 35 mm bore):
    the push could not move the rod 5 mm against the spring in the stance."""
    c, _ = ssp_runs["storage"]
    push = np.ptp(c["rod.position"][1:])
    assert 4e-3 < push < 7e-3, push


def test_fmpy_simulate_ssp_agrees_with_libcosim(monopod_ssp, ssp_runs):
    c, _ = ssp_runs["storage"]  # the .ssp's own controller.mode, 2
    f = run_fmpy.run(monopod_ssp, HORIZON)
    # simulate_ssp's time sums the steps in floating point and may take one more: compare
    # the communication points both have (fmpy's row k is libcosim's point k + 1).
    n = min(len(c["time"]) - 1, len(f["time"]))
    assert np.allclose(f["time"][:n], c["time"][1:n + 1], rtol=0, atol=1e-9)
    rp_c, rp_f = c["accumulator.pressure"][1:n + 1], f["accumulator.pressure"][:n]
    assert abs(rp_f[0] - 29e5) < 0.05e5 and abs(rp_c[0] - 29e5) < 0.05e5, "the preset's Rp of 29 bar"
    assert np.max(np.abs(rp_f - rp_c)) < 0.01e5
    hc, hf = master.apexes(c)[0], master.apexes({k: v[:n] for k, v in f.items()})[0]
    assert len(hf) == len(hc) >= 3, (hf, hc)
    assert np.max(np.abs(hf - hc)) < 1e-6


def test_the_ssd_is_the_python_masters_system(ssd, fmu_path, monopod_fmu):
    """The connections are examples/monopod.py's CONNECTIONS, every connector a variable of its
    FMU with the matching causality (checked without libcosim)."""
    from fmpy import read_model_description

    connections = sorted((c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector"))
                         for c in ssd.iterfind(".//ssd:Connection", NS))
    assert connections == sorted(master.CONNECTIONS)
    for component in ssd.iterfind(".//ssd:Component", NS):
        fmu = {"ieha": fmu_path, "monopod": monopod_fmu}[component.get("name")]
        assert component.get("source") == f"resources/{component.get('name')}.fmu"
        names = {v.name: v for v in read_model_description(str(fmu)).modelVariables}
        for connector in component.iterfind(".//ssd:Connector", NS):
            assert names[connector.get("name")].causality == connector.get("kind"), connector.get("name")


def test_the_ssd_has_what_omsimulator_needs(ssd):
    """OMSimulator (3.0) refuses names that are not identifiers, imports as FMUs only the
    components of type application/x-fmu-sharedlibrary, and reads its master and step from
    an org.openmodelica annotation of the system that each component names. The step is the
    one libcosim reads from the com.opensimulationplatform annotation."""
    system = ssd.find("ssd:System", NS)
    components = system.findall("ssd:Elements/ssd:Component", NS)
    for name in [ssd.get("name"), system.get("name")] + [c.get("name") for c in components]:
        assert name.isidentifier(), name
    assert all(c.get("type") == "application/x-fmu-sharedlibrary" for c in components)
    oms = "ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/oms:Annotations/oms:SimulationInformation"
    (solver,) = system.findall(oms, NS)
    assert solver.get("method") == "oms_ma"
    assert all(c.find(oms, NS).get("name") == solver.get("name") for c in components)
    osp = ssd.find("ssd:DefaultExperiment//osp:FixedStepAlgorithm", NS)
    assert float(solver.get("fixedStepSize")) == float(osp.get("baseStepSize")) == master.STEP


def test_the_ssp_validates_against_the_ssp_1_0_schema(monopod_ssp):
    """SSP 1.0's normative XSD, as fmpy ships it (fmpy/ssp/schema): fmpy's read_ssd validates
    the .ssd and every parameter file it binds."""
    from fmpy.ssp.ssd import read_ssd

    system = read_ssd(str(monopod_ssp)).system
    bound = {c.name: [p.name for b in c.parameterBindings for s in b.parameterValues for p in s.parameters]
             for c in system.elements}
    assert bound["monopod"] == ["controller.mode"]
    assert len(bound["ieha"]) == 10
