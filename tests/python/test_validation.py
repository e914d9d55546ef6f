"""The packaged FMU as a file and at instantiation: schema validity, ModelStructure, capability
flags, GUID.

fmpy's validate_fmu only reads the XML: it catches neither a wrong GUID nor a missing binary,
so the GUID checks instantiate the FMU.
"""

import hashlib
import math
import pathlib
import re
import subprocess
import sys
import zipfile
from ctypes import byref

import pytest
from fmpy.fmi2 import fmi2CoSimulation, fmi2False, fmi2ModelExchange
from fmpy.validation import validate_fmu
from lxml import etree

from ieha_support import ERROR, OK

SOURCE_XML = pathlib.Path(__file__).resolve().parents[2] / "modelDescription" / "modelDescription.xml"


@pytest.fixture(scope="module")
def packaged_xml(fmu_path):
    with zipfile.ZipFile(fmu_path) as z:
        return etree.fromstring(z.read("modelDescription.xml"))


def test_validate_fmu_finds_no_problem(fmu_path):
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "validate_fmu: " + "\n".join(problems)


def test_fmu_manipulation_toolbox_check_passes(fmu_path, tmp_path):
    """The FMU Manipulation Toolbox's conformity and semantic checks (`fmutool -check`, a
    second, independent validator). It reports in its log, so the verdict lines are read
    and no ERROR or WARNING line may appear."""
    fmutool = pathlib.Path(sys.executable).with_name("fmutool")
    copy = tmp_path / "ieha.fmu"  # fmutool works on its input's directory
    copy.write_bytes(fmu_path.read_bytes())
    run = subprocess.run([str(fmutool), "-input", str(copy), "-check"], capture_output=True, text=True, timeout=120)
    log = run.stdout + run.stderr
    assert run.returncode == 0, log
    assert "seems to be compliant with FMI-2.0" in log, log
    assert "No semantic error against the FMI-2 standard" in log, log
    bad = [line for line in log.splitlines() if re.match(r"^(ERROR|WARNING)\b", line)]
    assert bad == [], log


def test_archive_holds_the_description_and_the_linux64_binary(fmu_path, model_description):
    with zipfile.ZipFile(fmu_path) as z:
        names = set(z.namelist())
    assert "modelDescription.xml" in names
    assert f"binaries/linux64/{model_description.coSimulation.modelIdentifier}.so" in names


def test_both_interfaces_share_one_binary(model_description):
    assert model_description.fmiVersion == "2.0"
    assert model_description.coSimulation.modelIdentifier == "ieha"
    assert model_description.modelExchange.modelIdentifier == "ieha"


def test_every_output_is_in_model_structure_outputs(model_description):
    md = model_description
    index = {id(v): i + 1 for i, v in enumerate(md.modelVariables)}  # 1-based, as in the XML
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    listed = [u.variable for u in md.outputs]
    assert outputs, "the model has no outputs"
    assert len(listed) == len({id(v) for v in listed}), "an output is listed twice"
    assert {v.name for v in listed} == {v.name for v in outputs}
    # Listed in the order of ModelVariables, as the standard's "ordered list" asks.
    assert [index[id(v)] for v in listed] == sorted(index[id(v)] for v in listed)
    # Co-Simulation: every output with initial="calculated" (or "approx") is an initial unknown.
    calculated = {v.name for v in outputs if v.initial in ("calculated", "approx")}
    assert calculated <= {u.variable.name for u in md.initialUnknowns}


def test_declared_variable_names_the_brief_relies_on(variables):
    expected = {
        "spool.position": ("input", "Real"),
        "load.force": ("input", "Real"),
        "storage.active": ("input", "Boolean"),
        "rod.position": ("output", "Real"),
        "rod.velocity": ("output", "Real"),
        "rod.force": ("output", "Real"),
        "carriage.eccentricity": ("output", "Real"),
        "carriage.velocity": ("output", "Real"),
        "carriage.p_a": ("output", "Real"),
        "carriage.p_b": ("output", "Real"),
        "pump.flow": ("output", "Real"),
        "cylinder.p_a": ("output", "Real"),
        "cylinder.p_b": ("output", "Real"),
        "distributor.position": ("output", "Real"),
        "pump.pistons": ("parameter", "Integer"),
        "solver.method": ("parameter", "Integer"),
        "solver.step": ("parameter", "Real"),
        "load.mass": ("parameter", "Real"),
        "model.pump": ("parameter", "Integer"),
        "model.distributor": ("parameter", "Integer"),
        "distributor.opening_law": ("parameter", "Integer"),
        "pump.leakage": ("output", "Real"),
        "pump.piston_pressure": ("output", "Real"),
        "pump.friction_power": ("output", "Real"),
    }
    for name, (causality, type_) in expected.items():
        assert name in variables, name
        assert (variables[name].causality, variables[name].type) == (causality, type_), name
    params = [v for v in variables.values() if v.causality == "parameter"]
    assert all(v.variability == "fixed" for v in params), "all parameters are fixed"


@pytest.mark.parametrize(
    "flag, value",
    [
        ("canHandleVariableCommunicationStepSize", "true"),
        ("canGetAndSetFMUstate", "true"),
        ("canSerializeFMUstate", "true"),
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canInterpolateInputs", "true"),
        ("canRunAsynchronuously", "false"),
        ("canNotUseMemoryManagementFunctions", "true"),
        ("providesDirectionalDerivative", "true"),
    ],
)
def test_capability_flags(packaged_xml, model_description, flag, value):
    cs = packaged_xml.find("CoSimulation")
    # Declared explicitly (the XSD default of every flag is false, so "true" must be written).
    assert cs.get(flag) == value, f"{flag}={cs.get(flag)!r}"
    assert getattr(model_description.coSimulation, flag) is (value == "true")


def test_the_flags_say_what_the_fmu_does(packaged_xml, make_slave):
    """canInterpolateInputs: a first input derivative is taken; maxOutputDerivativeOrder = 1:
    order 1 is given, order 2 refused; canRunAsynchronuously false: fmi2CancelStep is an error;
    providesDirectionalDerivative true: an output with respect to an input is given (0: no
    output feeds through an input), a parameter as a known refused (docs/fmi.md)."""
    from ctypes import c_double, c_int, c_uint

    cs = packaged_xml.find("CoSimulation")
    assert cs.get("maxOutputDerivativeOrder") == "1"
    s = make_slave("flags")
    s.initialize({"spool.position": -2.5e-4})
    assert s.do_step(0.0, 1e-3) == OK
    spool, rod = (c_uint * 1)(*s.vrs(["spool.position"])), (c_uint * 1)(*s.vrs(["rod.position"]))
    one, two, value = (c_int * 1)(1), (c_int * 1)(2), (c_double * 1)(1e-3)
    assert s.call("fmi2SetRealInputDerivatives", spool, 1, one, value) == OK, s.log_text()
    assert s.call("fmi2GetRealOutputDerivatives", rod, 1, one, value) == OK, s.log_text()
    assert value[0] > 0.0, "the rod moves to +Y"
    assert s.call("fmi2GetRealOutputDerivatives", rod, 1, two, value) == ERROR
    assert s.call("fmi2CancelStep") == ERROR
    assert s.call("fmi2Reset") == OK
    s.initialize({"spool.position": -2.5e-4})
    assert s.do_step(0.0, 1e-3) == OK
    assert s.call("fmi2GetDirectionalDerivative", rod, 1, spool, 1, (c_double * 1)(1.0), value) == OK, s.log_text()
    assert value[0] == 0.0
    mass = (c_uint * 1)(*s.vrs(["load.mass"]))
    assert s.call("fmi2GetDirectionalDerivative", rod, 1, mass, 1, (c_double * 1)(1.0), value) == ERROR
    assert [r.message.split(":")[0] for r in s.errors()] == [
        "fmi2GetRealOutputDerivatives", "fmi2CancelStep", "fmi2GetDirectionalDerivative"], s.log_text()


# The outputs storage.active switches at once (the active distributor), and the only input any
# output depends on directly.
FEEDTHROUGH = {"distributor.position", "power.shaft", "power.hydraulic", "pump.friction_power", "pump.piston_pressure"}


@pytest.mark.parametrize("options", [{}, {"model.pump": 1}, {"model.distributor": 1}],
                         ids=["averaged", "pistons", "rotary distributor"])
def test_only_the_declared_outputs_feed_through_an_input(make_slave, model_description, options):
    """Outputs depend on the continuous states, and directly on an input only where the
    ModelStructure says so: the active distributor (storage.active) switches the circuit at
    once. Setting the inputs between steps changes exactly those outputs before the next
    fmi2DoStep (the averaged model), or some of them (the detailed models, where the pump's
    sides are states of their own: one ModelStructure serves every configuration)."""
    md = model_description
    outputs = [u.variable.name for u in md.outputs]
    assert all(u.dependencies is not None for u in md.outputs), "an output declares no dependencies"
    feedthrough = {u.variable.name: {d.name for d in u.dependencies if d.causality == "input"} for u in md.outputs}
    assert {n for n, d in feedthrough.items() if d} == FEEDTHROUGH
    assert all(d <= {"storage.active"} for d in feedthrough.values()), feedthrough
    s = make_slave()
    s.initialize({"spool.position": -4e-4, **options})
    for i in range(20):
        assert s.do_step(i * 1e-4, 1e-4) == OK, s.log_text()
    before = dict(zip(outputs, s.get_reals(outputs)))
    for name, value in [("spool.position", 3e-4), ("load.force", 50.0), ("load.position", 0.1),
                        ("load.velocity", 0.2), ("storage.active", False)]:
        assert s.set_value(name, value) == OK
    assert dict(zip(outputs, s.get_reals(outputs))) == before
    assert s.set_value("storage.active", True) == OK
    after = dict(zip(outputs, s.get_reals(outputs)))
    changed = {n for n in outputs if after[n] != before[n]}
    if options:
        assert changed and changed <= FEEDTHROUGH, changed
        return
    assert changed == FEEDTHROUGH
    # Storage: the cylinder is cut off and the ideal pump charges Rp, |Q|*p_Rp into the
    # shaft plus the pistons' friction (at the delivery pressure p_Rp).
    assert after["distributor.position"] == 0.0 and after["power.hydraulic"] == 0.0
    assert after["pump.friction_power"] > 0.0
    assert after["power.shaft"] == pytest.approx(
        after["pump.flow"] * after["accumulator.pressure"] + after["pump.friction_power"], rel=1e-12)


def _perturbed(v):
    if v.type == "Integer":
        return int(v.start) + 1 if v.max is None or int(v.start) + 1 <= int(v.max) else int(v.start) - 1
    start = float(v.start)
    return 1.1 * start if start != 0.0 else 0.01


# Knobs whose effect shows only in another mode: they are perturbed in that context (the
# baseline is taken in the same context).
CONTEXT = {
    "load.position": {"load.mode": 1},
    "load.velocity": {"load.mode": 1},
    "load.mode": {"load.position": 0.05, "load.velocity": 0.01},
    # The parameters of the detailed models, in them (the pistons start at Rp's pressure, the
    # distributor closed: none of the declared initial values may move).
    **{name: {"model.pump": 1} for name in ("pump.port_angle", "pump.gap_angle", "pump.port_area",
                                            "pump.dead_volume", "pump.piston_mass", "pump.clearance",
                                            "pump.piston_length", "pump.friction_coefficient",
                                            "fluid.viscosity", "fluid.air_fraction")},
    **{name: {"model.distributor": 1} for name in ("distributor.opening_law", "distributor.inertia",
                                                   "distributor.displacement", "distributor.damping",
                                                   "distributor.area", "pump.line_volume")},
}


def test_initial_unknowns_depend_on_what_they_declare(make_slave, model_description):
    """In initialization mode, changing one parameter or input changes exactly the initial
    unknowns whose dependencies list it (dependencies="" : none). Parameters that change a
    value they are not declared for mean a missing dependency."""
    md = model_description
    # Derivatives (Model Exchange) declare no dependencies: they depend on everything.
    unknowns = [u.variable.name for u in md.initialUnknowns if u.dependencies is not None]
    declared = {u.variable.name: {d.name for d in u.dependencies} for u in md.initialUnknowns if u.dependencies is not None}
    knobs = [
        v
        for v in md.modelVariables
        if v.causality in ("parameter", "input") and v.type in ("Real", "Integer")
    ]
    s = make_slave()
    s.initialize()  # just to be sure a plain initialization works

    def initial_values(context, knob=None):
        assert s.call("fmi2Reset") == OK
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        for name, value in context.items():
            assert s.set_value(name, value) == OK, s.log_text()
        if knob is not None:
            assert s.set_value(knob.name, _perturbed(knob)) == OK, s.log_text()
        return dict(zip(unknowns, s.get_reals(unknowns)))

    problems = []
    plain = initial_values({})
    for v in knobs:
        context = CONTEXT.get(v.name, {})
        baseline = initial_values(context) if context else plain
        values = initial_values(context, v)
        # A 10 % change of a parameter a value depends on moves it by far more than 1e-12;
        # less is rounding (the accumulator's pressure goes through its volume and back).
        changed = {n for n in unknowns if not math.isclose(values[n], baseline[n], rel_tol=1e-12, abs_tol=0.0)}
        expected = {n for n in unknowns if v.name in declared[n]}
        if changed != expected:
            problems.append(f"{v.name}: changes {sorted(changed)}, declared for {sorted(expected)}")
    assert not problems, "\n".join(problems)
    assert not s.errors(), s.log_text()


def test_declared_initial_values_follow_from_the_parameters(make_slave):
    """rod.position starts at cylinder.initial_position; with the carriage centred on a
    symmetric underlapped spool, P->A and A->T are equal orifices, so each carriage chamber
    sits at half the supply pressure; nothing moves and no flow is delivered at E = 0."""
    s = make_slave()
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert s.set_value("cylinder.initial_position", 0.1) == OK
    assert s.set_value("valve.supply_pressure", 2.0e6) == OK
    names = ["rod.position", "carriage.p_a", "carriage.p_b", "carriage.eccentricity", "pump.flow",
             "rod.velocity", "distributor.position"]
    y, pa, pb, e, q, v, d = s.get_reals(names)
    assert y == pytest.approx(0.1, rel=1e-12)
    assert pa == pytest.approx(1.0e6, rel=1e-12)
    assert pb == pytest.approx(1.0e6, rel=1e-12)
    assert (e, q, v, d) == (0.0, 0.0, 0.0, 0.0)


def test_guid_is_accepted(make_slave, model_description):
    assert re.fullmatch(r"\{[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}\}",
                        model_description.guid)
    s = make_slave(logging_on=True)
    assert s.fmu.component is not None
    assert not s.errors(), s.log_text()
    s.initialize()
    assert s.do_step(0.0, 1e-3) == OK


@pytest.mark.skipif(not SOURCE_XML.is_file(), reason="modelDescription source not available")
def test_guid_is_the_content_hash_of_the_source_description(model_description):
    """build.rs derives the GUID from the source modelDescription.xml (SHA-256, first 16 bytes
    in GUID form): a mismatch means the FMU is stale (run cargo xtask fmu) or the GUID random."""
    text = SOURCE_XML.read_text(encoding="utf-8").replace("\r\n", "\n")
    h = hashlib.sha256(text.encode("utf-8")).hexdigest()[:32]
    guid = "{%s-%s-%s-%s-%s}" % (h[0:8], h[8:12], h[12:16], h[16:20], h[20:32])
    assert model_description.guid == guid, "the FMU is not built from the current modelDescription.xml"


def test_wrong_guid_makes_instantiate_fail_with_a_logged_error(make_slave, model_description):
    wrong = "{00000000-1111-2222-3333-444444444444}"
    assert wrong != model_description.guid
    s = make_slave("wrong_guid", guid=wrong, instantiate=False)
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.fmu.instantiate(callbacks=s.callbacks, loggingOn=False)
    assert s.fmu.component is None
    errors = s.errors()
    assert errors, "fmi2Instantiate refused the GUID without logging why"
    msg = errors[-1].message
    assert "fmi2Instantiate" in msg and wrong in msg, msg
    assert errors[-1].category == "logStatusError"
    assert errors[-1].instance == "wrong_guid"


def test_both_interface_types_instantiate_and_others_are_refused(make_slave, model_description, fmu_dir):
    s = make_slave("kinds", instantiate=False)
    f = s.fmu
    resources = (pathlib.Path(fmu_dir) / "resources").as_uri().encode()
    for kind, refused in ((fmi2ModelExchange, False), (fmi2CoSimulation, False), (7, True)):
        component = f.fmi2Instantiate(b"kinds", kind, model_description.guid.encode(), resources,
                                      byref(s.callbacks), fmi2False, fmi2False)
        assert (component is None) == refused, kind
        if component is not None:
            f.fmi2FreeInstance(component)
    errors = s.errors()
    assert len(errors) == 1 and "fmuType 7" in errors[0].message, s.log_text()
    assert errors[0].status == ERROR
