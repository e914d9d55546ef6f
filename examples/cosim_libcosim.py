"""Running FMUs in libcosim (the Open Simulation Platform's co-simulation engine) from Python,
through PyPI's libcosimpy (0.0.6): load one or more FMUs, set start values by name, run a
fixed-step execution and get the samples of chosen variables at every communication point.

    from cosim_libcosim import run_fixed_step
    samples = run_fixed_step({"ieha": "target/fmu/ieha.fmu"}, step=1e-3, stop_time=0.2,
                             start_values={"ieha": {"spool.position": -0.000475}},
                             outputs={"ieha": ["rod.position", "pump.flow"]})
    samples["time"], samples["ieha"]["rod.position"]

Pitfalls of libcosimpy 0.0.6 this module handles:
- Times and step sizes are integer nanoseconds. CosimExecution.from_step_size(1e-3)
  truncates to 0 ns, gets a NULL execution from libcosimc without raising, and the next call
  (add_local_slave) segfaults. Here times are seconds, converted with round(s * 1e9), and a
  NULL pointer raises.
- Start values go through real/integer/boolean_initial_value by value reference, typed;
  this module looks the reference and the type up by name in the FMU's modelDescription.xml.
- Observers: the last-value observer, read after every step, gives the value at each
  communication point (t = step, 2 step, ...).
- A start value the FMU refuses ends the whole process (an uncaught cosim::error, exit 134).
  Here every name and start value is checked against the modelDescription, and the start
  values go through one initialization in fmpy, first; a refusal is a one-line
  StartValueError.

From the command line: python examples/cosim_libcosim.py FMU --set NAME=VALUE --output NAME
prints the outputs' last values, or "error: ..." and exits 2.

Several FMUs (a system): pass more entries and `connections` as (from_fmu, from_var, to_fmu,
to_var) of the same type; libcosim then transfers the outputs at every communication point.
"""

import argparse
import difflib
import math
import sys
from pathlib import Path

import numpy as np

NANOS = 1_000_000_000


class StartValueError(ValueError):
    """A name or a value the modelDescription (or the FMU itself) refuses; one line."""


def nanoseconds(seconds):
    return int(round(seconds * NANOS))


def model_variables(fmu_path):
    """name -> fmpy ScalarVariable, from the FMU's modelDescription.xml."""
    from fmpy import read_model_description

    return {v.name: v for v in read_model_description(str(fmu_path)).modelVariables}


def variable(variables, instance, name, what="variable"):
    """The variable `name` of `instance`, or a StartValueError naming the closest names."""
    if name in variables:
        return variables[name]
    close = difflib.get_close_matches(name, list(variables), n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(close)}?" if close else ""
    raise StartValueError(f"{instance} has no {what} {name!r}{hint}")


def checked_value(v, instance, value):
    """`value` cast to `v`'s type if it is a settable parameter or input of that type within
    its min/max; else a StartValueError."""
    where = f"{instance}.{v.name}"
    if v.causality not in ("parameter", "input") or v.variability == "constant":
        raise StartValueError(f"{where} is {'a constant' if v.variability == 'constant' else 'an ' + v.causality}"
                              f" ({v.causality}, {v.variability}): only parameters and inputs take start values")
    if v.type == "Boolean":
        if not isinstance(value, (bool, np.bool_)) and value not in (0, 1):
            raise StartValueError(f"{where} is a Boolean: got {value!r}")
        return bool(value)
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise StartValueError(f"{where} is {'an' if v.type[0] in 'IE' else 'a'} {v.type}: got {value!r}")
    if v.type in ("Integer", "Enumeration"):
        if float(value) != int(value):
            raise StartValueError(f"{where} is an {v.type}: got {value!r}")
        value = int(value)
    elif v.type == "Real":
        value = float(value)
        if not math.isfinite(value):
            raise StartValueError(f"{where} must be finite: got {value!r}")
    else:
        raise StartValueError(f"{where} is a {v.type}: not supported here")
    low, high = _bound(v, "min"), _bound(v, "max")
    if (low is not None and value < low) or (high is not None and value > high):
        unit = f" {v.unit or (v.declaredType.unit if v.declaredType else '') or ''}".rstrip()
        raise StartValueError(f"{where} = {value!r} is outside its range "
                              f"{'-inf' if low is None else low:g} .. {'inf' if high is None else high:g}{unit}")
    return value


def _bound(v, which):
    text = getattr(v, which, None)
    if text is None and v.declaredType is not None:
        text = getattr(v.declaredType, which, None)
    return None if text is None else float(text)


def check_start_values(fmus, start_values, outputs=None, connections=()):
    """Every name against its FMU's modelDescription, every start value against its variable
    (causality, type, min/max), then the start values through one initialization of each FMU
    in fmpy, so that what the FMU itself refuses is a StartValueError with the FMU's message
    and not an abort inside libcosim. Returns instance -> {name: ScalarVariable} and the start
    values cast to their variables' types."""
    unknown = [name for name in list(start_values or {}) + list(outputs or {}) if name not in fmus]
    unknown += [i for a, _, b, _ in connections for i in (a, b) if i not in fmus]
    if unknown:
        raise StartValueError(f"no FMU named {unknown[0]!r} (the FMUs are {', '.join(fmus)})")
    variables = {name: model_variables(path) for name, path in fmus.items()}
    for name, names in (outputs or {}).items():
        for var in names:
            variable(variables[name], name, var)
    for a, va, b, vb in connections:
        variable(variables[a], a, va), variable(variables[b], b, vb)
    cast = {}
    for name, values in (start_values or {}).items():
        cast[name] = {var: checked_value(variable(variables[name], name, var), name, value)
                      for var, value in values.items()}
        _initializes(fmus[name], name, variables[name], cast[name])
    return variables, cast


def _initializes(fmu_path, instance, variables, values):
    """Instantiate the FMU in fmpy, set `values` and initialize: a refusal is a StartValueError
    with the FMU's last message."""
    import shutil

    from fmpy import calloc, extract, free, read_model_description
    from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

    said = []
    callbacks = fmi2CallbackFunctions()  # kept alive until the instance is freed
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, category, message: said.append(message))
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    md = read_model_description(str(fmu_path))
    unzipped = extract(str(fmu_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=instance)
    setters = {"Real": fmu.setReal, "Integer": fmu.setInteger, "Enumeration": fmu.setInteger,
               "Boolean": fmu.setBoolean}
    try:
        fmu.instantiate(callbacks=callbacks)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        for var, value in values.items():
            setters[variables[var].type]([variables[var].valueReference], [value])
        fmu.exitInitializationMode()
        fmu.terminate()
    except Exception as e:  # noqa: BLE001 - fmpy raises FMICallException on any refusal
        message = said[-1].decode("utf-8", "replace") if said and said[-1] else str(e)
        raise StartValueError(f"{instance} refuses the start values: {message.splitlines()[0]}") from None
    finally:
        if getattr(fmu, "component", None):
            fmu.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)


def _step_count(step, stop_time):
    """The step in nanoseconds and the number of steps, both positive."""
    step_ns, steps = nanoseconds(step), int(round(stop_time / step)) if step > 0 else 0
    if step_ns <= 0 or steps <= 0:
        raise ValueError(f"step {step} s and stop time {stop_time} s must be positive (libcosim counts in ns)")
    return step_ns, steps


def run_fixed_step(fmus, step, stop_time, start_values=None, outputs=None, connections=(), log_level=None):
    """Runs the FMUs `fmus` (instance name -> path) in one libcosim execution with the fixed
    communication step `step` [s] up to `stop_time` [s].

    start_values: instance -> {variable name: value}, applied as initial values.
    outputs: instance -> [variable names] (Real, Integer or Boolean) to sample.
    connections: (from instance, from variable, to instance, to variable) tuples.
    log_level: a libcosimpy CosimLogLevel (default WARNING).
    Returns {"time": array, instance: {name: array}} with one sample per communication point
    after a step, t = step, 2*step, ..., stop_time."""
    try:
        from libcosimpy.CosimEnums import CosimVariableType
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimObserver import CosimObserver
        from libcosimpy.CosimSlave import CosimLocalSlave
    except ModuleNotFoundError as e:  # the demo's environment has no libcosim
        raise ModuleNotFoundError(f"{e.name} is not installed: install libcosim's package with "
                                  f".venv/bin/pip install -r requirements/cosim.txt", name=e.name) from e

    step_ns, steps = _step_count(step, stop_time)
    # libcosim aborts the process on a start value the FMU refuses: checked here first.
    variables, start_values = check_start_values(fmus, start_values, outputs, connections)
    log_output_level(CosimLogLevel.WARNING if log_level is None else log_level)  # libcosim logs every FMI Library call at its default level
    execution = CosimExecution.from_step_size(step_size=step_ns)
    if not execution._CosimExecution__ptr:
        raise RuntimeError("libcosim could not create the execution")
    index, slaves = {}, []
    for name, path in fmus.items():
        slave = CosimLocalSlave(fmu_path=str(path), instance_name=name)
        if not slave.ptr():
            raise RuntimeError(f"libcosim could not load {path}")
        slaves.append(slave)  # keep it alive as long as the execution
        index[name] = execution.add_local_slave(local_slave=slave)
        if index[name] < 0:
            raise RuntimeError(f"libcosim refused the slave {name} ({path})")
    setters = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
               "Enumeration": execution.integer_initial_value, "Boolean": execution.boolean_initial_value}
    for name, values in start_values.items():
        for var, value in values.items():
            v = variables[name][var]
            if not setters[v.type](index[name], v.valueReference, value):
                raise RuntimeError(f"libcosim refused the start value {name}.{var} = {value}")
    connectors = {"Real": execution.connect_real_variables, "Integer": execution.connect_integer_variables,
                  "Boolean": execution.connect_boolean_variables}
    for a, va, b, vb in connections:
        ra, rb = variables[a][va], variables[b][vb]
        if not connectors[ra.type](index[a], ra.valueReference, index[b], rb.valueReference):
            raise RuntimeError(f"libcosim refused the connection {a}.{va} -> {b}.{vb}")
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    readers = {
        "Real": (observer.last_real_values, CosimVariableType.REAL),
        "Integer": (observer.last_integer_values, CosimVariableType.INTEGER),
        "Boolean": (observer.last_boolean_values, CosimVariableType.BOOLEAN),
    }
    outputs = outputs or {}

    def sample():
        row = {}
        for name, names in outputs.items():
            for var in names:
                v = variables[name][var]
                row[(name, var)] = readers[v.type][0](index[name], [v.valueReference])[0]
        return row

    # The first step() also initializes the slaves (fmi2ExitInitializationMode).
    rows = []
    execution.real_time_simulation_enabled(False)
    for k in range(steps):
        if not execution.step():
            raise RuntimeError(f"libcosim step {k + 1} (to {(k + 1) * step} s) failed")
        rows.append(sample())
    status = execution.status()
    result = {"time": step * np.arange(1, steps + 1), "status_time": status.current_time / NANOS}
    for name, names in outputs.items():
        result[name] = {var: np.array([r[(name, var)] for r in rows]) for var in names}
    return result


def assignment(text):
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"{text!r}: expected NAME=VALUE")
    if value.lower() in ("true", "false"):
        return name, value.lower() == "true"
    try:
        return name, int(value)
    except ValueError:
        try:
            return name, float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: the value must be a number, true or false") from None


def main(argv=None):
    p = argparse.ArgumentParser(description="Run one FMU in libcosim with a fixed step and print the outputs' "
                                "last values; the start values are checked against the FMU first.")
    p.add_argument("fmu", help="the .fmu")
    p.add_argument("--set", dest="start", action="append", type=assignment, default=[], metavar="NAME=VALUE",
                   help="a start value (repeatable), e.g. --set load.mass=20")
    p.add_argument("--output", action="append", default=[], metavar="NAME", help="a variable to print (repeatable)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    p.add_argument("--stop-time", type=float, default=0.2, help="stop time [s] (default 0.2)")
    args = p.parse_args(argv)
    name = Path(args.fmu).stem  # the instance name in messages: ieha.load.mass
    try:
        result = run_fixed_step({name: args.fmu}, args.step, args.stop_time, start_values={name: dict(args.start)},
                                outputs={name: args.output})
    except (StartValueError, ValueError, OSError) as e:  # a bad name, value, step or path: one line
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"t = {result['time'][-1]:g} s" + "".join(f", {k} = {v[-1]:.6g}" for k, v in result[name].items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
