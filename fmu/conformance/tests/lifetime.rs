//! Lifetime: 10 000 instantiate / initialize / step / free cycles of every FMU in one process
//! with resident memory flat. A leak of a single small allocation per cycle (a log buffer, a
//! state, a string) would add at least 16 B x 10 000 = 160 KiB (glibc's smallest chunk is 32 B,
//! so in fact 320 KiB); the bound is 256 KiB, well above the page-granular noise (measured: +0 KiB
//! for each of the six FMUs).

#![deny(clippy::undocumented_unsafe_blocks)]

mod common;

use common::all_fmus;
use fmu_conformance::{OK, resident_bytes};

const CYCLES: usize = 10_000;
const WARMUP: usize = 500;
const BOUND: u64 = 256 << 10;

#[test]
fn ten_thousand_cycles_keep_resident_memory_flat() {
    let fmus = all_fmus();
    let mut report = Vec::new();
    for fmu in &fmus {
        let h = fmu.description.default_experiment.2.unwrap_or(1e-4);
        let cycle = || {
            let inst = fmu.initialized("cycle");
            for k in 0..10 {
                assert_eq!(
                    inst.step(k as f64 * h, h),
                    OK,
                    "{}: {:?}",
                    fmu.id(),
                    inst.capture().take()
                );
            }
            // A state taken and freed, and a refused call with its log message, every cycle.
            let state = inst.get_state().expect("state");
            assert_eq!(inst.free_state(state), OK);
            assert_eq!(inst.step(0.0, -1.0), fmu_conformance::ERROR);
            assert_eq!(inst.terminate(), OK);
            inst.free();
        };
        for _ in 0..WARMUP {
            cycle();
        }
        let started = std::time::Instant::now();
        let before = resident_bytes();
        for _ in 0..CYCLES {
            cycle();
        }
        let after = resident_bytes();
        let growth = after.saturating_sub(before);
        report.push(format!(
            "{}: RSS {} KiB -> {} KiB (+{} KiB) over {CYCLES} cycles, {:.0} us/cycle",
            fmu.id(),
            before >> 10,
            after >> 10,
            growth >> 10,
            started.elapsed().as_secs_f64() * 1e6 / CYCLES as f64
        ));
        assert!(
            growth < BOUND,
            "{}: resident memory grew by {growth} bytes over {CYCLES} cycles",
            fmu.id()
        );
    }
    eprintln!("{}", report.join("\n"));
}
