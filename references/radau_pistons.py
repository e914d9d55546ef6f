"""The independent reference of the per-piston pump (model.pump = 1): the model's very
equations, from the `ieha` crate through the C API of references/reference_ffi, integrated by
SciPy's variable-step, variable-order implicit Runge-Kutta method Radau IIA (order 5,
scipy.integrate.solve_ivp) at a tight tolerance. Not our integrator: only the right-hand
side (and, as a Newton aid, its Jacobian) is ours.

    cargo build --release -p ieha-reference-ffi
    .venv/bin/python references/radau_pistons.py target/release/libieha_reference_ffi.so \\
        target/bench/reference [--pistons 10,20,40] [--rtol 1e-8] [--cross-check]
    cargo bench --bench work_precision -- --pistons    (compares against what it finds)

`cargo xtask bench` does all three (the benchmark reads target/bench/reference). The
experiment is benches/work_precision.rs `per_piston`: Table 2.1, the per-piston pump with N
pistons, the Fig. 2.9 spool step X = -0.95 Emax from rest at t = 0, to 40 ms. For each N it
writes OUT_DIR/pistons_<N>.csv: piston 0's chamber pressure, the pump flow (and E, Y, pA,
pB) every 10 us over 20-40 ms, from Radau's dense output; OUT_DIR/pistons_<N>_fine.csv, piston
0's pressure every 1 us; and OUT_DIR/pistons_timing.csv
with the wall time and SciPy's counters.

Tolerances: rtol (1e-8 by default) and atol = rtol times each state's scale (the model's
own `scales`: 10 bar for the pump lines, what 10 bar compresses into a piston chamber for
its liquid content, Emax for E...), the per-component error test of SciPy. The longest
step is capped at 0.1 ms (a piston's port crosses its channel gap in 0.64 ms at 3000 rpm),
so that no step can stride over a port's opening.

The Jacobian passed as `jac` is the crate's (references/reference_ffi/src/lib.rs: for the
per-piston pump, forward differences of the model's equations; the model has no analytic
one). --cross-check also integrates the first N without `jac` (SciPy's own differences)
and with SciPy's BDF, and prints and writes (OUT_DIR/pistons_crosscheck.csv) how far they
are from the Radau reference.

--stop and --window shorten the run (the smoke test of references/reference_ffi runs 1 ms).

`Model(lib, 0, start_values={...})` builds any configuration from FMI start values instead
(ieha_ref_new): tests/python/test_scipy_reference.py compares the FMU with this integration
on the Fig. 2.9 step of the averaged model and on 20 ms of the per-piston one.
"""

import argparse
import csv
import ctypes
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices; the machine is shared
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

SPOOL_OVER_EMAX = -0.95
SAMPLE = 1e-5
# The fine file's spacing: what the benchmark interpolates at its own step ends.
FINE_SAMPLE = 1e-6
WINDOW = (0.02, 0.04)
MAX_STEP = 1e-4
OUTPUTS = ["piston0.pressure", "pump.flow", "carriage.eccentricity", "rod.position", "cylinder.p_a", "cylinder.p_b"]

_double_p = ctypes.POINTER(ctypes.c_double)


class Model:
    """One model of the cdylib: rates, Jacobian and outputs at (t, y), y = (x, q)."""

    def __init__(self, lib, pistons, spool_over_emax=SPOOL_OVER_EMAX, start_values=None):
        """The preset of `pistons` pistons, or, given `start_values` (FMI name -> value), the
        FMU's defaults with those set (`pistons` and `spool_over_emax` then unused)."""
        self.lib = lib
        error = ctypes.create_string_buffer(512)
        if start_values is None:
            self.ptr = lib.ieha_ref_new_pistons(pistons, spool_over_emax, error, len(error))
        else:
            names = (ctypes.c_char_p * len(start_values))(*[k.encode() for k in start_values])
            values = (ctypes.c_double * len(start_values))(*[float(v) for v in start_values.values()])
            self.ptr = lib.ieha_ref_new(names, values, len(start_values), error, len(error))
        if not self.ptr:
            what = f"N = {pistons}" if start_values is None else f"the start values {start_values}"
            raise SystemExit(f"radau_pistons.py: the model refused {what}: {error.value.decode()}")
        self.n = lib.ieha_ref_dimension(self.ptr)
        self.states = lib.ieha_ref_states(self.ptr)
        self._dy = np.empty(self.n)
        self.calls = {"rhs": 0, "jac": 0}

    def close(self):
        if self.ptr:
            self.lib.ieha_ref_free(self.ptr)
            self.ptr = None

    def _check(self, rc, what):
        if rc != 0:
            raise RuntimeError(f"ieha_ref_{what} returned {rc}")

    def initial_state(self):
        y = np.empty(self.n)
        self._check(self.lib.ieha_ref_initial_state(self.ptr, y.ctypes.data, self.n), "initial_state")
        return y

    def scales(self):
        s = np.empty(self.n)
        self._check(self.lib.ieha_ref_scales(self.ptr, s.ctypes.data, self.n), "scales")
        return s

    def rhs(self, t, y):
        y = np.ascontiguousarray(y, dtype=np.float64)
        dy = np.empty(self.n)
        self.calls["rhs"] += 1
        self._check(self.lib.ieha_ref_derivatives(self.ptr, float(t), y.ctypes.data, dy.ctypes.data, self.n), "derivatives")
        return dy

    def jacobian(self, t, y):
        y = np.ascontiguousarray(y, dtype=np.float64)
        jac = np.empty((self.n, self.n))
        self.calls["jac"] += 1
        self._check(self.lib.ieha_ref_jacobian(self.ptr, float(t), y.ctypes.data, jac.ctypes.data, self.n), "jacobian")
        return jac

    def outputs(self, t, y):
        y = np.ascontiguousarray(y, dtype=np.float64)
        out = np.empty(len(OUTPUTS))
        self._check(
            self.lib.ieha_ref_outputs(self.ptr, float(t), y.ctypes.data, self.n, out.ctypes.data, len(out)), "outputs"
        )
        return out


def load(path):
    lib = ctypes.CDLL(str(path))
    vp, sz, c = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double
    lib.ieha_ref_new_pistons.argtypes = [ctypes.c_uint32, c, ctypes.c_char_p, sz]
    lib.ieha_ref_new_pistons.restype = vp
    lib.ieha_ref_new.argtypes = [ctypes.POINTER(ctypes.c_char_p), ctypes.POINTER(c), sz, ctypes.c_char_p, sz]
    lib.ieha_ref_new.restype = vp
    lib.ieha_ref_free.argtypes = [vp]
    lib.ieha_ref_free.restype = None
    for name in ["ieha_ref_states", "ieha_ref_dimension"]:
        getattr(lib, name).argtypes = [vp]
        getattr(lib, name).restype = sz
    lib.ieha_ref_initial_state.argtypes = [vp, vp, sz]
    lib.ieha_ref_scales.argtypes = [vp, vp, sz]
    lib.ieha_ref_derivatives.argtypes = [vp, c, vp, vp, sz]
    lib.ieha_ref_jacobian.argtypes = [vp, c, vp, vp, sz]
    lib.ieha_ref_outputs.argtypes = [vp, c, vp, sz, vp, sz]
    for name in ["ieha_ref_initial_state", "ieha_ref_scales", "ieha_ref_derivatives", "ieha_ref_jacobian", "ieha_ref_outputs"]:
        getattr(lib, name).restype = ctypes.c_int
    return lib


def integrate(model, stop, rtol, method="Radau", use_jac=True, max_step=MAX_STEP):
    """solve_ivp from rest to `stop`; (solution, wall seconds)."""
    y0 = model.initial_state()
    atol = rtol * model.scales()
    t0 = time.perf_counter()
    sol = solve_ivp(
        model.rhs,
        (0.0, stop),
        y0,
        method=method,
        rtol=rtol,
        atol=atol,
        jac=model.jacobian if use_jac else None,
        dense_output=True,
        max_step=max_step,
    )
    wall = time.perf_counter() - t0
    if not sol.success:
        raise SystemExit(f"radau_pistons.py: {method} failed: {sol.message}")
    return sol, wall


def sample(model, sol, window, spacing=SAMPLE):
    """The times every `spacing` over the window, and the outputs there (rows)."""
    k = int(round((window[1] - window[0]) / spacing))
    times = window[0] + spacing * np.arange(k + 1)
    states = sol.sol(times)
    rows = np.array([model.outputs(t, states[:, i]) for i, t in enumerate(times)])
    if not np.all(np.isfinite(rows)):
        raise SystemExit("radau_pistons.py: an output is not finite")
    return times, rows


def metrics(rows, reference):
    """(max piston 0 pressure difference, % of the reference's range; pump-flow peak to
    peak, % off the reference's), as the benchmark computes them."""
    span = lambda v: v.max() - v.min()  # noqa: E731
    p = 100.0 * np.abs(rows[:, 0] - reference[:, 0]).max() / span(reference[:, 0])
    ripple = 100.0 * abs(span(rows[:, 1]) / span(reference[:, 1]) - 1.0)
    return p, ripple


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("library", help="the cdylib of references/reference_ffi (libieha_reference_ffi.so)")
    ap.add_argument("out_dir")
    ap.add_argument("--pistons", default="10,20,40", help="comma-separated piston counts N")
    ap.add_argument("--rtol", type=float, default=1e-8)
    ap.add_argument("--method", default="Radau", choices=["Radau", "BDF"])
    ap.add_argument("--no-jac", action="store_true", help="let SciPy difference the Jacobian itself")
    ap.add_argument("--stop", type=float, default=WINDOW[1], help="end of the run [s]")
    ap.add_argument("--window", type=float, nargs=2, default=None, help="sampled window [s] (default 20-40 ms)")
    ap.add_argument("--cross-check", action="store_true", help="also Radau without jac and BDF, for the first N")
    args = ap.parse_args()
    window = tuple(args.window) if args.window else WINDOW
    if not (0.0 <= window[0] < window[1] <= args.stop + 1e-12):
        raise SystemExit(f"radau_pistons.py: window {window} outside 0..{args.stop}")
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    lib = load(args.library)
    jac_label = "SciPy's differences" if args.no_jac else "the crate's (forward differences of the model)"
    timings = []
    for n in [int(v) for v in args.pistons.split(",") if v.strip()]:
        model = Model(lib, n)
        try:
            sol, wall = integrate(model, args.stop, args.rtol, args.method, not args.no_jac)
            times, rows = sample(model, sol, window)
            steps = len(sol.sol.ts) - 1
            path = out_dir / f"pistons_{n}.csv"
            with open(path, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["time"] + OUTPUTS)
                for t, r in zip(times, rows):
                    w.writerow([repr(float(t))] + [repr(float(v)) for v in r])
            # Piston 0's pressure every FINE_SAMPLE: linear interpolation in it is within
            # about 0.02 % of the pressure's range, where the SAMPLE rows are 2 % off.
            fine_times, fine_rows = sample(model, sol, window, FINE_SAMPLE)
            with open(out_dir / f"pistons_{n}_fine.csv", "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["time", OUTPUTS[0]])
                for t, r in zip(fine_times, fine_rows):
                    w.writerow([repr(float(t)), repr(float(r[0]))])
            timings.append([n, args.stop, wall, args.method, args.rtol, not args.no_jac, sol.nfev, sol.njev, sol.nlu, steps])
            print(
                f"radau_pistons.py: N = {n}: {args.method} rtol {args.rtol:g}, {model.n} states, {args.stop:g} s in "
                f"{wall:.1f} s wall ({steps} steps, {sol.nfev} rhs, {sol.njev} jac, {sol.nlu} LU; jac: {jac_label}) -> {path}",
                flush=True,
            )
            if args.cross_check and len(timings) == 1:
                cross_check(model, n, args, window, rows, out_dir)
        finally:
            model.close()
    with open(out_dir / "pistons_timing.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["pistons", "stop_time_s", "wall_s", "method", "rtol", "our_jacobian", "nfev", "njev", "nlu", "steps"])
        w.writerows(timings)


def cross_check(model, n, args, window, reference, out_dir):
    """The first N again by other routes, against the reference just computed."""
    results = []
    for label, method, rtol, use_jac in [
        ("Radau, SciPy's own Jacobian", "Radau", args.rtol, False),
        ("BDF, our Jacobian", "BDF", args.rtol, True),
        ("Radau, 10x looser rtol", "Radau", 10 * args.rtol, True),
    ]:
        sol, wall = integrate(model, args.stop, rtol, method, use_jac)
        _, rows = sample(model, sol, window)
        p, ripple = metrics(rows, reference)
        results.append([label, method, rtol, use_jac, wall, p, ripple])
        print(
            f"radau_pistons.py: cross-check N = {n}, {label} (rtol {rtol:g}): "
            f"piston 0 pressure {p:.3g} % of its range, ripple {ripple:.3g} % off the reference ({wall:.1f} s)",
            flush=True,
        )
    with open(out_dir / "pistons_crosscheck.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["variant", "method", "rtol", "our_jacobian", "wall_s", "p0_err_pct_range", "ripple_pct"])
        w.writerows(results)


if __name__ == "__main__":
    sys.exit(main())
