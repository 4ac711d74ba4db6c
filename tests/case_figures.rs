//! The path from a case to its figure lines and from there to `scripts/study`: the DEM-only
//! restitution case (Chung & Ooi 2011 test 3, ../shared/VALIDATION.md) run by its own Allrun
//! prints a passing figure line whose value is the rebound ratio, and the study over dt and
//! softening records each run's cost, error and `foamdem check`'s verdict.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh folder for this test (removed at the end of the test that made it).
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("foamdem-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let name = e.file_name();
        let s = name.to_string_lossy();
        if s == "VTK" || s == "post" || s.starts_with("log.") {
            continue;
        }
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(&name));
        } else {
            std::fs::copy(e.path(), to.join(&name)).unwrap();
        }
    }
}

fn run(cmd: &mut Command) -> String {
    let out = cmd
        .env("FOAMDEM_ROOT", root())
        .env("FOAMDEM_BIN", env!("CARGO_BIN_EXE_foamdem"))
        .output()
        .expect("cannot start");
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{cmd:?} failed:\n{text}");
    text
}

/// A study's CSV: its text, the header's column names and the rows (the label, quoted because
/// it holds commas, left empty as column 0; the other fields plain).
fn study_csv(path: &Path) -> (String, Vec<String>, Vec<Vec<String>>) {
    let csv = std::fs::read_to_string(path).unwrap();
    let mut lines = csv.lines();
    let head = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            let rest = l.rsplit_once('"').map(|(_, r)| r).unwrap_or(l);
            std::iter::once(String::new())
                .chain(rest.trim_start_matches(',').split(',').map(str::to_string))
                .collect()
        })
        .collect();
    (csv, head, rows)
}

#[test]
fn restitution_case_prints_its_figure_line() {
    let dir = scratch("restitution-case");
    let case = dir.join("restitution");
    copy_dir(&root().join("cases/restitution"), &case);
    let out = run(Command::new("timeout").arg("300").arg(case.join("Allrun")));
    let line = out
        .lines()
        .find(|l| l.starts_with("figure: restitution/rebound_ratio = "))
        .unwrap_or_else(|| panic!("no figure line in:\n{out}"));
    let value: f64 = line["figure: restitution/rebound_ratio = ".len()..]
        .split(';')
        .next()
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    // Chung & Ooi test 3: the rebound ratio is the restitution coefficient, 0.5, within 1e-3
    assert!((value - 0.5).abs() <= 1e-3, "rebound ratio {value}: {line}");
    assert!(line.ends_with("; pass"), "{line}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn study_records_error_cost_and_checks_verdict() {
    let out_dir = scratch("study");
    run(Command::new("timeout")
        .arg("600")
        .arg(root().join("scripts/study"))
        .args(["restitution", "--quick", "--out"])
        .arg(&out_dir));
    let (csv, head, rows) = study_csv(&out_dir.join("restitution.csv"));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    // quick grid: dt/T_R in {0.02, 0.2, 0.7} x softening in {1, 1000}
    assert_eq!(rows.len(), 6, "{csv}");
    for r in &rows {
        let dt: f64 = r[col("dt_over_TR")].parse().unwrap();
        let steps: f64 = r[col("particle_steps")].parse().unwrap();
        assert!(steps > 0.0, "a run did not run: {r:?}");
        let check = &r[col("check")];
        let softening: f64 = r[col("softening")].parse().unwrap();
        // foamdem check: refuses dt > 0.5 T_R, warns above 0.2 T_R (README, time step); warns
        // when the peak overlap at the impact speed passes 1 % of the radius (README, softening:
        // Young's modulus 1000x softer gives about 1000^(2/5) = 16x the stiff material's overlap)
        if dt > 0.5 {
            assert_eq!(check, "refused", "{r:?}");
        } else if dt < 0.1 && softening == 1.0 {
            assert_eq!(check, "passed", "{r:?}");
        } else if softening == 1000.0 {
            assert_eq!(check, "warned", "{r:?}");
        }
        if r[col("is_default")] == "True" {
            let err: f64 = r[col("error")].parse().unwrap();
            assert!(err <= 1e-3, "the default's error {err}: {r:?}");
            assert_eq!(r[col("outcome")], "within");
        }
    }
    for png in ["restitution.png", "restitution-map.png"] {
        let bytes = std::fs::read(out_dir.join(png)).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{png} is not a PNG");
    }
    std::fs::remove_dir_all(&out_dir).unwrap();
}

/// The star grid (the default, then each knob alone) and check's warned topics: on the
/// restitution study's quick values, 4 runs; the 1000x-softened sphere (peak overlap 6.8 % of
/// the radius at 3.9 m/s, above the 5 % guard) is warned on `stiffness`, the stiff default on
/// nothing, dt = 0.7 T_R refused.
#[test]
fn study_star_grid_records_checks_topics() {
    let out_dir = scratch("study-star");
    run(Command::new("timeout")
        .arg("600")
        .arg(root().join("scripts/study"))
        .args(["restitution", "--quick", "--star", "--out"])
        .arg(&out_dir));
    let (csv, head, rows) = study_csv(&out_dir.join("restitution.csv"));
    let col = |name: &str| head.iter().position(|h| h == name).unwrap();
    // default (0.02 T_R, 1x), then dt 0.2 and 0.7 T_R at 1x, then 1000x at 0.02 T_R
    assert_eq!(rows.len(), 4, "{csv}");
    for r in &rows {
        let dt: f64 = r[col("dt_over_TR")].parse().unwrap();
        let softening: f64 = r[col("softening")].parse().unwrap();
        let topics = &r[col("check_topics")];
        assert!(dt == 0.02 || softening == 1.0, "not a star point: {r:?}");
        if softening == 1000.0 {
            assert_eq!(r[col("check")], "warned", "{r:?}");
            assert!(topics.split(';').any(|t| t == "stiffness"), "{r:?}");
        } else if dt > 0.5 {
            assert_eq!(r[col("check")], "refused", "{r:?}");
        } else if dt < 0.1 {
            assert_eq!(r[col("check")], "passed", "{r:?}");
            assert_eq!(topics, "", "{r:?}");
        }
    }
    std::fs::remove_dir_all(&out_dir).unwrap();
}
