//! A DEM-only run's outputs: never half-written (VTK, series and restart files appear whole
//! under their names: a reader polling the folders during a run and a run killed with SIGKILL
//! find no truncated file), wall loads appended per line.

mod restart_support;
use restart_support::*;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Whether a file that foamdem names is complete: XML ends with its closing tag, a restart
/// file passes its checksums, a CSV ends with a line break. None for other files.
fn complete(path: &Path) -> Option<Result<(), String>> {
    let name = path.file_name()?.to_string_lossy().into_owned();
    if name.starts_with('.') {
        return None; // a temporary, not yet renamed
    }
    let ext = path.extension()?.to_string_lossy().into_owned();
    let bytes = std::fs::read(path).ok()?;
    let ok = match ext.as_str() {
        "vtu" | "vtp" | "pvd" => String::from_utf8_lossy(&bytes)
            .trim_end()
            .ends_with("</VTKFile>"),
        "bin" => foamdem::io::restart::check_header(path).is_ok(),
        "csv" => bytes.last() == Some(&b'\n'),
        _ => return None,
    };
    Some(if ok {
        Ok(())
    } else {
        Err(format!(
            "{}: incomplete ({} bytes)",
            path.display(),
            bytes.len()
        ))
    })
}

/// Every file under the case's output folders, checked by `complete`: (checked, failures).
fn scan(dir: &Path) -> (usize, Vec<String>) {
    let mut n = 0;
    let mut bad = Vec::new();
    for sub in ["VTK", "restart", "post"] {
        let Ok(rd) = std::fs::read_dir(dir.join(sub)) else {
            continue;
        };
        for e in rd.flatten() {
            match complete(&e.path()) {
                Some(Ok(())) => n += 1,
                Some(Err(m)) => bad.push(m),
                None => {}
            }
        }
    }
    (n, bad)
}

/// A case writing VTK every 50 steps and a restart file every 500, for `end` seconds.
fn busy_case(end: f64) -> String {
    case_json(end, r#""interval": 0.001"#).replace(
        r#""threads": 1,"#,
        r#""threads": 1, "output": { "interval": 0.0001, "progress_seconds": 0.2 },"#,
    )
}

#[test]
fn a_reader_never_sees_a_half_written_output() {
    let dir = case_dir("atomic", &busy_case(0.01));
    let done = Arc::new(AtomicBool::new(false));
    let watcher = {
        let (dir, done) = (dir.clone(), done.clone());
        std::thread::spawn(move || {
            let (mut n, mut bad) = (0, Vec::new());
            while !done.load(Ordering::Relaxed) {
                let (k, b) = scan(&dir);
                n += k;
                bad.extend(b);
            }
            (n, bad)
        })
    };
    let out = Command::new(foamdem())
        .arg("run")
        .arg(&dir)
        .output()
        .unwrap();
    done.store(true, Ordering::Relaxed);
    let (n, bad) = watcher.join().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (n_end, bad_end) = scan(&dir);
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("{n} files read during the run, {n_end} after");
    assert!(n > 100 && n_end > 100, "{n} and {n_end} files checked");
    assert!(
        bad.is_empty() && bad_end.is_empty(),
        "{bad:#?}\n{bad_end:#?}"
    );
}

#[test]
fn a_killed_run_leaves_no_truncated_file() {
    // SIGKILL at 8 moments of a run: whatever is there under a foamdem name is whole
    let mut checked = 0;
    for k in 0..8 {
        let dir = case_dir(&format!("kill{k}"), &busy_case(1.0));
        let mut child = Command::new(foamdem())
            .arg("run")
            .arg(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // after the first outputs, at a different moment each time
        let t0 = Instant::now();
        while scan(&dir).0 < 3 && t0.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(5));
        }
        std::thread::sleep(Duration::from_millis(37 * k as u64));
        child.kill().unwrap(); // SIGKILL, by its pid
        child.wait().unwrap();
        let (n, bad) = scan(&dir);
        std::fs::remove_dir_all(&dir).ok();
        assert!(bad.is_empty(), "kill {k}: {bad:#?}");
        checked += n;
    }
    assert!(checked > 24, "{checked} files checked");
}

/// The names in a case's folder `sub`, sorted (temporaries included).
fn names(dir: &Path, sub: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir.join(sub))
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn run_ok(dir: &Path) -> String {
    let out = Command::new(foamdem())
        .arg("run")
        .arg(dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{err}");
    err
}

/// A case with VTK output every `out` seconds and restart files every `rst`, to `end`.
fn series_case(end: f64, out: f64, restart: &str) -> String {
    case_json(end, restart).replace(
        r#""threads": 1,"#,
        &format!(r#""threads": 1, "output": {{ "interval": {out} }},"#),
    )
}

#[test]
fn a_rerun_replaces_the_earlier_runs_outputs() {
    // 0.004 s with outputs every 0.0005 s and restarts every 0.001 s, then again with
    // outputs every 0.001 s and restarts every 0.002 s: only the second run's files remain
    let dir = case_dir("rerun", &series_case(0.004, 0.0005, r#""interval": 0.001"#));
    run_ok(&dir);
    assert_eq!(names(&dir, "VTK").len(), 2 * 9 + 2);
    assert_eq!(names(&dir, "restart").len(), 4);
    // a copy under another name is the user's and stays
    std::fs::copy(
        dir.join("restart/restart_000000001000.bin"),
        dir.join("restart/keep.bin"),
    )
    .unwrap();
    std::fs::write(dir.join("VTK/notes.txt"), "mine").unwrap();
    std::fs::write(
        dir.join("DEM/dem.json"),
        series_case(0.004, 0.001, r#""interval": 0.002"#),
    )
    .unwrap();
    let err = run_ok(&dir);
    assert!(
        err.contains("removed 20 VTK files of an earlier run"),
        "{err}"
    );
    let vtk = names(&dir, "VTK");
    let rst = names(&dir, "restart");
    let pvd = std::fs::read_to_string(dir.join("VTK/particles.pvd")).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let mut want: Vec<String> = (0..5)
        .flat_map(|k| [format!("particles_{k:06}.vtu"), format!("walls_{k:06}.vtu")])
        .collect();
    want.extend(["notes.txt", "particles.pvd", "walls.pvd"].map(String::from));
    want.sort();
    assert_eq!(vtk, want);
    assert_eq!(
        rst,
        [
            "keep.bin",
            "restart_000000001000.bin",
            "restart_000000002000.bin"
        ]
    );
    assert_eq!(pvd.matches("<DataSet").count(), 5);
}

#[test]
fn a_resume_continues_the_series_and_the_wall_loads() {
    // straight to 0.004 s; against 0.002 s then resumed to 0.004 s; and resumed from the
    // earlier restart file (0.001 s) to 0.003 s after the longer run
    let straight = case_dir(
        "series-straight",
        &series_case(0.004, 0.0005, r#""interval": 0.001"#),
    );
    run_ok(&straight);
    let split = case_dir(
        "series-split",
        &series_case(0.002, 0.0005, r#""interval": 0.001"#),
    );
    run_ok(&split);
    let resume = |dir: &Path, end: f64, from: &str| {
        std::fs::write(
            dir.join("DEM/dem.json"),
            series_case(
                end,
                0.0005,
                &format!(r#""interval": 0.001, "from": "restart/{from}""#),
            ),
        )
        .unwrap();
        run_ok(dir)
    };
    resume(&split, 0.004, "restart_000000001000.bin");
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    let same_series = read(&straight, "VTK/particles.pvd") == read(&split, "VTK/particles.pvd")
        && read(&straight, "VTK/walls.pvd") == read(&split, "VTK/walls.pvd");
    let loads = (
        read(&straight, "post/wall_loads.csv"),
        read(&split, "post/wall_loads.csv"),
    );
    let vtk = (names(&straight, "VTK"), names(&split, "VTK"));
    // from the earlier restart file to 0.003 s: the series and loads end there
    resume(&split, 0.003, "restart_000000000500.bin");
    let short_pvd = read(&split, "VTK/particles.pvd");
    let short_loads = read(&split, "post/wall_loads.csv");
    let short_vtk = names(&split, "VTK");
    std::fs::remove_dir_all(&straight).ok();
    std::fs::remove_dir_all(&split).ok();
    assert!(
        same_series,
        "the resumed series differs from the uninterrupted run's"
    );
    assert_eq!(loads.0.lines().count(), 1 + 8);
    assert_eq!(loads.0, loads.1, "wall loads of the resumed run");
    assert_eq!(vtk.0, vtk.1);
    assert_eq!(short_pvd.matches("<DataSet").count(), 7, "{short_pvd}");
    assert!(
        short_pvd.contains("particles_000006.vtu") && !short_pvd.contains("particles_000007.vtu")
    );
    assert_eq!(short_vtk.len(), 2 * 7 + 2, "{short_vtk:?}");
    let lines: Vec<&str> = short_loads.lines().collect();
    assert_eq!(lines.len(), 1 + 6, "{short_loads}");
    // the kept lines are the longer run's own (the first three, to 0.0015 s), bit for bit
    let straight_lines: Vec<&str> = loads.0.lines().collect();
    assert_eq!(lines[..4], straight_lines[..4]);
}

/// A resume with another output interval (a change the rule allows) keeps one file per entry:
/// no name of the kept entries is written again.
#[test]
fn a_resume_with_another_output_interval_keeps_every_entry_its_file() {
    let dir = case_dir(
        "series-interval",
        &series_case(0.002, 0.0005, r#""interval": 0.001"#),
    );
    run_ok(&dir);
    std::fs::write(
        dir.join("DEM/dem.json"),
        series_case(
            0.004,
            0.001,
            r#""interval": 0.001, "from": "restart/restart_000000000500.bin""#,
        ),
    )
    .unwrap();
    run_ok(&dir);
    let entries = foamdem::io::vtk::read_pvd(&dir.join("VTK/particles.pvd")).unwrap();
    let files = names(&dir, "VTK");
    let bytes: Vec<u64> = entries
        .iter()
        .map(|(_, f)| std::fs::metadata(dir.join("VTK").join(f)).unwrap().len())
        .collect();
    std::fs::remove_dir_all(&dir).ok();
    // kept: the entries before the restart time 1 ms (0 and 0.5 ms); then 1, 2, 3 and 4 ms
    let times: Vec<f64> = entries.iter().map(|e| e.0).collect();
    let want = [0.0, 0.0005, 0.001, 0.002, 0.003, 0.004];
    assert_eq!(times.len(), want.len(), "{entries:?}");
    for (t, w) in times.iter().zip(want) {
        assert!((t - w).abs() < 1e-9, "{entries:?}");
    }
    let mut unique: Vec<&String> = entries.iter().map(|e| &e.1).collect();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), entries.len(), "{entries:?}");
    assert!(bytes.iter().all(|&b| b > 0));
    assert_eq!(files.len(), 2 * 6 + 2, "{files:?}");
}
