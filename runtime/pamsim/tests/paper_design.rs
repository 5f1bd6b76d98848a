//! The paper's own design through the packed FMUs: its printed gains and Theorem 1 as printed
//! in the closed loops of `pamsim compare`, and the controllers' pressure input `p` left
//! unconnected.

#![forbid(unsafe_code)]

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use fmi_cosim::master::{System, load_fmus};
use fmi_cosim::record::MemoryRecorder;
use pamsim::compare::{self, CONTROLLERS, Column, Condition, LoopResult, PAPER_DESIGN, Section};

use common::fmu_dir;

const MM: f64 = 1e-3;

fn run(sections: &[Section]) -> Vec<LoopResult> {
    compare::run_sections(fmu_dir(), sections, 2, &mut |_, _| {})
        .expect("the loops run")
        .loops
}

fn get<'a>(loops: &'a [LoopResult], c: Condition, load: f64, name: &str) -> &'a LoopResult {
    loops
        .iter()
        .find(|r| r.condition == c && r.load == load && r.controller == name)
        .unwrap_or_else(|| panic!("no loop {name} {c:?} {load} kg"))
}

/// Max of `|y_ref - y|` over the recorded points with `from <= t < to`.
fn max_error(r: &LoopResult, from: f64, to: f64) -> f64 {
    r.time
        .iter()
        .zip(r.y_ref.iter().zip(&r.y))
        .filter(|(t, _)| (from..to).contains(*t))
        .map(|(_, (a, b))| (a - b).abs())
        .fold(0.0, f64::max)
}

/// A stable loop tracks: every value finite, the error bounded by the reference's 12.5 mm
/// amplitude (an unstable or runaway loop leaves the stroke), and not growing: the last period
/// of the 0.25 Hz reference (16-20 s) errs no more than 5 % above the second one (4-8 s).
fn assert_stable(r: &LoopResult) {
    let what = format!("{} {:?} {} kg", r.controller, r.condition, r.load);
    assert!(r.y.iter().all(|y| y.is_finite()), "{what}: not finite");
    assert!(r.max_all < 12.5 * MM, "{what}: max error {} m", r.max_all);
    let (early, late) = (max_error(r, 4.0, 8.0), max_error(r, 16.0, 20.0));
    assert!(
        late <= 1.05 * early,
        "{what}: error grows, {early} m then {late} m"
    );
}

/// The printed gains, then Theorem 1: the two halves of the paper-design section's columns.
static PRINTED: Section = Section {
    title: "printed gains",
    columns: PAPER_DESIGN.columns.split_at(2).0,
    conditions: PAPER_DESIGN.conditions,
};
static THEOREM_1: Section = Section {
    title: "Theorem 1",
    columns: PAPER_DESIGN.columns.split_at(2).1,
    conditions: PAPER_DESIGN.conditions,
};

static PID_IN_B: Section = Section {
    title: "PID in b",
    columns: &[Column {
        name: CONTROLLERS[0].0,
        file: CONTROLLERS[0].1,
        parameters: &[],
    }],
    conditions: &[Condition::B],
};

#[test]
fn the_printed_gains_keep_ndots_within_0_55_mm_in_b_ts_behind_pid_and_every_loop_stable() {
    let loops = run(&[PRINTED, PID_IN_B]);
    for load in compare::LOADS {
        let ndots = get(&loops, Condition::B, load, "NDOTS printed");
        let ts = get(&loops, Condition::B, load, "TS printed");
        let pid = get(&loops, Condition::B, load, "PID");
        // `max` is compare's metric: from METRIC_FROM = 0.5 s on, 20 s at h = 1e-4 s.
        // The bound of the acceptance test: the paper's own gains with the observer hold
        // the model error of condition b to about the 0.5 mm that our synthesised design gives.
        assert!(
            ndots.max <= 0.55 * MM,
            "NDOTS printed {load} kg: {} m",
            ndots.max
        );
        // The paper's ordering without the observer: TS, which trusts the wrong model, errs more
        // than PID.
        assert!(
            ts.max > pid.max,
            "{load} kg: TS {} m, PID {} m",
            ts.max,
            pid.max
        );
    }
    let printed: Vec<_> = loops
        .iter()
        .filter(|r| r.controller.ends_with("printed"))
        .collect();
    assert_eq!(printed.len(), 2 * 3 * 2, "TS and NDOTS, a-c, both loads");
    for r in printed {
        assert_stable(r);
    }
}

#[test]
fn theorem_1_as_printed_gives_stable_loops_in_every_condition() {
    // M = 1 kg (the fixture without load) is where Theorem 1 is solved in the paper; the
    // synthesis at the told mass must succeed (the FMU refuses initialization otherwise) and
    // every loop of a-c must be stable.
    let loops = run(&[THEOREM_1]);
    let theorem1: Vec<_> = loops
        .iter()
        .filter(|r| r.controller.ends_with("Thm 1"))
        .collect();
    assert_eq!(theorem1.len(), 2 * 3 * 2, "TS and NDOTS, a-c, both loads");
    for r in theorem1 {
        assert_stable(r);
    }
}

/// The plant trajectory of NDOTS in condition c at 2.5 kg over one period of the reference with
/// `schedule` and, when `wire_p`, the plant's `p` connected to the controller's.
fn trajectory(schedule: i64, wire_p: bool) -> Vec<u64> {
    let column = Column {
        name: "NDOTS",
        file: CONTROLLERS[2].1,
        parameters: &[],
    };
    let dir = fmu_dir();
    let plant = fmi_cosim::loader::Fmu::load(dir.join("PamPlant.fmu")).unwrap();
    let mut controller = BTreeMap::new();
    controller.insert(
        "schedule".to_owned(),
        fmi_cosim::scenario::Value::Integer(schedule),
    );
    let mut s = compare::loop_scenario(
        dir,
        Condition::C,
        &column,
        Condition::C.plant_parameters(&plant, 2.5).unwrap(),
        controller,
    );
    s.stop = 4.0;
    if wire_p {
        s.connections.push(fmi_cosim::scenario::Connection {
            from: "plant.p".into(),
            to: "controller.p".into(),
        });
    }
    let fmus = load_fmus(&s).unwrap();
    let system = System::build(&s, Path::new("unconnected p"), fmus.as_slice()).unwrap();
    let mut rec = MemoryRecorder::with_rows(usize::try_from(system.recorded_rows()).unwrap());
    system.run(&mut rec).unwrap();
    rec.column("plant.y")
        .unwrap()
        .iter()
        .map(|y| y.to_bits())
        .collect()
}

#[test]
fn an_unconnected_p_changes_nothing_bit_for_bit() {
    // The reference scheduling ignores p, connected or not; the pressure scheduling with p at its
    // start value (the holding pressure at y = 0, below p0) picks the reference's low-pressure
    // branches, since the model's holding pressure along the paper's reference stays below p0.
    let reference = trajectory(0, false);
    assert_eq!(reference.len(), 4001);
    assert!(
        reference == trajectory(0, true),
        "schedule 0 with p connected"
    );
    assert!(
        reference == trajectory(2, false),
        "schedule 2 with p unconnected"
    );
}
