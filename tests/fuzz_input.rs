//! Bad input, generated: deterministic mutations of the bundled cases' DEM inputs
//! (cases/*/DEM/dem.json and settle.json: fields dropped, wrong types, negative, zero, huge,
//! NaN/Infinity literals, null, truncated text, duplicated objects, text after the object),
//! each through `foamdem check` and `foamdem run` in a copy of its case. Asserted for every
//! one: no panic (exit 101 / "panicked"), no hang (each process killed by its pid after
//! LIMIT), a non-zero exit names the input file, a refusal leaves no file behind, and what
//! `check` refuses `run` refuses. A mutation `check` accepts is run to a short end time (the
//! bases are cut to 10 steps and at most 300 particles first, so that they fail or finish
//! fast); coupled ones that `check` accepts are not run (they would wait for OpenFOAM).

use serde_json::Value;
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The longest a `check` or `run` of a mutation may take.
const LIMIT: Duration = Duration::from_secs(20);

/// What one process did.
struct Outcome {
    code: Option<i32>,
    out: String,
    timed_out: bool,
}

/// Runs `foamdem <cmd> <dir>`, killing the child by its pid if it exceeds LIMIT.
fn foamdem(cmd: &str, dir: &Path) -> Outcome {
    let mut child = Command::new(env!("CARGO_BIN_EXE_foamdem"))
        .arg(cmd)
        .arg(dir)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("RUST_BACKTRACE", "0")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("foamdem starts");
    let pipe = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = Vec::new();
            r.read_to_end(&mut s).ok();
            String::from_utf8_lossy(&s).into_owned()
        })
    };
    let out = pipe(Box::new(child.stdout.take().unwrap()));
    let err = pipe(Box::new(child.stderr.take().unwrap()));
    let t0 = Instant::now();
    let (code, timed_out) = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break (st.code(), false);
        }
        if t0.elapsed() > LIMIT {
            child.kill().ok(); // this child only, by its pid
            child.wait().ok();
            break (None, true);
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    Outcome {
        code,
        out: format!("{}{}", out.join().unwrap(), err.join().unwrap()),
        timed_out,
    }
}

/// A bundled case input cut to a fast base: 10 steps, at most 300 particles per insertion,
/// outputs every 5 steps, no resume from a restart file the repository does not hold.
fn fast_base(mut v: Value) -> Value {
    let dt = v["dt"].as_f64().unwrap();
    v["end_time"] = (10.0 * dt).into();
    if let Some(o) = v.get_mut("output").and_then(|o| o.as_object_mut()) {
        if o.contains_key("interval") {
            o.insert("interval".into(), (5.0 * dt).into());
        }
    }
    if let Some(r) = v.get_mut("restart").and_then(|o| o.as_object_mut()) {
        r.remove("from");
        if r.contains_key("interval") {
            r.insert("interval".into(), (5.0 * dt).into());
        }
    }
    if let Some(list) = v.get_mut("insertion").and_then(|l| l.as_array_mut()) {
        for ins in list {
            if let Some(c) = ins.get("count").and_then(Value::as_u64) {
                ins["count"] = c.min(300).into();
            }
        }
    }
    v
}

/// Paths (object keys and array indices) to every node below the root.
fn node_paths(v: &Value, prefix: &mut Vec<Key>, out: &mut Vec<Vec<Key>>) {
    match v {
        Value::Object(m) => {
            for (k, c) in m {
                prefix.push(Key::Field(k.clone()));
                out.push(prefix.clone());
                node_paths(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(Key::Index(i));
                out.push(prefix.clone());
                node_paths(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

#[derive(Debug, Clone)]
enum Key {
    Field(String),
    Index(usize),
}

fn get_mut<'a>(v: &'a mut Value, path: &[Key]) -> &'a mut Value {
    path.iter().fold(v, |v, k| match k {
        Key::Field(f) => &mut v[f.as_str()],
        Key::Index(i) => &mut v[*i],
    })
}

fn show(path: &[Key]) -> String {
    path.iter()
        .map(|k| match k {
            Key::Field(f) => format!(".{f}"),
            Key::Index(i) => format!("[{i}]"),
        })
        .collect()
}

/// Removes the node at `path` (a field, or an array element).
fn remove(v: &mut Value, path: &[Key]) {
    let (last, parent) = path.split_last().unwrap();
    match (get_mut(v, parent), last) {
        (Value::Object(m), Key::Field(f)) => {
            m.remove(f);
        }
        (Value::Array(a), Key::Index(i)) => {
            a.remove(*i);
        }
        _ => unreachable!(),
    }
}

/// Marks the label of a mutation that is no input at all (broken JSON, text after the
/// object): `check` must refuse it.
const BROKEN: &str = "broken: ";

/// The mutations of one base: (label, file bytes).
fn mutations(base: &Value, salt: usize) -> Vec<(String, Vec<u8>)> {
    let text = serde_json::to_string_pretty(base).unwrap();
    let mut out: Vec<(String, Vec<u8>)> = Vec::new();
    // the text itself
    for f in [0.0, 0.25, 0.5, 0.9, 0.999] {
        let n = (text.len() as f64 * f) as usize;
        out.push((
            format!("{BROKEN}truncated at {n} bytes"),
            text.as_bytes()[..n].to_vec(),
        ));
    }
    out.push((
        format!("{BROKEN}the object twice"),
        format!("{text}\n{text}").into_bytes(),
    ));
    out.push((
        format!("{BROKEN}a second object after it"),
        format!("{text}\n{{\"dt\": -1}}").into_bytes(),
    ));
    out.push((
        format!("{BROKEN}not UTF-8"),
        [b"\xff\xfe".as_slice(), text.as_bytes()].concat(),
    ));
    out.push((format!("{BROKEN}an array"), b"[]".to_vec()));
    // every node, one kind of damage each (rotating, so each kind meets many fields)
    let mut paths = Vec::new();
    node_paths(base, &mut Vec::new(), &mut paths);
    const KINDS: usize = 12;
    // every other node (about 550 mutations in all: a few seconds per hundred)
    for (i, path) in paths
        .iter()
        .enumerate()
        .filter(|(i, _)| (i + salt) % 2 == 0)
    {
        let kind = (i / 2 + salt) % KINDS;
        let mut v = base.clone();
        let node = get_mut(&mut v, path);
        let (what, literal): (&str, Option<&str>) = match kind {
            0 => {
                remove(&mut v, path);
                ("dropped", None)
            }
            1 => {
                *node = "x".into();
                ("a string", None)
            }
            2 => {
                *node = match node {
                    Value::Number(n) => (-n.as_f64().unwrap().abs() - 1.0).into(),
                    _ => (-5).into(),
                };
                ("negative", None)
            }
            3 => {
                *node = 1e300.into();
                ("1e300", None)
            }
            4 => {
                *node = 0.into();
                ("zero", None)
            }
            5 => {
                *node = Value::Null;
                ("null", None)
            }
            6 => {
                *node = serde_json::json!([1, 2]);
                ("an array", None)
            }
            7 => ("NaN", Some("NaN")),
            8 => ("1e400", Some("1e400")),
            9 => ("Infinity", Some("-Infinity")),
            10 => {
                // a duplicated object: the node's copy appended to its array, or a field twice
                let copy = node.clone();
                let (last, parent) = path.split_last().unwrap();
                match (get_mut(&mut v, parent), last) {
                    (Value::Array(a), _) => {
                        a.push(copy);
                        ("duplicated in its array", None)
                    }
                    (_, Key::Field(f)) => {
                        let t = serde_json::to_string_pretty(&v).unwrap();
                        let key = format!("\"{f}\": ");
                        let dup = t.replacen(
                            &key,
                            &format!("{key}{}, {key}", serde_json::to_string(&copy).unwrap()),
                            1,
                        );
                        out.push((format!("{}: field twice", show(path)), dup.into_bytes()));
                        continue;
                    }
                    _ => unreachable!(),
                }
            }
            _ => {
                *node = match node {
                    Value::Number(n) => (n.as_f64().unwrap() * 1e12).into(),
                    Value::String(s) => format!("{s},\"'").into(),
                    Value::Bool(b) => (!*b).into(),
                    _ => serde_json::json!({}),
                };
                ("times 1e12 / odd text / flipped / emptied", None)
            }
        };
        let bytes = match literal {
            // a literal JSON cannot hold: put a marker there and replace it in the text
            Some(lit) => {
                *get_mut(&mut v, path) = "__FUZZ__".into();
                serde_json::to_string_pretty(&v)
                    .unwrap()
                    .replace("\"__FUZZ__\"", lit)
            }
            None => serde_json::to_string_pretty(&v).unwrap(),
        };
        out.push((format!("{}: {what}", show(path)), bytes.into_bytes()));
    }
    out
}

/// Every file below `dir`, relative.
fn files(dir: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            out.insert(p.strip_prefix(dir).unwrap().to_path_buf());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        let t = to.join(e.file_name());
        if p.is_dir() {
            copy_dir(&p, &t);
        } else {
            std::fs::copy(&p, &t).unwrap();
        }
    }
}

#[test]
fn generated_bad_inputs_fail_cleanly_in_check_and_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let work = std::env::temp_dir().join(format!("foamdem-fuzz-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&work);
    let mut bases = Vec::new();
    let mut cases: Vec<_> = std::fs::read_dir(root.join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    cases.sort();
    for case in &cases {
        for name in ["dem.json", "settle.json"] {
            let f = case.join("DEM").join(name);
            if f.is_file() {
                let v: Value = serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
                bases.push((case.clone(), name, fast_base(v)));
            }
        }
    }
    assert!(bases.len() >= 6, "bundled inputs found: {}", bases.len());
    let (mut total, mut passed_check, mut ran, mut skipped_coupled) = (0, 0, 0, 0);
    let mut failures: Vec<String> = Vec::new();
    let t0 = Instant::now();
    for (b, (case, name, base)) in bases.iter().enumerate() {
        let coupled = base.get("coupling").is_some();
        for (label, bytes) in mutations(base, b) {
            total += 1;
            let what = format!(
                "{}/DEM/{name} {label}",
                case.file_name().unwrap().to_string_lossy()
            );
            // a copy of the case's inputs (DEM/, and for coupled cases OpenFOAM's dictionaries)
            let dir = work.join(format!("m{total}"));
            std::fs::create_dir_all(dir.join("DEM")).unwrap();
            for sub in ["constant", "system"] {
                if case.join(sub).is_dir() {
                    copy_dir(&case.join(sub), &dir.join(sub));
                }
            }
            std::fs::write(dir.join("DEM/dem.json"), &bytes).unwrap();
            let inputs = files(&dir);
            let mut fail = |why: String| failures.push(format!("{what}: {why}"));
            let judge = |o: &Outcome, cmd: &str, fail: &mut dyn FnMut(String)| {
                if o.timed_out {
                    fail(format!("{cmd}: no exit within {LIMIT:?}"));
                } else if o.code == Some(101) || o.out.contains("panicked") {
                    fail(format!("{cmd}: panic: {}", o.out));
                } else if o.code != Some(0) && !o.out.contains("DEM/dem.json") {
                    // (a coupled run launched without OpenFOAM names the input too)
                    fail(format!(
                        "{cmd}: exit {:?} without naming the file: {}",
                        o.code, o.out
                    ));
                }
            };
            let c = foamdem("check", &dir);
            judge(&c, "check", &mut fail);
            if files(&dir) != inputs {
                fail(format!(
                    "check left files: {:?}",
                    files(&dir).difference(&inputs).collect::<Vec<_>>()
                ));
            }
            if c.code == Some(0) && label.starts_with(BROKEN) {
                fail(format!("check accepted it: {}", c.out));
            }
            if c.code == Some(0) {
                passed_check += 1;
                if coupled {
                    // run would wait for OpenFOAM: not run here
                    skipped_coupled += 1;
                    std::fs::remove_dir_all(&dir).ok();
                    continue;
                }
            }
            let r = foamdem("run", &dir);
            ran += 1;
            judge(&r, "run", &mut fail);
            match (c.code == Some(0), r.code == Some(0)) {
                (false, true) => fail(format!("check refused but run passed: {}", c.out)),
                (true, false) if !r.timed_out => {
                    fail(format!("check passed but run refused: {}", r.out))
                }
                _ => {}
            }
            if r.code != Some(0) && files(&dir) != inputs {
                fail(format!(
                    "run failed and left files: {:?}",
                    files(&dir).difference(&inputs).collect::<Vec<_>>()
                ));
            }
            std::fs::remove_dir_all(&dir).ok();
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    eprintln!(
        "fuzz: {total} mutations of {} inputs, {passed_check} passed check, {ran} run, \
         {skipped_coupled} coupled ones passing check not run, {} failed the assertions, {:.1} s",
        bases.len(),
        failures.len(),
        t0.elapsed().as_secs_f64()
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
