//! A master step allocates nothing: the number of heap allocations of a whole run does not
//! grow with the number of steps (counted by a global allocator in this test binary, with the
//! C test FMUs `Decay` (FMI 2.0) and `Decay3` (FMI 3.0, a component with feedthrough exchanging
//! in Event Mode), which themselves do not allocate after instantiation).

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use std::alloc::{GlobalAlloc, Layout, System as Heap};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use fmi_cosim::master::{System, load_fmus};
use fmi_cosim::record::{CsvRecorder, NoRecorder, Recorder};
use fmi_cosim::scenario::Scenario;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; the counter has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { Heap.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { Heap.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { Heap.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn scenario(stop: f64, fmu: &str) -> String {
    format!(
        r#"
stop = {stop}
step = 0.001
record_every = 1
record = ["a.x", "b.x", "g.y", "b.n", "b.low", "b.u"]
[[component]]
name = "a"
fmu = "{fmu}"
[[component]]
name = "b"
fmu = "{fmu}"
parameters = {{ k = 5.0 }}
[[component]]
name = "g"
fmu = "{fmu}"
[[connection]]
from = "a.x"
to = "b.u"
[[connection]]
from = "b.x"
to = "g.u"
[[metric]]
name = "e"
reference = "a.x"
signal = "b.x"
"#
    )
}

/// Allocations of one run of `stop` seconds (1 ms steps) of `fmu` into `recorder`.
fn allocations(dir: &Path, fmu: &str, stop: f64, recorder: &mut dyn Recorder) -> usize {
    let origin = dir.join("s.toml");
    let s = Scenario::parse(&scenario(stop, fmu), &origin, dir).unwrap();
    let fmus = load_fmus(&s).unwrap();
    let system = System::build(&s, &origin, fmus.as_slice()).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let summary = system.run(recorder).unwrap();
    let used = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(summary.steps, (stop * 1000.0).round() as u64);
    used
}

#[test]
fn allocations_do_not_grow_with_the_number_of_steps() {
    let dir = tempfile::tempdir().unwrap();
    common::decay_fmu(dir.path());
    common::decay3_fmu_with(dir.path(), &[]);
    for fmu in ["Decay.fmu", "Decay3.fmu"] {
        let short = allocations(dir.path(), fmu, 0.01, &mut NoRecorder);
        let long = allocations(dir.path(), fmu, 10.0, &mut NoRecorder);
        assert_eq!(short, long, "{fmu}: 10 vs 10 000 steps without recording");

        let mut csv = CsvRecorder::create(&dir.path().join("short.csv")).unwrap();
        let short = allocations(dir.path(), fmu, 0.01, &mut csv);
        csv.finish().unwrap();
        let mut csv = CsvRecorder::create(&dir.path().join("long.csv")).unwrap();
        let long = allocations(dir.path(), fmu, 10.0, &mut csv);
        csv.finish().unwrap();
        assert_eq!(short, long, "{fmu}: 10 vs 10 000 steps recorded to CSV");
    }
}

/// Allocations of one run of the Model Exchange ball (`tests/data/ball.c`) for `stop` seconds.
fn ball_allocations(dir: &Path, stop: f64) -> usize {
    let text = format!(
        r#"
stop = {stop}
step = 0.001
record = ["ball.h", "ball.v", "ball.bounces"]
[[component]]
name = "ball"
fmu = "Ball.fmu"
rtol = 1e-8
"#
    );
    let origin = dir.join("ball.toml");
    let s = Scenario::parse(&text, &origin, dir).unwrap();
    let fmus = load_fmus(&s).unwrap();
    let system = System::build(&s, &origin, fmus.as_slice()).unwrap();
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let summary = system.run(&mut NoRecorder).unwrap();
    let used = ALLOCATIONS.load(Ordering::Relaxed) - before;
    assert_eq!(summary.steps, (stop * 1000.0).round() as u64);
    used
}

#[test]
fn model_exchange_steps_and_events_allocate_nothing() {
    let dir = tempfile::tempdir().unwrap();
    common::ball_fmu_with(dir.path(), "Ball.fmu", common::BALL_XML, &[]);
    // 10 steps without a bounce against 2000 steps with the bounces until 2 s: integrator
    // steps, state events and their event iterations allocate nothing.
    let short = ball_allocations(dir.path(), 0.01);
    let long = ball_allocations(dir.path(), 2.0);
    assert_eq!(short, long, "10 vs 2000 steps of the bouncing ball");
}
