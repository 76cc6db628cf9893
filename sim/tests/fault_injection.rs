//! The fault-injection table (issue 14, item 4): every scenario of `scenarios/faults/`
//! (one injected hardware fault each, on the paper robot) run through the supervised loop
//! (`taut run --dry-run`) in the robust mode (as the files say) and in the paper mode, and
//! held to the row docs/hardware-checklist.md gives it: the check that stopped the robot
//! (the cause is logged), the latency from the fault to the first frame with the hold at
//! most the documented one, the largest true tension from the fault on at most the
//! documented one, the smallest at least the documented one, the body's fall at most the
//! documented one. The documented numbers are the measured ones (rounded outwards); a
//! change that makes any of them worse fails here, one that improves them should update
//! the table.
//!
//! Also: every file has a row, every fault kind has a file, and the runs that the table
//! does not call a miss keep every true tension within u_max + 10 N.

mod common;

use std::path::{Path, PathBuf};
use taut_core::control::Mode;
use taut_runtime::runner::RunOptions;
use taut_sim::Scenario;
use taut_sim::dry_run::dry_run;
use taut_sim::plant::faults::FaultKind;
use taut_sim::reaction::{self, Reaction};

/// One row of the documented table.
#[derive(Debug)]
struct Row {
    scenario: String,
    /// Per mode (robust, paper): the check's name or "none".
    detected: [String; 2],
    /// ms, `None` for "-".
    latency: [Option<f64>; 2],
    peak: [f64; 2],
    least: [f64; 2],
    fall: [f64; 2],
    miss: bool,
}

fn pair(cell: &str) -> [String; 2] {
    let mut parts = cell.split(" / ").map(|s| s.trim().to_string());
    let a = parts.next().unwrap_or_default();
    let b = parts.next().unwrap_or_default();
    [a, b]
}

fn numbers(cell: &str) -> [f64; 2] {
    pair(cell).map(|s| s.parse().unwrap_or_else(|_| panic!("not a number: {s:?}")))
}

fn table() -> Vec<Row> {
    let docs = std::fs::read_to_string(common::root().join("docs/hardware-checklist.md"))
        .expect("checklist");
    let start = docs.find("<!-- fault-table").expect("table start");
    let end = docs.find("<!-- /fault-table -->").expect("table end");
    docs[start..end]
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| scenario"))
        .map(|l| {
            let cells: Vec<&str> = l.trim_matches('|').split(" | ").map(str::trim).collect();
            assert_eq!(cells.len(), 8, "{l}");
            Row {
                scenario: cells[0].to_string(),
                detected: pair(cells[2]),
                latency: pair(cells[3]).map(|s| s.parse().ok()),
                peak: numbers(cells[4]),
                least: numbers(cells[5]),
                fall: numbers(cells[6]),
                miss: cells[7].contains("**miss"),
            }
        })
        .collect()
}

fn files() -> Vec<PathBuf> {
    let dir = common::root().join("scenarios/faults");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("scenarios/faults")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

/// The measured reaction of a file in a mode (0 robust, 1 paper), and the stop cause.
fn measure(file: &Path, mode: Mode) -> (Option<String>, Reaction, f64) {
    let mut sc = Scenario::load(file).expect("scenario loads");
    sc.controller.mode = Some(mode);
    let fault = *sc.faults.first().expect("one fault");
    let r = dry_run(&sc, &RunOptions::default()).expect("dry run");
    let reaction = reaction::of(&r, &fault).expect("reaction");
    let cause = r.stop_cause.map(|c| format!("{:?}", c.cause.check()));
    (cause, reaction, sc.limits.u_max)
}

#[test]
fn every_injected_fault_is_seen_and_held_as_documented() {
    let rows = table();
    let files = files();
    // Every file has a row and every row a file.
    for f in &files {
        let stem = f.file_stem().and_then(|s| s.to_str()).unwrap_or("");
        assert!(
            rows.iter().any(|r| r.scenario == stem),
            "{stem}: no row in docs/hardware-checklist.md's fault table"
        );
    }
    assert_eq!(rows.len(), files.len(), "rows without a file");
    // Every kind has a file.
    let kinds: Vec<FaultKind> = files
        .iter()
        .map(|f| Scenario::load(f).expect("loads").faults[0].kind)
        .collect();
    for kind in FaultKind::ALL {
        assert!(kinds.contains(&kind), "no scenario injects {}", kind.name());
    }

    // Both modes of every file, on two threads.
    let jobs: Vec<(usize, usize)> = (0..files.len()).flat_map(|i| [(i, 0), (i, 1)]).collect();
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results = std::sync::Mutex::new(Vec::new());
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(&(i, m)) = jobs.get(k) else { break };
                    let mode = if m == 0 { Mode::Robust } else { Mode::Paper };
                    let out = measure(&files[i], mode);
                    results.lock().expect("results").push((i, m, out));
                }
            });
        }
    });
    let mut failures = Vec::new();
    for (i, m, (cause, x, u_max)) in results.into_inner().expect("results") {
        let stem = files[i].file_stem().and_then(|s| s.to_str()).unwrap_or("");
        let row = rows.iter().find(|r| r.scenario == stem).expect("row");
        let mode = ["robust", "paper"][m];
        let mut check = |ok: bool, what: String| {
            if !ok {
                failures.push(format!("{stem} ({mode}): {what}"));
            }
        };
        let cause = cause.unwrap_or_else(|| "none".to_string());
        check(
            cause == row.detected[m],
            format!("stopped by {cause}, documented {}", row.detected[m]),
        );
        match row.latency[m] {
            Some(doc) => {
                let latency = x.latency.map(|l| l * 1e3);
                check(
                    latency.is_some_and(|l| l <= doc + 1e-6),
                    format!("latency {latency:?} ms > documented {doc} ms"),
                );
            }
            None => check(
                x.hold_from.is_none(),
                format!("documented undetected, but held from {:?} s", x.hold_from),
            ),
        }
        check(
            x.peak_tension.0 <= row.peak[m] + 0.05,
            format!(
                "max true tension {:.2} N > documented {} N",
                x.peak_tension.0, row.peak[m]
            ),
        );
        check(
            x.least_tension.0 >= row.least[m] - 0.05,
            format!(
                "least true tension {:.2} N < documented {} N",
                x.least_tension.0, row.least[m]
            ),
        );
        check(
            x.drop * 1e3 <= row.fall[m] + 0.05,
            format!(
                "fell {:.2} mm > documented {} mm",
                x.drop * 1e3,
                row.fall[m]
            ),
        );
        if !row.miss {
            check(
                x.peak_tension.0 <= u_max + taut_runtime::supervisor::TENSION_MARGIN,
                format!("{:.1} N above u_max + 10 N", x.peak_tension.0),
            );
        }
        eprintln!(
            "{stem} ({mode}): {cause}, latency {:?} ms, true tension {:.1}–{:.1} N, fell \
             {:.1} mm",
            x.latency.map(|l| (l * 1e3).round()),
            x.least_tension.0,
            x.peak_tension.0,
            x.drop * 1e3
        );
    }
    assert!(
        failures.is_empty(),
        "against docs/hardware-checklist.md's fault table (update it if the change is \
         intended):\n  {}",
        failures.join("\n  ")
    );
}
