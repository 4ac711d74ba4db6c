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
