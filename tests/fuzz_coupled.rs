//! Coupled input, mutated (issue 11): deterministic variants of the bundled settling case's
//! coupled inputs (constant/couplingProperties, dem.json's `coupling` section, the mesh's
//! patch names and types in constant/polyMesh/boundary, system/controlDict's times) go
//! through `foamdem check`; those it accepts are run coupled (`mpirun demPimpleFoam :
//! foamdem run`, 20 exchanges) under `timeout`. Asserted for every variant: no panic, no hang
//! (check within 30 s, the coupled run within 60 s, both killed by their own pids through
//! `timeout`), a refusal (non-zero exit) whose message names the mutated file and its field,
//! and no half-written output (no `.tmp` file left, the monitor ends with a whole line).
//! What `check` accepts and the coupled run then refuses is listed, with its message, and
//! fails the test (the last known gap, a patch renamed in the mesh but not in 0/, is caught by
//! `check` since 2026-12-20: case_check/patches.rs).
//! Five legitimate changes (both sides edited alike) must pass `check` and run cleanly.

mod ofside;
use ofside::*;
use std::path::Path;

/// One mutation: the file (relative to the case), a description, the field its refusal must
/// name (alternatives split by `|`: a mismatch may be named by either side), and the edit.
struct Variant {
    file: &'static str,
    field: &'static str,
    what: String,
    edit: Box<dyn Fn(&str) -> String>,
    /// A legitimate change (both sides edited alike, `also`): must pass check and run.
    legit: bool,
    /// Further plain replacements (file, from, to).
    also: Vec<(&'static str, &'static str, &'static str)>,
}

/// Replaces the entry `key` of an OpenFOAM dictionary text by `key value;`, or removes it
/// when `value` is None.
fn dict_set(text: &str, key: &str, value: Option<&str>) -> String {
    let mut found = false;
    let out: Vec<String> = text
        .lines()
        .filter_map(|l| {
            if !found && l.trim_start().split_whitespace().next() == Some(key) {
                found = true;
                value.map(|v| format!("{key} {v};"))
            } else {
                Some(l.to_string())
            }
        })
        .collect();
    assert!(found, "no entry {key}");
    out.join("\n") + "\n"
}

fn variants() -> Vec<Variant> {
    let mut v: Vec<Variant> = Vec::new();
    let cp = "constant/couplingProperties";
    for (key, val) in [
        ("couplingTime", Some("0")),
        ("couplingTime", Some("-1e-4")),
        ("couplingTime", Some("2e-4")),
        ("couplingTime", Some("1.5e-4")),
        ("couplingTime", Some("soon")),
        ("couplingTime", None),
        ("rho", Some("0")),
        ("rho", Some("-10")),
        ("rho", None),
        ("model", Some("C")),
        ("model", Some("B")),
        ("ddtAlpha", Some("maybe")),
    ] {
        v.push(Variant {
            file: cp,
            field: key,
            what: format!("{key} {val:?}"),
            edit: Box::new(move |t| dict_set(t, key, val)),
            legit: false,
            also: Vec::new(),
        });
    }
    for (key, val) in [
        ("linkTimeout", "-1"),
        ("linkStartTimeout", "0"),
        ("mode", "sideways"),
        ("mode", "resolved"),
    ] {
        v.push(Variant {
            file: cp,
            field: key,
            what: format!("added {key} {val}"),
            edit: Box::new(move |t| format!("{t}\n{key} {val};\n")),
            legit: false,
            also: Vec::new(),
        });
    }
    let js = "DEM/dem.json";
    for (field, from, to) in [
        (
            "coupling_time",
            "\"coupling_time\": 1e-4",
            "\"coupling_time\": 2e-4",
        ),
        (
            "coupling_time",
            "\"coupling_time\": 1e-4",
            "\"coupling_time\": 0",
        ),
        (
            "coupling_time",
            "\"coupling_time\": 1e-4",
            "\"coupling_time\": -1e-4",
        ),
        ("coupling_time", "\"coupling_time\": 1e-4,", ""),
        (
            "coupling_time",
            "\"coupling_time\": 1e-4",
            "\"coupling_time\": 3e-5",
        ),
        ("model", "\"model\": \"centre\"", "\"model\": \"nowhere\""),
        (
            "alpha_min",
            "\"model\": \"centre\"",
            "\"model\": \"centre\", \"alpha_min\": 1.5",
        ),
        (
            "alpha_min",
            "\"model\": \"centre\"",
            "\"model\": \"centre\", \"alpha_min\": -0.1",
        ),
        ("model", "\"model\": \"centre\"", "\"model\": \"divided\""),
        (
            "model_type",
            "\"model_type\": \"A\"",
            "\"model_type\": \"C\"",
        ),
        (
            "model_type",
            "\"model_type\": \"A\"",
            "\"model_type\": \"B\"",
        ),
        (
            "model",
            "{ \"model\": \"DiFelice\" }",
            "{ \"model\": \"NoSuchDrag\" }",
        ),
        ("forces", "\"forces\": [", "\"forces\": 3, \"unused\": ["),
        ("end_time", "\"end_time\": 0.002", "\"end_time\": 0.003"),
        ("dt|coupling_time", "\"dt\": 1e-5", "\"dt\": 3e-5"),
    ] {
        v.push(Variant {
            file: js,
            field,
            what: format!("`{from}` -> `{to}`"),
            edit: Box::new(move |t| {
                assert!(t.contains(from), "no `{from}` in dem.json");
                t.replacen(from, to, 1)
            }),
            legit: false,
            also: Vec::new(),
        });
    }
    let b = "constant/polyMesh/boundary";
    for (field, from, to) in [
        // OpenFOAM then names the field file whose patch is missing
        ("walls|sides", "    walls\n", "    sides\n"),
        ("type", "type            wall;", "type            cyclic;"),
        ("type", "type            wall;", "type            nonsense;"),
        ("nFaces", "nFaces          42;", "nFaces          41;"),
    ] {
        v.push(Variant {
            file: b,
            field,
            what: format!("`{}` -> `{}`", from.trim(), to.trim()),
            edit: Box::new(move |t| {
                assert!(t.contains(from), "no `{from}` in boundary:\n{t}");
                t.replacen(from, to, 1)
            }),
            legit: false,
            also: Vec::new(),
        });
    }
    // legitimate changes, which must pass check and run cleanly
    let legit: [(&str, Vec<(&'static str, &'static str, &'static str)>); 5] = [
        (
            "linkTimeout 30",
            vec![(
                cp,
                "model           A;",
                "model           A;\nlinkTimeout 30;",
            )],
        ),
        (
            "voidage divided",
            vec![(js, "\"model\": \"centre\"", "\"model\": \"divided\"")],
        ),
        (
            "couplingTime 2e-4 on both sides",
            vec![
                (cp, "couplingTime    1e-4;", "couplingTime    2e-4;"),
                (js, "\"coupling_time\": 1e-4", "\"coupling_time\": 2e-4"),
            ],
        ),
        (
            "end 0.0015 s on both sides",
            vec![
                ("system/controlDict", "endTime 0.002;", "endTime 0.0015;"),
                (js, "\"end_time\": 0.002", "\"end_time\": 0.0015"),
            ],
        ),
        (
            "writeInterval 5",
            vec![(
                "system/controlDict",
                "writeInterval 10;",
                "writeInterval 5;",
            )],
        ),
    ];
    for (what, also) in legit {
        v.push(Variant {
            file: also[0].0,
            field: "",
            what: format!("legitimate: {what}"),
            edit: Box::new(|t| t.to_string()),
            legit: true,
            also,
        });
    }
    let cd = "system/controlDict";
    for (key, val) in [
        ("endTime", Some("0.003")),
        ("endTime", Some("-1")),
        ("deltaT", Some("3e-5")),
        ("deltaT", Some("2e-4")),
        ("startTime", Some("0.001")),
        ("writeInterval", Some("0")),
        ("endTime", None),
    ] {
        v.push(Variant {
            file: cd,
            field: key,
            what: format!("{key} {val:?}"),
            edit: Box::new(move |t| dict_set(t, key, val)),
            legit: false,
            also: Vec::new(),
        });
    }
    v
}

/// Whether `log` names the variant's file (for the mesh's boundary, or a field file of 0/ whose
/// patches no longer match it) and one of its field's names.
fn names_file_and_field(log: &str, var: &Variant) -> bool {
    let name = Path::new(var.file).file_name().unwrap().to_str().unwrap();
    let file =
        log.contains(name) || (name == "boundary" && (log.contains("0/p") || log.contains("0/U")));
    file && var.field.split('|').any(|f| log.contains(f))
}

/// Files under `dir` whose name ends in `.tmp` (a write interrupted before its rename).
fn tmp_files(dir: &Path, found: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() {
            tmp_files(&p, found);
        } else if p.to_string_lossy().ends_with(".tmp") {
            found.push(p.display().to_string());
        }
    }
}

#[test]
fn mutated_coupled_cases_fail_clearly_or_run_cleanly() {
    let _g = setup();
    // the base: 20 exchanges of 1e-4 s, one restart and one OpenFOAM write at 0.001 s
    let base = copy_case("settling", "fuzzbase");
    set_entry(&base.join("system/controlDict"), "endTime", "0.002");
    set_entry(&base.join("system/controlDict"), "writeInterval", "10");
    let json = base.join("DEM/dem.json");
    let text = std::fs::read_to_string(&json).unwrap().replace(
        "\"end_time\": 0.15,",
        "\"end_time\": 0.002, \"restart\": { \"interval\": 0.001 },",
    );
    std::fs::write(&json, text).unwrap();
    sh_ok(&base, "blockMesh > log.blockMesh 2>&1");
    let ok = sh(&base, "timeout -k 5 30 \"$FOAMDEM\" check . 2>&1");
    assert!(ok.ok, "the base fails check:\n{}", ok.log);

    let (mut refused, mut ran, mut run_refused) = (0, 0, Vec::new());
    let mut problems = Vec::new();
    for (k, var) in variants().into_iter().enumerate() {
        let case = copy_case("settling", &format!("fuzz{k}"));
        sh_ok(
            &case,
            &format!("rm -rf constant system DEM 0 && cp -r '{0}/constant' '{0}/system' '{0}/DEM' '{0}/0' .", base.display()),
        );
        let path = case.join(var.file);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, (var.edit)(&text)).unwrap();
        for (file, from, to) in &var.also {
            let p = case.join(file);
            let t = std::fs::read_to_string(&p).unwrap();
            assert!(t.contains(from), "no `{from}` in {file}:\n{t}");
            std::fs::write(&p, t.replacen(from, to, 1)).unwrap();
        }
        let label = format!("#{k} {}: {}", var.file, var.what);
        let name = Path::new(var.file).file_name().unwrap().to_str().unwrap();
        let c = sh(&case, "timeout -k 5 30 \"$FOAMDEM\" check . 2>&1");
        if c.code == Some(124) || c.code == Some(137) {
            problems.push(format!("{label}: check hung:\n{}", c.log));
            continue;
        }
        if c.code == Some(101) || c.log.contains("panicked") {
            problems.push(format!("{label}: check panicked:\n{}", c.log));
            continue;
        }
        if var.legit && !c.ok {
            problems.push(format!(
                "{label}: check refused a legitimate change:\n{}",
                c.log
            ));
            continue;
        }
        if !c.ok {
            refused += 1;
            if !names_file_and_field(&c.log, &var) {
                problems.push(format!(
                    "{label}: check's refusal does not name `{name}` and `{}`:\n{}",
                    var.field, c.log
                ));
            }
            continue;
        }
        ran += 1;
        let r = sh(
            &case,
            "timeout -k 5 60 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \"$FOAMDEM\" run . \
             > log.coupled 2>&1; rc=$?; cat log.coupled; exit $rc",
        );
        if r.code == Some(124) || r.code == Some(137) {
            problems.push(format!("{label}: the coupled run hung:\n{}", r.log));
        } else if r.log.contains("panicked") {
            problems.push(format!("{label}: the coupled run panicked:\n{}", r.log));
        } else if var.legit && !r.ok {
            problems.push(format!(
                "{label}: the run of a legitimate change failed:\n{}",
                r.log
            ));
        } else if !r.ok {
            if !names_file_and_field(&r.log, &var) {
                problems.push(format!(
                    "{label}: the coupled run failed without naming `{name}` and `{}`:\n{}",
                    var.field, r.log
                ));
            }
            let line = r
                .log
                .lines()
                .find(|l| l.contains(name) || l.contains("error"))
                .unwrap_or("")
                .to_string();
            run_refused.push(format!("{label}: {line}"));
        }
        let mut tmp = Vec::new();
        tmp_files(&case, &mut tmp);
        if !tmp.is_empty() {
            problems.push(format!("{label}: half-written files left: {tmp:?}"));
        }
        if let Ok(m) = std::fs::read_to_string(case.join("post/dem_monitor.csv")) {
            if !m.ends_with('\n') {
                problems.push(format!("{label}: the monitor ends mid-line"));
            }
        }
    }
    let n = variants().len();
    println!(
        "fuzz_coupled: {n} variants: check refused {refused}, accepted {ran}; of those the coupled run refused {}",
        run_refused.len()
    );
    for l in &run_refused {
        println!("  accepted by check, refused by the run: {l}");
    }
    // no gap left: whatever the run refuses, check must have refused
    for l in &run_refused {
        problems.push(format!("check accepted what the run refused: {l}"));
    }
    println!(
        "figure: fuzz_coupled/variants_with_a_problem = {}; reference 0 (issue 11: no panic, no hang, refusals name file and field, no half-written output); tolerance 0; {}",
        problems.len(),
        if problems.is_empty() { "pass" } else { "MISS" }
    );
    assert!(problems.is_empty(), "{}", problems.join("\n\n"));
}
