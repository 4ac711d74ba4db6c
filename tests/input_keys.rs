//! The DEM input and its docs (issue 16): every key the input accepts is documented in
//! docs/input.md (as `key`), so is every value a key takes from a fixed list (`plane`, `x`,
//! `interpolated`, ...), every registered model and shape has an example there, and every
//! example in docs/input.md, README.md and of-coupling/README.md parses.
//!
//! The accepted keys are read from the schema itself, not from a list kept by hand: a probe key
//! injected into an object draws serde's "unknown field `__probe__`, expected one of ..." error,
//! which lists the keys that object takes; a probe string in place of a value that names a
//! variant draws "unknown variant `__probe__`, expected one of ...". Objects are probed in the
//! bundled cases' inputs and in every docs example merged into a bundled case, and keys an
//! object accepts but does not hold are probed with an object, a list of objects and a string
//! in their place (what `pair_overrides`, `neighbours`, `averaging` take).

use foamdem::case::Config;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

const PROBE: &str = "__probe__";
/// The bundled case every example is merged into (a coupled case: every section present).
const BASE: &str = "cases/liquidBed/DEM/dem.json";
/// The keys that select a variant (serde's internally tagged enums).
const TAGS: [&str; 2] = ["model", "type"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

#[derive(Clone)]
enum Step {
    Key(String),
    Index(usize),
}

/// A site: the path's keys joined by dots, list indices as `[]` and the names of a map's
/// entries (a material's, a template's) as `{}` (`walls[].type`, `templates.{}.material`).
fn site(parts: &[String]) -> String {
    let mut s = String::new();
    for p in parts {
        if !s.is_empty() && p != "[]" {
            s.push('.');
        }
        s.push_str(p);
    }
    s
}

fn at<'a>(v: &'a mut Value, path: &[Step]) -> &'a mut Value {
    let mut cur = v;
    for s in path {
        cur = match s {
            Step::Key(k) => &mut cur[k.as_str()],
            Step::Index(i) => &mut cur[*i],
        };
    }
    cur
}

/// The case folder examples are read in: it holds the STL file the docs' STL faces name,
/// `constant/triSurface/inlet.stl` (solid `inlet`: a 16 x 10 mm rectangle about the origin in
/// z = 0, two triangles).
fn case_dir() -> &'static std::path::Path {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("foamdem_input_keys_{}", std::process::id()));
        std::fs::create_dir_all(d.join("constant/triSurface")).unwrap();
        let v = |x: f64, y: f64| nalgebra::Vector3::new(x, y, 0.0);
        let (a, b, c, e) = (
            v(-0.008, -0.005),
            v(0.008, -0.005),
            v(0.008, 0.005),
            v(-0.008, 0.005),
        );
        foamdem::io::stl::write_ascii(
            &d.join("constant/triSurface/inlet.stl"),
            "inlet",
            &[[a, b, c], [a, c, e]],
        )
        .unwrap();
        d
    })
}

/// The error of parsing `v` as a case, if any.
fn parse_error(v: &Value) -> Option<String> {
    Config::parse_in(&v.to_string(), "probe", Some(case_dir()))
        .err()
        .map(|e| format!("{e:#}"))
}

/// The back-quoted names after serde's "<what> `__probe__`, expected one of `a`, `b`" (or
/// "expected `a`"); empty without that message.
fn listed(msg: &str, what: &str) -> Vec<String> {
    let Some(k) = msg.find(&format!("{what} `{PROBE}`")) else {
        return Vec::new();
    };
    let rest = &msg[k..];
    let rest = &rest[..rest.find('\n').unwrap_or(rest.len())];
    rest.split('`')
        .skip(3)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// What the probes found.
#[derive(Default)]
struct Schema {
    /// Every key some object accepts.
    keys: BTreeSet<String>,
    /// Per site, the values a variant-naming key accepts.
    variants: BTreeMap<String, BTreeSet<String>>,
    /// Per site, the values the probed inputs use.
    used: BTreeMap<String, BTreeSet<String>>,
}

impl Schema {
    /// Probes every object and string of `input` (a valid case).
    fn probe(&mut self, input: &Value) {
        assert_eq!(parse_error(input), None, "the probed input must be valid");
        self.walk(input, &mut Vec::new(), &mut Vec::new(), input);
    }

    /// Learns from the error of `input` with `value` at `path` (site `at`).
    fn learn(&mut self, input: &Value, path: &[Step], at_site: &[String], value: Value) {
        let mut probed = input.clone();
        *at(&mut probed, path) = value;
        if let Some(msg) = parse_error(&probed) {
            self.keys.extend(listed(&msg, "unknown field"));
            let vs = listed(&msg, "unknown variant");
            if !vs.is_empty() {
                self.variants.entry(site(at_site)).or_default().extend(vs);
            }
        }
    }

    fn walk(&mut self, input: &Value, path: &mut Vec<Step>, sites: &mut Vec<String>, v: &Value) {
        match v {
            Value::Object(m) => {
                let mut probed = input.clone();
                at(&mut probed, path)
                    .as_object_mut()
                    .expect("an object")
                    .insert(PROBE.into(), Value::from(0));
                let msg = parse_error(&probed).unwrap_or_default();
                let accepted = listed(&msg, "unknown field");
                // a struct names the probe an unknown field; a map (of names) does not
                let is_map = !msg.contains(&format!("unknown field `{PROBE}`"));
                for k in &accepted {
                    self.keys.insert(k.clone());
                    if m.contains_key(k) {
                        continue;
                    }
                    // a key this object does not hold: what does it take?
                    path.push(Step::Key(k.clone()));
                    sites.push(k.clone());
                    let obj = serde_json::json!({ PROBE: 0 });
                    for candidate in [obj.clone(), Value::Array(vec![obj]), Value::from(PROBE)] {
                        self.learn(input, path, sites, candidate);
                    }
                    sites.pop();
                    path.pop();
                }
                for (k, c) in m {
                    path.push(Step::Key(k.clone()));
                    sites.push(if is_map { "{}".into() } else { k.clone() });
                    if let Value::String(s) = c {
                        self.learn(input, path, sites, Value::from(PROBE));
                        let here = site(sites);
                        if self.variants.contains_key(&here) {
                            self.used.entry(here).or_default().insert(s.clone());
                            if TAGS.contains(&k.as_str()) {
                                self.keys.insert(k.clone());
                            }
                        }
                    }
                    self.walk(input, path, sites, c);
                    sites.pop();
                    path.pop();
                }
            }
            Value::Array(a) => {
                for (i, c) in a.iter().enumerate() {
                    path.push(Step::Index(i));
                    sites.push("[]".into());
                    self.walk(input, path, sites, c);
                    sites.pop();
                    path.pop();
                }
            }
            _ => {}
        }
    }
}

/// The bundled cases' DEM inputs (DEM/dem.json, DEM/settle.json).
fn case_inputs() -> Vec<(String, Value)> {
    let mut out = Vec::new();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root().join("cases"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    dirs.sort();
    for d in dirs {
        for f in ["dem.json", "settle.json"] {
            let p = d.join("DEM").join(f);
            if let Ok(t) = std::fs::read_to_string(&p) {
                let v = serde_json::from_str(&t).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
                out.push((p.display().to_string(), v));
            }
        }
    }
    out
}

/// A markdown file's code blocks as (first line number, text): fenced blocks (``` or ```json
/// only, if `json_only`) and, unless `json_only`, indented blocks (4 spaces after a blank line).
fn code_blocks(md: &str, json_only: bool) -> Vec<(usize, String)> {
    let lines: Vec<&str> = md.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let t = lines[i].trim_start();
        if let Some(lang) = t.strip_prefix("```") {
            let start = i + 1;
            let mut j = start;
            while j < lines.len() && !lines[j].trim_start().starts_with("```") {
                j += 1;
            }
            if !json_only || lang.trim() == "json" {
                out.push((start + 1, lines[start..j.min(lines.len())].join("\n")));
            }
            i = j + 1;
        } else if !json_only
            && lines[i].starts_with("    ")
            && (i == 0 || lines[i - 1].trim().is_empty())
        {
            let start = i;
            while i < lines.len() && (lines[i].starts_with("    ") || lines[i].trim().is_empty()) {
                i += 1;
            }
            out.push((start + 1, lines[start..i].join("\n")));
        } else {
            i += 1;
        }
    }
    out
}

/// A docs example merged into the bundled case: its top-level keys replace the case's.
fn merged(base: &Value, fragment: &Value) -> Value {
    let mut v = base.clone();
    for (k, x) in fragment.as_object().expect("an object") {
        v[k.as_str()] = x.clone();
    }
    v
}

/// The JSON examples of a markdown file: in docs/input.md every ```json block; in the READMEs
/// every code block that starts with `{` or `"` (a member list such as `"coupling": {...}` is
/// read as an object). Each as (where, fragment), or an error naming where.
fn examples(file: &str, json_only: bool) -> Vec<(String, Result<Value, String>)> {
    code_blocks(&read(file), json_only)
        .into_iter()
        .filter_map(|(line, text)| {
            let t = text.trim();
            let json = if t.starts_with('{') {
                t.to_string()
            } else if t.starts_with('"') && !json_only {
                format!("{{{t}}}")
            } else if json_only {
                t.to_string()
            } else {
                return None;
            };
            let parsed = serde_json::from_str::<Value>(&json)
                .map_err(|e| format!("not JSON: {e}"))
                .and_then(|v| {
                    v.is_object()
                        .then_some(v)
                        .ok_or_else(|| "not a JSON object".to_string())
                });
            Some((format!("{file}:{line}"), parsed))
        })
        .collect()
}

/// The schema as the cases and every docs example (merged into the base case) show it, with
/// the failures of examples that do not parse.
fn schema() -> (Schema, Vec<String>) {
    let base: Value = serde_json::from_str(&read(BASE)).unwrap();
    let mut s = Schema::default();
    let mut failures = Vec::new();
    for (_, v) in case_inputs() {
        s.probe(&v);
    }
    for (file, json_only) in [
        ("docs/input.md", true),
        ("README.md", false),
        ("of-coupling/README.md", false),
    ] {
        let ex = examples(file, json_only);
        eprintln!("{file}: {} JSON examples", ex.len());
        // the extraction finds what is there (the README's coupling example)
        let least = match file {
            "docs/input.md" => 10,
            "README.md" => 1,
            _ => 0,
        };
        assert!(
            ex.len() >= least,
            "{file}: only {} JSON examples found",
            ex.len()
        );
        for (place, fragment) in ex {
            match fragment {
                Err(e) => failures.push(format!("{place}: {e}")),
                Ok(f) => {
                    let v = merged(&base, &f);
                    match parse_error(&v) {
                        Some(e) => failures.push(format!("{place}: merged into {BASE}: {e}")),
                        None => s.probe(&v),
                    }
                }
            }
        }
    }
    (s, failures)
}

/// Back-quoted spans of a markdown text (single back quotes, outside code blocks' fences).
fn spans(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in md.lines().filter(|l| !l.trim_start().starts_with("```")) {
        let parts: Vec<&str> = line.split('`').collect();
        for k in (1..parts.len()).step_by(2) {
            if k + 1 < parts.len() {
                out.push(parts[k].to_string());
            }
        }
    }
    out
}

fn is_ident(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

#[test]
fn every_example_in_the_docs_parses() {
    let (_, failures) = schema();
    assert!(
        failures.is_empty(),
        "examples that do not parse:\n{}",
        failures.join("\n")
    );
}

#[test]
fn every_accepted_key_and_value_is_documented() {
    let (s, _) = schema();
    let doc = read("docs/input.md");
    let doc_spans = spans(&doc);
    let mut missing = Vec::new();
    for k in &s.keys {
        // as `key`, or as the last part of a dotted `section.key`
        let shown = doc_spans
            .iter()
            .any(|sp| sp == k || (sp.ends_with(&format!(".{k}")) && sp.split('.').all(is_ident)));
        if !shown {
            missing.push(format!("key `{k}`"));
        }
    }
    for (at, vs) in &s.variants {
        for v in vs {
            if !doc.contains(&format!("`{v}`")) {
                missing.push(format!("value `{v}` of `{at}`"));
            }
        }
    }
    eprintln!(
        "{} keys: {:?}\nvalues: {:?}",
        s.keys.len(),
        s.keys,
        s.variants
    );
    assert!(
        missing.is_empty(),
        "accepted by the input but not in docs/input.md:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_registered_variant_has_an_example() {
    let (s, _) = schema();
    let registries: [(&str, Vec<&str>); 4] = [
        (
            "walls[].type",
            foamdem::dem::walls::WALL_SHAPES
                .iter()
                .map(|m| m.name)
                .collect(),
        ),
        (
            "contact.model",
            foamdem::dem::contact::CONTACT_LAWS
                .iter()
                .map(|m| m.name)
                .collect(),
        ),
        (
            "rolling.model",
            foamdem::dem::contact::ROLLING_LAWS
                .iter()
                .map(|m| m.name)
                .collect(),
        ),
        (
            "coupling.forces.forces[].model",
            foamdem::coupling::forces::REGISTRY
                .iter()
                .map(|m| m.name)
                .collect(),
        ),
    ];
    let mut missing = Vec::new();
    // the probe sees every registered model (none hides behind a site it did not reach)
    for (at, names) in &registries {
        let found: Vec<&str> = s
            .variants
            .get(*at)
            .map(|v| v.iter().map(String::as_str).collect())
            .unwrap_or_default();
        for n in names {
            if !found.contains(n) {
                missing.push(format!(
                    "registered `{n}` at `{at}`: no input or example selects it"
                ));
            }
        }
    }
    // every variant of every tagged section is selected by some case or docs example
    for (at, vs) in &s.variants {
        if !TAGS
            .iter()
            .any(|t| at.ends_with(&format!(".{t}")) || at == t)
        {
            continue;
        }
        for v in vs {
            if !s.used.get(at).map_or(false, |u| u.contains(v)) {
                missing.push(format!(
                    "`{at}` = `{v}`: no example in docs/input.md selects it"
                ));
            }
        }
    }
    assert!(missing.is_empty(), "{}", missing.join("\n"));
}

#[test]
fn keys_named_in_the_readmes_are_accepted() {
    let (s, _) = schema();
    let base: Value = serde_json::from_str(&read(BASE)).unwrap();
    let top: BTreeSet<&str> = base
        .as_object()
        .unwrap()
        .keys()
        .map(|k| k.as_str())
        .chain([
            "pair_overrides",
            "rolling",
            "neighbours",
            "threads",
            "coupling",
        ])
        .collect();
    let mut wrong = Vec::new();
    for file in ["README.md", "of-coupling/README.md", "docs/input.md"] {
        for sp in spans(&read(file)) {
            // `"key": value` or `key: value`
            let t = sp.trim();
            let unq = t.strip_prefix('"').unwrap_or(t);
            let name: String = unq
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let after = unq[name.len()..].trim_start_matches('"').trim_start();
            let member = after.starts_with(':') && !after.starts_with("::");
            if is_ident(&name) && member && !s.keys.contains(&name) {
                wrong.push(format!(
                    "{file}: `{sp}`: `{name}` is not a key of the input"
                ));
            }
            // a dotted path from a top-level section: `coupling.forces.fluid_velocity`
            let parts: Vec<&str> = t.split('.').collect();
            let file_name = [
                ".rs", ".md", ".csv", ".pvd", ".vtp", ".bin", ".json", ".png",
            ]
            .iter()
            .any(|e| t.ends_with(e));
            if parts.len() >= 2
                && !file_name
                && parts.iter().all(|p| is_ident(p))
                && top.contains(parts[0])
            {
                for p in &parts {
                    if !s.keys.contains(*p) && !TAGS.contains(p) {
                        wrong.push(format!("{file}: `{sp}`: `{p}` is not a key of the input"));
                    }
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The spin convention docs/input.md states, on its own walls example: the surface velocity
/// is `velocity` + (w axis) x (p - o), axis = a plane's normal or a cylinder's +axis.
#[test]
fn wall_spin_follows_the_documented_convention() {
    let base: Value = serde_json::from_str(&read(BASE)).unwrap();
    let (place, fragment) = examples("docs/input.md", true)
        .into_iter()
        .find(|(_, f)| {
            f.as_ref()
                .map_or(false, |v| v["walls"].to_string().contains("turntable"))
        })
        .expect("the walls example of docs/input.md (with its `turntable`)");
    let cfg = Config::parse(&merged(&base, &fragment.unwrap()).to_string(), &place).unwrap();
    let setup = foamdem::case::build::setup(&cfg).unwrap();
    let wall = |name: &str| {
        setup
            .walls
            .iter()
            .find(|w| w.name == name)
            .unwrap_or_else(|| panic!("{place}: no wall `{name}`"))
    };
    type V = nalgebra::Vector3<f64>;
    // (wall, point, expected surface velocity [m/s]): the turntable (normal +z, w = 2) turns
    // counterclockwise seen from above, the drum (axis z, w = -1.5) clockwise, the lid translates
    let cases = [
        ("turntable", V::new(0.01, 0.0, 0.0), V::new(0.0, 0.02, 0.0)),
        ("turntable", V::new(0.0, 0.01, 0.0), V::new(-0.02, 0.0, 0.0)),
        ("drum", V::new(0.011, 0.0, 0.05), V::new(0.0, -0.0165, 0.0)),
        ("lid", V::new(0.005, 0.0, 0.12), V::new(0.0, 0.0, -0.01)),
        ("shaft", V::new(0.002, 0.0, 0.05), V::new(0.0, 0.0, 0.0)),
    ];
    for (name, p, want) in cases {
        let got = wall(name).surface_velocity(&p);
        eprintln!("{name}: surface velocity at {p:?} = {got:?}, documented {want:?}");
        assert!(
            (got - want).norm() <= 1e-12,
            "{place}: wall `{name}` at {p:?}: surface velocity {got:?}, docs/input.md says {want:?}"
        );
    }
}
