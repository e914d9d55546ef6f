"""Client side: a Dask cluster (local or an existing scheduler), the FMU shipped to the workers
once, one task per grid point, the rows gathered into a table."""

import contextlib
import csv
import logging
import os
import sys
import time
import uuid

import cloudpickle

from . import worker
from .worker import FmuBlob, run_point

# Pickle the worker module by value: a remote worker (and the scheduler, which unpickles
# the task graph) then needs dask, numpy and fmpy, not this package.
cloudpickle.register_pickle_by_value(worker)


class _ByValue:
    """A function that pickles as cloudpickle's bytes of it. distributed pickles a task
    graph with plain pickle first, which names a module function by reference (and the
    scheduler then fails with "No module named 'ieha_sweep'"); the registration above only
    applies once cloudpickle is the one pickling. Unpickled, it is the function itself."""

    def __init__(self, fn):
        self.fn = fn

    def __call__(self, *args, **kwargs):
        return self.fn(*args, **kwargs)

    def __reduce__(self):
        return cloudpickle.loads, (cloudpickle.dumps(self.fn),)


@contextlib.contextmanager
def dask_client(scheduler=None, workers=None):
    """A distributed.Client on `scheduler` (tcp://host:8786), or on a LocalCluster of
    `workers` processes (default: the cores) with one thread each: an FMU instance is never
    shared between threads, and one process per core keeps the GIL out of the way."""
    from distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with LocalCluster(
        n_workers=n,
        threads_per_worker=1,
        processes=True,
        scheduler_kwargs={"dashboard": False},  # no dashboard pages on a shared machine
        # The scheduler's HTTP server (health checks) on any free local port: on the default
        # 8787, a second cluster on the machine warns "Port 8787 is already in use" on stderr.
        dashboard_address="127.0.0.1:0",
        silence_logs=logging.ERROR,
    ) as cluster, Client(cluster) as client:
        yield client


# Kept against fmpy's own pattern (examples/parameter_variation.py: dask.bag.map_partitions
# on the local process pool), measured on 40 speed-map points of 0.2 s (averaged pump), 2
# processes on a loaded 2-core machine: fmpy's takes 2.3-4.4 s in all, this 6.7-8.4 s, of
# which 3.8-5.2 s start the LocalCluster and 0.7-1.3 s close it. What this does and that does
# not: a point the FMU discards is an error row (there the compute raises: 0 of 40 rows);
# workers on other machines get the FMU (broadcast once) and the task (pickled by value)
# without a shared filesystem or this package; progress per point. The instance per worker,
# reset between points, is fmpy's (worker._Instance).
def run_sweep(client, fmu_path, points, progress=True, every=5.0, out=None):
    """Run every point of `points` (dicts for worker.run_point) on `client`; rows in grid
    order. The FMU's bytes are scattered once to every worker (broadcast), not sent per task.
    progress: "bar" (dask.distributed's text bar, for a terminal), "lines" (a plain line on
    `out` every `every` seconds and at the end, for a log or a pipe), True (the bar on a
    terminal, else lines) or False (nothing)."""
    from distributed import progress as dask_progress
    from distributed import wait

    out = out or sys.stdout
    if progress is True:
        progress = "bar" if out.isatty() else "lines"
    blob = FmuBlob.from_file(fmu_path)
    started = time.perf_counter()
    shipped = client.scatter(blob, broadcast=True)
    # pure=False: two equal points are two runs; retries=0: a failure is a row, not a retry.
    run = uuid.uuid4().hex[:8]
    futures = client.map(_ByValue(run_point), points, blob=shipped, pure=False,
                         key=[f"ieha-point-{run}-{p['index']}" for p in points])
    if progress == "bar":
        dask_progress(futures)  # dask.distributed's text progress bar, on stdout
        print(file=out)
    elif progress == "lines":
        _progress_lines(futures, every, started, out)
    wait(futures)
    rows = []
    for point, future in zip(points, futures):
        if future.status == "finished":
            rows.append(future.result())
        else:
            # A task that died outside run_point (a worker killed, a pickling failure) is
            # still a row.
            exc = future.exception()
            rows.append({"index": point["index"], **point.get("labels", {}), "status": "error",
                         "error": f"task failed: {type(exc).__name__}: {exc}"})
    # The rows are in hand: release the results and the FMU now, so that the workers hold
    # nothing when the cluster closes (retiring a worker moves the data it still holds).
    client.cancel(futures + [shipped])
    elapsed = time.perf_counter() - started
    return rows, elapsed


def _progress_lines(futures, every, started, out):
    """'k/n points done, t s' on `out` every `every` seconds until all are done, and at the end."""
    from distributed import wait

    def line():
        done = sum(1 for f in futures if f.done())
        print(f"{done}/{len(futures)} points done, {time.perf_counter() - started:.1f} s", file=out, flush=True)

    while True:
        try:
            wait(futures, timeout=every)
            break
        except TimeoutError:
            line()
    line()


def columns_of(rows):
    cols = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    # status and error last, easier to read
    return [c for c in cols if c not in ("status", "error")] + ["status", "error"]


def write_table(rows, out_dir, stem):
    """CSV always; Parquet too when pyarrow is importable (it is not a requirement)."""
    os.makedirs(out_dir, exist_ok=True)
    cols = columns_of(rows)
    path = os.path.join(out_dir, f"{stem}.csv")
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, restval="")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    written = [path]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return written
    table = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows])
    pq.write_table(table, os.path.join(out_dir, f"{stem}.parquet"))
    written.append(os.path.join(out_dir, f"{stem}.parquet"))
    return written
