"""What runs on a Dask worker: one grid point = one run of the worker's FMU2Slave instance
(instantiated once per worker process, fmi2Reset between points) to its stop time, its
outputs averaged over a window, returned as a flat dict (a table row).

Self-contained on purpose (stdlib, numpy and fmpy only, nothing else of ieha_sweep): the
client registers this module to be pickled by value, so a remote worker needs fmpy and dask
but not this package, and the FMU itself travels as bytes (FmuBlob), so it needs no shared
filesystem either.
"""

import hashlib
import math
import os
import shutil
import tempfile
import time
import traceback

# Per-process cache: digest -> (unzip directory, ModelDescription), and the instance. Kept on the dask Worker
# object when there is one (a module pickled by value gets a fresh copy of its globals with
# every task, so a module-level dict would not survive from one task to the next).
_LOCAL_CACHE = {}

FMI_STATUS = {0: "OK", 1: "Warning", 2: "Discard", 3: "Error", 4: "Fatal", 5: "Pending"}


class FmuBlob:
    """The bytes of an .fmu and their SHA-256, scattered once to every worker."""

    def __init__(self, data, name="ieha.fmu"):
        self.data = bytes(data)
        self.name = name
        self.digest = hashlib.sha256(self.data).hexdigest()

    @classmethod
    def from_file(cls, path):
        with open(path, "rb") as f:
            return cls(f.read(), os.path.basename(str(path)))


def _cache_and_dir():
    try:
        from distributed import get_worker

        worker = get_worker()
    except (ImportError, ValueError):
        return _LOCAL_CACHE, tempfile.gettempdir()
    cache = getattr(worker, "_ieha_fmu_cache", None)
    if cache is None:
        cache = {}
        worker._ieha_fmu_cache = cache
    return cache, worker.local_directory


def unpacked(blob):
    """The FMU of `blob` extracted once per worker process (later tasks reuse it)."""
    from fmpy import extract, read_model_description

    cache, base = _cache_and_dir()
    hit = cache.get(blob.digest)
    if hit is not None:
        return hit
    target = os.path.join(base, f"ieha-fmu-{blob.digest[:16]}")
    if not os.path.isfile(os.path.join(target, "modelDescription.xml")):
        # Extract beside the target and rename: a second process or thread on the same
        # directory never sees a half-written FMU.
        staging = tempfile.mkdtemp(dir=base, prefix="ieha-fmu-staging-")
        archive = os.path.join(staging, blob.name)
        with open(archive, "wb") as f:
            f.write(blob.data)
        extract(archive, os.path.join(staging, "x"))
        try:
            os.rename(os.path.join(staging, "x"), target)
        except OSError:
            pass  # another task got there first
        shutil.rmtree(staging, ignore_errors=True)
    hit = (target, read_model_description(target))
    cache[blob.digest] = hit
    return hit


def _value_setter(fmu, variable, value):
    vr = [variable.valueReference]
    if variable.type == "Real":
        fmu.setReal(vr, [float(value)])
    elif variable.type in ("Integer", "Enumeration"):
        fmu.setInteger(vr, [int(value)])
    elif variable.type == "Boolean":
        fmu.setBoolean(vr, [bool(value)])
    else:
        raise TypeError(f"{variable.name}: type {variable.type} is not supported")


class _Instance:
    """One FMU2Slave per worker process and FMU, instantiated once and reset between points
    (fmi2Reset, then setupExperiment and the start values). Its logger writes into `log`,
    which each point empties first; the callbacks live as long as the instance, since the
    FMU keeps the logger pointer. A reset, setup and initialization take 0.47 ms of CPU; a
    new FMU2Slave (which loads the library again) to its freeInstance 2.15 ms."""

    def __init__(self, unzip_dir, md):
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        self.log = []
        self.runs = 0

        def on_log(env, instance, status, category, message):
            text = message.decode("utf-8", "replace") if message else ""
            self.log.append(f"[{FMI_STATUS.get(status, status)}] {text}")

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(on_log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip_dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=f"sweep-{os.getpid()}")
        self.fmu.instantiate(callbacks=self.callbacks)

    def start(self, stop_time):
        """Back to the instantiated state (fmi2Reset, except on first use) and set up."""
        self.log.clear()
        if self.runs:
            self.fmu.reset()
        self.runs += 1
        self.fmu.setupExperiment(startTime=0.0, stopTime=stop_time)

    def free(self):
        try:
            self.fmu.freeInstance()
        except Exception:  # noqa: BLE001 - freeing after an error must not mask it
            pass


def instance(blob):
    """This process's instance of the FMU of `blob`, made on first use."""
    cache, _ = _cache_and_dir()
    key = ("instance", blob.digest)
    hit = cache.get(key)
    if hit is None:
        hit = cache[key] = _Instance(*unpacked(blob))
    return hit, key, cache


def _averaged_outputs(fmu, vrs, stop, h, window, progress):
    """Steps to `stop`; the trapezoidal time average of `vrs` over the last `window` seconds
    of the values at communication points. `progress[0]` follows the time reached."""
    window_start = stop - window
    n = int(round(stop / h))
    sums = [0.0] * len(vrs)
    span = 0.0
    previous = None
    for k in range(n):
        fmu.doStep(currentCommunicationPoint=progress[0], communicationStepSize=h)
        progress[0] = (k + 1) * h
        values = fmu.getReal(vrs)
        if progress[0] > window_start - 0.5 * h:  # the first sample at the window's start opens it
            if previous is not None:
                sums = [s + 0.5 * h * (a + b) for s, a, b in zip(sums, previous, values)]
                span += h
            previous = values
    return [s / span if span > 0 else math.nan for s in sums]


def run_point(point, blob):
    """Simulate one grid point on this worker's instance of the FMU.

    point: dict with
      "index"      position in the grid (kept in the row)
      "labels"     dict of what the grid varies (copied into the row)
      "start"      start values: parameters and inputs, set before initialization
      "stop_time", "step"   horizon and communication step [s]
      "window"     averaging starts at stop_time - window [s]
      "outputs"    names whose time average over the window goes into the row (as mean.NAME)
      "read"       parameter names read back from the FMU after initialization (as NAME)
    Never raises for a failure of the FMU or of the inputs: the row then has status "error"
    and the message (with the FMU's own log lines). After a failure the instance is freed,
    and the next point on this worker gets a new one.
    """
    row = {"index": point["index"], **point.get("labels", {})}
    started = time.perf_counter()
    progress = [0.0]
    inst = None
    try:
        _, md = unpacked(blob)
        variables = {v.name: v for v in md.modelVariables}
        for name in list(point["start"]) + list(point.get("outputs", [])) + list(point.get("read", [])):
            if name not in variables:
                raise KeyError(f"the FMU has no variable {name!r}")
        inst, key, cache = instance(blob)
        fmu = inst.fmu
        stop, h = float(point["stop_time"]), float(point["step"])
        inst.start(stop)
        row["instance_run"] = inst.runs  # 1 for the instance's first point
        fmu.enterInitializationMode()
        for name, value in point["start"].items():
            _value_setter(fmu, variables[name], value)
        fmu.exitInitializationMode()
        for name in point.get("read", []):
            v = variables[name]
            get = fmu.getReal if v.type == "Real" else fmu.getInteger
            row[name] = get([v.valueReference])[0]
        outputs = list(point.get("outputs", []))
        means = _averaged_outputs(fmu, [variables[n].valueReference for n in outputs], stop, h,
                                  float(point["window"]), progress)
        row.update({f"mean.{name}": m for name, m in zip(outputs, means)})
        row["status"] = "ok"
        row["error"] = ""
        fmu.terminate()
    except Exception as e:  # noqa: BLE001 - every failure of a point becomes its row
        row["status"] = "error"
        what = f"{type(e).__name__}: {e}"
        if not str(e):
            what += " " + traceback.format_exc(limit=2).strip().splitlines()[-1]
        # What the FMU said (a Discard's reason, a refused value) is the useful part.
        said = " | ".join(inst.log[-3:]) if inst is not None else ""
        row["error"] = f"at t = {progress[0]:.6g} s: {what}" + (f" | FMU log: {said}" if said else "")
        if inst is not None:
            cache.pop(key, None)
            inst.free()
    row["wall_s"] = time.perf_counter() - started
    row["pid"] = os.getpid()
    return row
