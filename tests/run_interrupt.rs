//! SIGINT and SIGTERM in a DEM-only run: the run finishes its step, writes a restart file and
//! its summary, says so, and exits 130 / 143; the restart file is intact and resumes to the
//! same state, byte for byte, as a run that was never interrupted.

mod restart_support;
use restart_support::*;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `foamdem run dir`, sends `sig` to the child's pid once it printed a progress line of
/// a step past the first, and returns (exit code, stderr). Fails after 60 s.
fn interrupt(dir: &Path, sig: &str) -> (Option<i32>, String) {
    let mut child = Command::new(foamdem())
        .arg("run")
        .arg(dir)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    let err = child.stderr.take().unwrap();
    let reader = std::thread::spawn(move || {
        for line in BufReader::new(err).lines().map_while(Result::ok) {
            let _ = tx.send(line);
        }
    });
    let t0 = Instant::now();
    let mut text = String::new();
    let mut sent = false;
    loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(line) => {
                if !sent && line.starts_with("step ") && !line.starts_with("step 0/") {
                    let ok = Command::new("kill")
                        .arg(format!("-{sig}"))
                        .arg(pid.to_string())
                        .status()
                        .unwrap();
                    assert!(ok.success());
                    sent = true;
                }
                text += &line;
                text.push('\n');
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
            Err(_) => {}
        }
        if t0.elapsed() > Duration::from_secs(60) {
            child.kill().ok();
            panic!("foamdem did not stop within 60 s:\n{text}");
        }
    }
    reader.join().unwrap();
    let status = child.wait().unwrap();
    assert!(sent, "no progress line:\n{text}");
    (status.code(), text)
}

/// The restart file the message names.
fn named_restart(err: &str) -> PathBuf {
    let at = err.find("restart written to ").expect("restart named") + "restart written to ".len();
    PathBuf::from(err[at..].lines().next().unwrap().trim())
}

fn long_case(end: f64, restart: &str) -> String {
    case_json(end, restart).replace(
        r#""threads": 1,"#,
        r#""threads": 1, "output": { "progress_seconds": 0.05 },"#,
    )
}

#[test]
fn sigint_writes_a_restart_that_resumes_bit_identically() {
    let dir = case_dir("sigint", &long_case(10.0, ""));
    let (code, err) = interrupt(&dir, "INT");
    eprintln!("{err}");
    assert_eq!(code, Some(130), "{err}");
    assert!(
        err.contains("foamdem: interrupted by SIGINT at step "),
        "{err}"
    );
    assert!(
        err.contains("stopped: ") && err.contains("neighbour builds"),
        "{err}"
    );
    let file = named_restart(&err);
    foamdem::io::restart::check_header(&file).expect("an intact restart file");
    // the step it stopped at, from the file name
    let name = file.file_name().unwrap().to_string_lossy().into_owned();
    let step: u64 = name["restart_".len()..name.len() - 4].parse().unwrap();
    assert!(step > 0);
    // resumed to 100 steps later, against a run straight there: the same bytes
    let m = step + 100;
    let end = m as f64 * 2e-6;
    let straight = case_dir(
        "sigint-straight",
        &long_case(end, &format!(r#""interval": {end}"#)),
    );
    let out = Command::new(foamdem())
        .arg("run")
        .arg(&straight)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(
        dir.join("DEM/dem.json"),
        long_case(
            end,
            &format!(r#""interval": {end}, "from": "restart/{name}""#),
        ),
    )
    .unwrap();
    let out = Command::new(foamdem())
        .arg("run")
        .arg(&dir)
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && e.contains("resumed from"), "{e}");
    let last = format!("restart/restart_{m:012}.bin");
    let a = std::fs::read(straight.join(&last)).unwrap();
    let b = std::fs::read(dir.join(&last)).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_dir_all(&straight).ok();
    assert!(a == b, "the resumed run's state at step {m} differs");
}

#[test]
fn sigterm_stops_with_143() {
    let dir = case_dir("sigterm", &long_case(10.0, ""));
    let (code, err) = interrupt(&dir, "TERM");
    let file = named_restart(&err);
    let intact = foamdem::io::restart::check_header(&file);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(code, Some(143), "{err}");
    assert!(err.contains("interrupted by SIGTERM at step "), "{err}");
    intact.expect("an intact restart file");
}
