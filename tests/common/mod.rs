//! Helpers shared by the integration tests that load the packaged FMU: where it is, a `log`
//! logger that records what the FMU reports, and a small seeded random generator.
//!
//! Log capture: the FMU's logger callback is a C variadic function, which Rust cannot define,
//! so the tests pass fmi-sys' `callback_logger_handler` (C); it printf-formats the message and
//! forwards it to the `log` crate with the instance name as target and the status as level
//! (OK -> Info, Warning -> Warn, Discard -> Trace, Error/Fatal -> Error). The category is
//! dropped on the way.

#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::{Mutex, Once};

/// The FMU under test: `$IEHA_FMU`, or `<workspace>/target/fmu/ieha.fmu`.
pub fn fmu_path() -> PathBuf {
    let path = std::env::var_os("IEHA_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/fmu/ieha.fmu"));
    assert!(
        path.is_file(),
        "{} does not exist: run cargo xtask fmu first (or point IEHA_FMU at an FMU)",
        path.display()
    );
    path
}

/// One message the FMU (or the importer) logged.
#[derive(Clone, Debug)]
pub struct Message {
    /// The instance name the FMU passed to the logger (the `log` target).
    pub target: String,
    pub level: log::Level,
    pub text: String,
    /// The thread that made the call: the logger runs inside it.
    pub thread: std::thread::ThreadId,
}

static MESSAGES: Mutex<Vec<Message>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        let message = Message {
            target: record.target().to_string(),
            level: record.level(),
            text: record.args().to_string(),
            thread: std::thread::current().id(),
        };
        if std::env::var_os("IEHA_TEST_ECHO_LOG").is_some() {
            eprintln!("[{} {}] {}", message.level, message.target, message.text);
        }
        MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).push(message);
    }
    fn flush(&self) {}
}

/// Installs the capturing logger (once per test binary).
pub fn install_logger() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        log::set_logger(&Capture).expect("no other logger is installed in the test binary");
        log::set_max_level(log::LevelFilter::Trace);
    });
}

/// Everything logged so far under the instance name `target`, oldest first. Tests run in
/// parallel threads, so each test uses its own instance names.
pub fn messages_of(target: &str) -> Vec<Message> {
    MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).iter().filter(|m| m.target == target).cloned().collect()
}

/// Number of messages logged so far under `target` (to look only at what a call adds).
pub fn message_count(target: &str) -> usize {
    MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).iter().filter(|m| m.target == target).count()
}

/// Messages logged under `target` after the first `since` of them.
pub fn messages_since(target: &str, since: usize) -> Vec<Message> {
    messages_of(target).into_iter().skip(since).collect()
}

/// Position in the log of everything captured so far, every instance's (for
/// [`messages_after`]: cheaper than a scan per instance when a test checks every call).
pub fn log_position() -> usize {
    MESSAGES.lock().unwrap_or_else(|e| e.into_inner()).len()
}

/// The messages under `target` captured after `position` (from [`log_position`]) from calls
/// made on this thread. For the names the FMU chooses itself ("?" for a NULL or non-UTF-8
/// instance name, "" for an empty one), which tests running in parallel threads share.
pub fn messages_here_after(target: &str, position: usize) -> Vec<Message> {
    let here = std::thread::current().id();
    messages_after(position).into_iter().filter(|m| m.target == target && m.thread == here).collect()
}

/// Every message, any instance's, captured after `position` (from [`log_position`]).
pub fn messages_after(position: usize) -> Vec<Message> {
    let all = MESSAGES.lock().unwrap_or_else(|e| e.into_inner());
    all.get(position..).unwrap_or_default().to_vec()
}

/// xorshift64* with a fixed seed: the same sequence on every run and every machine.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.max(1))
    }
    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    /// Uniform in `0..n` (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        &items[self.below(items.len())]
    }
    pub fn bytes(&mut self, n: usize) -> Vec<u8> {
        (0..n).map(|_| self.next_u64() as u8).collect()
    }
}
