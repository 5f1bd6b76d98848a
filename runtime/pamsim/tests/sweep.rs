//! `pamsim sweep` on the project's FMUs, with short loops (0.3 s) and few samples: the same seed
//! gives the same CSV whatever the threads, the draws follow the file, a failing sample is
//! recorded and the sweep goes on, reused instances give the results of fresh ones (the plain
//! master run of the same parameters), the command's total variation is that of the recorded
//! command, and the summary statistics follow from the rows.

#![forbid(unsafe_code)]

mod common;

use std::path::{Path, PathBuf};

use common::{fmu_dir, pamsim, workspace};
use fmi_cosim::master::System;
use fmi_cosim::record::MemoryRecorder;
use fmi_cosim::scenario::{Scenario, Value};
use pamsim::sweep::{self, Metrics, Row, Sweep};

/// Writes the paper's loop (metric from 0.1 s) and a sweep file around it into `dir`; `body`
/// holds the sweep's own keys and its `[parameters]`.
fn sweep_file(dir: &Path, body: &str) -> PathBuf {
    let fmus = fmu_dir().display().to_string();
    let scenario = std::fs::read_to_string(workspace().join("examples/paper.toml"))
        .unwrap()
        .replace("../target/fmu", &fmus)
        .replace("from = 0.5", "from = 0.1");
    std::fs::write(dir.join("loop.toml"), scenario).unwrap();
    let path = dir.join("sweep.toml");
    std::fs::write(
        &path,
        format!(
            "scenario = \"loop.toml\"\nstop = 0.3\ncontrollers = [\"{fmus}/PidController.fmu\", \
             \"{fmus}/NdotsController.fmu\"]\n{body}"
        ),
    )
    .unwrap();
    path
}

const DRAWS: &str = r#"
samples = 4
seed = 11
[parameters]
"plant.load" = { uniform = [0.0, 5.0] }
"plant.F0" = { uniform = [0.8, 1.2], relative = true }
"plant.K20" = { normal = [1.0, 0.05], relative = true }
"plant.damping_rule" = { list = [0, 1] }
"#;

fn run(sweep: &Sweep, threads: usize) -> Vec<Row> {
    let fmus = sweep.load_fmus().unwrap();
    let plans = sweep.plans(&fmus).unwrap();
    sweep.run(&fmus, &plans, threads, &|| {}).unwrap().rows
}

fn metrics(row: &Row) -> &Metrics {
    row.outcome
        .as_ref()
        .unwrap_or_else(|e| panic!("sample {} {}: {e}", row.sample, row.controller))
}

fn float(v: &Value) -> f64 {
    match v {
        Value::Float(x) => *x,
        Value::Integer(i) => *i as f64,
        other => panic!("not a number: {other:?}"),
    }
}

#[test]
fn the_same_seed_gives_the_same_csv_on_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = Sweep::from_file(&sweep_file(dir.path(), DRAWS)).unwrap();
    let names = sweep.parameter_names();
    let one = sweep::rows_csv(&names, &run(&sweep, 1));
    let two = sweep::rows_csv(&names, &run(&sweep, 2));
    assert_eq!(one, two);
    assert_eq!(
        one.lines().count(),
        1 + 4 * 2,
        "a header and 4 samples x 2 controllers"
    );

    let csv = dir.path().join("cli.csv");
    let out = pamsim(&[
        "sweep".as_ref(),
        dir.path().join("sweep.toml").as_os_str(),
        "--threads".as_ref(),
        "2".as_ref(),
        "--out".as_ref(),
        csv.as_os_str(),
        "--out-dir".as_ref(),
        dir.path().as_os_str(),
    ]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        one,
        "the command writes the same rows"
    );
    assert!(out.stdout.contains("NdotsController"), "{}", out.stdout);
    for f in [
        "sweep_summary.md",
        "sweep_max_error.png",
        "sweep_max_error.svg",
        "sweep_error_plant_load.png",
        "sweep_error_plant_load.svg",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} written");
    }

    let other = Sweep::from_file(&sweep_file(
        dir.path(),
        &DRAWS.replace("seed = 11", "seed = 12"),
    ))
    .unwrap();
    assert_ne!(
        other.draws().unwrap(),
        sweep.draws().unwrap(),
        "another seed, other draws"
    );
}

#[test]
fn draws_follow_the_file_and_every_controller_gets_the_same() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = Sweep::from_file(&sweep_file(dir.path(), DRAWS)).unwrap();
    // Sorted by name: plant.F0, plant.K20, plant.damping_rule, plant.load.
    assert_eq!(
        sweep.parameter_names(),
        ["plant.F0", "plant.K20", "plant.damping_rule", "plant.load"]
    );
    let fmus = sweep.load_fmus().unwrap();
    let plans = sweep.plans(&fmus).unwrap();
    let draws = sweep.draws().unwrap();
    assert_eq!(plans.len(), 8);
    for pair in plans.chunks(2) {
        assert_eq!(pair[0].sample, pair[1].sample);
        assert_eq!(pair[0].values, pair[1].values, "common random numbers");
        let v = &pair[0].values;
        let factor = float(&draws[pair[0].sample][0]);
        // Table I: F0 = -202.32 N, the plant FMU's start value.
        assert_eq!(float(&v[0]), -202.32 * factor);
        assert!((0.8..=1.2).contains(&factor), "F0 factor {factor}");
        assert!(
            float(&v[1]) / 77548.0 > 0.7 && float(&v[1]) / 77548.0 < 1.3,
            "K20 {v:?}"
        );
        assert!(
            matches!(v[2], Value::Integer(0 | 1)),
            "damping_rule {:?}",
            v[2]
        );
        assert!((0.0..=5.0).contains(&float(&v[3])), "load {:?}", v[3]);
    }

    let table = dir.path().join("draws.csv");
    let out = pamsim(&[
        "sweep".as_ref(),
        dir.path().join("sweep.toml").as_os_str(),
        "--draws-only".as_ref(),
        "--out".as_ref(),
        table.as_os_str(),
    ]);
    assert_eq!(out.code, 0, "stderr: {}", out.stderr);
    assert_eq!(
        std::fs::read_to_string(&table).unwrap(),
        sweep::draws_csv(&sweep, &plans)
    );
}

#[test]
fn a_failing_sample_is_recorded_and_the_sweep_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    // The plant refuses a negative load (its minimum is 0 kg).
    let body = "samples = 8\nseed = 3\n[parameters]\n\"plant.load\" = { list = [0.5, -1.0] }\n";
    let sweep = Sweep::from_file(&sweep_file(dir.path(), body)).unwrap();
    let rows = run(&sweep, 1);
    assert_eq!(rows.len(), 16);
    let (failed, done): (Vec<&Row>, Vec<&Row>) = rows.iter().partition(|r| r.outcome.is_err());
    assert!(
        !failed.is_empty() && !done.is_empty(),
        "seed 3 draws both loads"
    );
    for r in &failed {
        assert_eq!(r.values, [Value::Float(-1.0)]);
        let message = r.outcome.as_ref().unwrap_err();
        assert!(
            message.contains("plant") && message.contains("load"),
            "{message}"
        );
    }
    for r in &done {
        assert_eq!(r.values, [Value::Float(0.5)]);
    }
    // Every completed run equals the first one of its controller, failures in between or not.
    for r in &done {
        let first = done.iter().find(|f| f.controller == r.controller).unwrap();
        assert_eq!(metrics(r), metrics(first), "sample {}", r.sample);
    }
    let csv = sweep::rows_csv(&sweep.parameter_names(), &rows);
    let failed_lines = csv.lines().filter(|l| l.contains(",0,1,\"")).count();
    assert_eq!(
        failed_lines,
        failed.len(),
        "failed rows carry failed = 1 and the message"
    );
    let summary = sweep::summarize(&sweep.controller_names(), &rows);
    assert_eq!(
        summary.iter().map(|s| s.failed).sum::<usize>(),
        failed.len()
    );
}

/// The sweep's metrics of a plan, recomputed with a fresh instantiation by [`System::run`]
/// and the command recorded at every step.
fn reference_run(sweep: &Sweep, row: &Row, controller: &Path) -> (f64, f64, Vec<f64>, u64) {
    let mut s: Scenario = sweep.scenario.clone();
    for (p, v) in sweep.parameters.iter().zip(&row.values) {
        let (component, variable) = p.name.split_once('.').unwrap();
        let c = s
            .components
            .iter_mut()
            .find(|c| c.name == component)
            .unwrap();
        c.parameters.insert(variable.to_owned(), v.clone());
    }
    s.components
        .iter_mut()
        .find(|c| c.name == "controller")
        .unwrap()
        .fmu = controller.to_owned();
    s.record = vec!["controller.p_cmd".into()];
    s.record_every = 1;
    let fmus = fmi_cosim::master::load_fmus(&s).unwrap();
    let system = System::build(&s, Path::new("reference"), fmus.as_slice()).unwrap();
    let mut rec = MemoryRecorder::default();
    let summary = system.run(&mut rec).unwrap();
    let m = &summary.metrics[0];
    (
        m.max,
        m.rms,
        rec.column("controller.p_cmd").unwrap().to_vec(),
        system.metric_first_step(0).unwrap(),
    )
}

#[test]
fn reused_instances_and_the_command_metrics_match_fresh_runs() {
    let dir = tempfile::tempdir().unwrap();
    let body = DRAWS.replace(
        "samples = 4",
        "samples = 3\nchatter_window = 0.05\nchatter_tv_rate = 0.0",
    );
    let sweep = Sweep::from_file(&sweep_file(dir.path(), &body)).unwrap();
    // One thread: every sample after the first of a controller runs on reset instances.
    let rows = run(&sweep, 1);
    let h = sweep.scenario.step;
    for (row, k) in rows.iter().zip([0, 1].iter().cycle()) {
        let m = metrics(row);
        let (max, rms, u, first) = reference_run(&sweep, row, &sweep.controllers[*k]);
        assert_eq!(
            (m.max_error, m.rms_error),
            (max, rms),
            "sample {}",
            row.sample
        );
        // TV over n > first, and its 0.05 s (500-step) windows from `first` on.
        let first = usize::try_from(first).unwrap();
        let d: Vec<f64> = u[first..].windows(2).map(|w| (w[1] - w[0]).abs()).collect();
        let total = d.iter().fold(0.0, |a, x| a + x);
        let peak = d
            .chunks_exact(500)
            .map(|c| c.iter().fold(0.0, |a, x| a + x))
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(m.command_tv, total);
        assert_eq!(m.command_tv_rate, total / (d.len() as f64 * h));
        assert_eq!(m.command_tv_peak, peak / (500.0 * h));
        assert!(
            m.chattered,
            "a zero threshold flags every run that moves its command"
        );
        assert!(
            m.max_error > 0.0 && m.max_error < 5e-3,
            "the loop tracks: {m:?}"
        );
    }
}

fn row(controller: &str, max_mm: f64, chattered: bool) -> Row {
    Row {
        sample: 0,
        controller: controller.to_owned(),
        values: Vec::new(),
        rejections: 0,
        outcome: Ok(Metrics {
            max_error: max_mm * 1e-3,
            rms_error: max_mm * 0.5e-3,
            command_tv: 1.0,
            command_tv_rate: max_mm,
            command_tv_peak: 2.0 * max_mm,
            chattered,
        }),
    }
}

#[test]
fn summary_statistics_follow_the_rows() {
    // Controller A: max errors 1..20 mm (shuffled), two failures, three chattered runs.
    let mut rows: Vec<Row> = [
        7, 3, 20, 1, 15, 9, 12, 5, 18, 2, 11, 4, 16, 8, 13, 6, 19, 10, 14, 17,
    ]
    .iter()
    .map(|&v| row("A", f64::from(v), v % 7 == 0))
    .collect();
    for message in ["plant: fmi2SetReal refused", "controller: fmi2Error"] {
        rows.push(Row {
            outcome: Err(message.to_owned()),
            ..row("A", 0.0, false)
        });
    }
    rows.push(row("B", 0.4, false));
    let s = sweep::summarize(&["A".to_owned(), "B".to_owned(), "C".to_owned()], &rows);
    let a = &s[0];
    assert_eq!((a.runs, a.failed, a.chattered), (22, 2, 2));
    // Type 7 quantiles of 1..20: median at h = 9.5 -> 10.5; 95 % at h = 18.05 -> 19.05.
    let close = |x: f64, want: f64| (x - want).abs() <= 1e-12 * want.abs().max(1.0);
    assert!(close(a.max_error.median, 10.5e-3), "{:?}", a.max_error);
    assert!(close(a.max_error.p95, 19.05e-3), "{:?}", a.max_error);
    assert_eq!(a.max_error.worst, 20e-3);
    assert!(close(a.rms_error.median, 5.25e-3), "{:?}", a.rms_error);
    assert!(
        close(a.command_tv_peak.p95, 38.1),
        "{:?}",
        a.command_tv_peak
    );
    let b = &s[1];
    assert_eq!((b.runs, b.failed), (1, 0));
    assert_eq!(
        (b.max_error.median, b.max_error.p95, b.max_error.worst),
        (0.4e-3, 0.4e-3, 0.4e-3)
    );
    let c = &s[2];
    assert_eq!(c.runs, 0);
    assert!(c.max_error.median.is_nan(), "no runs, no statistics");

    assert_eq!(sweep::quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
    assert_eq!(sweep::quantile(&[1.0, 2.0, 3.0, 4.0], 1.0), 4.0);
    assert_eq!(sweep::quantile(&[5.0], 0.95), 5.0);
    let table = sweep::table(&s);
    assert!(
        table.contains("10.500") && table.contains("19.050"),
        "{table}"
    );
}

#[test]
fn a_bad_sweep_file_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    for (body, expected) in [
        (
            "samples = 2\nseed = 1\n[parameters]\n\"plant.nope\" = { uniform = [0.0, 1.0] }\n",
            "no variable 'nope'",
        ),
        (
            "samples = 2\nseed = 1\n[parameters]\n\"plant.load\" = { uniform = [2.0, 1.0] }\n",
            "low <= high",
        ),
        (
            "samples = 2\nseed = 1\n[parameters]\n\
             \"plant.load\" = { uniform = [0.0, 1.0], normal = [1.0, 0.1] }\n",
            "exactly one of",
        ),
        (
            "samples = 2\nseed = 1\n[parameters]\n\"motor.load\" = { uniform = [0.0, 1.0] }\n",
            "no component named 'motor'",
        ),
        (
            "samples = 2\nseed = 1\n[parameters]\n\
             \"plant.K10\" = { uniform = [0.8, 1.2], relative = true, group = \"K\" }\n\
             \"plant.K20\" = { uniform = [0.9, 1.1], relative = true, group = \"K\" }\n",
            "group \"K\" shares one draw",
        ),
        (
            "samples = 2\nseed = 1\ninvalid = \"retry\"\n[parameters]\n\
             \"plant.load\" = { uniform = [0.0, 1.0] }\n",
            "invalid",
        ),
    ] {
        let path = sweep_file(dir.path(), body);
        let out = pamsim(&["sweep".as_ref(), path.as_os_str(), "--no-figures".as_ref()]);
        assert_eq!(out.code, 2, "{body}: {}", out.stderr);
        assert!(out.stderr.contains(expected), "{body}: {}", out.stderr);
    }
}

#[test]
fn the_example_sweep_file_fits_the_packed_fmus() {
    fmu_dir();
    let sweep = Sweep::from_file(&workspace().join("examples/sweep.toml")).unwrap();
    assert_eq!(
        sweep.controller_names(),
        ["PidController", "TsController", "NdotsController"]
    );
    assert_eq!((sweep.samples, sweep.parameters.len()), (1000, 11));
    assert_eq!(sweep.x_axis.as_deref(), Some("plant.load"));
    let fmus = sweep.load_fmus().unwrap();
    let plans = sweep.plans(&fmus).unwrap();
    assert_eq!(plans.len(), 3000);
    sweep.check(&plans, &fmus).unwrap();
}

#[test]
fn relative_draws_scale_the_scenarios_value_else_the_fmus_start() {
    let dir = tempfile::tempdir().unwrap();
    let body = r#"
samples = 3
seed = 4
[parameters]
"plant.load" = { uniform = [0.5, 1.5], relative = true }
"plant.F1" = { uniform = [0.5, 1.5], relative = true }
"controller.F0" = { uniform = [0.5, 1.5], relative = true }
"#;
    let path = sweep_file(dir.path(), body);
    // The scenario sets the plant's load to 2 kg; F1 and the controllers' F0 keep their starts.
    let scenario = dir.path().join("loop.toml");
    let text = std::fs::read_to_string(&scenario).unwrap();
    std::fs::write(&scenario, text.replace("load = 0.0", "load = 2.0")).unwrap();
    let sweep = Sweep::from_file(&path).unwrap();
    assert_eq!(
        sweep.parameter_names(),
        ["controller.F0", "plant.F1", "plant.load"]
    );
    let fmus = sweep.load_fmus().unwrap();
    let plans = sweep.plans(&fmus).unwrap();
    let draws = sweep.draws().unwrap();
    for plan in &plans {
        let f: Vec<f64> = draws[plan.sample].iter().map(float).collect();
        // Table I: F0 = -202.32 N in both controllers' models, F1 = 0.007 N/Pa in the plant.
        let want = [-202.32 * f[0], 0.007 * f[1], 2.0 * f[2]];
        let got: Vec<f64> = plan.values.iter().map(float).collect();
        assert_eq!(
            got, want,
            "sample {} controller {}",
            plan.sample, plan.controller
        );
    }
}

#[test]
fn run_reusing_keeps_the_instances_of_a_completed_run_and_frees_those_of_a_failed_one() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = Sweep::from_file(&sweep_file(dir.path(), "samples = 1\nseed = 1\n")).unwrap();
    let fmus = fmi_cosim::master::load_fmus(&sweep.scenario).unwrap();
    let system = System::build(&sweep.scenario, Path::new("loop"), fmus.as_slice()).unwrap();
    let mut kept = fmi_cosim::master::Instances::default();
    assert!(kept.is_empty());
    let first = system
        .run_reusing(&mut kept, &mut fmi_cosim::record::NoRecorder)
        .unwrap();
    assert_eq!(kept.len(), 3, "reference, controller and plant are kept");
    let again = system
        .run_reusing(&mut kept, &mut fmi_cosim::record::NoRecorder)
        .unwrap();
    assert_eq!(
        again.metrics, first.metrics,
        "a reset run repeats the first"
    );
    let fresh = system.run(&mut fmi_cosim::record::NoRecorder).unwrap();
    assert_eq!(fresh.metrics, first.metrics);

    let mut bad = sweep.scenario.clone();
    let plant = bad
        .components
        .iter_mut()
        .find(|c| c.name == "plant")
        .unwrap();
    plant.parameters.insert("load".into(), Value::Float(-1.0));
    let failing = System::build(&bad, Path::new("bad loop"), fmus.as_slice()).unwrap();
    assert!(
        failing
            .run_reusing(&mut kept, &mut fmi_cosim::record::NoRecorder)
            .is_err()
    );
    assert!(kept.is_empty(), "a failed run frees its instances");
    let after = system
        .run_reusing(&mut kept, &mut fmi_cosim::record::NoRecorder)
        .unwrap();
    assert_eq!(
        after.metrics, first.metrics,
        "fresh instances after a failure"
    );
}

#[test]
fn grouped_parameters_share_one_draw_and_the_others_keep_their_stream() {
    let dir = tempfile::tempdir().unwrap();
    let body = r#"
samples = 5
seed = 3
[parameters]
"plant.F0" = { uniform = [0.8, 1.2], relative = true }
"plant.K10" = { uniform = [0.8, 1.2], relative = true, group = "K" }
"plant.K11" = { uniform = [0.8, 1.2], relative = true, group = "K" }
"plant.K20" = { uniform = [0.8, 1.2], relative = true, group = "K" }
"plant.load" = { uniform = [0.0, 5.0] }
"#;
    let sweep = Sweep::from_file(&sweep_file(dir.path(), body)).unwrap();
    let draws = sweep.draws().unwrap();
    for d in &draws {
        assert_eq!(d[1], d[2], "K10 and K11 share the draw");
        assert_eq!(d[1], d[3], "K10 and K20 share the draw");
    }
    let fmus = sweep.load_fmus().unwrap();
    let plant = &fmus
        .iter()
        .find(|(p, _)| p.ends_with("PamPlant.fmu"))
        .unwrap()
        .1;
    let start = |name: &str| -> f64 {
        plant
            .variable(name)
            .unwrap()
            .start
            .as_deref()
            .unwrap()
            .parse()
            .unwrap()
    };
    for plan in sweep.plans(&fmus).unwrap() {
        // Each K is its plant start value (Table I) times the group's one factor.
        let f = float(&draws[plan.sample][1]);
        let got: Vec<f64> = plan.values[1..4].iter().map(float).collect();
        let want: Vec<f64> = ["K10", "K11", "K20"].iter().map(|n| start(n) * f).collect();
        assert_eq!(got, want, "sample {}", plan.sample);
    }
    // A group draws once per sample: the two ungrouped parameters take the 2nd and 3rd numbers
    // of the stream of each sample, as the same file without K11 and K20 would give them.
    let ungrouped = Sweep::from_file(&sweep_file(
        dir.path(),
        &body
            .replace(
                "\"plant.K11\" = { uniform = [0.8, 1.2], relative = true, group = \"K\" }\n",
                "",
            )
            .replace(
                "\"plant.K20\" = { uniform = [0.8, 1.2], relative = true, group = \"K\" }\n",
                "",
            ),
    ))
    .unwrap();
    let fewer = ungrouped.draws().unwrap();
    for (d, e) in draws.iter().zip(&fewer) {
        assert_eq!([&d[0], &d[1], &d[4]], [&e[0], &e[1], &e[2]]);
    }
}

/// A loop sweep whose load is -1 kg (refused by the plant) in a third of the draws.
const INVALID_LOADS: &str = r#"
samples = 6
seed = 5
invalid = "redraw"
[parameters]
"plant.F0" = { uniform = [0.8, 1.2], relative = true }
"plant.load" = { list = [0.0, 2.5, -1.0] }
"#;

#[test]
fn redrawing_never_keeps_an_invalid_plant_and_counts_the_rejections() {
    let dir = tempfile::tempdir().unwrap();
    let sweep = Sweep::from_file(&sweep_file(dir.path(), INVALID_LOADS)).unwrap();
    let fmus = sweep.load_fmus().unwrap();
    let plans = sweep.plans(&fmus).unwrap();
    // The expected plans from the raw stream (the same generator, no rejection): each sample
    // takes the next draw with a load >= 0 and counts the negative ones it skipped.
    let mut raw = sweep.clone();
    raw.samples = 60;
    let stream = raw.draws().unwrap();
    let mut next = stream.iter();
    let mut expected = Vec::new();
    for _ in 0..sweep.samples {
        let mut skipped = 0;
        let accepted = loop {
            let d = next.next().expect("enough raw draws");
            if float(&d[1]) >= 0.0 {
                break d;
            }
            skipped += 1;
        };
        expected.push((float(&accepted[1]), skipped));
    }
    let got: Vec<(f64, usize)> = plans
        .iter()
        .step_by(2)
        .map(|p| (float(&p.values[1]), p.rejections))
        .collect();
    assert_eq!(got, expected);
    let rejected: usize = expected.iter().map(|e| e.1).sum();
    assert!(rejected > 0, "seed 5 draws a negative load: {expected:?}");

    let one = run(&sweep, 1);
    let two = run(&sweep, 2);
    let names = sweep.parameter_names();
    assert_eq!(sweep::rows_csv(&names, &one), sweep::rows_csv(&names, &two));
    assert!(one.iter().all(|r| r.outcome.is_ok()), "no failed sample");
    let summary = sweep::summarize(&sweep.controller_names(), &one);
    assert!(
        summary
            .iter()
            .all(|s| s.rejections == rejected && s.failed == 0)
    );
    assert!(sweep::markdown(&summary).contains(&format!("| {rejected} | 0 |")));

    // The same file recording invalid draws as failed: the raw stream's first six draws.
    let mut failing = sweep.clone();
    failing.invalid = sweep::Invalid::Fail;
    let rows = run(&failing, 2);
    let negative = stream[..6].iter().filter(|d| float(&d[1]) < 0.0).count();
    assert_eq!(
        rows.iter().filter(|r| r.outcome.is_err()).count(),
        2 * negative
    );
    assert!(rows.iter().all(|r| r.rejections == 0));
}

#[test]
fn redrawing_gives_up_after_max_redraws_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let body = "samples = 2\nseed = 1\ninvalid = \"redraw\"\nmax_redraws = 5\n[parameters]\n\
                \"plant.load\" = { list = [-1.0] }\n";
    let sweep = Sweep::from_file(&sweep_file(dir.path(), body)).unwrap();
    let fmus = sweep.load_fmus().unwrap();
    let err = sweep.plans(&fmus).unwrap_err().to_string();
    assert!(
        err.contains("5 draws in a row were invalid") && err.contains("load"),
        "{err}"
    );
}
