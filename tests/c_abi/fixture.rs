//! What the C-ABI tests share: the variables they use, read from the model description that
//! tests/dlopen loads; an instance initialized at a spool position; the reference run; and the
//! check that an instance recovers from an fmi2Error.

use crate::dlopen::{self, Causality, ERROR, Inst, Kind, OK};
use fmi_sys::fmi2 as sys;
use std::ffi::CStr;
use std::sync::OnceLock;

/// The FMU refuses arrays longer than this (its documented bound); anything above is garbage.
pub const HUGE: usize = (1 << 24) + 1;

/// A Real parameter of the model description: value reference, start, min, max.
#[derive(Clone, Copy, Debug)]
pub struct Param {
    pub vr: u32,
    pub start: f64,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

/// The value references and start values the tests name, and the variables by kind and
/// causality.
pub struct Variables {
    pub guid: &'static CStr,
    pub resources: &'static CStr,
    pub spool: u32,
    pub load_force: u32,
    /// The Real outputs, in the order of ModelVariables.
    pub outputs: Vec<u32>,
    pub params: Vec<Param>,
    pub all_reals: Vec<u32>,
    pub e_max: f64,
    pub solver_step_vr: u32,
    pub solver_method_vr: u32,
    pub pistons_vr: u32,
    pub storage_vr: u32,
    pub model_pump_vr: u32,
    pub model_distributor_vr: u32,
    /// The Real locals (initial="calculated"): never settable.
    pub locals: Vec<u32>,
    /// The Integer variables (all fixed parameters): value reference, declared min and max.
    pub integers: Vec<(u32, i32, i32)>,
}

/// The variables of the packaged FMU, read once.
pub fn fmu() -> &'static Variables {
    static VARIABLES: OnceLock<Variables> = OnceLock::new();
    VARIABLES.get_or_init(|| {
        let d = dlopen::fmu();
        let real = |name: &str| {
            let v = d.var(name);
            assert_eq!(v.kind, Kind::Real, "{name}");
            v.vr
        };
        let mut params = Vec::new();
        let mut outputs = Vec::new();
        let mut all_reals = Vec::new();
        let mut locals = Vec::new();
        let mut integers = Vec::new();
        for v in &d.vars {
            match v.kind {
                Kind::Integer => {
                    let (min, max) = (v.min.expect("Integer min"), v.max.expect("Integer max"));
                    integers.push((v.vr, min as i32, max as i32));
                }
                Kind::Real => {
                    all_reals.push(v.vr);
                    match v.causality {
                        Causality::Output => outputs.push(v.vr),
                        Causality::Local => locals.push(v.vr),
                        Causality::Parameter => params.push(Param {
                            vr: v.vr,
                            start: v.start.expect("parameters have a start"),
                            min: v.min,
                            max: v.max,
                        }),
                        _ => {}
                    }
                }
                Kind::Boolean => {}
            }
        }
        Variables {
            guid: &d.guid,
            resources: &d.resources,
            spool: real("spool.position"),
            load_force: real("load.force"),
            outputs,
            params,
            all_reals,
            e_max: {
                real("carriage.e_max");
                d.start("carriage.e_max")
            },
            solver_step_vr: real("solver.step"),
            solver_method_vr: d.vr("solver.method"),
            pistons_vr: d.vr("pump.pistons"),
            storage_vr: d.vr("storage.active"),
            model_pump_vr: d.vr("model.pump"),
            model_distributor_vr: d.vr("model.distributor"),
            locals,
            integers,
        }
    })
}

impl Inst {
    /// Instantiated, spool at `x_fraction`*e_max, initialized at t = 0 with `stop`.
    pub fn ready(name: &str, x_fraction: f64, stop: Option<f64>) -> Inst {
        let i = Inst::new(name);
        i.init(x_fraction, stop);
        i
    }

    pub fn init(&self, x_fraction: f64, stop: Option<f64>) {
        let f = fmu();
        assert_eq!(self.set_real(&[f.spool], &[x_fraction * f.e_max]), OK);
        self.initialize(stop);
    }

    /// Runs `n` steps of `h` from `t0`, reversing the spool at step `n/3`; returns the outputs
    /// after every step, as bits.
    pub fn run(&self, t0: f64, h: f64, n: usize) -> Vec<Vec<u64>> {
        let f = fmu();
        let mut trace = Vec::with_capacity(n);
        for k in 0..n {
            if k == n / 3 {
                assert_eq!(self.set_real(&[f.spool], &[0.4 * f.e_max]), OK);
            }
            let t = t0 + k as f64 * h;
            assert_eq!(self.step(t, h), OK, "{}: fmi2DoStep({t}, {h})", self.name);
            trace.push(self.output_bits());
        }
        trace
    }
}

/// fmi2SetInteger of one value.
pub fn set_integer(inst: &Inst, vr: u32, n: i32) -> sys::fmi2Status {
    inst.set_integer(&[vr], &[n])
}

/// After an fmi2Error: only gets, state functions, reset and free remain; fmi2Reset brings
/// back an instance that reruns a reference scenario exactly like a fresh one.
pub fn assert_recovers_after_error(inst: &Inst, what: &str) {
    let f = fmu();
    // The error state is sticky...
    assert_eq!(inst.step(0.0, 1e-3), ERROR, "{what}: fmi2DoStep in the error state");
    assert_eq!(inst.set_real(&[f.spool], &[0.0]), ERROR, "{what}: fmi2SetReal in the error state");
    // ...values may still be read (for debugging)...
    assert_eq!(inst.get_real(&f.outputs).0, OK, "{what}: fmi2GetReal in the error state");
    // ...and fmi2Reset gives a working instance back.
    assert_eq!(inst.reset(), OK, "{what}: fmi2Reset after the error");
    inst.init(-0.95, None);
    let again = inst.run(0.0, 1e-3, 12);
    assert_eq!(again, reference_run(), "{what}: the run after fmi2Reset");
}

/// The scenario of [`assert_recovers_after_error`] on a fresh instance.
pub fn reference_run() -> Vec<Vec<u64>> {
    static REFERENCE: OnceLock<Vec<Vec<u64>>> = OnceLock::new();
    REFERENCE.get_or_init(|| Inst::ready("reference", -0.95, None).run(0.0, 1e-3, 12)).clone()
}
