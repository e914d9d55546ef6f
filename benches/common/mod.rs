//! Shared by the benchmark targets: the experiments, the rows of the results table, timing.
//!
//! Each target writes its rows to `<out>/parts/<target>.csv` in the columns of [`HEADER`];
//! `cargo xtask bench` puts the parts together into `target/bench/results.csv` and prints
//! them. Run without `--bench` (as `cargo test` does), a target only takes a quick smoke
//! run: it checks that everything runs and asserts no timing.

#![allow(dead_code)] // each target uses its own part

use ieha::fmi2::{Instance, Kind, Model};
use ieha::fmu::IehaFmu;
use ieha::model::Parameters;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// True under `cargo bench` (which passes `--bench`), false under `cargo test`.
pub fn bench_mode() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// Where results go: `$IEHA_BENCH_OUT`, or `target/bench` of the workspace.
pub fn out_dir() -> PathBuf {
    std::env::var_os("IEHA_BENCH_OUT")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench"))
}

/// Where the independent references are: `$IEHA_BENCH_REFERENCE` (`cargo xtask bench
/// --quick` reads the last full run's), or `reference/` in [`out_dir`].
pub fn reference_dir() -> PathBuf {
    std::env::var_os("IEHA_BENCH_REFERENCE").map(PathBuf::from).unwrap_or_else(|| out_dir().join("reference"))
}

/// True with `--quick` (`cargo xtask bench --quick`): the headline rows only, briefly timed.
pub fn quick_mode() -> bool {
    std::env::args().any(|a| a == "--quick")
}

// ---------------------------------------------------------------------------------------------
// The experiments.

/// An experiment as an FMU user sets it up: start values on top of the XML's, the spool
/// step applied from t = 0, a horizon. `params` is the same set as the rlib preset; the
/// benches check that the start values, applied through the FMI layer, give exactly it.
pub struct Case {
    pub name: &'static str,
    pub description: &'static str,
    pub params: Parameters,
    /// Real and Integer start values by variable name (the spool position included).
    pub start_values: Vec<(&'static str, f64)>,
    pub spool: f64,
    pub stop_time: f64,
}

/// The three experiments of the work-precision part: the Fig. 2.9 step with the Table 2.1
/// parameters and with the Fig. 2.9 set, and the wall push of Fig. 2.22.
pub fn cases() -> Vec<Case> {
    let spool = -0.95 * Parameters::table_2_1().carriage.e_max;
    vec![
        Case {
            name: "fig2.9-table2.1",
            description: "Fig. 2.9 step X = -0.95 Emax, free 10 kg load, Table 2.1 (N = 20)",
            params: Parameters::table_2_1(),
            start_values: vec![("spool.position", spool)],
            spool,
            stop_time: 0.2,
        },
        Case {
            name: "fig2.9-set",
            description: "Fig. 2.9 step X = -0.95 Emax, free 10 kg load, Fig. 2.9 set (N = 10, r_cyl 0.99 mm)",
            params: Parameters::fig_2_9(),
            start_values: vec![("spool.position", spool), ("pump.pistons", 10.0), ("cylinder.vent_radius", 0.99e-3)],
            spool,
            stop_time: 0.2,
        },
        Case {
            name: "fig2.22-wall",
            description: "Fig. 2.22 wall push: 1 kg against 5000 N/m, 20 N.s/m from Y = 0, same spool step",
            params: Parameters::fig_2_22(),
            start_values: vec![
                ("spool.position", spool),
                ("load.mass", 1.0),
                ("load.wall_position", 0.0),
                ("load.wall_stiffness", 5000.0),
                ("load.wall_damping", 20.0),
            ],
            spool,
            stop_time: 0.2,
        },
    ]
}

/// The parameters an FMU user gets from `start_values`, through the Rust-level FMI layer
/// (set in the instantiated state, then initialized); an error names what the layer refused.
pub fn params_through_layer(start_values: &[(&str, f64)]) -> Result<Parameters, String> {
    let mut instance = rust_layer_instance("params-check")?;
    for &(name, value) in start_values {
        let v = IehaFmu::VARIABLES.iter().find(|v| v.name == name).ok_or_else(|| format!("no variable {name}"))?;
        let status = match v.kind {
            Kind::Real => instance.set_real(&[v.value_reference], &[value]),
            Kind::Integer => instance.set_integer(&[v.value_reference], &[value as i32]),
            _ => return Err(format!("{name}: only Real and Integer start values are used here")),
        };
        if status != ieha::fmi2::Status::Ok {
            return Err(format!("setting {name} = {value} returned {status:?}"));
        }
    }
    initialize(&mut instance, None)?;
    Ok(instance.model().model().params.clone())
}

/// An instance of the IEHA FMU through the Rust-level layer (no dlopen, no logger).
pub fn rust_layer_instance(name: &str) -> Result<Box<Instance<IehaFmu>>, String> {
    Instance::<IehaFmu>::co_simulation(name).ok_or_else(|| "fmi2Instantiate (Rust layer) refused".to_string())
}

/// fmi2SetupExperiment(0, stop) + fmi2EnterInitializationMode + fmi2ExitInitializationMode.
pub fn initialize(instance: &mut Instance<IehaFmu>, stop_time: Option<f64>) -> Result<(), String> {
    use ieha::fmi2::Status::Ok as OK;
    let steps = [
        instance.setup_experiment(None, 0.0, stop_time),
        instance.enter_initialization_mode(),
        instance.exit_initialization_mode(),
    ];
    if steps.iter().all(|s| *s == OK) { Ok(()) } else { Err(format!("initialization returned {steps:?}")) }
}

/// Checks that each case's start values give its rlib preset through the layer.
pub fn check_cases(cases: &[Case]) {
    for case in cases {
        let through = params_through_layer(&case.start_values)
            .unwrap_or_else(|e| panic!("{}: the start values do not apply: {e}", case.name));
        let mut expected = case.params.clone();
        expected.solver = through.solver.clone(); // the case fixes the physics, not the solver
        assert!(
            through == expected,
            "{}: the start values {:?} do not give the rlib preset\n{through:?}\nvs\n{expected:?}",
            case.name,
            case.start_values
        );
    }
}

/// The ten outputs a master reads every step in the overhead benchmarks (the rod, the
/// carriage and the pump, both cylinder pressures), by name, so that outputs added to the
/// model later do not change what is measured.
pub const TEN_OUTPUTS: [&str; 10] = [
    "rod.position",
    "rod.velocity",
    "rod.force",
    "carriage.eccentricity",
    "carriage.velocity",
    "carriage.p_a",
    "carriage.p_b",
    "pump.flow",
    "cylinder.p_a",
    "cylinder.p_b",
];

// ---------------------------------------------------------------------------------------------
// Rows of the results table.

pub const HEADER: &str = "section,case,configuration,value,unit,E_err_1ms_pctX,E_err_0.1ms_pctX,rod_end_rel,flow_last50ms_rel,p_cyl_err_pct_range,target,note";

#[derive(Clone, Debug, Default)]
pub struct Row {
    pub section: String,
    pub case: String,
    pub configuration: String,
    pub value: Option<f64>,
    pub unit: String,
    pub e_err_1ms: Option<f64>,
    pub e_err_01ms: Option<f64>,
    pub rod_end: Option<f64>,
    pub flow: Option<f64>,
    pub pressure: Option<f64>,
    pub target: String,
    pub note: String,
}

impl Row {
    pub fn new(section: &str, case: &str, configuration: &str) -> Self {
        Self { section: section.into(), case: case.into(), configuration: configuration.into(), ..Self::default() }
    }

    pub fn value(mut self, value: f64, unit: &str) -> Self {
        self.value = Some(value);
        self.unit = unit.into();
        self
    }

    pub fn target(mut self, target: impl Into<String>) -> Self {
        self.target = target.into();
        self
    }

    pub fn note(mut self, note: impl Into<String>) -> Self {
        self.note = note.into();
        self
    }
}

/// A CSV field: quoted when it holds a comma, a quote or a line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// A number for the CSV: full precision, empty when absent.
pub fn csv_number(v: Option<f64>) -> String {
    v.map(|v| format!("{v:e}")).unwrap_or_default()
}

/// Writes the rows of one target to `<out>/parts/<part>.csv`.
pub fn write_rows(part: &str, rows: &[Row]) {
    let mut text = String::from(HEADER);
    text.push('\n');
    for r in rows {
        let numbers = [r.value, r.e_err_1ms, r.e_err_01ms, r.rod_end, r.flow, r.pressure].map(csv_number);
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_field(&r.section),
            csv_field(&r.case),
            csv_field(&r.configuration),
            numbers[0],
            csv_field(&r.unit),
            numbers[1],
            numbers[2],
            numbers[3],
            numbers[4],
            numbers[5],
            csv_field(&r.target),
            csv_field(&r.note)
        );
    }
    let dir = out_dir().join("parts");
    std::fs::create_dir_all(&dir).expect("cannot create the results directory");
    let path = dir.join(format!("{part}.csv"));
    std::fs::write(&path, text).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    eprintln!("bench: wrote {}", path.display());
}

// ---------------------------------------------------------------------------------------------
// Timing.

/// Runs the rest of the process on the last CPU: no migration in the middle of a timing.
pub fn pin_to_one_core() {
    // SAFETY: plain libc calls on a zeroed cpu_set_t owned here.
    unsafe {
        let cpus = libc::sysconf(libc::_SC_NPROCESSORS_ONLN).max(1) as usize;
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpus - 1, &mut set);
        if libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0 {
            eprintln!("bench: could not pin to CPU {} (timings may migrate)", cpus - 1);
        }
    }
}

/// Statistics of repeated timings.
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    pub best: Duration,
    pub median: Duration,
    pub runs: usize,
}

pub fn summarize(mut samples: Vec<Duration>) -> Timing {
    assert!(!samples.is_empty());
    samples.sort();
    let runs = samples.len();
    Timing { best: samples[0], median: samples[runs / 2], runs }
}

/// Times `run` at least `min_runs` times and until `budget` is spent (at most `max_runs`).
pub fn time_repeated(min_runs: usize, max_runs: usize, budget: Duration, mut run: impl FnMut()) -> Timing {
    let start = Instant::now();
    let mut samples = Vec::new();
    while samples.len() < min_runs || (samples.len() < max_runs && start.elapsed() < budget) {
        let t = Instant::now();
        run();
        samples.push(t.elapsed());
    }
    summarize(samples)
}

/// Runs `jobs` on two threads (the machine's cores), in order of their index in the output.
/// For untimed work only: timings run alone, after.
pub fn parallel<T: Send>(jobs: Vec<Box<dyn FnOnce() -> T + Send + '_>>) -> Vec<T> {
    use std::sync::Mutex;
    let n = jobs.len();
    let queue = Mutex::new(jobs.into_iter().enumerate().collect::<Vec<_>>());
    let results = Mutex::new((0..n).map(|_| None).collect::<Vec<Option<T>>>());
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(1, 2);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let job = queue.lock().unwrap().pop();
                    let Some((i, job)) = job else { break };
                    let out = job();
                    results.lock().unwrap()[i] = Some(out);
                }
            });
        }
    });
    results.into_inner().unwrap().into_iter().map(|r| r.expect("every job ran")).collect()
}

/// Short numbers for notes: 3 significant digits.
pub fn sig(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.2e}")
    }
}
