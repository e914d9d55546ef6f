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

Several FMUs (a system): pass more entries and `connections` as (from_fmu, from_var, to_fmu,
to_var) of the same type; libcosim then transfers the outputs at every communication point.
"""

import zipfile
import xml.etree.ElementTree as ET

import numpy as np

NANOS = 1_000_000_000


def nanoseconds(seconds):
    return int(round(seconds * NANOS))


def variables_of(fmu_path):
    """name -> (value reference, type) from the FMU's modelDescription.xml."""
    with zipfile.ZipFile(fmu_path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    out = {}
    for v in root.iter("ScalarVariable"):
        kind = next(c.tag for c in v if c.tag in ("Real", "Integer", "Boolean", "String", "Enumeration"))
        out[v.get("name")] = (int(v.get("valueReference")), kind)
    return out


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

    log_output_level(CosimLogLevel.WARNING if log_level is None else log_level)  # libcosim logs every FMI Library call at its default level
    step_ns = nanoseconds(step)
    steps = int(round(stop_time / step))
    if step_ns <= 0 or steps <= 0:
        raise ValueError(f"step {step} s and stop time {stop_time} s must be positive (libcosim counts in ns)")
    execution = CosimExecution.from_step_size(step_size=step_ns)
    if not execution._CosimExecution__ptr:
        raise RuntimeError("libcosim could not create the execution")
    index, variables, slaves = {}, {}, []
    for name, path in fmus.items():
        slave = CosimLocalSlave(fmu_path=str(path), instance_name=name)
        if not slave.ptr():
            raise RuntimeError(f"libcosim could not load {path}")
        slaves.append(slave)  # keep it alive as long as the execution
        index[name] = execution.add_local_slave(local_slave=slave)
        if index[name] < 0:
            raise RuntimeError(f"libcosim refused the slave {name} ({path})")
        variables[name] = variables_of(path)
    setters = {
        "Real": (execution.real_initial_value, float),
        "Integer": (execution.integer_initial_value, int),
        "Enumeration": (execution.integer_initial_value, int),
        "Boolean": (execution.boolean_initial_value, bool),
    }
    for name, values in (start_values or {}).items():
        for var, value in values.items():
            ref, kind = variables[name][var]
            setter, cast = setters[kind]
            if not setter(index[name], ref, cast(value)):
                raise RuntimeError(f"libcosim refused the start value {name}.{var} = {value}")
    connectors = {"Real": execution.connect_real_variables, "Integer": execution.connect_integer_variables,
                  "Boolean": execution.connect_boolean_variables}
    for a, va, b, vb in connections:
        (ra, kind), (rb, _) = variables[a][va], variables[b][vb]
        if not connectors[kind](index[a], ra, index[b], rb):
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
                ref, kind = variables[name][var]
                row[(name, var)] = readers[kind][0](index[name], [ref])[0]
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
