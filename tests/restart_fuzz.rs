//! Restart fuzz: seeded random damage to a restart file (bit flips, truncations, zeroed
//! ranges, appended bytes, swapped or repeated sections, overwritten bytes), 300 files, each
//! through `foamdem run` with `restart.from`: no panic, no hang (10 s per run, then the child
//! is killed by its pid and the test fails), a non-zero exit and a message naming the file.

mod restart_support;
use foamdem::case::Config;
use foamdem::dem::rng::Rng;
use foamdem::dem::sim::Simulation;
use foamdem::io::restart;
use restart_support::*;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// One damaged copy of `good` (`secs`: its sections' frames) and what was done.
fn damage(good: &[u8], secs: &[(String, usize, usize)], rng: &mut Rng) -> (Vec<u8>, String) {
    let mut b = good.to_vec();
    let n = b.len();
    let pick = |rng: &mut Rng, k: usize| (rng.next_u64() % k as u64) as usize;
    match pick(rng, 7) {
        0 => {
            let flips = 1 + pick(rng, 8);
            for _ in 0..flips {
                let at = pick(rng, n);
                b[at] ^= 1 << pick(rng, 8);
            }
            (b, format!("{flips} bit flips"))
        }
        1 => {
            let at = pick(rng, n);
            b.truncate(at);
            (b, format!("truncated at {at}"))
        }
        2 => {
            let at = pick(rng, n);
            let len = (1 + pick(rng, 256)).min(n - at);
            let was = b[at..at + len].to_vec();
            b[at..at + len].fill(0);
            if was.iter().all(|&x| x == 0) {
                // zeroing zeros changes nothing: flip the first byte instead
                b[at] = 0xff;
            }
            (b, format!("{len} bytes zeroed at {at}"))
        }
        3 => {
            let len = 1 + pick(rng, 100);
            b.extend((0..len).map(|_| rng.next_u64() as u8));
            (b, format!("{len} bytes appended"))
        }
        4 => {
            let i = pick(rng, secs.len());
            let j = (i + 1 + pick(rng, secs.len() - 1)) % secs.len();
            let (i, j) = (i.min(j), i.max(j));
            let (a, c) = (&secs[i], &secs[j]);
            let mut out = good[..a.1].to_vec();
            out.extend_from_slice(&good[c.1..c.2]);
            out.extend_from_slice(&good[a.2..c.1]);
            out.extend_from_slice(&good[a.1..a.2]);
            out.extend_from_slice(&good[c.2..]);
            (out, format!("sections `{}` and `{}` swapped", a.0, c.0))
        }
        5 => {
            let i = pick(rng, secs.len());
            let s = &secs[i];
            let mut out = good[..s.2].to_vec();
            out.extend_from_slice(&good[s.1..s.2]);
            out.extend_from_slice(&good[s.2..]);
            (out, format!("section `{}` repeated", s.0))
        }
        _ => {
            let at = pick(rng, n);
            let len = (1 + pick(rng, 64)).min(n - at);
            for x in &mut b[at..at + len] {
                *x = x.wrapping_add(1 + (rng.next_u64() % 255) as u8);
            }
            (b, format!("{len} bytes overwritten at {at}"))
        }
    }
}

#[test]
fn damaged_restart_files_are_refused_by_foamdem_run() {
    // the restart file of the test case after 2000 steps (t = 4 ms); the resumed run would go
    // on for 10 steps
    let cfg = Config::parse(&case_json(1.0, ""), "test").unwrap();
    let mut sim = Simulation::from_config(&cfg).unwrap();
    sim.advance(2000).unwrap();
    let good = restart::to_bytes(&sim);
    let secs = sections(&good);
    let dir = case_dir(
        "fuzz",
        &case_json(0.00402, r#""from": "restart/damaged.bin""#),
    );
    std::fs::create_dir_all(dir.join("restart")).unwrap();
    let file = dir.join("restart/damaged.bin");
    let run = |bytes: &[u8]| {
        std::fs::write(&file, bytes).unwrap();
        let mut child = Command::new(foamdem())
            .arg("run")
            .arg(&dir)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("foamdem starts");
        let t0 = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break Some(s);
            }
            if t0.elapsed() > Duration::from_secs(10) {
                child.kill().ok(); // by its own pid
                child.wait().ok();
                break None;
            }
            std::thread::sleep(Duration::from_millis(2));
        };
        let mut err = String::new();
        use std::io::Read;
        child.stderr.take().unwrap().read_to_string(&mut err).ok();
        (status, err)
    };
    // the intact file resumes
    let (status, err) = run(&good);
    assert!(status.is_some_and(|s| s.success()), "{err}");
    assert!(err.contains("resumed from"), "{err}");

    let mut rng = Rng::new(20261215);
    let mut kinds = std::collections::BTreeMap::new();
    let t0 = Instant::now();
    let total = 300;
    for k in 0..total {
        let (bytes, what) = damage(&good, &secs, &mut rng);
        assert_ne!(bytes, good, "case {k}: {what} changed nothing");
        let (status, err) = run(&bytes);
        let Some(status) = status else {
            panic!("case {k} ({what}): foamdem still running after 10 s (killed)");
        };
        assert!(
            !err.contains("panicked") && status.code().is_some(),
            "case {k} ({what}): {status:?}\n{err}"
        );
        assert_eq!(status.code(), Some(1), "case {k} ({what}): {err}");
        assert!(err.contains("damaged.bin"), "case {k} ({what}): {err}");
        let kind = [
            "flips",
            "truncated",
            "zeroed",
            "appended",
            "swapped",
            "repeated",
            "overwritten",
        ]
        .into_iter()
        .find(|w| what.contains(w))
        .unwrap_or("other");
        *kinds.entry(kind).or_insert(0) += 1;
    }
    std::fs::remove_dir_all(&dir).ok();
    eprintln!(
        "{total} damaged restart files refused in {:.1} s: {kinds:?}",
        t0.elapsed().as_secs_f64()
    );
}
