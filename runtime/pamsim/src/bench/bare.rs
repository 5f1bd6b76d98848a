//! The bare master: a pamsim loop's FMI 2.0 calls made by a C program (`bare.c`) through the
//! libraries' function pointers, with the values in one array and nothing else. The loop makes
//! the calls of [`fmi_cosim::master::System::plain_fmi2`] in the same order, so it ends on the
//! same bits as pamsim, and what it costs beyond the direct loop is what the FMUs cost when the
//! master costs next to nothing.
//!
//! The program is compiled at run time with `cc` on PATH, from the source carried in pamsim,
//! like the C test FMUs of the master-overhead rows; without `cc` the rows say why they are
//! missing.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use fmi_cosim::master::{PlainCall, PlainRun};

/// The bare master's source.
const SOURCE: &str = include_str!("bare.c");

/// Compiles the bare master into `into`; the reason when it cannot.
pub fn build(into: &Path) -> Result<PathBuf, String> {
    let source = into.join("bare.c");
    let exe = into.join("bare");
    std::fs::write(&source, SOURCE).map_err(|e| format!("{}: {e}", source.display()))?;
    super::cc(&source, ["-O2", "-o"], &exe, &["-ldl"])?;
    Ok(exe)
}

/// The plan `bare.c` reads: one item per line, numbers that round-trip (`{:?}`).
pub fn plan_text(run: &PlainRun) -> String {
    let mut s = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(
        s,
        "start {:?}\nstop {:?}\nstep {:?}\nsteps {}\nrecord_every {}\nslots {}",
        run.start, run.stop, run.step, run.steps, run.record_every, run.slots
    );
    for i in &run.instances {
        let _ = writeln!(
            s,
            "instance {}\nlibrary {}\ntoken {}\nresources {}",
            i.name,
            i.library.display(),
            i.token,
            i.resources
        );
        for (vr, x) in &i.start_values {
            let _ = writeln!(s, "real {vr} {x:?}");
        }
    }
    let refs = |vrs: &[u32]| vrs.iter().map(|v| format!(" {v}")).collect::<String>();
    for call in &run.calls {
        match call {
            PlainCall::Get {
                instance,
                at,
                vrs,
                every,
            } => {
                let _ = writeln!(s, "get {instance} {at} {every} {}{}", vrs.len(), refs(vrs));
            }
            PlainCall::Set {
                instance,
                at,
                vrs,
                copies,
            } => {
                for (from, to) in copies {
                    let _ = writeln!(s, "copy {from} {to}");
                }
                let _ = writeln!(s, "set {instance} {at} {}{}", vrs.len(), refs(vrs));
            }
        }
    }
    s
}

/// Where the value of `vr` of instance `instance` is read into (at every point or at the
/// recorded ones).
pub fn slot_of(run: &PlainRun, instance: &str, vr: u32) -> Option<usize> {
    let index = run.instances.iter().position(|i| i.name == instance)?;
    run.calls.iter().find_map(|c| match c {
        PlainCall::Get {
            instance: i,
            at,
            vrs,
            ..
        } if *i == index => vrs.iter().position(|&v| v == vr).map(|k| at + k),
        _ => None,
    })
}

/// One run of `exe` on the plan file `plan`: the time of its loop and the exchanged values at
/// the end.
pub fn run(exe: &Path, plan: &Path) -> Result<(Duration, Vec<f64>), String> {
    let output = Command::new(exe)
        .arg(plan)
        .arg("1")
        .output()
        .map_err(|e| format!("cannot run {}: {e}", exe.display()))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(stderr
            .lines()
            .next()
            .unwrap_or("the bare master failed")
            .to_owned());
    }
    parse(&stdout).ok_or_else(|| format!("the bare master printed {stdout:?}"))
}

/// The loop time and final values of `bare.c`'s output.
fn parse(stdout: &str) -> Option<(Duration, Vec<f64>)> {
    let mut lines = stdout.lines();
    let ns: f64 = lines.next()?.strip_prefix("run ")?.parse().ok()?;
    let slots = lines
        .next()?
        .strip_prefix("slots")?
        .split_whitespace()
        .map(|v| v.parse().ok())
        .collect::<Option<Vec<f64>>>()?;
    (ns.is_finite() && ns >= 0.0).then(|| (Duration::from_secs_f64(ns * 1e-9), slots))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_output_gives_the_loop_time_and_every_value() {
        let (time, slots) = parse("run 2500000\nslots 0.5 -1.25e-05 3\n").expect("parsed");
        assert_eq!(time, Duration::from_micros(2500));
        assert_eq!(slots, [0.5, -1.25e-05, 3.0]);
        assert!(parse("run 12\n").is_none(), "the values are missing");
        assert!(parse("slots 1\n").is_none(), "the time is missing");
        assert!(
            parse("run 12\nslots 1 x\n").is_none(),
            "a value is not a number"
        );
    }
}
