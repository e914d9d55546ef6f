//! What the random test knows of the FMU, to say what each call must return: the state
//! machine state of every instance and FMU state, the verdicts of arguments, and the frame
//! of a serialized state, written independently of the FMU.

use crate::common::Rng;
use crate::dlopen::Inst;
use crate::fixture::HUGE;
use fmi_sys::fmi2 as sys;
use ieha::fmi2::InstanceState;
use ieha::fmi2::snapshot::Snapshot;
use ieha::fmu::IehaFmu;
use std::ffi::CString;

/// The FMI 2.0 Co-Simulation states a test can reach (P and X are unreachable: fmi2DoStep
/// never returns fmi2Pending).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum St {
    I,
    N,
    C,
    F,
    T,
    E,
}

impl St {
    /// The state an FMU state holds, as the FMU's own serialization names it.
    pub(super) fn of(s: InstanceState) -> Option<St> {
        match s {
            InstanceState::Instantiated => Some(St::I),
            InstanceState::InitializationMode => Some(St::N),
            InstanceState::StepComplete => Some(St::C),
            InstanceState::StepFailed => Some(St::F),
            InstanceState::Terminated => Some(St::T),
            InstanceState::Error => Some(St::E),
            _ => None,
        }
    }

    /// A state of a running simulation (the model went through fmi2ExitInitializationMode).
    pub(super) fn initialized(self) -> bool {
        matches!(self, St::C | St::F | St::T)
    }
}

/// What an FMU state (or the instance) holds that decides what later calls may do.
#[derive(Clone, Copy, Debug)]
pub(super) struct Info {
    pub(super) st: St,
    pub(super) time: f64,
    pub(super) start: f64,
    pub(super) stop: Option<f64>,
    /// fmi2LastSuccessfulTime.
    pub(super) last: f64,
}

impl Info {
    pub(super) fn of(s: &Snapshot<IehaFmu>) -> Option<Info> {
        let st = St::of(s.state)?;
        Some(Info { st, time: s.time, start: s.start_time, stop: s.stop_time, last: s.last_successful_time })
    }
}

pub(super) const FRESH: Info = Info { st: St::I, time: 0.0, start: 0.0, stop: None, last: 0.0 };

pub(super) struct Slot {
    pub(super) inst: Inst,
    pub(super) info: Info,
    /// This instance's live FMU states and what they hold.
    pub(super) states: Vec<(sys::fmi2FMUstate, Info)>,
    /// Whether the status categories logStatusError and logStatusDiscard are on
    /// (fmi2SetDebugLogging may switch them off).
    pub(super) errors_logged: bool,
    pub(super) discards_logged: bool,
}

impl Slot {
    pub(super) fn new(name: &str, logging_on: bool) -> Slot {
        Slot {
            inst: Inst::with_logging(name, logging_on),
            info: FRESH,
            states: Vec::new(),
            errors_logged: true,
            discards_logged: true,
        }
    }

    pub(super) fn owns(&self, s: sys::fmi2FMUstate) -> Option<usize> {
        self.states.iter().position(|(p, _)| *p == s && !s.is_null())
    }
}

/// A set or get argument: a value reference and whether the FMU must accept it.
#[derive(Clone, Copy)]
pub(super) enum Verdict {
    Valid,
    Invalid,
    /// Depends on rules this test does not model (e.g. the model's own checks).
    Either,
}

/// The random test's pointer choices for one array argument.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Arrays {
    Valid,
    /// n = 0 and both arrays NULL: a call that does nothing.
    Empty,
    NullVr,
    NullValue,
    /// A length no array of the call has (the FMU must refuse it without reading).
    Huge(usize),
}

/// Lengths no caller can mean.
pub(super) const HUGE_LENGTHS: [usize; 4] = [HUGE, 1 << 40, usize::MAX / 8, usize::MAX];

/// Text that is not UTF-8 (a lone continuation byte, an overlong encoding, a truncated
/// sequence), for instance names, categories and string values.
pub(super) fn not_utf8(rng: &mut Rng) -> CString {
    let tails: [&[u8]; 4] = [b"\x80", b"\xc0\xaf", b"\xe2\x82", b"\xff\xfe"];
    let mut bytes = b"fuzz-".to_vec();
    bytes.extend_from_slice(tails[rng.below(tails.len())]);
    bytes.extend_from_slice(format!("-{}", rng.below(1000)).as_bytes());
    CString::new(bytes).unwrap()
}

/// The length of the frame's checksum, which ends it.
pub(super) const CHECKSUM_LEN: usize = 4;

/// The frame of fmi2SerializeFMUstate (crates/fmi-export/src/fmi2/snapshot.rs: magic, format
/// version, GUID, the model's state version, payload, the CRC-32 of all that), written
/// independently of the FMU so the test can forge well-formed buffers around any payload.
pub(super) fn frame(payload: &[u8], guid: &[u8], state_version: u32) -> Vec<u8> {
    let mut out = b"FMI2STAT".to_vec();
    out.extend_from_slice(&2u16.to_le_bytes());
    out.extend_from_slice(&(guid.len() as u16).to_le_bytes());
    out.extend_from_slice(guid);
    out.extend_from_slice(&state_version.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    let sum = crc32fast::hash(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// What a buffer handed to fmi2DeSerializeFMUstate must give.
#[derive(Clone, Copy, Debug)]
pub(super) enum Expect {
    Refused,
    Accepted(Info),
    /// Well-formed, but whether the model accepts its contents is the model's business.
    Maybe(Info),
}
