//! What the FMI layer costs per communication step, in instructions (callgrind, which is
//! deterministic) or in wall time: a small host that dlopens the IEHA's and the floor FMU's
//! binaries and runs the same loops as `benches/fmi_host.rs`, each in a function of its own,
//! next to the same physics through the rlib.
//!
//!   cargo build --release --example layer_cost -p ieha && cargo build --release -p null-fmu
//!   valgrind --tool=callgrind --callgrind-out-file=target/layer.cg \
//!       target/release/examples/layer_cost [IEHA_SO] [NULL_SO]
//!   callgrind_annotate --inclusive=yes target/layer.cg | grep layer_cost::phase
//!
//! (defaults: target/release/libieha.so and target/release/libnull.so; the IEHA binary must
//! be of the same build as this example, the GUIDs are checked). Each `phase_*` function's
//! inclusive count divided by [`N`] is the cost of one iteration:
//!
//! - `phase_fmu_pairs`: fmi2DoStep(1 ms) + fmi2GetReal(10 outputs), steady state (0.2 ..
//!   0.4 s of the Fig. 2.9 step), as a master runs;
//! - `phase_rlib_pairs`: the same steps through the rlib, `Ieha::advance` + `Ieha::outputs`
//!   (the model's own evaluation of every output, the ten included): the physics of a pair;
//! - `phase_fmu_steps` / `phase_rlib_steps`: fmi2DoStep alone against `Ieha::advance` alone
//!   (0.4 .. 0.6 s);
//! - `phase_fmu_gets` / `phase_rlib_outputs`: fmi2GetReal(10) and `Ieha::outputs` repeated at
//!   one state (a second fmi2GetReal at the same state);
//! - `phase_null_pairs`, `phase_null_steps`, `phase_null_gets`: the floor FMU (fmus/null);
//! - `phase_bare`: two calls of a trivial dlopened C function.
//!
//! The layer's cost of a pair = phase_fmu_pairs - phase_rlib_pairs; the FMU and the rlib run
//! the same steps at the same times, so the model's work is the same in both (checked: the
//! values agree to the bit). Without valgrind the program prints the best wall time of each.

#[path = "../benches/common/mod.rs"]
mod common;
use common::TEN_OUTPUTS;
use fmi_sys::fmi2 as sys;
use ieha::fmi2::Model;
use ieha::fmu::IehaFmu;
use ieha::model::{Ieha, Parameters};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const COMM: f64 = 1e-3;
/// Iterations of each phase.
const N: usize = 200;
/// The floor FMU's GUID (fmus/null/src/lib.rs).
const NULL_GUID: &str = "{00000000-0000-4000-8000-6e756c6c0001}";

struct Api {
    do_step: unsafe extern "C" fn(sys::fmi2Component, f64, f64, sys::fmi2Boolean) -> sys::fmi2Status,
    get_real: unsafe extern "C" fn(sys::fmi2Component, *const u32, usize, *mut f64) -> sys::fmi2Status,
    types_platform: unsafe extern "C" fn() -> *const std::ffi::c_char,
    component: sys::fmi2Component,
    vrs: [u32; 10],
    _lib: sys::Fmi2Binding,
}

fn load(path: &PathBuf, guid: &str, vrs: [u32; 10], spool: Option<(u32, f64)>) -> Api {
    // SAFETY: an FMU binary of this workspace; loading it runs no initialisers of concern.
    let lib = unsafe { sys::Fmi2Binding::new(path) }.unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let callbacks = Box::leak(Box::new(sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler),
        allocateMemory: Some(libc::calloc),
        freeMemory: Some(libc::free),
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }));
    let name = c"layer-cost";
    let guid = std::ffi::CString::new(guid).unwrap();
    let ok = sys::fmi2Status_fmi2OK;
    macro_rules! sym {
        ($name:ident) => {
            *lib.$name.as_ref().unwrap_or_else(|e| panic!("{}: {e}", stringify!($name)))
        };
    }
    // SAFETY: the FMI calling sequence with valid strings, callbacks that live forever and
    // arrays of the stated lengths.
    let component = unsafe {
        let c = sym!(fmi2Instantiate)(
            name.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "{}: fmi2Instantiate refused (a binary of another build?)", path.display());
        assert_eq!(sym!(fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0), ok);
        if let Some((vr, x)) = spool {
            assert_eq!(sym!(fmi2SetReal)(c, &vr, 1, &x), ok);
        }
        assert_eq!(sym!(fmi2EnterInitializationMode)(c), ok);
        assert_eq!(sym!(fmi2ExitInitializationMode)(c), ok);
        c
    };
    Api {
        do_step: sym!(fmi2DoStep),
        get_real: sym!(fmi2GetReal),
        types_platform: sym!(fmi2GetTypesPlatform),
        component,
        vrs,
        _lib: lib,
    }
}

impl Api {
    #[inline(always)]
    fn step(&self, t: &mut f64) {
        // SAFETY: a live, initialized component.
        assert_eq!(unsafe { (self.do_step)(self.component, *t, COMM, 1) }, sys::fmi2Status_fmi2OK);
        *t += COMM;
    }

    #[inline(always)]
    fn get(&self, values: &mut [f64; 10]) {
        // SAFETY: a live component; ten value references and room for ten values.
        let s = unsafe { (self.get_real)(self.component, self.vrs.as_ptr(), 10, values.as_mut_ptr()) };
        assert_eq!(s, sys::fmi2Status_fmi2OK);
    }
}

/// The ten values of `Outputs`, in the order of [`TEN_OUTPUTS`].
fn ten(o: &ieha::model::Outputs) -> [f64; 10] {
    [
        o.rod_position,
        o.rod_velocity,
        o.rod_force,
        o.eccentricity,
        o.eccentricity_rate,
        o.carriage_p_a,
        o.carriage_p_b,
        o.pump_flow,
        o.cylinder_p_a,
        o.cylinder_p_b,
    ]
}

// The loops, inlined into one function per phase and FMU, each made distinct by its own
// `black_box(id)` so that the linker does not fold the floor's phases into the IEHA's
// (callgrind would count them as one).
#[inline(always)]
fn pairs(fmu: &Api, t: &mut f64, values: &mut [f64; 10]) {
    for _ in 0..N {
        fmu.step(t);
        fmu.get(values);
    }
}

#[inline(always)]
fn steps(fmu: &Api, t: &mut f64) {
    for _ in 0..N {
        fmu.step(t);
    }
}

#[inline(always)]
fn gets(fmu: &Api, values: &mut [f64; 10]) {
    for _ in 0..N {
        fmu.get(values);
    }
}

#[inline(never)]
fn phase_fmu_pairs(fmu: &Api, t: &mut f64, values: &mut [f64; 10]) {
    black_box(1);
    pairs(fmu, t, values)
}

#[inline(never)]
fn phase_fmu_steps(fmu: &Api, t: &mut f64) {
    black_box(2);
    steps(fmu, t)
}

#[inline(never)]
fn phase_fmu_gets(fmu: &Api, values: &mut [f64; 10]) {
    black_box(3);
    gets(fmu, values)
}

#[inline(never)]
fn phase_null_pairs(fmu: &Api, t: &mut f64, values: &mut [f64; 10]) {
    black_box(4);
    pairs(fmu, t, values)
}

#[inline(never)]
fn phase_null_steps(fmu: &Api, t: &mut f64) {
    black_box(5);
    steps(fmu, t)
}

#[inline(never)]
fn phase_null_gets(fmu: &Api, values: &mut [f64; 10]) {
    black_box(6);
    gets(fmu, values)
}

#[inline(never)]
fn phase_bare(f: unsafe extern "C" fn() -> *const std::ffi::c_char) {
    let f = black_box(f);
    for _ in 0..N {
        // SAFETY: fmi2GetTypesPlatform takes nothing and returns a static string.
        unsafe {
            black_box(f());
            black_box(f());
        }
    }
}

/// `Ieha::advance` to the times the FMU steps to (`t + COMM`, accumulated as a master does).
fn advance(m: &mut Ieha, t: &mut f64) {
    m.advance(*t + COMM).expect("the rlib run");
    *t += COMM;
}

#[inline(never)]
fn phase_rlib_pairs(m: &mut Ieha, t: &mut f64, values: &mut [f64; 10]) {
    for _ in 0..N {
        advance(m, t);
        *values = ten(&black_box(m.outputs()));
    }
}

#[inline(never)]
fn phase_rlib_steps(m: &mut Ieha, t: &mut f64) {
    for _ in 0..N {
        advance(m, t);
    }
}

#[inline(never)]
fn phase_rlib_outputs(m: &Ieha, values: &mut [f64; 10]) {
    for _ in 0..N {
        *values = ten(&black_box(m.outputs()));
    }
}

fn timed(best: &mut Duration, f: impl FnOnce()) {
    let start = Instant::now();
    f();
    *best = (*best).min(start.elapsed());
}

fn main() {
    let args: Vec<PathBuf> = std::env::args_os().skip(1).map(PathBuf::from).collect();
    let release = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/release");
    let ieha_so = args.first().cloned().unwrap_or_else(|| release.join("libieha.so"));
    let null_so = args.get(1).cloned().unwrap_or_else(|| release.join("libnull.so"));
    let repeats: usize = std::env::var("LAYER_COST_REPEATS").ok().and_then(|r| r.parse().ok()).unwrap_or(1);

    let vr = |name: &str| IehaFmu::VARIABLES.iter().find(|v| v.name == name).expect(name).value_reference;
    let spool = -0.95 * Parameters::table_2_1().carriage.e_max;
    let ieha_vrs = TEN_OUTPUTS.map(vr);
    let null_vrs = std::array::from_fn(|i| i as u32);

    let mut best = [Duration::MAX; 10];
    let (mut fmu_values, mut rlib_values) = ([0.0; 10], [0.0; 10]);
    for _ in 0..repeats {
        let fmu = load(&ieha_so, IehaFmu::GUID, ieha_vrs, Some((vr("spool.position"), spool)));
        let null = load(&null_so, NULL_GUID, null_vrs, None);
        let mut m = Ieha::new(Parameters::table_2_1(), 0.0);
        m.inputs.spool_position = spool;
        // The transient (0 .. 0.2 s), untimed, then the same steps on both sides.
        let (mut t_fmu, mut t_rlib, mut t_null) = (0.0, 0.0, 0.0);
        for _ in 0..N {
            fmu.step(&mut t_fmu);
            fmu.get(&mut fmu_values);
            advance(&mut m, &mut t_rlib);
            rlib_values = ten(&m.outputs());
        }
        timed(&mut best[0], || phase_fmu_pairs(&fmu, &mut t_fmu, &mut fmu_values));
        timed(&mut best[1], || phase_rlib_pairs(&mut m, &mut t_rlib, &mut rlib_values));
        assert_eq!(fmu_values.map(f64::to_bits), rlib_values.map(f64::to_bits), "the FMU and the rlib differ");
        timed(&mut best[2], || phase_fmu_steps(&fmu, &mut t_fmu));
        timed(&mut best[3], || phase_rlib_steps(&mut m, &mut t_rlib));
        timed(&mut best[4], || phase_fmu_gets(&fmu, &mut fmu_values));
        timed(&mut best[5], || phase_rlib_outputs(&m, &mut rlib_values));
        assert_eq!(fmu_values.map(f64::to_bits), rlib_values.map(f64::to_bits), "the FMU and the rlib differ");
        timed(&mut best[6], || phase_null_pairs(&null, &mut t_null, &mut fmu_values));
        timed(&mut best[7], || phase_null_steps(&null, &mut t_null));
        timed(&mut best[8], || phase_null_gets(&null, &mut fmu_values));
        timed(&mut best[9], || phase_bare(null.types_platform));
        // The instances and libraries stay loaded (freeing is not what is measured).
        std::mem::forget((fmu, null));
    }
    let names = [
        "fmu pairs",
        "rlib pairs",
        "fmu steps",
        "rlib steps",
        "fmu gets",
        "rlib outputs",
        "null pairs",
        "null steps",
        "null gets",
        "bare",
    ];
    let ns: Vec<f64> = best.iter().map(|d| d.as_nanos() as f64 / N as f64).collect();
    println!("best of {repeats}, ns per iteration ({N} iterations):");
    for (name, v) in names.iter().zip(&ns) {
        println!("  {name:>12}: {v:10.1}");
    }
    let layer = ns[0] - ns[1];
    println!("layer per pair = fmu pairs - rlib pairs = {layer:.1} ns = {:.2}x the floor pair", layer / ns[6]);
}
