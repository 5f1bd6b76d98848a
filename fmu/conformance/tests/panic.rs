//! Panic containment proof: the test-only FMU of `fmu/conformance/panicking` (built from the same
//! export layer as the real FMUs) panics inside `fmi2DoStep` on a given input. Loaded as a shared
//! object like any FMU, it must leave the host running, answer fmi2Fatal with a log message, and
//! answer fmi2Error to every later call on that instance; fmi2FreeInstance must still release it.
//! Through FMI 2.0 and FMI 3.0 alike, the host's stderr stays clean and the instance's log gets
//! the message.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::ffi::c_char;
use std::path::PathBuf;
use std::ptr::{null, null_mut};

use fmu_conformance::{ERROR, FATAL, Fmu, OK, built_library, pack_fmu, status_name, sys};
use panicking_fmu::{PANIC_INPUT, PANIC_TEXT, U, X};

/// The panicking test FMU's library, built beside this test executable.
fn panicking_library() -> PathBuf {
    let so: PathBuf = built_library("panicking_fmu");
    assert!(
        so.is_file(),
        "{} is missing: run `cargo build --release -p panicking-fmu` first",
        so.display()
    );
    so
}

fn panicking_fmu(dir: &std::path::Path) -> Fmu {
    let so = panicking_library();
    let path =
        pack_fmu(&so, &panicking_fmu::model_description(), dir).unwrap_or_else(|e| panic!("{e}"));
    Fmu::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn a_panic_in_do_step_is_fatal_for_its_instance_only() {
    let dir = tempfile::tempdir().expect("temp dir");
    let fmu = panicking_fmu(dir.path());
    let inst = match fmu.instantiate("victim") {
        Ok(i) => i,
        Err(m) => panic!("instantiate failed (a stale panicking-fmu binary? rebuild it): {m:?}"),
    };
    let bystander = fmu.initialized("bystander");
    assert_eq!(inst.setup(0.0, None), OK);
    assert_eq!(inst.enter(), OK);
    assert_eq!(inst.exit(), OK);
    let h = 0.01;
    assert_eq!(inst.set_real(U, 1.0), OK);
    assert_eq!(inst.step(0.0, h), OK);
    assert_eq!(inst.get_real(X), Ok(h), "x = h u after one step");

    assert_eq!(inst.set_real(U, PANIC_INPUT), OK);
    let status = inst.step(h, h);
    assert_eq!(
        status,
        FATAL,
        "a panic in the model must give fmi2Fatal, got {}",
        status_name(status)
    );
    inst.logged(FATAL, &["fmi2DoStep", PANIC_TEXT]).unwrap();

    // FMI 2.0 section 2.1.3: after fmi2Fatal no further call is possible; the layer answers each
    // one with fmi2Error instead of touching a model left half-updated by the unwind.
    let a = &fmu.api;
    let c = inst.raw();
    let (mut x, mut i, mut p, mut state, mut size, mut st) =
        (0.0, 0i32, null::<c_char>(), null_mut(), 0usize, OK);
    let blob = [0 as c_char; 64];
    let mut out = [0 as c_char; 64];
    // SAFETY: every pointer is valid; the instance is live (in the fatal state).
    let later = unsafe {
        [
            ("fmi2DoStep", (a.do_step)(c, 2.0 * h, h, 0)),
            ("fmi2GetReal", (a.get_real)(c, &X, 1, &mut x)),
            ("fmi2SetReal", (a.set_real)(c, &U, 1, &1.0)),
            ("fmi2GetInteger", (a.get_integer)(c, &X, 0, &mut i)),
            ("fmi2GetBoolean", (a.get_boolean)(c, &X, 0, &mut i)),
            ("fmi2GetString", (a.get_string)(c, &X, 0, &mut p)),
            (
                "fmi2SetDebugLogging",
                (a.set_debug_logging)(c, 1, 0, null()),
            ),
            (
                "fmi2SetupExperiment",
                (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            ),
            (
                "fmi2EnterInitializationMode",
                (a.enter_initialization_mode)(c),
            ),
            (
                "fmi2ExitInitializationMode",
                (a.exit_initialization_mode)(c),
            ),
            ("fmi2Terminate", (a.terminate)(c)),
            ("fmi2Reset", (a.reset)(c)),
            ("fmi2GetFMUstate", (a.get_fmu_state)(c, &mut state)),
            ("fmi2SetFMUstate", (a.set_fmu_state)(c, state)),
            ("fmi2FreeFMUstate", (a.free_fmu_state)(c, &mut state)),
            (
                "fmi2SerializedFMUstateSize",
                (a.serialized_fmu_state_size)(c, state, &mut size),
            ),
            (
                "fmi2SerializeFMUstate",
                (a.serialize_fmu_state)(c, state, out.as_mut_ptr(), out.len()),
            ),
            (
                "fmi2DeSerializeFMUstate",
                (a.deserialize_fmu_state)(c, blob.as_ptr(), blob.len(), &mut state),
            ),
            (
                "fmi2GetStatus",
                (a.get_status)(c, sys::fmi2StatusKind_fmi2DoStepStatus, &mut st),
            ),
            (
                "fmi2GetRealStatus",
                (a.get_real_status)(c, sys::fmi2StatusKind_fmi2LastSuccessfulTime, &mut x),
            ),
            (
                "fmi2GetBooleanStatus",
                (a.get_boolean_status)(c, sys::fmi2StatusKind_fmi2Terminated, &mut i),
            ),
            ("fmi2CancelStep", (a.cancel_step)(c)),
        ]
    };
    for (name, status) in later {
        assert_eq!(
            status,
            ERROR,
            "{name} after fmi2Fatal: {}",
            status_name(status)
        );
    }
    assert!(
        state.is_null(),
        "no FMU state was handed out after fmi2Fatal"
    );
    let messages = inst.capture().take();
    assert!(messages.iter().all(|m| m.status == ERROR), "{messages:?}");
    assert!(
        messages.len() >= later.len(),
        "each refused call is logged: {messages:?}"
    );

    // The other instance of the same binary never noticed.
    assert_eq!(bystander.set_real(U, 2.0), OK);
    assert_eq!(
        bystander.step(0.0, h),
        OK,
        "{:?}",
        bystander.capture().take()
    );
    assert_eq!(bystander.get_real(X), Ok(2.0 * h));
    assert!(bystander.capture().is_empty());
    inst.free();
    bystander.free();
}

#[test]
fn a_panic_in_a_model_exchange_evaluation_is_fatal_for_its_instance_only() {
    let dir = tempfile::tempdir().expect("temp dir");
    let fmu = panicking_fmu(dir.path());
    let me = |name| {
        let inst = fmu.instantiate_me(name).unwrap_or_else(|m| panic!("{m:?}"));
        assert_eq!(inst.setup(0.0, None), OK);
        assert_eq!(inst.enter(), OK);
        assert_eq!(inst.exit(), OK);
        let mut info = sys::fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        // SAFETY: a live instance and a writable event info.
        assert_eq!(
            // SAFETY: a live instance; the buffers hold the lengths passed.
            unsafe { (fmu.api.new_discrete_states)(inst.raw(), &mut info) },
            OK
        );
        // SAFETY: a live instance.
        assert_eq!(
            // SAFETY: a live instance; the buffers hold the lengths passed.
            unsafe { (fmu.api.enter_continuous_time_mode)(inst.raw()) },
            OK
        );
        inst
    };
    let (inst, bystander) = (me("victim"), me("bystander"));
    let mut dx = [0.0];
    for i in [&inst, &bystander] {
        assert_eq!(i.set_real(U, 2.0), OK);
        // SAFETY: one writable derivative.
        assert_eq!(
            // SAFETY: a live instance; the buffers hold the lengths passed.
            unsafe { (fmu.api.get_derivatives)(i.raw(), dx.as_mut_ptr(), 1) },
            OK
        );
        assert_eq!(dx, [2.0]);
    }
    assert_eq!(inst.set_real(U, PANIC_INPUT), OK);
    // SAFETY: one writable derivative.
    let status = unsafe { (fmu.api.get_derivatives)(inst.raw(), dx.as_mut_ptr(), 1) };
    assert_eq!(status, FATAL, "got {}", status_name(status));
    inst.logged(FATAL, &["fmi2GetDerivatives", PANIC_TEXT])
        .unwrap();
    // SAFETY: a live (fatal) instance.
    assert_eq!(unsafe { (fmu.api.set_time)(inst.raw(), 0.1) }, ERROR);
    // SAFETY: one writable derivative.
    assert_eq!(
        // SAFETY: a live instance; the buffers hold the lengths passed.
        unsafe { (fmu.api.get_derivatives)(bystander.raw(), dx.as_mut_ptr(), 1) },
        OK
    );
    assert_eq!(dx, [2.0], "the other instance is untouched");
    inst.free();
    bystander.free();
}

#[test]
fn a_panic_in_another_thread_is_contained_too() {
    // Masters step FMUs on worker threads; the unwind must stop at the boundary there as well.
    let dir = tempfile::tempdir().expect("temp dir");
    let fmu = panicking_fmu(dir.path());
    let statuses: Vec<u32> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|k| {
                let fmu = &fmu;
                s.spawn(move || {
                    let inst = fmu.initialized(&format!("worker{k}"));
                    let u = if k % 2 == 0 { PANIC_INPUT } else { 1.0 };
                    assert_eq!(inst.set_real(U, u), OK);
                    inst.step(0.0, 0.1)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("the host thread survived"))
            .collect()
    });
    assert_eq!(statuses, [FATAL, OK, FATAL, OK]);
}

/// Set in the child process of the tests below.
const CHILD: &str = "PANIC_TEST_CHILD";

/// Runs this test binary again as a child with only the test `name`, and checks what a host sees:
/// nothing of the panic on its stderr (file descriptor 2, which the FMU's own copy of the standard
/// library would write to), and on its stdout, where the child prints what it logged as
/// `logged <status>: <text>`, exactly one `fatal` message from `function` that gives the panic's
/// text and where the model panicked. The FMU's panic hook is that of the FMU's standard library,
/// so only a process of its own shows what reaches the host's stderr.
fn in_a_child_the_panic_is_logged_not_printed(name: &str, fatal: &str, function: &str) {
    let out = std::process::Command::new(std::env::current_exe().expect("test binary"))
        .args(["--exact", name, "--nocapture", "--test-threads=1"])
        .env(CHILD, "1")
        .output()
        .expect("run the child");
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains(PANIC_TEXT),
        "the host's stderr got: {stderr}"
    );
    // libtest prints the test's name on the line where the child's output begins.
    let tag = format!("logged {fatal}: ");
    let logged: Vec<&str> = stdout
        .lines()
        .filter_map(|l| l.find(&tag).map(|at| &l[at..]))
        .collect();
    assert_eq!(logged.len(), 1, "one fatal message: {stdout}");
    let line = logged[0];
    assert!(
        line.contains(&format!("{function}: internal error")) && line.contains(PANIC_TEXT),
        "{line}"
    );
    assert!(
        line.contains("(at ") && line.contains("lib.rs:"),
        "the message names where the model panicked: {line}"
    );
}

#[test]
fn a_panic_prints_nothing_on_the_host_stderr_and_its_message_goes_to_the_log() {
    const NAME: &str = "a_panic_prints_nothing_on_the_host_stderr_and_its_message_goes_to_the_log";
    if std::env::var_os(CHILD).is_none() {
        return in_a_child_the_panic_is_logged_not_printed(NAME, "fmi2Fatal", "fmi2DoStep");
    }
    let dir = tempfile::tempdir().expect("temp dir");
    let fmu = panicking_fmu(dir.path());
    let inst = fmu.initialized("child");
    assert_eq!(inst.set_real(U, PANIC_INPUT), OK);
    assert_eq!(inst.step(0.0, 0.01), FATAL);
    for m in inst.capture().take() {
        println!("logged {}: {}", status_name(m.status), m.text);
    }
    inst.free();
}

// The suite's FMI 3.0 importer loads `x86_64-linux` binaries only; under Wine the suite checks the
// FMI 2.0 entry points of the same guard.
#[cfg(not(windows))]
#[test]
fn through_fmi3_a_panic_prints_nothing_on_the_host_stderr_and_its_message_goes_to_the_log() {
    const NAME: &str =
        "through_fmi3_a_panic_prints_nothing_on_the_host_stderr_and_its_message_goes_to_the_log";
    use fmi2_export::Model;
    use fmu_conformance::fmi3::{FATAL3, Fmu3, OK3, pack_fmu3};
    if std::env::var_os(CHILD).is_none() {
        return in_a_child_the_panic_is_logged_not_printed(NAME, "fmi3Fatal", "fmi3DoStep");
    }
    let so = panicking_library();
    let dir = tempfile::tempdir().expect("temp dir");
    let xml = fmi2_export::model_description3(<panicking_fmu::Panicking as Model>::INFO);
    let path = pack_fmu3(&so, &xml, dir.path()).unwrap_or_else(|e| panic!("{e}"));
    let fmu = Fmu3::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let inst = fmu
        .instantiate("child", false)
        .unwrap_or_else(|m| panic!("{m:?}"));
    assert_eq!(inst.enter(0.0, None), OK3);
    assert_eq!(inst.exit(), OK3);
    assert_eq!(inst.set_reals(&[U], &[PANIC_INPUT]), OK3);
    assert_eq!(inst.step(0.0, 0.01), Err(FATAL3));
    for (status, _, text) in inst.capture().take() {
        let name = if status == FATAL3 {
            "fmi3Fatal"
        } else {
            "another status"
        };
        println!("logged {name}: {text}");
    }
    inst.free();
}
