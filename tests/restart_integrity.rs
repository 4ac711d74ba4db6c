//! Restart integrity: a damaged file (bit flips and truncations in every section, bytes
//! appended, sections swapped) is refused naming the file and the section; a file of another
//! case is refused listing every field that differs with both values; a change the rule
//! allows (a new end time) resumes to the same state, byte for byte, as a run that never
//! stopped.

mod restart_support;
use foamdem::case::Config;
use foamdem::dem::sim::Simulation;
use foamdem::io::restart;
use restart_support::*;
use std::path::Path;
use std::process::Command;

/// A run of the test case advanced by 2000 steps, and its restart file's bytes.
fn written() -> (Config, Vec<u8>) {
    let cfg = Config::parse(&case_json(1.0, ""), "test").unwrap();
    let mut sim = Simulation::from_config(&cfg).unwrap();
    sim.advance(2000).unwrap();
    assert!(sim.particles.len() > 300 && !sim.nbr.pairs.is_empty());
    assert!(!sim.wall_contacts.shear.is_empty());
    (cfg, restart::to_bytes(&sim))
}

/// The error of loading `bytes` (saved as `file`) into a fresh run of `cfg`.
fn load_error(cfg: &Config, file: &Path, bytes: &[u8]) -> Option<String> {
    std::fs::write(file, bytes).unwrap();
    let mut sim = Simulation::from_config_unstarted(cfg).unwrap();
    restart::read(&mut sim, file)
        .err()
        .map(|e| format!("{e:#}"))
}

#[test]
fn damage_in_every_section_is_refused_naming_the_file_and_section() {
    let (cfg, good) = written();
    let dir = std::env::temp_dir().join(format!("foamdem-damage-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("damaged.bin");
    assert_eq!(
        load_error(&cfg, &file, &good),
        None,
        "the intact file loads"
    );
    let secs = sections(&good);
    let names: Vec<&str> = secs.iter().map(|s| s.0.as_str()).collect();
    assert_eq!(names, restart::SECTIONS);
    let mut tried = 0;
    for (name, start, end) in &secs {
        // a bit in the payload's middle, in the name, in the length; truncation inside
        let mid = (start + 24 + end - 4) / 2;
        for (what, at, bit) in [
            ("payload", mid, 3),
            ("name", start + 2, 0),
            ("length", start + 17, 5),
        ] {
            let mut b = good.clone();
            b[at] ^= 1 << bit;
            let e = load_error(&cfg, &file, &b)
                .unwrap_or_else(|| panic!("{what} flip in `{name}` loaded"));
            assert!(e.contains("damaged.bin"), "{e}");
            if what == "payload" {
                assert!(
                    e.contains(&format!("section `{name}`")) && e.contains("checksum"),
                    "{e}"
                );
            }
            tried += 1;
        }
        for cut in [*start + 1, mid, end - 1] {
            let e = load_error(&cfg, &file, &good[..cut]).expect("truncated file loaded");
            assert!(
                e.contains("damaged.bin") && e.contains(&format!("truncated in section `{name}`")),
                "{e}"
            );
            tried += 1;
        }
    }
    // bytes appended, the trailer flipped, two sections swapped
    let mut b = good.clone();
    b.extend_from_slice(&[0u8; 5]);
    let e = load_error(&cfg, &file, &b).unwrap();
    assert!(
        e.contains("damaged.bin") && e.contains("5 bytes after its end"),
        "{e}"
    );
    let mut b = good.clone();
    let n = b.len();
    b[n - 2] ^= 0x10;
    let e = load_error(&cfg, &file, &b).unwrap();
    assert!(e.contains("damaged.bin") && e.contains("checksum"), "{e}");
    let (a, c) = (&secs[3], &secs[4]);
    let mut b = good[..a.1].to_vec();
    b.extend_from_slice(&good[c.1..c.2]);
    b.extend_from_slice(&good[a.1..a.2]);
    b.extend_from_slice(&good[c.2..]);
    let e = load_error(&cfg, &file, &b).unwrap();
    assert!(
        e.contains("damaged.bin") && e.contains("is `wall contacts`: expected `neighbours`"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
    eprintln!("{tried} damaged files refused");
}

#[test]
fn another_case_is_refused_listing_every_difference() {
    let (_, good) = written();
    let dir = std::env::temp_dir().join(format!("foamdem-other-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("other.bin");
    // the material renamed, dt changed, a wall moved, more particles packed
    let other = case_json(1.0, "")
        .replace("\"p\": {", "\"beads\": {")
        .replace("\"material\": \"p\"", "\"material\": \"beads\"")
        .replace("\"dt\": 2e-6", "\"dt\": 1e-6")
        .replace("\"point\": [0.016, 0, 0]", "\"point\": [0.015, 0, 0]")
        .replace("\"count\": 300", "\"count\": 250");
    let cfg = Config::parse(&other, "other").unwrap();
    let e = load_error(&cfg, &file, &good).expect("another case's restart file loaded");
    eprintln!("{e}");
    assert!(
        e.contains("other.bin") && e.contains("written by another case"),
        "{e}"
    );
    for line in [
        "dt: restart file 2e-6, case 1e-6",
        "materials: restart file p, w, case beads, w",
        "material_pairs.p/p: restart file PairMaterial",
        "material_pairs.beads/beads: restart file (absent), case PairMaterial",
        "templates.t: restart file material p, density 2500.0",
        "walls[2].geometry: restart file [0.016, 0.0, 0.0, -1.0, 0.0, 0.0], case [0.015, 0.0, 0.0, -1.0, 0.0, 0.0]",
        "insertion[0]: restart file Pack",
    ] {
        assert!(e.contains(line), "missing `{line}` in\n{e}");
    }
    assert!(
        e.contains("count: Some(300)") && e.contains("count: Some(250)"),
        "{e}"
    );
    // a changed restitution is refused, unless the case accepts material_pairs; dt never
    let soft = case_json(1.0, "").replace(
        "\"restitution\": 0.5, \"friction\": 0.5, \"density\"",
        "\"restitution\": 0.2, \"friction\": 0.5, \"density\"",
    );
    let cfg = Config::parse(&soft, "soft").unwrap();
    let e = load_error(&cfg, &file, &good).unwrap();
    assert!(
        e.contains("2 fields differ")
            && e.contains("material_pairs.p/p: restart file")
            && e.contains("restitution: 0.2"),
        "{e}"
    );
    let accepted = case_json(1.0, r#""accept_changes": ["material_pairs", "dt"]"#);
    let cfg = Config::parse(
        &accepted.replace(
            "\"restitution\": 0.5, \"friction\": 0.5, \"density\"",
            "\"restitution\": 0.2, \"friction\": 0.5, \"density\"",
        ),
        "soft",
    )
    .unwrap();
    let mut sim = Simulation::from_config_unstarted(&cfg).unwrap();
    std::fs::write(&file, &good).unwrap();
    restart::read_accepting(&mut sim, &file, &cfg.restart.accept_changes).unwrap();
    assert_eq!(sim.step, 2000);
    let cfg = Config::parse(&accepted.replace("\"dt\": 2e-6", "\"dt\": 1e-6"), "dt").unwrap();
    let mut sim = Simulation::from_config_unstarted(&cfg).unwrap();
    let e = format!(
        "{:#}",
        restart::read_accepting(&mut sim, &file, &cfg.restart.accept_changes).unwrap_err()
    );
    assert!(e.contains("dt: restart file 2e-6, case 1e-6"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The bundled cases that settle alone first (DEM/settle.json) and resume coupled (dem.json)
/// change only what the rule lets them (their dem.json lists it in `restart.accept_changes`).
#[test]
fn bundled_cases_resume_their_settled_beds() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut checked = 0;
    for case in std::fs::read_dir(&root).unwrap() {
        let dem = case.unwrap().path().join("DEM");
        if !dem.join("settle.json").is_file() {
            continue;
        }
        let settle = Config::load(&dem.join("settle.json")).unwrap();
        let run = Config::load(&dem.join("dem.json")).unwrap();
        let a = restart::identity(&Simulation::from_config_unstarted(&settle).unwrap());
        let b = restart::identity(&Simulation::from_config_unstarted(&run).unwrap());
        let (refused, _) = restart::differences(&a, &b, &run.restart.accept_changes);
        assert!(refused.is_empty(), "{}: {refused:#?}", dem.display());
        checked += 1;
    }
    assert!(checked >= 3, "{checked} cases with settle.json");
}

fn run(dir: &Path) -> std::process::Output {
    Command::new(foamdem())
        .arg("run")
        .arg(dir)
        .output()
        .expect("foamdem runs")
}

#[test]
fn a_new_end_time_resumes_to_the_state_of_an_uninterrupted_run() {
    // straight to 0.008 s, against 0.004 s then resumed with the end time moved to 0.008 s:
    // the final restart files are the same bytes
    let straight = case_dir("straight", &case_json(0.008, r#""interval": 0.004"#));
    let out = run(&straight);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let split = case_dir("split", &case_json(0.004, r#""interval": 0.004"#));
    let out = run(&split);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let first = restart_files(&split);
    assert_eq!(first.len(), 1);
    let from = first[0].strip_prefix(&split).unwrap().display().to_string();
    std::fs::write(
        split.join("DEM/dem.json"),
        case_json(0.008, &format!(r#""interval": 0.004, "from": "{from}""#)),
    )
    .unwrap();
    let out = run(&split);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success() && err.contains("resumed from"),
        "{err}"
    );
    let a = restart_files(&straight);
    let b = restart_files(&split);
    assert_eq!(a.len(), 2);
    assert_eq!(a.last().unwrap().file_name(), b.last().unwrap().file_name());
    let same =
        std::fs::read(a.last().unwrap()).unwrap() == std::fs::read(b.last().unwrap()).unwrap();
    std::fs::remove_dir_all(&straight).ok();
    std::fs::remove_dir_all(&split).ok();
    assert!(
        same,
        "the resumed run's final restart file differs from the uninterrupted run's"
    );
}

/// `foamdem check` compares the restart file with the case as `run` does: a file of the
/// case passes, one of an edited case fails listing the difference.
#[test]
fn check_catches_what_the_resume_refuses() {
    let (_, good) = written();
    let dir = case_dir("check", &case_json(1.0, r#""from": "r.bin""#));
    std::fs::write(dir.join("r.bin"), &good).unwrap();
    let check = || {
        let out = Command::new(foamdem())
            .arg("check")
            .arg(&dir)
            .output()
            .unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned()
                + &String::from_utf8_lossy(&out.stderr),
        )
    };
    let (ok, text) = check();
    assert!(
        ok && text.contains("resumes from") && text.contains("at step 2000"),
        "{text}"
    );
    std::fs::write(
        dir.join("DEM/dem.json"),
        case_json(1.0, r#""from": "r.bin""#)
            .replace("\"dt\": 2e-6,", "\"dt\": 2e-6, \"gravity\": [0, 0, -1.62],"),
    )
    .unwrap();
    let (ok, text) = check();
    std::fs::remove_dir_all(&dir).ok();
    assert!(!ok, "{text}");
    assert!(
        text.contains("r.bin")
            && text.contains("gravity: restart file [0.0, 0.0, -9.81], case [0.0, 0.0, -1.62]"),
        "{text}"
    );
}

/// Files with valid checksums whose content does not fit together (made by something other
/// than foamdem, or by a bug) are refused naming the file and section, never a panic.
#[test]
fn inconsistent_content_with_valid_checksums_is_refused() {
    let cfg = Config::parse(&case_json(1.0, ""), "test").unwrap();
    let mut sim = Simulation::from_config(&cfg).unwrap();
    sim.advance(2000).unwrap();
    let n = sim.particles.len() as u32;
    let dir = std::env::temp_dir().join(format!("foamdem-crafted-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("crafted.bin");
    type Edit = fn(&mut Simulation, u32);
    let edits: [(&str, &str, Edit); 12] = [
        ("neighbours", "pair beyond the particles", |s, n| {
            s.nbr.pairs[0][1] = n + 5
        }),
        ("neighbours", "offset beyond the pairs", |s, _| {
            *s.nbr.first.last_mut().unwrap() += 7
        }),
        ("neighbours", "a spring short", |s, _| {
            s.nbr.shear.pop();
        }),
        ("neighbours", "slabs ending early", |s, _| {
            *s.nbr.slab_start.last_mut().unwrap() -= 1
        }),
        ("neighbours", "positions at the build short", |s, _| {
            s.nbr.x0.pop();
        }),
        ("particles", "material 99", |s, _| {
            s.particles.material[3] = 99
        }),
        ("particles", "a NaN position", |s, _| {
            s.particles.x[4][2] = f64::NAN
        }),
        ("particles", "a negative radius", |s, _| {
            s.particles.radius[5] = -1e-3
        }),
        ("particles", "a column short", |s, _| {
            s.particles.v.pop();
        }),
        ("wall contacts", "wall 99", |s, _| {
            s.wall_contacts.element[0].wall = 99
        }),
        ("wall contacts", "offsets short", |s, _| {
            s.wall_contacts.first.pop();
        }),
        ("neighbours", "neighbour skin zero", |s, _| s.nbr.skin = 0.0),
    ];
    for (section, what, edit) in edits {
        let mut crafted = Simulation::from_config_unstarted(&cfg).unwrap();
        std::fs::write(&file, restart::to_bytes(&sim)).unwrap();
        restart::read(&mut crafted, &file).unwrap();
        edit(&mut crafted, n);
        let bytes = restart::to_bytes(&crafted);
        let e = load_error(&cfg, &file, &bytes).unwrap_or_else(|| panic!("{what}: loaded"));
        assert!(e.contains("crafted.bin"), "{what}: {e}");
        // (the skin is part of the identity too, which is compared first)
        let section = if what.contains("skin") {
            "identity"
        } else {
            section
        };
        assert!(
            e.contains(&format!("section `{section}`"))
                || (section == "identity" && e.contains("neighbours.skin")),
            "{what}: {e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
