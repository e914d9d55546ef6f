//! The FMU's C API attacked directly: binaries/linux64/ieha.so, extracted from the packaged
//! FMU (target/fmu/ieha.fmu, or $IEHA_FMU), loaded through fmi-sys' bindgen loader and
//! called with good, bad and hostile arguments, the way a careless or buggy importer might.
//!
//!     cargo xtask fmu && cargo test --release --test c_abi
//!
//! One test binary, a module per subject: [`handles`] (the exports, fmi2Instantiate, NULL and
//! stray components), [`value_references`] (the get and set arrays), [`logging`],
//! [`fmu_states`], [`stepping`], [`derivatives`], [`model_exchange`] (the importer's states),
//! [`state_machine`] (errors and the way back), [`fmi3`] (the FMI 3.0 functions of the same
//! library) and [`fuzz`], the random call sequences. [`fixture`] holds what they share; the loader and
//! the instance wrapper are tests/dlopen's.
//!
//! The random test (`random_call_sequences_never_crash_or_lie`) makes 100 000 calls from a
//! fixed seed; IEHA_FUZZ_SEED and IEHA_FUZZ_CALLS (decimal or 0x-hex) change both, and it
//! prints them first, so a failure is reproduced with the same two variables. Under valgrind
//! (`cargo xtask memcheck`) it makes 20 000.
//!
//! Every expectation is the FMI 2.0 standard's (or this FMU's stated choice where the standard
//! leaves it open): a wrong status is a failure, not something to adapt to. Log messages are
//! captured through fmi-sys' C variadic `callback_logger_handler` and the `log` crate (see
//! tests/common/mod.rs).

#[path = "../common/mod.rs"]
mod common;
#[path = "../dlopen/mod.rs"]
mod dlopen;
mod fixture;

mod derivatives;
mod fmi3;
mod fmu_states;
mod fuzz;
mod handles;
mod logging;
mod model_exchange;
mod state_machine;
mod stepping;
mod value_references;
