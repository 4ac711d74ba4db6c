//! The force-model registry: every registered model parses by its name, has a file headed by
//! its equation, and is named by at least one test.

use foamdem::coupling::forces::{DragChoice, ForceKind, ForceModel, REGISTRY};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The leading `//!` lines of a source file.
fn module_doc(text: &str) -> Vec<&str> {
    text.lines()
        .take_while(|l| l.starts_with("//!"))
        .map(|l| l.trim_start_matches("//!").trim())
        .collect()
}

/// The bodies of the `#[test]` functions of every file in tests/ (from one `#[test]` to the
/// next).
fn test_bodies() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(root().join("tests")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|x| x == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            for body in text.split("#[test]").skip(1) {
                out.push((p.display().to_string(), body.to_string()));
            }
        }
    }
    out
}

#[test]
fn every_registered_model_has_its_equation_and_a_test() {
    let bodies = test_bodies();
    assert!(
        REGISTRY.len() >= 10,
        "registry has {} models",
        REGISTRY.len()
    );
    for m in REGISTRY {
        // the case's name parses to a model of that name and role
        let json = format!(r#"{{"model": "{}"}}"#, m.name);
        let parsed: ForceModel = serde_json::from_str(&json)
            .unwrap_or_else(|e| panic!("{}: does not parse: {e}", m.name));
        assert_eq!(parsed.name(), m.name);
        assert_eq!(
            matches!(parsed.kind(), ForceKind::Drag(_)),
            m.drag,
            "{}",
            m.name
        );

        // the file is headed by a doc comment with the model's force equation
        let text = std::fs::read_to_string(root().join(m.file))
            .unwrap_or_else(|e| panic!("{}: {}: {e}", m.name, m.file));
        let doc = module_doc(&text);
        assert!(!doc.is_empty(), "{}: {} has no module doc", m.name, m.file);
        let has_equation = doc.iter().any(|l| {
            let l = l.trim_start();
            ["f = ", "f_d = ", "f_Saffman = "]
                .iter()
                .any(|lhs| l.starts_with(lhs) || l.contains(&format!(": {lhs}")))
        });
        assert!(
            has_equation,
            "{}: the module doc of {} states no force equation (a line `f = ...` or `f_d = ...`)",
            m.name, m.file
        );

        // some test names it: the case name in quotes, or the module's functions
        let module = Path::new(m.file).file_stem().unwrap().to_str().unwrap();
        let quoted = format!("\"{}\"", m.name);
        let path = format!("{module}::");
        let named_by: Vec<&str> = bodies
            .iter()
            .filter(|(_, b)| b.contains(&quoted) || b.contains(&path))
            .map(|(f, _)| f.as_str())
            .collect();
        assert!(
            !named_by.is_empty(),
            "{}: no #[test] in tests/ names it ({quoted} or {path})",
            m.name
        );
    }
}

#[test]
fn drag_laws_are_the_drag_entries_of_the_registry() {
    let from_registry: Vec<&str> = REGISTRY.iter().filter(|m| m.drag).map(|m| m.name).collect();
    let from_enum: Vec<&str> = DragChoice::ALL.iter().map(|d| d.name()).collect();
    assert_eq!(from_registry, from_enum);
    // names are unique across the registry
    for (i, m) in REGISTRY.iter().enumerate() {
        assert!(
            REGISTRY[..i].iter().all(|o| o.name != m.name),
            "{} registered twice",
            m.name
        );
    }
}
