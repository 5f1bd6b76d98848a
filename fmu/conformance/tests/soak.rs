//! Soak, run by hand (ignored by `cargo test`): `SOAK_LOOPS` closed loops (default 24, reference +
//! controller + plant, controllers round robin) step at once in their own threads for
//! `SOAK_SECONDS` (default 600), each repeating the paper's 20 s run at h = 1e-4 after fmi2Reset;
//! every repetition must equal the loop's first run bit for bit, and resident memory is sampled
//! every `SOAK_SAMPLE_SECONDS` (default 10).
//!
//! ```sh
//! nice -n 19 cargo test --release -p fmu-conformance --test soak -- --ignored --nocapture
//! ```
//!
//! Memory bound: after the first minute (instances, allocator arenas and each thread's trajectory
//! buffers in place) the mean resident memory of the last third of the samples may not exceed that
//! of the first third by more than 16 MiB: over the 1 163 runs of the first ten-minute run that is
//! a leak of about 14 KB per run (over the 12 766 runs of the last, on a faster host, 1.3 KB), or
//! of any chunk at all per step (32 B x 200 000 steps = 6.4 MB per run).
//! Single samples are noisy: each run allocates and frees a 4.8 MB trajectory per thread, so the
//! resident memory of 24 loops moved between 193 and 225 MiB, without trend, in the last run
//! measured; the means of thirds average that out (211.7 and 210.1 MiB there).

mod common;

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use common::all_fmus;
use fmu_conformance::{Fmu, Loop, is_controller, resident_bytes};

/// The paper's run: 20 s at h = 1e-4 s.
const STEPS: usize = 200_000;
const H: f64 = 1e-4;
const WARMUP: Duration = Duration::from_secs(60);
const GROWTH_BOUND: u64 = 16 << 20;

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

#[test]
#[ignore = "soak: ten minutes by hand"]
fn parallel_closed_loops_repeat_bit_for_bit_with_flat_memory() {
    let (loops, seconds, sample) = (
        env("SOAK_LOOPS", 24),
        env("SOAK_SECONDS", 600),
        env("SOAK_SAMPLE_SECONDS", 10),
    );
    let fmus = all_fmus();
    let by_id = |id: &str| {
        fmus.iter()
            .find(|f| f.id() == id)
            .unwrap_or_else(|| panic!("{id} not packed"))
    };
    let (reference, plant) = (by_id("PamReference"), by_id("PamPlant"));
    let controllers: Vec<&Fmu> = fmus
        .iter()
        .filter(|f| is_controller(&f.description))
        .collect();
    assert!(!controllers.is_empty(), "no controller FMU packed");
    let stop = AtomicBool::new(false);
    let runs = AtomicU64::new(0);
    let start = Instant::now();
    let mut samples: Vec<(f64, u64, u64)> = Vec::new();
    std::thread::scope(|s| {
        for k in 0..loops as usize {
            let controller = controllers[k % controllers.len()];
            let (stop, runs) = (&stop, &runs);
            s.spawn(move || {
                let l = Loop::new(reference, plant, controller, &format!("{k}"));
                let first = l.run(STEPS, H);
                runs.fetch_add(1, Ordering::Relaxed);
                while !stop.load(Ordering::Relaxed) {
                    l.restart();
                    let again = l.run(STEPS, H);
                    if let Err(e) = first.bitwise_eq(&again) {
                        panic!("loop {k} ({}) did not repeat itself: {e}", controller.id());
                    }
                    runs.fetch_add(1, Ordering::Relaxed);
                }
            });
        }
        while start.elapsed() < Duration::from_secs(seconds) {
            std::thread::sleep(Duration::from_secs(sample));
            let row = (
                start.elapsed().as_secs_f64(),
                resident_bytes(),
                runs.load(Ordering::Relaxed),
            );
            println!(
                "soak: t = {:6.0} s  RSS = {:8.1} MiB  runs = {}",
                row.0,
                row.1 as f64 / (1 << 20) as f64,
                row.2
            );
            samples.push(row);
        }
        stop.store(true, Ordering::Relaxed);
    });
    let total = runs.load(Ordering::Relaxed);
    let after_warmup: Vec<u64> = samples
        .iter()
        .filter(|(t, _, _)| *t >= WARMUP.as_secs_f64())
        .map(|(_, rss, _)| *rss)
        .collect();
    let third = after_warmup.len() / 3;
    let mean = |s: &[u64]| s.iter().sum::<u64>() / s.len().max(1) as u64;
    let (early, late) = (
        mean(&after_warmup[..third]),
        mean(&after_warmup[after_warmup.len() - third..]),
    );
    let mib = |b: u64| b as f64 / (1 << 20) as f64;
    println!(
        "soak: {loops} loops, {:.0} s, {total} runs of {STEPS} steps, each equal to its loop's first; RSS after {} s \
         between {:.1} and {:.1} MiB, mean of the first third {:.1} MiB, of the last third {:.1} MiB",
        start.elapsed().as_secs_f64(),
        WARMUP.as_secs(),
        mib(after_warmup.iter().copied().min().unwrap_or(0)),
        mib(after_warmup.iter().copied().max().unwrap_or(0)),
        mib(early),
        mib(late),
    );
    assert!(total >= loops, "every loop completed a run");
    assert!(
        late <= early + GROWTH_BOUND,
        "resident memory grew from {early} to {late} bytes (means of thirds)"
    );
}
