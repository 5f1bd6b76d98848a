//! `pamsim bench` works and measures like with like: in a short run (`--quick`, 1 s loops) the
//! in-process loops (pam-model + pam-control, no FMI) and the packed FMUs through pamsim end at
//! the same position and tracking error within 1e-12 m for PID, TS and NDOTS, and fmpy's
//! `FMU2Slave` loop (`tests/bench_fmpy.py`, needs the suite's venv: `bash tests/setup.sh`) ends
//! there too. Nothing here is timed: speed goals live in the benchmark's table.

#![forbid(unsafe_code)]

mod common;

use common::{fmu_dir, fmu3_dir, pamsim, workspace};
use pam_model::Reference;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use fmi_cosim::loader::Fmu;
use fmi_cosim::master::System;

use pamsim::bench::{self, AGREEMENT, FmpyRunner, Options, QUICK_STOP};

fn quick(fmpy: Option<FmpyRunner>) -> bench::Report {
    let options = Options {
        fmu_dir: fmu_dir().to_owned(),
        fmu3_dir: Some(fmu3_dir()),
        stop: QUICK_STOP,
        repeat: 1,
        fmpy,
        decay_dir: Some(workspace().join("runtime/cosim/tests/data")),
        pamsim: Some(env!("CARGO_BIN_EXE_pamsim").into()),
        sweep: Err("measured by its own test".to_owned()),
    };
    bench::run(&options, &mut |_| {}).expect("the benchmark runs and its ways agree")
}

/// Every controller tracks: at 1 s the plant is within 1 mm of the reference (the README's
/// table: the closed loops' max errors are 0.40 to 0.95 mm), so the agreement is not that of two
/// loops at rest.
#[test]
fn direct_and_pamsim_agree_on_every_loop() {
    let report = quick(None);
    assert_eq!(report.steps, 10_000);
    let (y_ref, _, _) = Reference::default().eval(QUICK_STOP);
    let names: Vec<&str> = report.loops.iter().map(|l| l.controller).collect();
    assert_eq!(names, ["PID", "TS", "NDOTS"]);
    for l in &report.loops {
        let (d, p) = (&l.direct, &l.pamsim);
        assert!(
            (d.y_final - p.y_final).abs() <= AGREEMENT,
            "{}: final y direct {:e} m, pamsim {:e} m",
            l.controller,
            d.y_final,
            p.y_final
        );
        assert!(
            (d.max_error - p.max_error).abs() <= AGREEMENT,
            "{}: max error direct {:e} m, pamsim {:e} m",
            l.controller,
            d.max_error,
            p.max_error
        );
        assert!(
            (d.y_final - y_ref).abs() < 1e-3,
            "{}: y(1 s) = {:e} m, y_ref = {y_ref:e} m",
            l.controller,
            d.y_final
        );
        assert!(d.max_error > 0.0 && d.max_error < 1e-3, "{}", l.controller);
        assert_eq!(d.whole.runs.len(), 1);
        assert_eq!(p.setup.runs.len(), 1);
        // NDOTS also runs with PamPlant as Model Exchange under pamsim's integrator, ending
        // within bench::ME_AGREEMENT of the exact co-simulation plant.
        match (l.controller, &l.pamsim_me) {
            ("NDOTS", Some(me)) => assert!(
                (me.y_final - p.y_final).abs() <= bench::ME_AGREEMENT,
                "NDOTS with the plant as Model Exchange: final y {:e} m, co-simulation {:e} m",
                me.y_final,
                p.y_final
            ),
            ("NDOTS", None) => {
                panic!("the NDOTS loop with the plant as Model Exchange did not run")
            }
            (_, me) => assert!(me.is_none(), "{}", l.controller),
        }
        // The FMI 3.0 loop runs the same binaries through the other API: the same bits.
        let p3 = l.pamsim3.as_ref().expect("the FMI 3.0 loop was run");
        same_bits(p3.y_final, p.y_final, l.controller);
        same_bits(p3.max_error, p.max_error, l.controller);
        assert_eq!(p3.whole.runs.len(), 1);
        // The bare C master makes pamsim's FMI 2.0 calls in pamsim's order: the same bits.
        let bare = l.bare.as_ref().expect("cc builds the bare master");
        same_bits(bare.y_final, p.y_final, l.controller);
        assert_eq!(bare.calls_per_step, p.calls_per_step);
        assert_eq!(bare.whole.runs.len(), 1);
        assert!(bare.stepping() > Duration::ZERO, "{}", l.controller);
    }
    // The Decay chain ran through pamsim: b starts at x0 = 1 and is fed a.x > 0, so forward
    // Euler at k h = 2e-4 keeps it positive (decay.xml's defaults, decay.c's step).
    let chain = report.master_loop.as_ref().expect("cc builds decay.c");
    assert!(chain.pamsim.y_final > 0.0 && chain.pamsim.y_final < 1.0);
    assert_eq!(chain.pamsim.whole.runs.len(), 1);
    assert!(chain.fmpy.is_none());
    // The bare C master makes pamsim's calls of the chain too, b.x read at the recorded points.
    let chain_bare = chain.bare.as_ref().expect("cc builds the bare master");
    same_bits(chain_bare.y_final, chain.pamsim.y_final, "Decay chain");
    assert_eq!(chain_bare.calls_per_step, Some(4));
    // The feedback loop through both versions: a.x decays at k - 3 = 1/s and feeds b, so b.x
    // stays in (0, 1) as in the chain; the same arithmetic ends on the same bits. Per step, a
    // gets x, sets u and steps, b sets u, gets y and steps: 6 calls either way (FMI 3.0's Event
    // Mode calls are not counted).
    let feedback = report
        .feedback
        .as_ref()
        .expect("cc builds decay.c and decay3.c");
    assert!(feedback.fmi2.y_final > 0.0 && feedback.fmi2.y_final < 1.0);
    same_bits(
        feedback.fmi3.y_final,
        feedback.fmi2.y_final,
        "Decay feedback",
    );
    assert_eq!(feedback.fmi2.calls_per_step, Some(6));
    assert_eq!(feedback.fmi3.calls_per_step, Some(6));
    assert_eq!(feedback.fmi3.whole.runs.len(), 1);
    // The targets are stated for 20 s loops: a quick run reports them without a verdict.
    let targets = bench::targets(&report);
    // pamsim / direct for each of the three controllers, fmpy / pamsim, FMI 3.0 / FMI 2.0, the
    // CSV run, the every-step CSV run, the whole process, the synthesis, and the sweep's
    // efficiency and setup share (not run here, so without a verdict either way).
    assert_eq!(targets.len(), 11, "{targets:?}");
    // The every-step run wrote a row per communication point and a column per recorded signal
    // with time; the whole process ran.
    let steps = (QUICK_STOP / 1e-4).round() as u64;
    assert_eq!(report.every_step_shape, (steps + 1, 8));
    assert_eq!(report.every_step.runs.len(), 1);
    assert_eq!(report.unrecorded.runs.len(), 1);
    let process = report.process.as_ref().expect("pamsim run was timed");
    assert_eq!(process.runs.len(), 1);
    for controller in ["PID", "TS", "NDOTS"] {
        let name = format!("{controller} stepping, pamsim / direct");
        assert!(
            targets.iter().any(|t| t.name == name),
            "{name}: {targets:?}"
        );
    }
    assert!(targets.iter().all(|t| t.met.is_none()), "{targets:?}");
    // A bare master that did not run leaves its rows out and says why, for a loop and for the
    // Decay chain alike.
    let mut report = report;
    report.loops[0].bare = Err("no loop reason".to_owned());
    if let Ok(chain) = &mut report.master_loop {
        chain.bare = Err("no chain reason".to_owned());
    }
    let table = bench::table(&report);
    assert!(
        table.contains("No PID loop through the bare C master: no loop reason."),
        "{table}"
    );
    assert!(
        table.contains("through the bare C master: no chain reason."),
        "{table}"
    );
    assert!(!table.contains("| PID | bare C master"), "{table}");
    assert!(
        !table.contains("(master overhead) | bare C master"),
        "{table}"
    );
    assert!(table.contains("| TS | bare C master"), "{table}");
}

#[test]
fn fmpy_ends_where_direct_ends() {
    let root = workspace();
    let report = quick(Some(FmpyRunner {
        python: root.join(".venv/bin/python"),
        script: root.join("tests/bench_fmpy.py"),
    }));
    let ndots = report
        .loops
        .iter()
        .find(|l| l.controller == "NDOTS")
        .expect("an NDOTS loop");
    let fmpy = ndots.fmpy.as_ref().expect("fmpy was run");
    assert!((fmpy.y_final - ndots.direct.y_final).abs() <= AGREEMENT);
    assert_eq!(fmpy.whole.runs.len(), 1);
    // The two-Decay chain: fmpy's loop makes the calls pamsim makes, counted two ways (fmpy's
    // by wrapping FMU2Slave at run time, pamsim's from its system), and ends on the same state.
    let chain = report
        .master_loop
        .as_ref()
        .expect("the Decay chain was run");
    let fmpy_chain = chain.fmpy.as_ref().expect("fmpy ran the Decay chain");
    assert_eq!(fmpy_chain.calls_per_step, chain.pamsim.calls_per_step);
    assert!((fmpy_chain.y_final - chain.pamsim.y_final).abs() <= AGREEMENT);
    assert_eq!(fmpy_chain.whole.runs.len(), 1);
    assert!(fmpy.calls_per_step.is_some_and(|c| c > 0));
}

#[test]
fn command_prints_the_table() {
    let dir = fmu_dir().to_str().expect("a UTF-8 path").to_owned();
    let out = pamsim(&[
        "bench",
        "--quick",
        "--no-fmpy",
        "--instructions",
        "--fmu-dir",
        &dir,
        "--sweep-samples",
        "2",
    ]);
    assert_eq!(out.code, 0, "{}", out.stderr);
    // The scaling runs wherever there are two cores; the targets' rows are there either way.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores > 1 {
        for row in [
            "| 1 thread |",
            &format!("| {cores} one-thread runs at once |"),
            "the machine's own efficiency",
            "Sweep scaling, ",
        ] {
            assert!(out.stdout.contains(row), "no {row:?} in\n{}", out.stdout);
        }
    }
    for row in [
        "| sweep, parallel efficiency",
        "| sweep, per-sample setup / sample |",
    ] {
        assert!(out.stdout.contains(row), "no {row:?} in\n{}", out.stdout);
    }
    for row in [
        "| FMI calls / step | per FMI call |",
        "| two Decay FMUs, a.x -> b.u (master overhead) | pamsim |",
        "| two Decay FMUs, a.x -> b.u (master overhead) | bare C master |",
        // A count (perf or callgrind) or the reason there is none.
        "Instructions per step: ",
        "| NDOTS | direct |",
        "| NDOTS | pamsim |",
        "| PID | pamsim |",
        "| PID | bare C master (pamsim's FMI 2.0 calls, nothing else) |",
        "| NDOTS bare C master / direct: the least any master allows with these FMUs |",
        "| NDOTS | pamsim FMI 3.0 |",
        "| NDOTS pamsim FMI 3.0 / FMI 2.0 |",
        "NDOTS stepping, pamsim FMI 3.0 / FMI 2.0",
        "LMI synthesis",
        "| NDOTS least pamsim / direct: direct + 8 calls per step at the cost of one in the two Decay FMUs",
        "| two Decay FMUs, a.x -> b.u, b.y -> a.u | pamsim FMI 3.0 (Decay3, b in Event Mode) |",
        "| two Decay FMUs, a.x -> b.u, b.y -> a.u pamsim FMI 3.0 / FMI 2.0 |",
        "| NDOTS least pamsim FMI 3.0 / FMI 2.0: FMI 2.0 + what FMI 3.0 adds per step to the two Decay FMUs",
    ] {
        assert!(out.stdout.contains(row), "no {row:?} in\n{}", out.stdout);
    }
    assert!(out.stdout.contains("agree on every loop"), "{}", out.stdout);
    assert!(!out.stdout.contains("| fmpy |"), "{}", out.stdout);
    instructions_add_up(&out.stdout);
}

/// Where callgrind counted, each loop's parts add up to its count per step (each rounded, so
/// within 3 of it), for FMI 2.0 and FMI 3.0, and FMI 3.0 crosses more boundary: its Event Mode
/// adds calls. The last column, the instruction cache misses per step, lies between none and one
/// per instruction.
fn instructions_add_up(table: &str) {
    if !table.contains("Instructions per step: callgrind") {
        return;
    }
    let row = |label: &str| -> Vec<f64> {
        let line = table
            .lines()
            .find(|l| l.starts_with(&format!("| {label} |")))
            .unwrap_or_else(|| panic!("no {label} row in\n{table}"));
        line.split('|')
            .skip(2)
            .filter(|c| !c.trim().is_empty())
            .map(|c| c.trim().parse().expect("a count"))
            .collect()
    };
    let (fmi2, fmi3) = (row("NDOTS, FMI 2.0"), row("NDOTS, FMI 3.0"));
    for counts in [&fmi2, &fmi3] {
        // Per step, the five parts, the first-level instruction cache misses: each miss is the
        // fetch of an instruction that was run, so there are at most as many as instructions.
        assert_eq!(counts.len(), 7, "{counts:?}");
        assert!(counts[6] >= 0.0 && counts[6] <= counts[0], "{counts:?}");
        let parts: f64 = counts[1..6].iter().sum();
        assert!((parts - counts[0]).abs() <= 3.0, "{counts:?}");
        assert!(
            counts[1] > 0.0 && counts[2] > 0.0 && counts[3] > 0.0,
            "{counts:?}"
        );
    }
    assert!(
        fmi3[1] > fmi2[1],
        "boundary {} against {}",
        fmi3[1],
        fmi2[1]
    );
}

/// `a` and `b` are the same number, bit for bit.
fn same_bits(a: f64, b: f64, what: &str) {
    assert_eq!(a.to_bits(), b.to_bits(), "{what}: {a:e} and {b:e}");
}

/// A system of FMI 2.0 co-simulation instances has a plain FMI 2.0 form, with the calls
/// [`System::calls_per_step`] counts (its gets and sets, and a step per instance); the same
/// loop through the FMI 3.0 FMUs has none.
#[test]
fn only_an_fmi2_co_simulation_system_has_a_plain_form() {
    for (dir, fmi2) in [(fmu_dir().to_owned(), true), (fmu3_dir(), false)] {
        let fmus: Vec<(PathBuf, Fmu)> = pamsim::compare::FMU_FILES
            .iter()
            .map(|f| {
                let path = dir.join(f);
                let fmu = Fmu::load(&path).expect("a packed FMU");
                (path, fmu)
            })
            .collect();
        let scenario = pamsim::compare::scenario(
            &dir,
            "NdotsController.fmu",
            BTreeMap::new(),
            BTreeMap::new(),
        );
        let system =
            System::build(&scenario, Path::new("plain form"), fmus.as_slice()).expect("built");
        match system.plain_fmi2() {
            Some(run) if fmi2 => {
                let names: Vec<&str> = run.instances.iter().map(|i| i.name.as_str()).collect();
                assert_eq!(names, ["reference", "controller", "plant"]);
                assert_eq!(
                    (run.calls.len() + run.instances.len()) as u64,
                    system.calls_per_step()
                );
                assert_eq!(run.steps, system.steps());
                assert!(run.instances.iter().all(|i| i.library.is_file()), "{run:?}");
            }
            None if !fmi2 => {}
            other => panic!("{}: {other:?}", dir.display()),
        }
    }
}

#[test]
fn missing_python_is_a_clear_error() {
    let dir = fmu_dir().to_str().expect("a UTF-8 path").to_owned();
    let out = pamsim(&[
        "bench",
        "--quick",
        "--fmu-dir",
        &dir,
        "--python",
        "/nonexistent/python",
    ]);
    assert_eq!(out.code, 2, "{}", out.stderr);
    assert!(out.stderr.contains("--no-fmpy"), "{}", out.stderr);
}

/// The least pamsim / direct adds the loop's FMI calls at what one costs between two FMUs whose
/// models cost next to nothing. Near one benchmark run of this machine: NDOTS direct 320 ns per
/// step, 8 calls, 15 ns per call of the Decay loop, so 1 + 120 / 320 = 1.375.
#[test]
fn the_least_ratio_adds_the_calls_at_the_cost_of_a_trivial_one() {
    let floor = bench::floor_over_direct(Duration::from_nanos(320), 8, Duration::from_nanos(15));
    assert!((floor - 1.375).abs() < 1e-12, "{floor}");
    assert_eq!(
        bench::floor_over_direct(Duration::from_nanos(320), 0, Duration::from_nanos(15)),
        1.0
    );
}

/// The least FMI 3.0 / FMI 2.0 adds to a loop's FMI 2.0 step what FMI 3.0 adds to a step
/// between two FMUs whose models cost next to nothing. Near one benchmark run of this machine:
/// NDOTS 200 ns per FMI 2.0 step, 15 ns more per step through FMI 3.0, so 1 + 15 / 200 = 1.075.
#[test]
fn the_least_fmi3_ratio_adds_what_fmi3_costs_a_trivial_loop() {
    let floor = bench::fmi3_floor(Duration::from_nanos(200), Duration::from_nanos(15));
    assert!((floor - 1.075).abs() < 1e-12, "{floor}");
    assert_eq!(
        bench::fmi3_floor(Duration::from_nanos(200), Duration::ZERO),
        1.0
    );
}

/// Efficiency is t(1) / (n t(n)): 10 s on one thread and 5.5 s on two is 10 / 11.
#[test]
fn efficiency_is_one_thread_over_the_threads_time() {
    let e = bench::scaling::efficiency(Duration::from_secs(10), Duration::from_millis(5_500), 2);
    assert!((e - 10.0 / 11.0).abs() < 1e-12, "{e}");
    assert_eq!(
        bench::scaling::efficiency(Duration::from_secs(3), Duration::from_secs(3), 1),
        1.0
    );
}

/// The scaling rounds of the project's sweep file, 2 samples of 1 s loops: every run (1 thread,
/// two threads, two one-thread copies at once, checked by the round against the first 1-thread
/// run bit for bit) completes, each counted round keeps one time of each kind, and a loop of one
/// step costs less than a loop of 10 000.
#[test]
fn the_sweep_scaling_runs_agree_and_are_timed() {
    // The file's FMUs are the packed ones of the workspace.
    fmu_dir();
    let options = bench::SweepOptions {
        file: workspace().join("examples/sweep.toml"),
        samples: 2,
        threads: 2,
        stop: Some(QUICK_STOP),
    };
    let mut runner = bench::scaling::Runner::new(&options).expect("the sweep file loads");
    runner.round(false).expect("the warm-up round agrees");
    runner.round(true).expect("the counted round agrees");
    let sc = runner.finish();
    assert_eq!((sc.samples, sc.loops, sc.threads), (2, 6, 2));
    assert_eq!(sc.model_time, QUICK_STOP);
    for t in [&sc.one, &sc.many, &sc.copies, &sc.setup] {
        assert_eq!(t.runs.len(), 1);
    }
    assert!(sc.setup.median() < sc.one.median(), "{sc:?}");
}

/// A sweep file that does not parse stops the benchmark with its error (on a machine of two
/// cores or more, where the scaling runs), and the error says how to skip the scaling.
#[test]
fn a_bad_sweep_file_is_a_clear_error() {
    if std::thread::available_parallelism().map_or(1, |n| n.get()) < 2 {
        // One core: the scaling, and so the file, is skipped before it is read.
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "samples = \"many\"\n").unwrap();
    let fmus = fmu_dir().to_str().expect("a UTF-8 path").to_owned();
    let out = pamsim(&[
        "bench",
        "--quick",
        "--no-fmpy",
        "--fmu-dir",
        &fmus,
        "--sweep",
        bad.to_str().expect("a UTF-8 path"),
    ]);
    assert_ne!(out.code, 0, "{}", out.stdout);
    assert!(
        out.stderr.contains("bad.toml") && out.stderr.contains("--no-sweep"),
        "{}",
        out.stderr
    );
}
