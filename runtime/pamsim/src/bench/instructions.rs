//! Instructions per step of the NDOTS loop through pamsim, for `pamsim bench --instructions`:
//! counted by `perf stat` where the machine's counters work, else by callgrind, whose output file
//! also says where they run ([`Part`]) and, from its cache simulation, how often an instruction
//! was not in the first-level instruction cache ([`I1`]).
//!
//! Each count is that of a `pamsim run --stop T` of the built-in scenario minus that of a shorter
//! one, over the steps between: start-up (loading, instantiation, the LMI synthesis) is the same
//! in both and cancels.

use std::fmt::Write as _;
use std::path::Path;

use crate::compare::STEP;

/// Model times \[s\] of the two runs whose counts are subtracted.
const INSTRUCTION_RUNS: [f64; 2] = [1.0, 2.0];

/// The first-level instruction cache callgrind simulates, as `--I1` takes it (size, ways, line
/// size in bytes): that of the x86-64 cores this was measured on (32 KiB, 8 ways, 64 B lines),
/// fixed so that counts compare across machines. Its 64 sets are picked by the address bits
/// within a 4 KiB page, so code of the three FMUs' libraries, each mapped at a page boundary,
/// shares them.
pub const I1: (u32, u32, u32) = (32 * 1024, 8, 64);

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

/// What one callgrind output file counted: instructions per [`Part`] and, where callgrind
/// simulated the caches (its event `I1mr`), the instruction fetches that missed the first-level
/// cache.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Costs {
    /// Instructions (`Ir`) per part, indexed by `Part as usize`.
    pub parts: [f64; 5],
    /// First-level instruction cache misses (`I1mr`), when counted.
    pub i1_misses: Option<f64>,
}

/// The costs of one callgrind output file (`--tool=callgrind`, with the event `Ir` and, under
/// `--cache-sim=yes`, `I1mr` among others): each function's own cost, the cost of the calls it
/// makes left out (they are the callees' own). `pamsim` is the file name of the pamsim
/// executable.
///
/// The format: `ob=`, `fn=` and their call-target forms name the object and function, as
/// `(id) name` the first time and `(id)` after; a cost line is the positions (as many as the
/// `positions:` line names, one by default) then one count per event of the `events:` line, the
/// zeros at its end left out; the cost line after a `calls=` line is the inclusive cost of that
/// call.
pub fn callgrind_parts(text: &str, pamsim: &str) -> Result<Costs, String> {
    let mut names: [std::collections::HashMap<String, String>; 2] = Default::default();
    let (mut object, mut function) = (String::new(), String::new());
    let mut after_call = false;
    let mut parts = [0.0; 5];
    let mut positions = 1;
    // Where `Ir` and `I1mr` are among the counts, once the events are known.
    let mut columns: Option<(usize, Option<usize>)> = None;
    let mut i1 = 0.0;
    for line in text.lines() {
        if let Some(names) = line.strip_prefix("positions:") {
            positions = names.split_whitespace().count().max(1);
            continue;
        }
        if let Some(events) = line.strip_prefix("events:") {
            let events: Vec<&str> = events.split_whitespace().collect();
            let at = |name: &str| events.iter().position(|e| *e == name);
            let ir =
                at("Ir").ok_or_else(|| format!("events \"{}\" without Ir", events.join(" ")))?;
            columns = Some((ir, at("I1mr")));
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
        let (ir, i1mr) = columns.ok_or("a cost line before the events: line")?;
        let counts: Vec<&str> = line.split_whitespace().skip(positions).collect();
        if counts.is_empty() {
            return Err(format!("cost line \"{line}\" without a count"));
        }
        let count = |column: usize| -> Result<f64, String> {
            counts.get(column).map_or(Ok(0.0), |c| {
                c.parse()
                    .map_err(|_| format!("cost line \"{line}\": count \"{c}\""))
            })
        };
        parts[Part::of(&object, &function, pamsim) as usize] += count(ir)?;
        if let Some(column) = i1mr {
            i1 += count(column)?;
        }
    }
    let (_, i1mr) = columns.ok_or("no events: line")?;
    Ok(Costs {
        parts,
        i1_misses: i1mr.map(|_| i1),
    })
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

/// One run's count: the total, and per [`Part`] with the cache misses where callgrind counted.
struct Count {
    total: f64,
    costs: Option<Costs>,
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
    let split = rows
        .iter()
        .all(|(_, a, b)| a.costs.is_some() && b.costs.is_some());
    let misses = split
        && rows.iter().all(|(_, a, b)| {
            [a, b]
                .iter()
                .all(|c| c.costs.is_some_and(|c| c.i1_misses.is_some()))
        });
    let mut s = format!(
        "{} of {} s minus {} s of the built-in NDOTS scenario through pamsim, / {steps} steps",
        tool.name(),
        INSTRUCTION_RUNS[1],
        INSTRUCTION_RUNS[0]
    );
    if misses {
        let (size, ways, line) = I1;
        let _ = write!(
            s,
            "; I1 misses: instruction fetches that missed callgrind's simulated first-level \
             instruction cache ({} KiB, {ways} ways, {line} B lines)",
            size / 1024
        );
    }
    s.push_str("\n\n| way | per step |");
    if split {
        for part in Part::ALL {
            let _ = write!(s, " {} |", part.header());
        }
    }
    if misses {
        s.push_str(" I1 misses |");
    }
    s.push_str("\n| --- | ---: |");
    if split {
        s.push_str(&" ---: |".repeat(Part::ALL.len()));
    }
    if misses {
        s.push_str(" ---: |");
    }
    for (label, short, long) in rows {
        let _ = write!(
            s,
            "\n| {label} | {:.0} |",
            (long.total - short.total) / steps
        );
        if let (true, Some(a), Some(b)) = (split, &short.costs, &long.costs) {
            for (x, y) in a.parts.iter().zip(&b.parts) {
                // A part the two runs share to the instruction is 0, not "-0".
                let per_step = (y - x) / steps;
                let per_step = if per_step.abs() < 0.5 { 0.0 } else { per_step };
                let _ = write!(s, " {per_step:.0} |");
            }
            if let (true, Some(x), Some(y)) = (misses, a.i1_misses, b.i1_misses) {
                let _ = write!(s, " {:.1} |", (y - x) / steps);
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
            let (size, ways, line) = I1;
            c.arg("--tool=callgrind")
                .arg("--cache-sim=yes")
                .arg(format!("--I1={size},{ways},{line}"))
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
        // "==pid== Collected : N ...", instructions first, then the cache events.
        Counter::Callgrind => stderr
            .lines()
            .find_map(|l| l.split_once("Collected :"))
            .and_then(|(_, v)| v.split_whitespace().next()?.parse::<f64>().ok()),
    }
    .ok_or_else(|| "no instruction count in its output".to_owned())?;
    let costs = match tool {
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
    Ok(Count { total, costs })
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
        let costs = callgrind_parts(FILE, "pamsim").expect("the sample parses");
        // Boundary: fmi2GetReal 100 + 20 (inlined, same function) + refresh 300 + tls 5; the
        // 5000 of the call is refresh's inclusive cost, already in its own lines.
        assert_eq!(costs.parts, [425.0, 450.0, 210.0, 20.0, 5.0]);
        assert_eq!(
            costs.parts.iter().sum::<f64>(),
            1110.0,
            "the file's summary"
        );
        assert_eq!(costs.i1_misses, None);
    }

    /// The same file as `--cache-sim=yes --dump-instr=yes` writes it: two positions per cost
    /// line, more events, and counts left out at the end where they are zero.
    #[test]
    fn cache_misses_are_summed_and_positions_skipped() {
        let mut file = String::new();
        for line in FILE.lines() {
            let cost = line
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_digit() || "+-*".contains(c));
            let out = match line {
                "positions: line" => "positions: instr line".to_owned(),
                "events: Ir" => "events: Ir Dr Dw I1mr".to_owned(),
                // The refresh's own lines miss 7 times, the call's inclusive cost line 1000
                // (left out: the callee's own lines hold its misses).
                "0 300" => "0x10 0 300 3 1 7".to_owned(),
                "0 5000" => "0x20 0 5000 0 0 1000".to_owned(),
                "+3 20" => "+2 +3 20 4".to_owned(),
                _ if cost => {
                    let (pos, count) = line.split_once(' ').expect("position and count");
                    format!("+1 {pos} {count}")
                }
                _ => line.to_owned(),
            };
            file.push_str(&out);
            file.push('\n');
        }
        let costs = callgrind_parts(&file, "pamsim").expect("the sample parses");
        assert_eq!(costs.parts, [425.0, 450.0, 210.0, 20.0, 5.0]);
        assert_eq!(costs.i1_misses, Some(7.0));
    }

    #[test]
    fn a_file_of_other_events_or_an_unnamed_id_is_refused() {
        let other = FILE.replace("events: Ir", "events: Dr Dw");
        assert_eq!(
            callgrind_parts(&other, "pamsim"),
            Err("events \"Dr Dw\" without Ir".into())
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
