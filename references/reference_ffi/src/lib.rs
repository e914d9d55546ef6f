//! The IEHA model's equations behind a small C API, for an outside integrator: the SciPy
//! reference of the per-piston pump (references/radau_pistons.py, which loads this cdylib
//! with ctypes). Nothing is integrated here: the caller owns the state
//! y = (x, q), the model's states `x` ([`Ieha::state`], as long as the parameters' layout
//! says) followed by the quadratures `q` ([`ieha::model::ieha::quadrature`]), and asks for
//! their rates, Jacobian and outputs at any (t, y). The rates are [`Ieha::rates_at`]: the
//! same [`ieha::model::Dynamics`] that `Ieha::advance` builds for an internal step, with the
//! pressure of Rp from the given q, and the makeup valve in its continuous form.
//!
//! # The C API
//! ```c
//! typedef struct IehaRef IehaRef;
//! /* A model at rest at t = 0, from FMI start values by name (modelDescription.xml's
//!    names, applied through the FMU's own Rust-level layer), or from the preset: Table 2.1,
//!    the per-piston pump with `pistons` pistons, spool.position = spool_over_emax*Emax.
//!    NULL on failure, with the reason in error[0..error_len] (NUL-terminated). */
//! IehaRef *ieha_ref_new(const char *const *names, const double *values, size_t count,
//!                       char *error, size_t error_len);
//! IehaRef *ieha_ref_new_pistons(uint32_t pistons, double spool_over_emax,
//!                               char *error, size_t error_len);
//! void    ieha_ref_free(IehaRef *model);
//! size_t  ieha_ref_states(const IehaRef *model);     /* length of x */
//! size_t  ieha_ref_dimension(const IehaRef *model);  /* length of y = x then q */
//! /* Each returns 0, or IEHA_REF_BAD_ARGUMENT (-1: a NULL pointer, a wrong length) or
//!    IEHA_REF_PANIC (-2: the model panicked; nothing unwinds across the boundary). */
//! int ieha_ref_initial_state(const IehaRef *m, double *y, size_t n);
//! int ieha_ref_scales(const IehaRef *m, double *scale, size_t n);
//! int ieha_ref_derivatives(const IehaRef *m, double t, const double *y, double *dy, size_t n);
//! int ieha_ref_jacobian(IehaRef *m, double t, const double *y, double *jac, size_t n);
//! int ieha_ref_outputs(const IehaRef *m, double t, const double *y, size_t n,
//!                      double *out, size_t n_out);
//! ```
//! `jac` is n*n, row-major (C order): jac[i*n + j] = d dy_i / d y_j. `out` takes the first
//! `n_out` (at most [`OUTPUT_COUNT`]) of: piston 0's chamber pressure [Pa], the pump flow
//! [m3/s], the eccentricity E [m], the rod position Y [m], the cylinder pressures pA, pB
//! [Pa] (the [`ieha::model::Outputs`] of that state, as the FMU reports them).
//!
//! # The Jacobian
//! The block d(dx)/dx is the one our SDIRK2 gets from [`ieha::solver::jacobian`]: the
//! analytic Jacobian of the averaged model, forward differences scaled to each state for
//! the detailed forms (which have no analytic one). The quadratures' blocks are forward
//! differences here: their rows d(dq)/dx, and the one column through which q acts back on
//! the motion, d(dx)/d(Rp's fluid volume) (the pressure of Rp; the other quadratures act on
//! nothing, their columns are zero). An implicit method needs the Jacobian only for its
//! Newton iterations: a rough one costs iterations, not accuracy.
//!
//! All of this crate's `unsafe` is in this file: every pointer is checked for NULL, every
//! length against the model's, and every call runs under `catch_unwind`.

use ieha::fmi2::{Instance, Kind, Model, Status};
use ieha::fmu::IehaFmu;
use ieha::model::ieha::quadrature;
use ieha::model::params::PumpModel;
use ieha::model::{Ieha, Parameters};
use ieha::solver::{JacobianWork, OdeSystem};
use nalgebra::DMatrix;
use std::ffi::{CStr, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// Return codes.
pub const IEHA_REF_OK: c_int = 0;
pub const IEHA_REF_BAD_ARGUMENT: c_int = -1;
pub const IEHA_REF_PANIC: c_int = -2;

/// The number of values [`ieha_ref_outputs`] can write.
pub const OUTPUT_COUNT: usize = 6;

/// A model and the scratch space of its Jacobian.
pub struct IehaRef {
    model: Ieha,
    jacobian: DMatrix<f64>,
    work: JacobianWork,
}

impl IehaRef {
    fn new(model: Ieha) -> Self {
        Self { model, jacobian: DMatrix::zeros(0, 0), work: JacobianWork::default() }
    }

    pub fn model(&self) -> &Ieha {
        &self.model
    }

    pub fn states(&self) -> usize {
        self.model.state().len()
    }

    pub fn dimension(&self) -> usize {
        self.states() + quadrature::COUNT
    }

    /// The state at rest at t = 0: x, then q.
    pub fn initial_state(&self, y: &mut [f64]) {
        let n = self.states();
        y[..n].copy_from_slice(self.model.state());
        y[n..].copy_from_slice(self.model.quadratures());
    }

    /// The states' scales ([`OdeSystem::scales`], [`Ieha::quadrature_scales`]).
    pub fn scales(&self, y: &[f64], scale: &mut [f64]) {
        let n = self.states();
        let (sx, sq) = scale.split_at_mut(n);
        self.model.dynamics_with(&y[n..]).scales(&y[..n], sx);
        self.model.quadrature_scales(sq);
    }

    /// dy/dt at (t, y).
    pub fn derivatives(&self, t: f64, y: &[f64], dy: &mut [f64]) {
        let n = self.states();
        let (x, q) = y.split_at(n);
        let (dx, dq) = dy.split_at_mut(n);
        self.model.rates_at(t, x, q, dx, dq);
    }

    /// The dense Jacobian d(dy)/dy at (t, y), row-major into `jac` (n*n), as the module doc
    /// describes.
    pub fn jacobian(&mut self, t: f64, y: &[f64], jac: &mut [f64]) {
        let (n, dim) = (self.states(), self.dimension());
        let mut f = vec![0.0; dim];
        self.derivatives(t, y, &mut f);
        let mut scale = vec![0.0; dim];
        self.scales(y, &mut scale);
        jac.iter_mut().for_each(|v| *v = 0.0);
        // d(dx)/dx: our integrator's, at Rp's pressure from q.
        let Self { model, jacobian, work } = self;
        let (x, q) = y.split_at(n);
        ieha::solver::jacobian(&model.dynamics_with(q), t, x, &f[..n], jacobian, work);
        for i in 0..n {
            for j in 0..n {
                jac[i * dim + j] = jacobian[(i, j)];
            }
        }
        // d(dq)/dx and d(dx)/d(Rp's fluid volume): forward differences.
        let mut yp = y.to_vec();
        let mut fp = vec![0.0; dim];
        let columns = (0..n).chain([n + quadrature::ACCUMULATOR_VOLUME]);
        for j in columns {
            let delta = f64::EPSILON.sqrt() * y[j].abs().max(scale[j]);
            yp[j] = y[j] + delta;
            let delta = yp[j] - y[j];
            self.derivatives(t, &yp, &mut fp);
            let rows = if j < n { n..dim } else { 0..dim };
            for i in rows {
                jac[i * dim + j] = (fp[i] - f[i]) / delta;
            }
            yp[j] = y[j];
        }
    }

    /// The outputs of [`OUTPUT_COUNT`] (see the module doc) at (t, y).
    pub fn outputs(&self, t: f64, y: &[f64]) -> [f64; OUTPUT_COUNT] {
        let n = self.states();
        let o = self.model.outputs_of(t, &y[..n], &y[n..]);
        let piston = if self.model.layout().pistons > 0 { o.piston_pressure } else { f64::NAN };
        [piston, o.pump_flow, o.eccentricity, o.rod_position, o.cylinder_p_a, o.cylinder_p_b]
    }
}

/// A model from FMI start values by name, through the FMU's Rust-level layer (set in the
/// instantiated state, then initialized at t = 0): the same names, checks and start
/// values as the FMU itself.
pub fn from_start_values(start_values: &[(&str, f64)]) -> Result<IehaRef, String> {
    let mut instance = Instance::<IehaFmu>::co_simulation("reference").ok_or("fmi2Instantiate (Rust layer) refused")?;
    for &(name, value) in start_values {
        let v = IehaFmu::VARIABLES.iter().find(|v| v.name == name).ok_or_else(|| format!("no variable {name}"))?;
        let status = match v.kind {
            Kind::Real => instance.set_real(&[v.value_reference], &[value]),
            Kind::Integer if value.fract() == 0.0 && value.abs() <= i32::MAX as f64 => {
                instance.set_integer(&[v.value_reference], &[value as i32])
            }
            Kind::Integer => return Err(format!("{name} is an Integer, {value} is not")),
            _ => return Err(format!("{name}: only Real and Integer variables can be set here")),
        };
        if status != Status::Ok {
            return Err(format!("setting {name} = {value} returned {status:?}"));
        }
    }
    let steps = [
        instance.setup_experiment(None, 0.0, None),
        instance.enter_initialization_mode(),
        instance.exit_initialization_mode(),
    ];
    if steps.iter().any(|s| *s != Status::Ok) {
        return Err(format!("initialization returned {steps:?}"));
    }
    Ok(IehaRef::new(instance.model().model().clone()))
}

/// The preset: Table 2.1 with the per-piston pump of `pistons` pistons, the spool at
/// `spool_over_emax` times Emax (the Fig. 2.9 step is -0.95), at rest at t = 0: what
/// benches/work_precision.rs `per_piston` runs.
pub fn pistons_preset(pistons: u32, spool_over_emax: f64) -> Result<IehaRef, String> {
    let mut p = Parameters::table_2_1();
    p.model.pump = PumpModel::Pistons;
    p.pump.pistons = pistons;
    let problems = p.problems();
    if !problems.is_empty() {
        return Err(problems.join("; "));
    }
    if !spool_over_emax.is_finite() {
        return Err(format!("the spool position {spool_over_emax} is not finite"));
    }
    let spool = spool_over_emax * p.carriage.e_max;
    let mut model = Ieha::new(p, 0.0);
    model.inputs.spool_position = spool;
    Ok(IehaRef::new(model))
}

// ---------------------------------------------------------------------------------------------
// The C boundary.

/// Runs `f`, turning a panic into [`IEHA_REF_PANIC`].
fn guarded(f: impl FnOnce() -> c_int) -> c_int {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(IEHA_REF_PANIC)
}

/// Writes `message` NUL-terminated into `error[..len]`, cut to fit.
///
/// # Safety
/// `error` is NULL or valid for `len` bytes.
unsafe fn write_error(error: *mut c_char, len: usize, message: &str) {
    if error.is_null() || len == 0 {
        return;
    }
    let bytes = message.as_bytes();
    let n = bytes.len().min(len - 1);
    // SAFETY: `error` is valid for `len` bytes and n + 1 <= len.
    unsafe {
        std::ptr::copy_nonoverlapping(bytes.as_ptr(), error as *mut u8, n);
        *error.add(n) = 0;
    }
}

/// A model handed out to C, or NULL with the reason in `error`.
///
/// # Safety
/// As [`write_error`].
unsafe fn hand_out(
    result: std::thread::Result<Result<IehaRef, String>>,
    error: *mut c_char,
    len: usize,
) -> *mut IehaRef {
    let message = match result {
        Ok(Ok(model)) => return Box::into_raw(Box::new(model)),
        Ok(Err(message)) => message,
        Err(_) => "the model panicked while being built".to_string(),
    };
    // SAFETY: passed on from the caller.
    unsafe { write_error(error, len, &message) };
    std::ptr::null_mut()
}

/// # Safety
/// `names` and `values` are valid for `count` entries (or NULL with `count` = 0), each name
/// a NUL-terminated string; `error` is NULL or valid for `error_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_new(
    names: *const *const c_char,
    values: *const f64,
    count: usize,
    error: *mut c_char,
    error_len: usize,
) -> *mut IehaRef {
    let parsed = (|| -> Result<Vec<(String, f64)>, String> {
        if count == 0 {
            return Ok(Vec::new());
        }
        if names.is_null() || values.is_null() {
            return Err("names or values is NULL".into());
        }
        (0..count)
            .map(|i| {
                // SAFETY: both arrays hold `count` entries (the caller's contract).
                let (name, value) = unsafe { (*names.add(i), *values.add(i)) };
                if name.is_null() {
                    return Err(format!("name {i} is NULL"));
                }
                // SAFETY: a non-NULL NUL-terminated string (the caller's contract).
                let name = unsafe { CStr::from_ptr(name) }.to_str().map_err(|_| format!("name {i} is not UTF-8"))?;
                Ok((name.to_string(), value))
            })
            .collect()
    })();
    let result = catch_unwind(|| {
        let pairs = parsed?;
        let borrowed: Vec<(&str, f64)> = pairs.iter().map(|(n, v)| (n.as_str(), *v)).collect();
        from_start_values(&borrowed)
    });
    // SAFETY: passed on from the caller.
    unsafe { hand_out(result, error, error_len) }
}

/// # Safety
/// `error` is NULL or valid for `error_len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_new_pistons(
    pistons: u32,
    spool_over_emax: f64,
    error: *mut c_char,
    error_len: usize,
) -> *mut IehaRef {
    let result = catch_unwind(|| pistons_preset(pistons, spool_over_emax));
    // SAFETY: passed on from the caller.
    unsafe { hand_out(result, error, error_len) }
}

/// # Safety
/// `model` is NULL or a pointer from `ieha_ref_new*` not yet freed.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_free(model: *mut IehaRef) {
    if !model.is_null() {
        // SAFETY: a pointer from Box::into_raw (the caller's contract); dropping cannot panic
        // (plain vectors and matrices).
        drop(unsafe { Box::from_raw(model) });
    }
}

/// # Safety
/// `model` is NULL or a live pointer from `ieha_ref_new*`. 0 for NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_states(model: *const IehaRef) -> usize {
    // SAFETY: NULL or live (the caller's contract).
    unsafe { model.as_ref() }.map_or(0, IehaRef::states)
}

/// # Safety
/// `model` is NULL or a live pointer from `ieha_ref_new*`. 0 for NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_dimension(model: *const IehaRef) -> usize {
    // SAFETY: NULL or live (the caller's contract).
    unsafe { model.as_ref() }.map_or(0, IehaRef::dimension)
}

/// The model, and `n` checked against its dimension.
///
/// # Safety
/// `model` is NULL or a live pointer from `ieha_ref_new*`.
unsafe fn checked<'a>(model: *const IehaRef, n: usize) -> Option<&'a IehaRef> {
    // SAFETY: NULL or live (the caller's contract).
    unsafe { model.as_ref() }.filter(|m| m.dimension() == n)
}

/// A slice from C: NULL is refused.
///
/// # Safety
/// `ptr` is NULL or valid for `n` values (for writing, with `mutable`) for the call.
unsafe fn slice<'a>(ptr: *const f64, n: usize) -> Option<&'a [f64]> {
    // SAFETY: the caller's contract.
    (!ptr.is_null()).then(|| unsafe { std::slice::from_raw_parts(ptr, n) })
}

/// # Safety
/// As [`slice`], for writing.
unsafe fn slice_mut<'a>(ptr: *mut f64, n: usize) -> Option<&'a mut [f64]> {
    // SAFETY: the caller's contract.
    (!ptr.is_null()).then(|| unsafe { std::slice::from_raw_parts_mut(ptr, n) })
}

/// # Safety
/// `model` is NULL or live; `y` is NULL or valid for `n` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_initial_state(model: *const IehaRef, y: *mut f64, n: usize) -> c_int {
    // SAFETY: the caller's contract.
    let (Some(m), Some(y)) = (unsafe { checked(model, n) }, unsafe { slice_mut(y, n) }) else {
        return IEHA_REF_BAD_ARGUMENT;
    };
    guarded(|| {
        m.initial_state(y);
        IEHA_REF_OK
    })
}

/// The scales at the initial state.
///
/// # Safety
/// `model` is NULL or live; `scale` is NULL or valid for `n` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_scales(model: *const IehaRef, scale: *mut f64, n: usize) -> c_int {
    // SAFETY: the caller's contract.
    let (Some(m), Some(scale)) = (unsafe { checked(model, n) }, unsafe { slice_mut(scale, n) }) else {
        return IEHA_REF_BAD_ARGUMENT;
    };
    guarded(|| {
        let mut y = vec![0.0; n];
        m.initial_state(&mut y);
        m.scales(&y, scale);
        IEHA_REF_OK
    })
}

/// # Safety
/// `model` is NULL or live; `y` and `dy` are NULL or valid for `n` values and do not
/// overlap.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_derivatives(
    model: *const IehaRef,
    t: f64,
    y: *const f64,
    dy: *mut f64,
    n: usize,
) -> c_int {
    // SAFETY: the caller's contract.
    let (Some(m), Some(y), Some(dy)) =
        (unsafe { checked(model, n) }, unsafe { slice(y, n) }, unsafe { slice_mut(dy, n) })
    else {
        return IEHA_REF_BAD_ARGUMENT;
    };
    guarded(|| {
        m.derivatives(t, y, dy);
        IEHA_REF_OK
    })
}

/// # Safety
/// `model` is NULL or live and not used elsewhere during the call; `y` is NULL or valid
/// for `n` values, `jac` NULL or valid for `n*n`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_jacobian(
    model: *mut IehaRef,
    t: f64,
    y: *const f64,
    jac: *mut f64,
    n: usize,
) -> c_int {
    let Some(nn) = n.checked_mul(n) else {
        return IEHA_REF_BAD_ARGUMENT;
    };
    // SAFETY: the caller's contract (NULL or live and exclusive).
    let m = unsafe { model.as_mut() }.filter(|m| m.dimension() == n);
    // SAFETY: the caller's contract.
    let (Some(m), Some(y), Some(jac)) = (m, unsafe { slice(y, n) }, unsafe { slice_mut(jac, nn) }) else {
        return IEHA_REF_BAD_ARGUMENT;
    };
    guarded(|| {
        m.jacobian(t, y, jac);
        IEHA_REF_OK
    })
}

/// # Safety
/// `model` is NULL or live; `y` is NULL or valid for `n` values, `out` NULL or valid for
/// `n_out` (at most [`OUTPUT_COUNT`]).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn ieha_ref_outputs(
    model: *const IehaRef,
    t: f64,
    y: *const f64,
    n: usize,
    out: *mut f64,
    n_out: usize,
) -> c_int {
    if n_out > OUTPUT_COUNT {
        return IEHA_REF_BAD_ARGUMENT;
    }
    // SAFETY: the caller's contract.
    let (Some(m), Some(y), Some(out)) =
        (unsafe { checked(model, n) }, unsafe { slice(y, n) }, unsafe { slice_mut(out, n_out) })
    else {
        return IEHA_REF_BAD_ARGUMENT;
    };
    guarded(|| {
        out.copy_from_slice(&m.outputs(t, y)[..n_out]);
        IEHA_REF_OK
    })
}
