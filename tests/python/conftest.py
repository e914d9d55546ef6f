"""Fixtures of the Python test suite of the IEHA FMU (pytest + fmpy).

The FMU under test is $IEHA_FMU, by default target/fmu/ieha.fmu of this checkout (built by
`cargo xtask fmu`).

  fmu_path           path of the .fmu (fails with "run cargo xtask fmu first" if it is absent)
  fmu_dir            the FMU extracted once per session
  model_description  fmpy's ModelDescription of the packaged modelDescription.xml
  variables          name -> fmpy ScalarVariable
  vr                 name -> value reference (unique across types, and the same in the FMI 3.0
                     FMU)
  defaults           parameter name -> start value declared in the packaged XML
  make_slave         factory of ieha_support.Slave (FMU2Slave + a logger recording
                     (status, category, message) per instance); frees its slaves after the test
  make_module_slave  the same, freed after the module (for runs shared by several tests)
  fmu3_path          path of the FMI 3.0 FMU ($IEHA_FMU3, by default target/fmu/ieha-fmi3.fmu,
                     also built by `cargo xtask fmu`), for test_fmi3*.py
  fmu3_dir, md3      the FMI 3.0 FMU extracted once per session, and fmpy's ModelDescription of it
  monopod_fmu        path of the monopod FMU ($MONOPOD_FMU, by default target/fmu/monopod.fmu,
                     also built by `cargo xtask fmu`), for test_monopod*.py and test_libcosim.py
  monopod_ssp        path of the monopod system ($MONOPOD_SSP, by default target/fmu/monopod.ssp,
                     packed by `cargo xtask fmu`), for test_libcosim_monopod.py
"""

import os
from pathlib import Path

import pytest
from fmpy import extract, read_model_description

from ieha_support import SlaveFactory, fmi3_fmu_file, fmu_file, monopod_fmu_file, monopod_ssp_file

# An unexpected skip fails the session; the expected ones are listed there.
pytest_plugins = ["skip_policy"]


def missing_fmu_message(path):
    return (
        f"the FMU {path} does not exist: run cargo xtask fmu first "
        "(from the repository root), or point IEHA_FMU at an ieha.fmu"
    )


def pytest_sessionstart(session):
    # One clear message instead of an error per test.
    path = fmu_file()
    if not path.is_file():
        pytest.exit(missing_fmu_message(path), returncode=pytest.ExitCode.TESTS_FAILED)


@pytest.fixture(scope="session")
def fmu_path():
    path = fmu_file()
    if not path.is_file():
        pytest.fail(missing_fmu_message(path), pytrace=False)
    return path


def built(path, what, variable):
    """`path`, which `cargo xtask fmu` writes; the test fails with what to do if it is absent."""
    if not path.is_file():
        pytest.fail(f"the {what} {path} does not exist: run cargo xtask fmu first, or point {variable} at one",
                    pytrace=False)
    return path


@pytest.fixture(scope="session")
def fmu3_path():
    return built(fmi3_fmu_file(), "FMI 3.0 FMU", "IEHA_FMU3")


@pytest.fixture(scope="session")
def fmu3_dir(fmu3_path, tmp_path_factory):
    return extract(str(fmu3_path), str(tmp_path_factory.mktemp("ieha_fmi3")))


@pytest.fixture(scope="session")
def md3(fmu3_dir):
    return read_model_description(fmu3_dir)


@pytest.fixture(scope="session")
def monopod_fmu():
    return built(monopod_fmu_file(), "monopod FMU", "MONOPOD_FMU")


@pytest.fixture(scope="session")
def monopod_ssp():
    return built(monopod_ssp_file(), "monopod system", "MONOPOD_SSP")


@pytest.fixture(scope="session")
def fmu_dir(fmu_path, tmp_path_factory):
    return Path(extract(str(fmu_path), str(tmp_path_factory.mktemp("ieha_fmu"))))


@pytest.fixture(scope="session")
def model_description(fmu_dir):
    return read_model_description(str(fmu_dir))


@pytest.fixture(scope="session")
def variables(model_description):
    return {v.name: v for v in model_description.modelVariables}


@pytest.fixture(scope="session")
def vr(variables):
    return {name: v.valueReference for name, v in variables.items()}


@pytest.fixture
def make_slave(fmu_dir, model_description):
    factory = SlaveFactory(fmu_dir, model_description)
    yield factory
    factory.close()


@pytest.fixture(scope="module")
def make_module_slave(fmu_dir, model_description):
    factory = SlaveFactory(fmu_dir, model_description)
    yield factory
    factory.close()


@pytest.fixture(scope="session")
def defaults(model_description):
    """Start value of every parameter, as the packaged modelDescription.xml declares it."""
    out = {}
    for v in model_description.modelVariables:
        if v.causality == "parameter":
            out[v.name] = int(v.start) if v.type == "Integer" else float(v.start)
    return out


