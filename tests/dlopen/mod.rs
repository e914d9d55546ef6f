//! The packaged FMU's binary (binaries/linux64/ieha.so extracted from target/fmu/ieha.fmu or
//! $IEHA_FMU, bound with fmi-sys' loader), with the variables looked up by name in its model
//! description, and an instance wrapper whose methods are the C calls. The one loader of the
//! tests that call the C API: tests/c_abi/, tests/robustness.rs and tests/long_run.rs.
//!
//! FMU states read back: a serialized FMU state is decoded with the crate's own format
//! (`ieha::fmi2::snapshot`), so a test can compare two states field by field and read the
//! whole model state (every piston, the pump lines), which no output exposes. That needs
//! the test's build of the crate and the packaged binary to be the same model: the GUIDs
//! must agree (rebuild the FMU with `cargo xtask fmu` after changing the model).

#![allow(dead_code)]

use crate::common;
use fmi::fmi2::import::Fmi2Import;
pub use fmi::fmi2::schema::Causality;
use fmi::fmi2::schema::ScalarVariableElement;
use fmi::traits::FmiImport;
use fmi_sys::fmi2 as sys;
use ieha::fmi2::Model;
use ieha::fmi2::snapshot::{self, Snapshot};
use ieha::fmu::IehaFmu;
use std::collections::HashMap;
use std::ffi::{CString, c_char};
use std::ptr::null_mut;
use std::sync::OnceLock;

pub const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
pub const WARNING: sys::fmi2Status = sys::fmi2Status_fmi2Warning;
pub const DISCARD: sys::fmi2Status = sys::fmi2Status_fmi2Discard;
pub const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
pub const FATAL: sys::fmi2Status = sys::fmi2Status_fmi2Fatal;
pub const CS: sys::fmi2Type = sys::fmi2Type_fmi2CoSimulation;
pub const ME: sys::fmi2Type = sys::fmi2Type_fmi2ModelExchange;
pub const LAST_SUCCESSFUL_TIME: sys::fmi2StatusKind = sys::fmi2StatusKind_fmi2LastSuccessfulTime;
/// The model's state version, which frames every serialized FMU state.
pub const STATE_VERSION: u32 = <IehaFmu as Model>::STATE_VERSION;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

/// One variable of the model description.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub kind: Kind,
    pub vr: u32,
    pub causality: Causality,
    pub start: Option<f64>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

pub struct Fmu {
    /// Keeps the extracted FMU (and so the .so) on disk.
    _import: Fmi2Import,
    pub lib: sys::Fmi2Binding,
    /// The extracted library, which exports the FMI 3.0 functions too.
    pub library: std::path::PathBuf,
    pub guid: CString,
    pub resources: CString,
    /// Every variable, in the order of ModelVariables.
    pub vars: Vec<Var>,
    by_name: HashMap<String, usize>,
}

// SAFETY: the binding is a table of function pointers into a library that stays loaded; the
// FMU declares canBeInstantiatedOnlyOncePerProcess="false" and keeps no global state.
unsafe impl Sync for Fmu {}
unsafe impl Send for Fmu {}

pub fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        common::install_logger();
        let path = common::fmu_path();
        let import = fmi::import::from_path::<Fmi2Import>(&path)
            .unwrap_or_else(|e| panic!("cannot extract {}: {e}", path.display()));
        let so = import.archive_path().join("binaries/linux64/ieha.so");
        assert!(so.is_file(), "{} is not in the FMU", so.display());
        // SAFETY: loading the FMU's library runs no initialisers of concern.
        let lib = unsafe { sys::Fmi2Binding::new(&so) }.unwrap_or_else(|e| panic!("cannot load {}: {e}", so.display()));
        let md = import.model_description();
        // fmi-schema 0.8 does not keep min and max: read them from the XML text.
        let xml =
            std::fs::read_to_string(import.archive_path().join("modelDescription.xml")).expect("modelDescription.xml");
        let bounds = bounds(&xml);
        let mut vars = Vec::new();
        for v in md.get_model_variables() {
            let (kind, start) = match &v.elem {
                ScalarVariableElement::Real(r) => (Kind::Real, r.start),
                ScalarVariableElement::Integer(i) => (Kind::Integer, i.start.map(f64::from)),
                ScalarVariableElement::Boolean(b) => (Kind::Boolean, b.start.map(|b| b as i32 as f64)),
                other => panic!("{}: unexpected type {other:?}", v.name),
            };
            let (min, max) = bounds.get(v.name.as_str()).copied().unwrap_or((None, None));
            vars.push(Var {
                name: v.name.clone(),
                kind,
                vr: v.value_reference,
                causality: v.causality.clone(),
                start,
                min,
                max,
            });
        }
        let by_name = vars.iter().enumerate().map(|(i, v)| (v.name.clone(), i)).collect();
        Fmu {
            guid: CString::new(md.guid.clone()).unwrap(),
            resources: CString::new(import.canonical_resource_path_string()).unwrap(),
            vars,
            by_name,
            lib,
            library: so,
            _import: import,
        }
    })
}

/// min and max of every variable, by name, from the text of modelDescription.xml.
fn bounds(xml: &str) -> HashMap<&str, (Option<f64>, Option<f64>)> {
    fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
        let key = format!(" {name}=\"");
        let at = tag.find(&key)? + key.len();
        Some(&tag[at..at + tag[at..].find('"')?])
    }
    let mut out = HashMap::new();
    for chunk in xml.split("<ScalarVariable").skip(1) {
        let end = chunk.find("</ScalarVariable>").unwrap_or(chunk.len());
        let chunk = &chunk[..end];
        let name = attr(chunk, "name").expect("a ScalarVariable without a name");
        for element in ["<Real", "<Integer"] {
            if let Some(at) = chunk.find(element) {
                let tag = &chunk[at..at + chunk[at..].find('>').unwrap()];
                let num = |a| attr(tag, a).map(|v: &str| v.parse::<f64>().expect("a number"));
                out.insert(name, (num("min"), num("max")));
            }
        }
    }
    out
}

impl Fmu {
    pub fn var(&self, name: &str) -> &Var {
        &self.vars[*self.by_name.get(name).unwrap_or_else(|| panic!("{name} is not in modelDescription.xml"))]
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// The start value of `name` (parameters and inputs have one).
    pub fn start(&self, name: &str) -> f64 {
        self.var(name).start.unwrap_or_else(|| panic!("{name} has no start value"))
    }

    /// Value references of every variable of `kind`, in the order of ModelVariables.
    pub fn all(&self, kind: Kind) -> Vec<u32> {
        self.vars.iter().filter(|v| v.kind == kind).map(|v| v.vr).collect()
    }

    /// Value references of the Real outputs.
    pub fn outputs(&self) -> Vec<u32> {
        self.vars.iter().filter(|v| v.kind == Kind::Real && v.causality == Causality::Output).map(|v| v.vr).collect()
    }
}

pub fn lib() -> &'static sys::Fmi2Binding {
    &fmu().lib
}

pub fn callbacks() -> sys::fmi2CallbackFunctions {
    sys::fmi2CallbackFunctions {
        logger: Some(sys::logger::callback_logger_handler as _),
        allocateMemory: Some(libc::calloc),
        freeMemory: Some(libc::free),
        stepFinished: None,
        componentEnvironment: null_mut(),
    }
}

/// fmi2Instantiate with the given raw arguments and the FMU's resource location (the callback
/// struct lives on this stack frame only: the FMU must copy what it needs).
pub fn instantiate_raw(
    name: *const c_char,
    kind: sys::fmi2Type,
    guid: *const c_char,
    logging_on: bool,
) -> sys::fmi2Component {
    let cb = callbacks();
    // SAFETY: valid C strings or NULL, a valid callback struct.
    unsafe { lib().fmi2Instantiate(name, kind, guid, fmu().resources.as_ptr(), &cb, 0, logging_on as sys::fmi2Boolean) }
}

/// The packaged FMU's GUID.
pub fn guid() -> &'static str {
    fmu().guid.to_str().unwrap()
}

/// Decodes a serialized FMU state the way the FMU does (same format, same model type).
pub fn try_decode(bytes: &[u8]) -> Result<Snapshot<IehaFmu>, String> {
    snapshot::deserialize::<IehaFmu>(bytes, guid(), STATE_VERSION)
}

/// Decodes a serialized FMU state of the packaged FMU with this build's state format.
pub fn decode(bytes: &[u8]) -> Snapshot<IehaFmu> {
    assert_eq!(
        guid(),
        ieha::fmu::variables::GUID,
        "the packaged FMU is not this build of the model: rebuild it with cargo xtask fmu"
    );
    try_decode(bytes).unwrap_or_else(|e| panic!("cannot decode the FMU's serialized state: {e}"))
}

/// The bytes of `snapshot` in the FMU's format (what fmi2SerializeFMUstate would give).
pub fn encode(snapshot: &Snapshot<IehaFmu>) -> Vec<u8> {
    snapshot::serialize(snapshot, guid(), STATE_VERSION).unwrap()
}

// -------------------------------------------------------------------------------------------
// An instance, freed on drop.

pub struct Inst {
    pub c: sys::fmi2Component,
    pub name: String,
}

// SAFETY: an instance is used by one thread at a time (moved, never shared).
unsafe impl Send for Inst {}

impl Inst {
    pub fn new(name: &str) -> Inst {
        Self::with_logging(name, false)
    }

    /// A Co-Simulation instance with fmi2Instantiate's loggingOn.
    pub fn with_logging(name: &str, logging_on: bool) -> Inst {
        let cname = CString::new(name).unwrap();
        let c = instantiate_raw(cname.as_ptr(), CS, fmu().guid.as_ptr(), logging_on);
        assert!(!c.is_null(), "fmi2Instantiate({name}) returned NULL");
        Inst { c, name: name.to_string() }
    }

    pub fn setup(&self, start: f64, stop: Option<f64>) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe {
            lib().fmi2SetupExperiment(self.c, 0, 0.0, start, stop.is_some() as sys::fmi2Boolean, stop.unwrap_or(0.0))
        }
    }

    pub fn setup_raw(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe {
            lib().fmi2SetupExperiment(
                self.c,
                tolerance.is_some() as sys::fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as sys::fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    pub fn enter_initialization(&self) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe { lib().fmi2EnterInitializationMode(self.c) }
    }

    pub fn exit_initialization(&self) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe { lib().fmi2ExitInitializationMode(self.c) }
    }

    /// fmi2SetupExperiment(0, stop), enter and exit the initialization mode: all fmi2OK.
    pub fn initialize(&self, stop: Option<f64>) {
        assert_eq!(self.setup(0.0, stop), OK, "{}: fmi2SetupExperiment", self.name);
        assert_eq!(self.enter_initialization(), OK, "{}: fmi2EnterInitializationMode", self.name);
        assert_eq!(self.exit_initialization(), OK, "{}: fmi2ExitInitializationMode", self.name);
    }

    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { lib().fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_integer(&self, vrs: &[u32], values: &[i32]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { lib().fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_boolean(&self, vrs: &[u32], values: &[bool]) -> sys::fmi2Status {
        assert_eq!(vrs.len(), values.len());
        let values: Vec<sys::fmi2Boolean> = values.iter().map(|&b| b as sys::fmi2Boolean).collect();
        // SAFETY: arrays of vrs.len() elements.
        unsafe { lib().fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// Sets the variable `name` (Real, Integer or Boolean) to `value`.
    pub fn set(&self, name: &str, value: f64) -> sys::fmi2Status {
        let v = fmu().var(name);
        match v.kind {
            Kind::Real => self.set_real(&[v.vr], &[value]),
            Kind::Integer => self.set_integer(&[v.vr], &[value as i32]),
            Kind::Boolean => self.set_boolean(&[v.vr], &[value != 0.0]),
        }
    }

    /// Sets `name`, which must succeed.
    pub fn set_ok(&self, name: &str, value: f64) {
        assert_eq!(self.set(name, value), OK, "{}: setting {name} = {value}", self.name);
    }

    pub fn get_real(&self, vrs: &[u32]) -> (sys::fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe { lib().fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) };
        (s, values)
    }

    pub fn real(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(&[fmu().vr(name)]);
        assert_eq!(s, OK, "{}: fmi2GetReal({name})", self.name);
        v[0]
    }

    /// Every Real (but the derivatives), Integer and Boolean value, as bits; fails unless
    /// the getters return fmi2OK. The derivatives are left out: before
    /// fmi2ExitInitializationMode has checked the parameters, a zero mass makes them infinite
    /// (and fmi2GetReal refuses them, naming the parameter).
    pub fn values(&self) -> Vec<u64> {
        let f = fmu();
        let reals: Vec<u32> =
            f.vars.iter().filter(|v| v.kind == Kind::Real && !v.name.starts_with("der(")).map(|v| v.vr).collect();
        let (s, reals) = self.get_real(&reals);
        assert_eq!(s, OK, "{}: fmi2GetReal of every Real", self.name);
        let ints = f.all(Kind::Integer);
        let mut int_values = vec![0; ints.len()];
        let bools = f.all(Kind::Boolean);
        let mut bool_values = vec![0; bools.len()];
        // SAFETY: arrays of the lengths passed.
        unsafe {
            assert_eq!(lib().fmi2GetInteger(self.c, ints.as_ptr(), ints.len(), int_values.as_mut_ptr()), OK);
            assert_eq!(lib().fmi2GetBoolean(self.c, bools.as_ptr(), bools.len(), bool_values.as_mut_ptr()), OK);
        }
        reals.iter().map(|v| v.to_bits()).chain(int_values.iter().chain(&bool_values).map(|&n| n as u64)).collect()
    }

    /// The Real outputs; fails the test unless fmi2GetReal returns fmi2OK.
    pub fn outputs(&self) -> Vec<f64> {
        let (s, v) = self.get_real(&fmu().outputs());
        assert_eq!(s, OK, "{}: fmi2GetReal of the outputs", self.name);
        v
    }

    /// The Real outputs, as bits.
    pub fn output_bits(&self) -> Vec<u64> {
        self.outputs().iter().map(|v| v.to_bits()).collect()
    }

    pub fn step(&self, t: f64, h: f64) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe { lib().fmi2DoStep(self.c, t, h, 0) }
    }

    pub fn reset(&self) -> sys::fmi2Status {
        // SAFETY: a live component.
        unsafe { lib().fmi2Reset(self.c) }
    }

    /// fmi2GetFMUstate into `slot` (a new state if NULL, else that state overwritten).
    pub fn get_state_into(&self, slot: &mut sys::fmi2FMUstate) {
        // SAFETY: a valid slot.
        assert_eq!(unsafe { lib().fmi2GetFMUstate(self.c, slot) }, OK, "{}: fmi2GetFMUstate", self.name);
    }

    /// A new FMU state of the instance as it is now.
    pub fn get_state(&self) -> sys::fmi2FMUstate {
        let mut s: sys::fmi2FMUstate = null_mut();
        self.get_state_into(&mut s);
        assert!(!s.is_null(), "{}: fmi2GetFMUstate handed out NULL", self.name);
        s
    }

    pub fn set_state(&self, s: sys::fmi2FMUstate) -> sys::fmi2Status {
        // SAFETY: the FMU only compares the pointer with its own states.
        unsafe { lib().fmi2SetFMUstate(self.c, s) }
    }

    pub fn free_state(&self, slot: &mut sys::fmi2FMUstate) -> sys::fmi2Status {
        // SAFETY: a valid slot.
        unsafe { lib().fmi2FreeFMUstate(self.c, slot) }
    }

    /// fmi2SerializeFMUstate of `state` into `buffer` (resized to fit).
    pub fn serialize_into(&self, state: sys::fmi2FMUstate, buffer: &mut Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: a valid out-pointer, a buffer of `size` bytes.
        unsafe {
            assert_eq!(lib().fmi2SerializedFMUstateSize(self.c, state, &mut size), OK, "{}", self.name);
            buffer.resize(size, 0);
            let status = lib().fmi2SerializeFMUstate(self.c, state, buffer.as_mut_ptr() as *mut c_char, size);
            assert_eq!(status, OK, "{}: fmi2SerializeFMUstate", self.name);
        }
    }

    /// fmi2SerializeFMUstate of `state`, into a new buffer.
    pub fn serialize(&self, state: sys::fmi2FMUstate) -> Vec<u8> {
        let mut bytes = Vec::new();
        self.serialize_into(state, &mut bytes);
        assert!(!bytes.is_empty(), "{}: fmi2SerializedFMUstateSize gave 0", self.name);
        bytes
    }

    pub fn deserialize(&self, bytes: &[u8], slot: &mut sys::fmi2FMUstate) -> sys::fmi2Status {
        // SAFETY: a buffer of bytes.len() bytes and a valid slot.
        unsafe { lib().fmi2DeSerializeFMUstate(self.c, bytes.as_ptr() as *const c_char, bytes.len(), slot) }
    }

    /// The instance's FMU state right now, serialized (the state is freed again).
    pub fn state_bytes(&self) -> Vec<u8> {
        let mut s = self.get_state();
        let bytes = self.serialize(s);
        assert_eq!(self.free_state(&mut s), OK, "{}: fmi2FreeFMUstate", self.name);
        bytes
    }

    /// Restores a serialized FMU state (fmi2DeSerializeFMUstate, fmi2SetFMUstate).
    pub fn restore(&self, bytes: &[u8]) -> sys::fmi2Status {
        let mut s = null_mut();
        let status = self.deserialize(bytes, &mut s);
        if status != OK {
            return status;
        }
        let status = self.set_state(s);
        assert_eq!(self.free_state(&mut s), OK, "{}: fmi2FreeFMUstate", self.name);
        status
    }

    /// fmi2GetRealStatus(fmi2LastSuccessfulTime).
    pub fn last_successful_time(&self) -> (sys::fmi2Status, f64) {
        let mut t = f64::NAN;
        // SAFETY: a valid out-pointer.
        let s = unsafe { lib().fmi2GetRealStatus(self.c, LAST_SUCCESSFUL_TIME, &mut t) };
        (s, t)
    }

    /// fmi2GetRealOutputDerivatives into NaN-filled values.
    pub fn get_output_derivatives(&self, vrs: &[u32], orders: &[i32]) -> (sys::fmi2Status, Vec<f64>) {
        assert_eq!(vrs.len(), orders.len());
        let mut values = vec![f64::NAN; vrs.len()];
        // SAFETY: arrays of vrs.len() elements.
        let s = unsafe {
            lib().fmi2GetRealOutputDerivatives(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_mut_ptr())
        };
        (s, values)
    }

    pub fn set_input_derivatives(&self, vrs: &[u32], orders: &[i32], values: &[f64]) -> sys::fmi2Status {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        // SAFETY: arrays of vrs.len() elements.
        unsafe { lib().fmi2SetRealInputDerivatives(self.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) }
    }

    pub fn log_count(&self) -> usize {
        common::message_count(&self.name)
    }

    pub fn log_since(&self, n: usize) -> Vec<common::Message> {
        common::messages_since(&self.name, n)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate and is freed once.
        unsafe { lib().fmi2FreeInstance(self.c) }
    }
}

/// Asserts that some message logged since `since` has status Error and contains every word.
pub fn assert_logged_error<W: AsRef<str> + std::fmt::Debug>(inst: &Inst, since: usize, words: &[W]) {
    let log = inst.log_since(since);
    assert!(
        log.iter().any(|m| m.level == log::Level::Error && words.iter().all(|w| m.text.contains(w.as_ref()))),
        "{}: no error message containing {words:?}; got {log:#?}",
        inst.name
    );
}
