"""Helpers of the Python tests of the IEHA FMU: an fmpy FMU2Slave with a recording logger,
and small assertion helpers. The fixtures that use them are in conftest.py."""

import math
import os
from collections import namedtuple
from pathlib import Path



import numpy as np
from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2OK,
    fmi2True,
)

REPOSITORY = Path(__file__).resolve().parents[2]


def fmu_file():
    """$IEHA_FMU, or the FMU `cargo xtask fmu` writes in this checkout."""
    return Path(os.environ.get("IEHA_FMU", REPOSITORY / "target" / "fmu" / "ieha.fmu"))


def fmi3_fmu_file():
    """$IEHA_FMU3, or the FMI 3.0 FMU `cargo xtask fmu` writes in this checkout."""
    return Path(os.environ.get("IEHA_FMU3", REPOSITORY / "target" / "fmu" / "ieha-fmi3.fmu"))


def monopod_fmu_file():
    """$MONOPOD_FMU, or the monopod FMU `cargo xtask fmu` writes in this checkout."""
    return Path(os.environ.get("MONOPOD_FMU", REPOSITORY / "target" / "fmu" / "monopod.fmu"))


def monopod_ssp_file():
    """$MONOPOD_SSP, or the monopod system `cargo xtask fmu` packs in this checkout."""
    return Path(os.environ.get("MONOPOD_SSP", REPOSITORY / "target" / "fmu" / "monopod.ssp"))


def default_start(name):
    """The start value the packaged modelDescription.xml declares for `name`."""
    from fmpy import read_model_description

    for v in read_model_description(str(fmu_file())).modelVariables:
        if v.name == name:
            return float(v.start)
    raise KeyError(name)

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
STATUS_CATEGORIES = ("logStatusError", "logStatusWarning", "logStatusDiscard", "logStatusFatal")
DEBUG_CATEGORIES = ("logCalls", "logEvents")

# What the instance logged: status (fmi2Status), category, message (exactly as the FMU passed
# it: a printf format, so a literal '%' arrives as '%%'), instance (the instanceName argument).
LogRecord = namedtuple("LogRecord", "status category message instance")


def printf(message):
    """The text a printf-style host logger prints for `message` with no arguments ('%%' -> '%').

    Raises TypeError/ValueError if the message holds an unescaped conversion such as '%s',
    which a C host would expand by reading variadic arguments that were never passed."""
    return message % ()


class Slave:
    """One FMU2Slave instance with its own callbacks: everything it logs lands in `self.log`.

    `call(fname, ...)` calls an fmi2 function on the instance and returns its status instead
    of raising (fmpy raises FMICallException for any status above fmi2Warning)."""

    def __init__(self, fmu_dir, md, name, guid=None, logging_on=False, instantiate=True, model_exchange=False):
        self.name = name
        self.md = md
        self.variables = {v.name: v for v in md.modelVariables}
        self.log = []
        # The callbacks object (and the ctypes function objects in it) must outlive the
        # instance: the FMU keeps the logger pointer it was given.
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._on_log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        # fmpy's FMU2Model instantiates with fmi2ModelExchange, FMU2Slave with fmi2CoSimulation.
        kind, interface = (FMU2Model, md.modelExchange) if model_exchange else (FMU2Slave, md.coSimulation)
        self.fmu = kind(
            guid=md.guid if guid is None else guid,
            unzipDirectory=str(fmu_dir),
            modelIdentifier=interface.modelIdentifier,
            instanceName=name,
        )
        self.freed = False
        if instantiate:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    def _on_log(self, env, instance_name, status, category, message):
        def text(b):
            return None if b is None else b.decode("utf-8", errors="replace")

        self.log.append(LogRecord(status, text(category), text(message), text(instance_name)))

    # -- log inspection -------------------------------------------------------------------

    def records(self, status=None, category=None):
        return [
            r
            for r in self.log
            if (status is None or r.status == status) and (category is None or r.category == category)
        ]

    def errors(self):
        return self.records(status=ERROR)

    def log_text(self):
        return "\n".join(f"  [{r.status} {r.category}] {r.message}" for r in self.log) or "  (nothing)"

    # -- calls ----------------------------------------------------------------------------

    def call(self, fname, *args):
        """Status of `fname(component, *args)` (an fmi2* function), without raising."""
        try:
            status = getattr(self.fmu, fname)(self.fmu.component, *args)
        except FMICallException as e:
            return e.status
        return fmi2OK if status is None else status

    def vrs(self, names):
        return [self.variables[n].valueReference for n in names]

    def set_value(self, name, value):
        """Sets one variable by name with the setter of its type; returns the status."""
        v = self.variables[name]
        setter = {
            "Real": self.fmu.setReal,
            "Integer": self.fmu.setInteger,
            "Boolean": self.fmu.setBoolean,
            "Enumeration": self.fmu.setInteger,
        }[v.type]
        try:
            setter([v.valueReference], [value])
        except FMICallException as e:
            return e.status
        return OK

    def get_reals(self, names):
        return self.fmu.getReal(self.vrs(names))

    def do_step(self, t, h, no_set_prior=fmi2True):
        return self.call("fmi2DoStep", t, h, no_set_prior)

    def initialize(self, start_values=None, start_time=0.0, stop_time=None):
        """setupExperiment, initialization mode with `start_values` applied, exit."""
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        for name, value in (start_values or {}).items():
            status = self.set_value(name, value)
            assert status == OK, f"setting {name} = {value} failed ({status}):\n{self.log_text()}"
        self.fmu.exitInitializationMode()

    def step_through(self, steps, outputs, t0=0.0):
        """Takes the communication steps `steps` from t0, recording `outputs` at t0 and after
        every step. Returns a dict of numpy arrays, with 'time'."""
        refs = self.vrs(outputs)
        t = t0
        rows = [self.fmu.getReal(refs)]
        times = [t]
        for h in steps:
            status = self.do_step(t, h)
            assert status == OK, f"fmi2DoStep({t}, {h}) returned {status}:\n{self.log_text()}"
            t += h
            rows.append(self.fmu.getReal(refs))
            times.append(t)
        data = np.array(rows)
        result = {name: data[:, i] for i, name in enumerate(outputs)}
        result["time"] = np.array(times)
        return result

    def simulate(self, stop_time, h, outputs, start_values=None, start_time=0.0):
        """Initializes, then steps with constant h up to stop_time."""
        self.initialize(start_values, start_time=start_time)
        n = int(round((stop_time - start_time) / h))
        return self.step_through([h] * n, outputs, t0=start_time)

    def free(self):
        """fmi2FreeInstance (and unloading the library); also cleans up after a refused
        fmi2Instantiate. Idempotent."""
        if self.freed:
            return
        self.freed = True
        if self.fmu.component is not None:
            self.fmu.freeInstance()
        else:
            self.fmu.freeLibrary()


class SlaveFactory:
    def __init__(self, fmu_dir, md):
        self.fmu_dir, self.md = fmu_dir, md
        self.slaves = []
        self.count = 0

    def __call__(self, name=None, **kwargs):
        self.count += 1
        slave = Slave(self.fmu_dir, self.md, name or f"ieha{self.count}", **kwargs)
        self.slaves.append(slave)
        return slave

    def close(self):
        for s in reversed(self.slaves):
            s.free()


def closing_factory(make_one):
    """A fixture's body: yields a factory of `make_one(**kwargs)` instances and closes every
    one it made once the test is over."""
    made = []

    def make(**kwargs):
        made.append(make_one(**kwargs))
        return made[-1]

    yield make
    for instance in made:
        instance.close()


def assert_close(actual, expected, rel, what):
    assert math.isfinite(actual), f"{what}: {actual} is not finite"
    assert abs(actual - expected) <= rel * abs(expected), (
        f"{what}: {actual:.6g} differs from the expected {expected:.6g} by "
        f"{abs(actual / expected - 1) * 100:.3g} % (allowed {rel * 100:.3g} %)"
    )
