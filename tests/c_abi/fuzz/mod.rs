//! Seeded random call sequences: `random_call_sequences_never_crash_or_lie` makes 100 000
//! calls of all 34 functions (IEHA_FUZZ_CALLS and IEHA_FUZZ_SEED change that) on a few
//! instances, with valid, invalid and hostile arguments, and checks every status against the
//! standard's state machine ([`oracle`]), every error's log message, and the outputs after
//! every successful call. The calls are drawn by kind: [`values`], [`life_cycle`],
//! [`fmu_states`], [`other_functions`].

mod fmu_states;
mod life_cycle;
mod oracle;
mod other_functions;
mod values;

use crate::common::{self, Message, Rng};
use crate::dlopen::{DISCARD, ERROR, FATAL, Inst, OK};
use crate::fixture::fmu;
use fmi_sys::fmi2 as sys;
use oracle::{Info, Slot, St};

/// The 34 functions of FMI 2.0 Co-Simulation: the random test counts its calls of each, and
/// must have called every one.
use ieha::fmi2::functions::CO_SIMULATION_FUNCTIONS as FUNCTIONS;

/// Probability that the random test picks a deliberately invalid argument for one choice.
/// Any fmi2Error sends the instance to the error state until fmi2Reset, so a higher rate
/// would leave few calls in the step-complete state.
const BAD: f64 = 0.04;

/// The seed and call count of the random test: $IEHA_FUZZ_SEED and $IEHA_FUZZ_CALLS
/// (decimal or 0x-hexadecimal), or the defaults.
/// The random calls of a native run (docs/robustness.md quotes it; tests/README.md).
const DEFAULT_CALLS: u64 = 100_000;

fn env_number(name: &str, default: u64) -> u64 {
    let Ok(text) = std::env::var(name) else {
        return default;
    };
    let t = text.trim().replace('_', "");
    let parsed = match t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        Some(hex) => u64::from_str_radix(hex, 16),
        None => t.parse(),
    };
    parsed.unwrap_or_else(|_| panic!("{name}={text} is not a number"))
}

struct Fuzz {
    rng: Rng,
    slots: Vec<Slot>,
    /// Serialized states, any instance's, with what they hold.
    blobs: Vec<(Vec<u8>, Info)>,
    /// Pointers of freed states (any instance), to hand back later.
    freed: Vec<sys::fmi2FMUstate>,
    generation: usize,
    /// Calls of the FMU's functions so far.
    calls: usize,
    by_status: [usize; 5],
    /// Calls per function, in the order of [`FUNCTIONS`].
    per_function: [usize; 34],
    /// How often each interesting thing happened: the sequence must reach them.
    coverage: std::collections::BTreeMap<&'static str, usize>,
    /// The instance the current calls go to (name; whether its error and discard messages
    /// are on), for the log check; `None` for a call without an instance.
    target: Option<(String, bool, bool)>,
    /// Where the part of the captured log that the last call may have written starts.
    log_mark: usize,
    /// Wall time per kind of operation.
    elapsed: std::collections::BTreeMap<&'static str, std::time::Duration>,
    /// Zeroed memory passed as a component: not an instance, and never written.
    stray: Box<[u64; 8192]>,
    /// The instance that forged FMU states are tried on.
    probe: Inst,
}

impl Fuzz {
    fn new(seed: u64) -> Fuzz {
        let mut fuzz = Fuzz {
            rng: Rng::new(seed),
            slots: Vec::new(),
            blobs: Vec::new(),
            freed: Vec::new(),
            generation: 0,
            calls: 0,
            by_status: [0; 5],
            per_function: [0; 34],
            coverage: Default::default(),
            target: None,
            log_mark: 0,
            elapsed: Default::default(),
            stray: Box::new([0; 8192]),
            probe: Inst::new("fuzz-forged"),
        };
        fuzz.count("fmi2Instantiate");
        for k in 0..3 {
            fuzz.count("fmi2Instantiate");
            fuzz.slots.push(Slot::new(&format!("fuzz-{k}-0"), false));
        }
        fuzz
    }

    fn hit(&mut self, what: &'static str) {
        *self.coverage.entry(what).or_default() += 1;
    }

    /// Counts a call of the function `what` names first; returns the function's name.
    fn count(&mut self, what: &str) -> &'static str {
        let name = what.split(|c: char| !c.is_ascii_alphanumeric()).next().unwrap_or("");
        let Some(i) = FUNCTIONS.iter().position(|&f| f == name) else {
            panic!("{what}: not one of the 34 functions");
        };
        self.per_function[i] += 1;
        self.calls += 1;
        FUNCTIONS[i]
    }

    /// The following calls go to slot `k`'s instance.
    fn aim(&mut self, k: usize) {
        let s = &self.slots[k];
        self.target = Some((s.inst.name.clone(), s.errors_logged, s.discards_logged));
        self.log_mark = common::log_position();
    }

    /// The following calls go to no instance (a NULL or stray component).
    fn aim_nowhere(&mut self) {
        self.target = None;
        self.log_mark = common::log_position();
    }

    /// Counts the call, checks that `s` is an fmi2Status, and that an fmi2Error or
    /// fmi2Discard came with a message that names the function (unless the host switched
    /// the status' category off: then with none).
    fn check_status(&mut self, what: &str, s: sys::fmi2Status) {
        let name = self.count(what);
        assert!(s <= FATAL, "call {}: {what} returned {s}, not an fmi2Status", self.calls);
        self.by_status[s as usize] += 1;
        if matches!(s, DISCARD | ERROR | FATAL)
            && let Some((target, errors_on, discards_on)) = self.target.clone()
        {
            let (level, on) =
                if s == DISCARD { (log::Level::Trace, discards_on) } else { (log::Level::Error, errors_on) };
            let log = common::messages_after(self.log_mark);
            let mine: Vec<&Message> = log.iter().filter(|m| m.target == *target && m.level == level).collect();
            let prefix = format!("{name}: ");
            if on {
                assert!(
                    mine.iter().any(|m| m.text.starts_with(&prefix) && m.text.len() > prefix.len() + 8),
                    "call {}: {what} returned {s} without a message that names {name} (instance '{target}'): {mine:#?}",
                    self.calls
                );
            } else {
                assert!(mine.is_empty(), "call {}: {what}: its category is off, yet {mine:#?}", self.calls);
                self.hit("a status message the host switched off stayed silent");
            }
            // A caught panic is a bug whatever the instance holds. Outputs that are not
            // finite are one too, unless the state was forged: the FMU does not re-validate
            // the parameters of a restored state, and some values (an accumulator.gas_volume
            // of 1e304, within its declared range) overflow; it says so and returns 0.
            let panic = mine.iter().find(|m| m.text.contains("please report it"));
            assert!(panic.is_none(), "call {}: {what}: {panic:?}", self.calls);
            let internal = mine.iter().find(|m| m.text.contains("internal error"));
            if internal.is_some() && target == self.probe.name {
                self.hit("a forged state whose outputs are not finite (reported)");
            } else {
                assert!(internal.is_none(), "call {}: {what}: {internal:?}", self.calls);
            }
        }
        self.log_mark = common::log_position();
    }

    /// Applies the standard's transitions: any fmi2Error leaves the instance in the error
    /// state.
    fn after(&mut self, k: usize, s: sys::fmi2Status) {
        if s == ERROR {
            self.slots[k].info.st = St::E;
        }
    }

    /// After a call returned fmi2OK: in every state that allows fmi2GetReal, the outputs can
    /// be read and are finite numbers.
    fn outputs_are_finite(&mut self, k: usize, what: &str) {
        let st = self.slots[k].info.st;
        if st == St::I {
            return;
        }
        let (s, v) = self.slots[k].inst.get_real(&fmu().outputs);
        self.check_status("fmi2GetReal", s);
        assert_eq!(
            s, OK,
            "call {}: {what} returned fmi2OK, then fmi2GetReal of the outputs failed in state {st:?}",
            self.calls
        );
        assert!(v.iter().all(|x| x.is_finite()), "call {}: outputs not finite after {what}: {v:?}", self.calls);
    }

    fn expect(&self, what: &str, s: sys::fmi2Status, allowed: &[sys::fmi2Status]) {
        assert!(allowed.contains(&s), "call {}: {what} returned {s}, expected one of {allowed:?}", self.calls);
    }

    fn one_call(&mut self) {
        let k = self.rng.below(self.slots.len());
        self.aim(k);
        let before = self.by_status[OK as usize];
        let what = match self.rng.below(100) {
            0..=13 => {
                self.set_real(k);
                "fmi2SetReal"
            }
            14..=24 => {
                self.get_real(k);
                "fmi2GetReal"
            }
            25..=32 => {
                self.integer_or_boolean(k, false);
                "fmi2Set/GetInteger/Boolean"
            }
            33..=56 => {
                self.do_step(k);
                "fmi2DoStep"
            }
            57..=70 => {
                self.state_call(k);
                "an FMU state function"
            }
            71..=89 => {
                self.life_cycle(k);
                "a life-cycle or status function"
            }
            90..=93 => {
                self.other_functions(k);
                "String, unsupported and status functions"
            }
            94..=95 => {
                self.debug_logging(k);
                "fmi2SetDebugLogging"
            }
            96 => {
                self.null_component();
                return;
            }
            97 => {
                self.constant_functions();
                return;
            }
            98 => {
                if self.rng.chance(0.5) {
                    self.instantiate_attack();
                } else {
                    self.forged_probe();
                }
                return;
            }
            _ => {
                self.reinstantiate(k);
                return;
            }
        };
        if self.by_status[OK as usize] > before {
            self.aim(k);
            self.outputs_are_finite(k, what);
        }
    }
}

#[test]
fn random_call_sequences_never_crash_or_lie() {
    let seed = env_number("IEHA_FUZZ_SEED", 0x1e4a_2013_f1a9);
    let calls = env_number("IEHA_FUZZ_CALLS", DEFAULT_CALLS) as usize;
    eprintln!(
        "random calls: seed {seed:#x}, {calls} calls (reproduce with IEHA_FUZZ_SEED={seed:#x} IEHA_FUZZ_CALLS={calls})"
    );
    let mut fuzz = Fuzz::new(seed);
    // Bias towards the step-complete state, where the interesting calls are allowed: an
    // instance that cannot step any more is taken through its life cycle again now and then.
    while fuzz.calls < calls {
        let k = fuzz.rng.below(fuzz.slots.len());
        let stuck = matches!(fuzz.slots[k].info.st, St::I | St::E | St::T | St::F);
        let started = std::time::Instant::now();
        let kind = if stuck && fuzz.rng.chance(0.3) {
            fuzz.guided_init(k);
            "guided initialization"
        } else {
            fuzz.one_call();
            "random call"
        };
        *fuzz.elapsed.entry(kind).or_default() += started.elapsed();
    }
    let by = fuzz.by_status;
    eprintln!(
        "random calls: {} (fmi2OK {}, fmi2Warning {}, fmi2Discard {}, fmi2Error {}, fmi2Fatal {}; {} without a status), \
         {} live FMU states, {} blobs",
        fuzz.calls,
        by[0],
        by[1],
        by[2],
        by[3],
        by[4],
        fuzz.calls - by.iter().sum::<usize>(),
        fuzz.slots.iter().map(|s| s.states.len()).sum::<usize>(),
        fuzz.blobs.len()
    );
    eprintln!("calls per function:");
    for (name, n) in FUNCTIONS.iter().zip(fuzz.per_function) {
        eprintln!("  {name:<30} {n:>7}");
    }
    eprintln!("coverage:");
    for (what, n) in &fuzz.coverage {
        eprintln!("  {what:<55} {n:>7}");
    }
    eprintln!("time: {:?}", fuzz.elapsed);
    assert!(fuzz.calls >= calls);
    let never: Vec<&str> = FUNCTIONS.iter().zip(fuzz.per_function).filter(|p| p.1 == 0).map(|p| *p.0).collect();
    assert!(never.is_empty(), "never called: {never:?}");
    // At the default 100 000 calls each is reached many times over; the thresholds scale
    // with IEHA_FUZZ_CALLS (and only mean something from about 20 000 calls). Each floor is
    // an eighth to about a half of its count at the default seed (the coverage printed): it
    // guards against a change of the generator that stops reaching a path (a count falling
    // to zero or by an order of magnitude), not the count, which follows the random path.
    let scaled = |n: usize| (n * calls / DEFAULT_CALLS as usize).max(1);
    for (what, at_least) in [
        ("fmi2DoStep OK", 2000),
        // Discards come from rare random parameter sets: about 30 in 100,000 calls, 3 in the
        // first 20,000 (memcheck's run); a count that small varies with the seed's path, so
        // the floor asks for a few.
        ("fmi2DoStep discarded", 10),
        ("fmi2SetFMUstate OK", 200),
        ("fmi2SerializeFMUstate OK", 200),
        ("fmi2DeSerializeFMUstate OK", 150),
        ("fmi2ExitInitializationMode OK", 1500),
        ("fmi2ExitInitializationMode refused", 50),
        ("a fixed parameter set after initialization", 40),
        ("a fixed Integer parameter set after initialization", 10),
        ("an output set", 50),
        ("a calculated local set", 50),
        ("an unknown Real value reference", 150),
        ("an unknown Integer value reference", 30),
        ("a huge nvr", 100),
        ("vr[] NULL", 100),
        ("value[] NULL", 100),
        ("nvr = 0 with NULL arrays", 50),
        ("a String value reference (the model has none)", 50),
        ("a log category that is not UTF-8", 10),
        ("a String value that is not UTF-8", 5),
        ("an input derivative set", 2),
        ("an input derivative of order < 1 or not finite", 2),
        ("an output derivative read", 5),
        ("an output derivative of an order above 1 or below 1", 5),
        ("an instanceName that is not UTF-8", 5),
        ("a wrong GUID", 5),
        ("a freed FMU state freed again", 10),
        ("a truncated state", 40),
        ("a state with a flipped bit", 40),
        ("another model's state", 40),
        ("a newer state version", 40),
        ("a foreign payload in a good frame", 80),
        ("a forged state machine state", 40),
        ("a forged time that is not finite", 40),
        ("a forged payload refused", 20),
        ("a forged payload accepted", 20),
        ("random bytes", 100),
        ("a status message the host switched off stayed silent", 100),
    ] {
        let got = fuzz.coverage.get(what).copied().unwrap_or(0);
        assert!(got >= scaled(at_least), "the sequence reached {what} only {got} times");
    }
    // The sequence must have exercised both sides.
    assert!(by[OK as usize] > calls / 5, "too few fmi2OK: {by:?}");
    assert!(by[ERROR as usize] > calls / 10, "too few fmi2Error: {by:?}");
    // fmi2Warning only where expected: an input derivative the model does not use.
    let warned = fuzz.coverage.get("an input derivative of order 2 (a warning)").copied().unwrap_or(0);
    assert_eq!(by[1], warned, "fmi2Warning where none was expected");
    assert_eq!(by[4], 0, "fmi2Fatal");
    assert!(fuzz.stray.iter().all(|&w| w == 0), "the FMU wrote into memory that is not an instance");
}
