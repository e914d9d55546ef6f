//! The packaged FMU (target/fmu/ieha.fmu, or $IEHA_FMU) as an importer sees it, through
//! rust-fmi's importer: the model description it parses, the thesis Fig. 2.9 step, and
//! several instances in one process (interleaved on one thread, and on two threads).
//!
//!     cargo xtask fmu && cargo test --release --test fmu_import

mod common;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::fmi2::schema::{Causality, Fmi2ModelDescription, ScalarVariableElement};
use fmi::traits::FmiImport;

fn load() -> Fmi2Import {
    common::install_logger();
    let path = common::fmu_path();
    fmi::import::from_path::<Fmi2Import>(&path).unwrap_or_else(|e| panic!("cannot import {}: {e}", path.display()))
}

/// Value reference of the Real variable `name`.
fn real_vr(md: &Fmi2ModelDescription, name: &str) -> u32 {
    let v = md.model_variable_by_name(name).unwrap_or_else(|_| panic!("{name} is not in the model description"));
    assert!(matches!(v.elem, ScalarVariableElement::Real(_)), "{name} is not a Real");
    v.value_reference
}

/// Start value of the Real variable `name` in the model description.
fn real_start(md: &Fmi2ModelDescription, name: &str) -> f64 {
    match &md.model_variable_by_name(name).unwrap().elem {
        ScalarVariableElement::Real(r) => r.start.unwrap_or_else(|| panic!("{name}: no start")),
        _ => panic!("{name} is not a Real"),
    }
}

/// The Real outputs, in the order of ModelVariables.
fn outputs(md: &Fmi2ModelDescription) -> Vec<(String, u32)> {
    md.get_model_variables()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| {
            assert!(matches!(v.elem, ScalarVariableElement::Real(_)));
            (v.name.clone(), v.value_reference)
        })
        .collect()
}

fn get(inst: &mut InstanceCS, vrs: &[u32]) -> Vec<f64> {
    let mut values = vec![f64::NAN; vrs.len()];
    inst.get_real(vrs, &mut values).unwrap_or_else(|e| panic!("fmi2GetReal {vrs:?}: {e:?}"));
    values
}

fn get1(inst: &mut InstanceCS, vr: u32) -> f64 {
    get(inst, &[vr])[0]
}

#[test]
fn model_description_is_the_ieha_co_simulation_fmu() {
    let import = load();
    let md = import.model_description();
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.model_name, "ieha");
    let me = md.model_exchange.as_ref().expect("a ModelExchange element");
    assert_eq!(me.model_identifier, "ieha", "one binary serves both interfaces");
    let cs = md.co_simulation.as_ref().expect("a CoSimulation element");
    assert_eq!(cs.model_identifier, "ieha");
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_ne!(cs.can_be_instantiated_only_once_per_process, Some(true));
    assert_ne!(cs.needs_execution_tool, Some(true));
    assert_eq!(cs.provides_directional_derivative, Some(true), "fmi2GetDirectionalDerivative answers");

    // The GUID: filled in at build time (not the @GUID@ placeholder), {8-4-4-4-12} hex.
    let guid = &md.guid;
    assert!(guid.starts_with('{') && guid.ends_with('}'), "GUID {guid} is not braced");
    let groups: Vec<&str> = guid[1..guid.len() - 1].split('-').collect();
    assert_eq!(groups.iter().map(|g| g.len()).collect::<Vec<_>>(), [8, 4, 4, 4, 12], "GUID {guid}");
    assert!(groups.iter().all(|g| g.chars().all(|c| c.is_ascii_hexdigit())), "GUID {guid}");
    // ...and the binary accepts exactly this GUID (fmi2Instantiate checks it).
    import
        .instantiate_cs("guid-check", false, false)
        .expect("fmi2Instantiate with the GUID of the packaged modelDescription.xml");

    let names: Vec<&str> =
        md.log_categories.as_ref().expect("LogCategories").categories.iter().map(|c| c.name.as_str()).collect();
    for c in ["logStatusError", "logStatusWarning", "logStatusDiscard", "logStatusFatal", "logCalls", "logEvents"] {
        assert!(names.contains(&c), "log category {c} missing: {names:?}");
    }
    let de = md.default_experiment.as_ref().expect("DefaultExperiment");
    assert_eq!(de.stop_time, Some(0.2));
    assert_eq!(de.step_size, Some(1e-3));
    // What Model Exchange importers take as their relative tolerance (docs/fmi.md).
    assert_eq!(de.tolerance, Some(1e-4));

    // Value references are unique per type (FMI 2.0 allows the same number across types).
    let mut seen = std::collections::HashSet::new();
    for v in md.get_model_variables() {
        let kind = std::mem::discriminant(&v.elem);
        assert!(
            seen.insert((kind, v.value_reference)),
            "value reference {} used twice for one type ({})",
            v.value_reference,
            v.name
        );
    }
    let xml = include_str!("../modelDescription/modelDescription.xml");
    assert_eq!(md.num_variables(), xml.matches("<ScalarVariable ").count());
    let declared_outputs = xml.matches("causality=\"output\"").count();
    assert!(declared_outputs >= 19, "{declared_outputs} outputs");
    assert_eq!(outputs(md).len(), declared_outputs);
    assert_eq!(md.model_structure.outputs.unknowns.len(), declared_outputs);
}

/// Thesis Fig. 2.9: a spool step X = -0.95*Emax at t = 0 with the free 10 kg load of
/// Table 2.1, run for 0.2 s in 1 ms communication steps.
#[test]
fn fig_2_9_spool_step() {
    let import = load();
    let md = import.model_description();
    let spool = real_vr(md, "spool.position");
    let e_vr = real_vr(md, "carriage.eccentricity");
    let flow_vr = real_vr(md, "pump.flow");
    let v_vr = real_vr(md, "rod.velocity");
    let y_vr = real_vr(md, "rod.position");
    let dist_vr = real_vr(md, "distributor.position");
    let e_max_vr = real_vr(md, "carriage.e_max");
    let area_vr = real_vr(md, "cylinder.area_a");

    let name = "fig-2-9";
    let mut inst = import.instantiate_cs(name, false, true).expect("fmi2Instantiate");
    // Parameters cannot be read before initialization (fmi2GetReal is not allowed in the
    // instantiated state), so X comes from the declared start of e_max, checked below
    // against the value the FMU reports.
    let e_max_declared = real_start(md, "carriage.e_max");
    let x = -0.95 * e_max_declared;
    inst.set_real(&[spool], &[x]).expect("set spool.position before initialization");
    inst.setup_experiment(None, 0.0, Some(0.2)).expect("fmi2SetupExperiment");
    inst.enter_initialization_mode().expect("fmi2EnterInitializationMode");
    inst.exit_initialization_mode().expect("fmi2ExitInitializationMode");

    let e_max = get1(&mut inst, e_max_vr);
    let area_a = get1(&mut inst, area_vr);
    assert_eq!(e_max, e_max_declared, "carriage.e_max");
    assert!(area_a > 0.0, "cylinder.area_a = {area_a}");
    assert_eq!(get1(&mut inst, spool), x, "spool.position reads back");

    let h = 1e-3;
    let n = 200;
    let mut rod = vec![get1(&mut inst, y_vr)];
    for k in 0..n {
        let t = k as f64 * h;
        inst.do_step(t, h, true).unwrap_or_else(|e| panic!("fmi2DoStep at t = {t}: {e:?}"));
        rod.push(get1(&mut inst, y_vr));
    }
    assert_eq!(inst.last_successful_time().expect("fmi2GetRealStatus"), (n - 1) as f64 * h + h);

    let e = get1(&mut inst, e_vr);
    assert!((e - x).abs() <= 0.02 * x.abs(), "E = {e} m is not within 2 % of X = {x} m after 0.2 s");
    let flow = get1(&mut inst, flow_vr);
    let v = get1(&mut inst, v_vr);
    let v_expected = flow / area_a;
    assert!(v_expected > 0.0, "pump.flow = {flow}");
    assert!(
        (v - v_expected).abs() <= 0.02 * v_expected,
        "rod.velocity = {v} m/s is not within 2 % of pump.flow/cylinder.area_a = {v_expected} m/s"
    );
    assert_eq!(get1(&mut inst, dist_vr), -1.0, "E < 0 feeds chamber A (distributor at -1)");
    // The rod moves towards +Y from the first communication point on, and never back.
    for (k, w) in rod.windows(2).enumerate() {
        assert!(w[1] > w[0], "rod.position does not increase over step {k}: {} -> {}", w[0], w[1]);
    }

    // loggingOn = true: the instance reported its mode changes through the logger.
    let log = common::messages_of(name);
    assert!(
        log.iter().any(|m| m.text.contains("fmi2ExitInitializationMode")),
        "no event message from fmi2ExitInitializationMode: {log:?}"
    );
    assert!(log.iter().all(|m| m.level > log::Level::Warn), "warnings or errors during a clean run: {log:?}");
}

/// One run, as a scenario: what is set before initialization, the communication steps.
#[derive(Clone, Copy, Debug)]
struct Scenario {
    /// Spool command as a fraction of carriage.e_max (declared start).
    x_fraction: f64,
    load_force: f64,
    step: f64,
    steps: usize,
    /// From this step on the spool command is reversed (exercises inputs set mid-run).
    reverse_at: usize,
}

const A: Scenario = Scenario { x_fraction: -0.95, load_force: 0.0, step: 1e-3, steps: 60, reverse_at: 40 };
const B: Scenario = Scenario { x_fraction: 0.5, load_force: 50.0, step: 2.5e-4, steps: 240, reverse_at: 100 };

/// A run in progress: the instance and what it produced so far.
struct Run<'a> {
    inst: InstanceCS,
    scenario: Scenario,
    k: usize,
    outputs: Vec<u32>,
    spool: u32,
    x: f64,
    trace: Vec<Vec<u64>>,
    _md: &'a Fmi2ModelDescription,
}

impl<'a> Run<'a> {
    fn start(import: &'a Fmi2Import, name: &str, scenario: Scenario) -> Self {
        let md = import.model_description();
        let mut inst = import.instantiate_cs(name, false, false).expect("fmi2Instantiate");
        let spool = real_vr(md, "spool.position");
        let x = scenario.x_fraction * real_start(md, "carriage.e_max");
        inst.set_real(&[spool, real_vr(md, "load.force")], &[x, scenario.load_force])
            .expect("fmi2SetReal of the inputs");
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        let outputs: Vec<u32> = outputs(md).into_iter().map(|(_, vr)| vr).collect();
        Run { inst, scenario, k: 0, outputs, spool, x, trace: Vec::new(), _md: md }
    }

    fn done(&self) -> bool {
        self.k == self.scenario.steps
    }

    fn step(&mut self) {
        let s = self.scenario;
        if self.k == s.reverse_at {
            self.inst.set_real(&[self.spool], &[-self.x]).unwrap();
        }
        let t = self.k as f64 * s.step;
        self.inst
            .do_step(t, s.step, true)
            .unwrap_or_else(|e| panic!("{} fmi2DoStep at {t}: {e:?}", fmi::traits::FmiInstance::name(&self.inst)));
        let values = get(&mut self.inst, &self.outputs);
        assert!(values.iter().all(|v| v.is_finite()), "{values:?}");
        self.trace.push(values.iter().map(|v| v.to_bits()).collect());
        self.k += 1;
    }

    fn finish(mut self) -> Vec<Vec<u64>> {
        while !self.done() {
            self.step();
        }
        self.trace
    }
}

fn assert_same(name: &str, reference: &[Vec<u64>], got: &[Vec<u64>]) {
    assert_eq!(reference.len(), got.len(), "{name}: number of steps");
    for (k, (r, g)) in reference.iter().zip(got).enumerate() {
        assert_eq!(r, g, "{name}: outputs differ (bit for bit) from the instance run alone at step {k}");
    }
}

/// Two live instances in one process, stepped alternately with different inputs, step
/// sizes and input changes, produce exactly what each produces alone.
#[test]
fn two_interleaved_instances_do_not_interfere() {
    let import = load();
    let alone_a = Run::start(&import, "alone-a", A).finish();
    let alone_b = Run::start(&import, "alone-b", B).finish();
    assert_ne!(alone_a.last(), alone_b.last(), "the scenarios must differ for the test to mean anything");

    let mut a = Run::start(&import, "together-a", A);
    let mut b = Run::start(&import, "together-b", B);
    while !(a.done() && b.done()) {
        if !a.done() {
            a.step();
        }
        // B takes smaller steps: four of them per step of A.
        for _ in 0..4 {
            if !b.done() {
                b.step();
            }
        }
    }
    assert_same("A", &alone_a, &a.finish());
    assert_same("B", &alone_b, &b.finish());
}

/// The same on two threads at once, sharing one loaded library.
#[test]
fn two_instances_on_two_threads_do_not_interfere() {
    let import = load();
    let alone_a = Run::start(&import, "seq-a", A).finish();
    let alone_b = Run::start(&import, "seq-b", B).finish();
    let barrier = std::sync::Barrier::new(2);
    let (par_a, par_b) = std::thread::scope(|s| {
        let (import, barrier) = (&import, &barrier);
        let ta = s.spawn(move || {
            let run = Run::start(import, "thread-a", A);
            barrier.wait();
            run.finish()
        });
        let tb = s.spawn(move || {
            let run = Run::start(import, "thread-b", B);
            barrier.wait();
            run.finish()
        });
        (ta.join().unwrap(), tb.join().unwrap())
    });
    assert_same("A on a thread", &alone_a, &par_a);
    assert_same("B on a thread", &alone_b, &par_b);
}

/// Values set before and during initialization reach the initial unknowns: the
/// InitialUnknowns say rod.position depends on cylinder.initial_position and the carriage
/// pressures on valve.supply_pressure, and fmi2GetReal in initialization mode must see the
/// values set so far.
#[test]
fn initialization_mode_sees_the_values_set_so_far() {
    let import = load();
    let md = import.model_description();
    let y0 = real_vr(md, "cylinder.initial_position");
    let y = real_vr(md, "rod.position");
    let ps = real_vr(md, "valve.supply_pressure");
    let pca = real_vr(md, "carriage.p_a");
    let mut inst = import.instantiate_cs("initial-unknowns", false, false).unwrap();
    inst.set_real(&[y0], &[0.1]).expect("set in the instantiated state");
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    assert_eq!(get1(&mut inst, y), 0.1, "rod.position from initial_position set before");
    inst.set_real(&[y0], &[0.05]).expect("initial exact: settable in initialization mode");
    assert_eq!(get1(&mut inst, y), 0.05, "rod.position after initial_position changed");
    let p_default = get1(&mut inst, pca);
    let ps_default = get1(&mut inst, ps);
    inst.set_real(&[ps], &[2.0 * ps_default]).unwrap();
    let p_doubled = get1(&mut inst, pca);
    assert_ne!(p_default, p_doubled, "carriage.p_a ignores valve.supply_pressure");
    inst.exit_initialization_mode().unwrap();
    assert_eq!(get1(&mut inst, y), 0.05, "rod.position after initialization");
    assert_eq!(get1(&mut inst, pca), p_doubled, "carriage.p_a after initialization");
}

/// Communication steps that are not a multiple of solver.step: the remainder of every step
/// is integrated, not dropped, so the trajectory matches a run on the internal grid.
#[test]
fn communication_steps_off_the_internal_grid_lose_no_time() {
    let import = load();
    let md = import.model_description();
    let solver_step = real_start(md, "solver.step");
    let watch = [real_vr(md, "rod.position"), real_vr(md, "carriage.eccentricity"), real_vr(md, "rod.velocity")];
    let run = |name: &str, h: f64, n: usize| {
        let mut inst = import.instantiate_cs(name, false, false).unwrap();
        let x = -0.95 * real_start(md, "carriage.e_max");
        inst.set_real(&[real_vr(md, "spool.position")], &[x]).unwrap();
        inst.setup_experiment(None, 0.0, None).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        let mut t = 0.0;
        for _ in 0..n {
            inst.do_step(t, h, true).unwrap();
            t += h;
        }
        (t, get(&mut inst, &watch))
    };
    // 300 steps of 3.3 grid steps = 990 grid steps (0.99 s at the default 1 ms grid); each
    // communication step is 3 grid steps and a 0.3-step remainder.
    let h = 3.3 * solver_step;
    let (t_off, off) = run("off-grid", h, 300);
    let (t_on, on) = run("on-grid", solver_step, 990);
    assert!((t_off - t_on).abs() < 1e-12, "{t_off} vs {t_on}");
    for ((name, a), b) in ["rod.position", "carriage.eccentricity", "rod.velocity"].iter().zip(&off).zip(&on) {
        assert!((a - b).abs() <= 1e-4 * b.abs(), "{name}: {a} with {h} s steps, {b} on the internal grid");
    }
}
