//! Instructions per step of the NDOTS loop through pamsim, for `pamsim bench --instructions`:
//! counted by `perf stat` where the machine's counters work, else by callgrind, whose output file
//! also says where they run ([`Part`]).
//!
//! Each count is that of a `pamsim run --stop T` of the built-in scenario minus that of a shorter
//! one, over the steps between: start-up (loading, instantiation, the LMI synthesis) is the same
//! in both and cancels.

use std::fmt::Write as _;
use std::path::Path;

use crate::compare::STEP;

/// Model times \[s\] of the two runs whose counts are subtracted.
const INSTRUCTION_RUNS: [f64; 2] = [1.0, 2.0];

/// Where an instruction of the loop runs, by callgrind's object file and function.
///
/// Code the compiler inlined is counted where it was inlined: the layer's output refresh holds
/// the models' output computations, so the boundary includes some model math.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The FMUs' export layer: the `fmi2*`/`fmi3*` functions, `fmi2_export` (guard, checks, gets,
    /// sets, refresh) and its thread-local access (`__tls_get_addr`).
    Boundary,
    /// The rest of the FMU binaries (pam-model, pam-control, the models' own code) and libm.
    Model,
    /// pamsim's own code: the master (exchange, metrics), the standard library.
    Master,
    /// The `fmi` crate's bindings, as pamsim calls the FMUs through them.
    FmiCrate,
    /// Anything else (the C library, the dynamic loader).
    Other,
}

impl Part {
    /// Every part, in the order of the table's columns and of their declaration (`as usize`).
    pub const ALL: [Part; 5] = [
        Part::Boundary,
        Part::Model,
        Part::Master,
        Part::FmiCrate,
        Part::Other,
    ];

    fn header(self) -> &'static str {
        match self {
            Part::Boundary => "FMU boundary",
            Part::Model => "model math",
            Part::Master => "master",
            Part::FmiCrate => "`fmi` crate",
            Part::Other => "other",
        }
    }

    /// The part of `function` in the object file `object` (callgrind's `fn=` and `ob=`), where
    /// `pamsim` is the file name of the pamsim executable. An FMU's binary lies under its
    /// `binaries/` folder.
    pub fn of(object: &str, function: &str, pamsim: &str) -> Part {
        let file = object.rsplit('/').next().unwrap_or(object);
        if object.contains("/binaries/") {
            let layer = ["fmi2", "fmi3", "fmi2_export::", "<fmi2_export::"];
            if layer.iter().any(|p| function.starts_with(p)) {
                Part::Boundary
            } else {
                Part::Model
            }
        } else if file.starts_with("libm.") {
            Part::Model
        } else if function == "__tls_get_addr" {
            // pamsim is an executable and needs no call for its thread-locals; the FMUs' shared
            // objects do, for the guard's one.
            Part::Boundary
        } else if file == pamsim {
            let binding = ["fmi_sys::", "<fmi_sys::", "fmi::", "<fmi::"];
            if binding.iter().any(|p| function.starts_with(p)) {
                Part::FmiCrate
            } else {
                Part::Master
            }
        } else {
            Part::Other
        }
    }
}

/// Instructions per part of one callgrind output file (`--tool=callgrind`, its default event
/// `Ir` only): each function's own cost, the cost of the calls it makes left out (they are the
/// callees' own). `pamsim` is the file name of the pamsim executable.
///
/// The format: `ob=`, `fn=` and their call-target forms name the object and function, as
/// `(id) name` the first time and `(id)` after; a cost line is positions then the count; the cost
/// line after a `calls=` line is the inclusive cost of that call.
pub fn callgrind_parts(text: &str, pamsim: &str) -> Result<[f64; 5], String> {
    let mut names: [std::collections::HashMap<String, String>; 2] = Default::default();
    let (mut object, mut function) = (String::new(), String::new());
    let mut after_call = false;
    let mut parts = [0.0; 5];
    let mut events_ok = false;
    for line in text.lines() {
        if let Some(events) = line.strip_prefix("events:") {
            if events.split_whitespace().collect::<Vec<_>>() != ["Ir"] {
                return Err(format!("events \"{}\", not Ir alone", events.trim()));
            }
            events_ok = true;
            continue;
        }
        let named = [("ob=", 0), ("cob=", 0), ("fn=", 1), ("cfn=", 1)]
            .into_iter()
            .find_map(|(key, kind)| line.strip_prefix(key).map(|rest| (key, kind, rest)));
        if let Some((key, kind, rest)) = named {
            let name = match rest.strip_prefix('(').and_then(|r| r.split_once(')')) {
                Some((id, name)) => {
                    let name = name.trim();
                    if name.is_empty() {
                        names[kind]
                            .get(id)
                            .cloned()
                            .ok_or_else(|| format!("{key}({id}) before its name"))?
                    } else {
                        names[kind].insert(id.to_owned(), name.to_owned());
                        name.to_owned()
                    }
                }
                None => rest.trim().to_owned(),
            };
            match key {
                "ob=" => object = name,
                "fn=" => function = name,
                _ => {}
            }
            continue;
        }
        if line.starts_with("calls=") {
            after_call = true;
            continue;
        }
        let cost_line = line
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_digit() || "+-*".contains(c));
        if !cost_line {
            continue;
        }
        if std::mem::take(&mut after_call) {
            continue;
        }
        let count = line
            .split_whitespace()
            .nth(1)
            .ok_or_else(|| format!("cost line \"{line}\" without a count"))?;
        let count: f64 = count
            .parse()
            .map_err(|_| format!("cost line \"{line}\": count \"{count}\""))?;
        parts[Part::of(&object, &function, pamsim) as usize] += count;
    }
    if !events_ok {
        return Err("no events: line".into());
    }
    Ok(parts)
}

/// How instructions are counted.
#[derive(Debug, Clone, Copy)]
enum Counter {
    Perf,
    Callgrind,
}

impl Counter {
    fn name(self) -> &'static str {
        match self {
            Counter::Perf => "perf stat",
            Counter::Callgrind => "callgrind",
        }
    }
}

/// One run's count: the total, and per [`Part`] where callgrind counted.
struct Count {
    total: f64,
    parts: Option<[f64; 5]>,
}

/// Instructions per step of the built-in NDOTS scenario through pamsim (the executable `pamsim`),
/// for each of `ways`, a label and a folder of packed FMUs (FMI 2.0, FMI 3.0): a sentence naming
/// the counter and a table, per part where callgrind counted, or a sentence saying why there is
/// no count.
pub fn instructions_per_step(pamsim: &Path, ways: &[(&str, &Path)]) -> String {
    let steps = ((INSTRUCTION_RUNS[1] - INSTRUCTION_RUNS[0]) / STEP).round();
    let mut why = Vec::new();
    for tool in [Counter::Perf, Counter::Callgrind] {
        let counted: Result<Vec<(&str, Count, Count)>, String> = ways
            .iter()
            .map(|(label, dir)| {
                let short = count_instructions(tool, pamsim, dir, INSTRUCTION_RUNS[0])?;
                let long = count_instructions(tool, pamsim, dir, INSTRUCTION_RUNS[1])?;
                Ok((*label, short, long))
            })
            .collect();
        match counted {
            Ok(rows) => return table(tool, steps, &rows),
            Err(e) => why.push(format!("{}: {e}", tool.name())),
        }
    }
    format!("unavailable ({}).", why.join("; "))
}

fn table(tool: Counter, steps: f64, rows: &[(&str, Count, Count)]) -> String {
    let mut s = format!(
        "{} of {} s minus {} s of the built-in NDOTS scenario through pamsim, / {steps} steps\n\n\
         | way | per step |",
        tool.name(),
        INSTRUCTION_RUNS[1],
        INSTRUCTION_RUNS[0]
    );
    let split = rows
        .iter()
        .all(|(_, a, b)| a.parts.is_some() && b.parts.is_some());
    if split {
        for part in Part::ALL {
            let _ = write!(s, " {} |", part.header());
        }
    }
    s.push_str("\n| --- | ---: |");
    if split {
        s.push_str(&" ---: |".repeat(Part::ALL.len()));
    }
    for (label, short, long) in rows {
        let _ = write!(
            s,
            "\n| {label} | {:.0} |",
            (long.total - short.total) / steps
        );
        if let (true, Some(a), Some(b)) = (split, &short.parts, &long.parts) {
            for (x, y) in a.iter().zip(b) {
                let _ = write!(s, " {:.0} |", (y - x) / steps);
            }
        }
    }
    s
}

/// Instructions of one `pamsim run --stop stop` under `tool`.
fn count_instructions(
    tool: Counter,
    pamsim: &Path,
    fmu_dir: &Path,
    stop: f64,
) -> Result<Count, String> {
    let scratch = tempfile::tempdir().map_err(|e| e.to_string())?;
    // The run starts in the scratch folder (callgrind writes there): an absolute FMU folder.
    let fmu_dir =
        std::path::absolute(fmu_dir).map_err(|e| format!("{}: {e}", fmu_dir.display()))?;
    let out_file = scratch.path().join("callgrind.out");
    let mut command = match tool {
        Counter::Perf => {
            let mut c = std::process::Command::new("perf");
            c.args(["stat", "-x,", "-e", "instructions", "--"]);
            c
        }
        Counter::Callgrind => {
            let mut c = std::process::Command::new("valgrind");
            c.arg("--tool=callgrind")
                .arg(format!("--callgrind-out-file={}", out_file.display()));
            c
        }
    };
    let output = command
        .arg(pamsim)
        .arg("run")
        .arg("--fmu-dir")
        .arg(&fmu_dir)
        .arg("--stop")
        .arg(stop.to_string())
        .current_dir(scratch.path())
        .output()
        .map_err(|e| format!("cannot start: {e}"))?;
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        let last = stderr.lines().rev().find(|l| !l.trim().is_empty());
        return Err(format!("{}: {}", output.status, last.unwrap_or("")));
    }
    let total = match tool {
        // CSV: value,unit,event,...; "<not supported>" where the counters do not work.
        Counter::Perf => stderr
            .lines()
            .find(|l| l.contains("instructions"))
            .and_then(|l| l.split(',').next())
            .and_then(|v| v.trim().parse::<f64>().ok()),
        // "==pid== Collected : N"
        Counter::Callgrind => stderr
            .lines()
            .find_map(|l| l.split_once("Collected :"))
            .and_then(|(_, v)| v.trim().parse::<f64>().ok()),
    }
    .ok_or_else(|| "no instruction count in its output".to_owned())?;
    let parts = match tool {
        Counter::Perf => None,
        Counter::Callgrind => {
            let text = std::fs::read_to_string(&out_file)
                .map_err(|e| format!("{}: {e}", out_file.display()))?;
            let name = pamsim
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or("pamsim");
            Some(callgrind_parts(&text, name)?)
        }
    };
    Ok(Count { total, parts })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A callgrind file in the format valgrind 3.19 writes: names compressed, an inlined file
    /// (`fi=`), a call whose inclusive cost must not count, and a switch of object.
    const FILE: &str = "\
# callgrind format
version: 1
creator: callgrind-3.19.0
positions: line
events: Ir
summary: 1110

ob=(1) /tmp/fmi-cosim-fmuX/binaries/linux64/NdotsController.so
fl=(1) ???
fn=(1) fmi2GetReal
0 100
cob=(1)
cfn=(2) fmi2_export::instance::Instance<M>::refresh
calls=3 0
0 5000
fi=(2) /work/fmu/export/src/instance.rs
+3 20
fn=(2)
0 300
fn=(3) <ndots_controller::NdotsController as fmi2_export::Model>::update_outputs
0 400
ob=(2) /usr/lib/x86_64-linux-gnu/libm.so.6
fn=(4) __sincos_fma
0 50
ob=(3) /work/target/release/pamsim
fn=(5) fmi_cosim::master::System::run_reusing
0 200
* 10
fn=(6) fmi_sys::fmi2::Fmi2Binding::fmi2GetReal
0 20
ob=(4) /usr/lib/x86_64-linux-gnu/ld-linux-x86-64.so.2
fn=(7) __tls_get_addr
0 5
fn=(8) _dl_runtime_resolve
0 5
";

    #[test]
    fn callgrind_costs_fall_to_their_parts_and_calls_count_once() {
        let parts = callgrind_parts(FILE, "pamsim").expect("the sample parses");
        // Boundary: fmi2GetReal 100 + 20 (inlined, same function) + refresh 300 + tls 5; the
        // 5000 of the call is refresh's inclusive cost, already in its own lines.
        assert_eq!(parts, [425.0, 450.0, 210.0, 20.0, 5.0]);
        assert_eq!(parts.iter().sum::<f64>(), 1110.0, "the file's summary");
    }

    #[test]
    fn a_file_of_other_events_or_an_unnamed_id_is_refused() {
        let other = FILE.replace("events: Ir", "events: Ir Dr");
        assert_eq!(
            callgrind_parts(&other, "pamsim"),
            Err("events \"Ir Dr\", not Ir alone".into())
        );
        let unnamed = FILE.replace("fn=(3) <ndots", "fn=(9)\n0 1\nfn=(3) <ndots");
        assert_eq!(
            callgrind_parts(&unnamed, "pamsim"),
            Err("fn=(9) before its name".into())
        );
    }

    #[test]
    fn the_pamsim_executable_is_known_by_its_file_name() {
        let o = "/x/target/release/pamsim";
        assert_eq!(
            Part::of(o, "fmi_cosim::master::System::run", "pamsim"),
            Part::Master
        );
        assert_eq!(
            Part::of(o, "<fmi::fmi3::import::Fmi3Import>::load", "pamsim"),
            Part::FmiCrate
        );
        assert_eq!(Part::of(o, "main", "other-name"), Part::Other);
        let in_order = Part::ALL.iter().enumerate().all(|(i, p)| *p as usize == i);
        assert!(in_order, "a part's column is its declaration's place");
    }
}
