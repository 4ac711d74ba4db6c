//! The patch names of the case's field files (`0/U`, `0/p`, `0/p_rgh`, `0/alpha...`, every
//! file of `0/` with a `boundaryField`) against the mesh's `constant/polyMesh/boundary`, matched
//! as OpenFOAM matches them when it reads a field (v1912's GeometricBoundaryField::readField):
//!
//!   1. a key equal to the patch's name;
//!   2. a key equal to a group of the patch: its `inGroups`, and its own type for every type but
//!      the generic `patch` (OpenFOAM puts constraint patches and walls in their type's group);
//!   3. a quoted key, a regular expression matching the whole name (`".*"`, `"(inlet|outlet)"`);
//!   4. an `empty` patch needs no key (OpenFOAM gives it an empty field itself).
//!
//! A mesh patch left without an entry is refused by OpenFOAM at start-up ("Cannot find
//! patchField entry for ..."): an error here, naming the field file, the patch and the mesh's
//! patch list. A plain key matching no patch and no group is ignored by OpenFOAM, but it is
//! usually a typo: a warning. `#includeEtc "caseDicts/setConstraintTypes"` is understood (it
//! gives the constraint types' groups, OpenFOAM's etc/caseDicts/setConstraintTypes); any other
//! `#include...`, `$macro` or regular expression this check cannot read makes the file's
//! entries unknown: its missing-patch error is not given, and a line says so.

use super::strip_comments;
use anyhow::{bail, Result};
use std::path::Path;

/// A patch of the mesh's boundary file: name, type and groups (`inGroups`).
#[derive(Debug, Clone, PartialEq)]
pub struct MeshPatch {
    pub name: String,
    pub kind: String,
    pub groups: Vec<String>,
}

impl MeshPatch {
    /// Whether the field key `key` (a plain word) names a group of this patch.
    fn in_group(&self, key: &str) -> bool {
        self.groups.iter().any(|g| g == key) || (self.kind != "patch" && self.kind == key)
    }
}

/// The keys of a field file's `boundaryField`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FieldKeys {
    /// Plain keys (patch or group names).
    pub plain: Vec<String>,
    /// Quoted keys (regular expressions).
    pub patterns: Vec<String>,
    /// Keys given by `#includeEtc "caseDicts/setConstraintTypes"` (groups; never warned).
    pub constraint_groups: Vec<String>,
    /// What this check cannot expand (`#include "file"`, `$macro`): its entries are unknown.
    pub unknown: Vec<String>,
}

/// The groups `caseDicts/setConstraintTypes` gives an entry (OpenFOAM v1912's etc file).
const CONSTRAINT_TYPES: [&str; 12] = [
    "cyclic",
    "cyclicAMI",
    "cyclicACMI",
    "cyclicSlip",
    "empty",
    "nonuniformTransformCyclic",
    "processor",
    "processorCyclic",
    "symmetryPlane",
    "symmetry",
    "wedge",
    "internal",
];

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Quoted(String),
    Punct(char),
}

/// Words, quoted strings and the punctuation `{ } ; ( )` of a dictionary text (comments
/// removed by the caller).
fn tokens(text: &str) -> Vec<Tok> {
    let mut out = Vec::new();
    let mut chars = text.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_whitespace() {
            chars.next();
        } else if c == '"' {
            chars.next();
            let mut s = String::new();
            while let Some(c) = chars.next() {
                match c {
                    '"' => break,
                    '\\' => {
                        if let Some(n) = chars.next() {
                            s.push('\\');
                            s.push(n);
                        }
                    }
                    _ => s.push(c),
                }
            }
            out.push(Tok::Quoted(s));
        } else if "{};()".contains(c) {
            chars.next();
            out.push(Tok::Punct(c));
        } else {
            let mut s = String::new();
            while let Some(&c) = chars.peek() {
                if c.is_whitespace() || "{};()\"".contains(c) {
                    break;
                }
                s.push(c);
                chars.next();
            }
            out.push(Tok::Word(s));
        }
    }
    out
}

/// The index after the brace group opening at `toks[i]` (a `{` or `(`).
fn skip_group(toks: &[Tok], i: usize) -> usize {
    let mut depth = 0i32;
    let mut j = i;
    while j < toks.len() {
        match toks[j] {
            Tok::Punct('{' | '(') => depth += 1,
            Tok::Punct('}' | ')') => {
                depth -= 1;
                if depth == 0 {
                    return j + 1;
                }
            }
            _ => {}
        }
        j += 1;
    }
    j
}

/// The keys of the `boundaryField` of a field file's text; None when it has none (not a
/// field file: `0/uniform/time`, a dictionary).
pub fn field_keys(text: &str) -> Option<FieldKeys> {
    let toks = tokens(&strip_comments(text));
    // the top-level `boundaryField {`
    let mut i = 0;
    let mut start = None;
    while i < toks.len() {
        match &toks[i] {
            Tok::Word(w) if w == "boundaryField" && toks.get(i + 1) == Some(&Tok::Punct('{')) => {
                start = Some(i + 1);
                break;
            }
            Tok::Punct('{' | '(') => i = skip_group(&toks, i),
            _ => i += 1,
        }
    }
    let open = start?;
    let end = skip_group(&toks, open) - 1;
    let mut keys = FieldKeys::default();
    let mut i = open + 1;
    while i < end {
        match &toks[i] {
            Tok::Word(w) if w.starts_with('#') => {
                let arg = match toks.get(i + 1) {
                    Some(Tok::Quoted(s) | Tok::Word(s)) => s.clone(),
                    _ => String::new(),
                };
                if w == "#includeEtc"
                    && arg.trim_end_matches(".cfg") == "caseDicts/setConstraintTypes"
                {
                    keys.constraint_groups
                        .extend(CONSTRAINT_TYPES.iter().map(|s| s.to_string()));
                    i += 2;
                } else if w == "#remove" {
                    i = match toks.get(i + 1) {
                        Some(Tok::Punct('(')) => skip_group(&toks, i + 1),
                        _ => i + 2,
                    };
                } else {
                    keys.unknown.push(format!("{w} \"{arg}\""));
                    i += 2;
                }
            }
            Tok::Word(w) if w.starts_with('$') => {
                keys.unknown.push(w.clone());
                i += 1;
            }
            Tok::Word(k) | Tok::Quoted(k) => {
                let quoted = matches!(toks[i], Tok::Quoted(_));
                if toks.get(i + 1) == Some(&Tok::Punct('{')) {
                    if quoted {
                        keys.patterns.push(k.clone());
                    } else {
                        keys.plain.push(k.clone());
                    }
                    i = skip_group(&toks, i + 1);
                } else {
                    // a non-dictionary entry (`key value;`): not a patch field
                    while i < end && toks[i] != Tok::Punct(';') {
                        i = match toks[i] {
                            Tok::Punct('{' | '(') => skip_group(&toks, i),
                            _ => i + 1,
                        };
                    }
                    i += 1;
                }
            }
            _ => i += 1,
        }
    }
    Some(keys)
}

/// The patches of a `constant/polyMesh/boundary` text: `N ( name { type t; inGroups ...; } ... )`.
pub fn mesh_patches(text: &str) -> Vec<MeshPatch> {
    let toks = tokens(&strip_comments(text));
    let mut out = Vec::new();
    // the list: the first `(` at the top level (after FoamFile's dictionary)
    let mut i = 0;
    while i < toks.len() && toks[i] != Tok::Punct('(') {
        i = match toks[i] {
            Tok::Punct('{') => skip_group(&toks, i),
            _ => i + 1,
        };
    }
    let end = skip_group(&toks, i).saturating_sub(1);
    i += 1;
    while i < end {
        let (Tok::Word(name) | Tok::Quoted(name)) = &toks[i] else {
            i += 1;
            continue;
        };
        if toks.get(i + 1) != Some(&Tok::Punct('{')) {
            i += 1;
            continue;
        }
        let close = skip_group(&toks, i + 1) - 1;
        let body = &toks[i + 2..close];
        let mut p = MeshPatch {
            name: name.clone(),
            kind: String::new(),
            groups: Vec::new(),
        };
        let mut j = 0;
        while j < body.len() {
            match &body[j] {
                Tok::Word(k) if k == "type" => {
                    if let Some(Tok::Word(t)) = body.get(j + 1) {
                        p.kind = t.clone();
                    }
                    j += 2;
                }
                Tok::Word(k) if k == "inGroups" => {
                    // `inGroups List<word> 1(wall);` or `inGroups (wall);`
                    j += 1;
                    while j < body.len() && body[j] != Tok::Punct('(') && body[j] != Tok::Punct(';')
                    {
                        j += 1;
                    }
                    if body.get(j) == Some(&Tok::Punct('(')) {
                        j += 1;
                        while j < body.len() && body[j] != Tok::Punct(')') {
                            if let Tok::Word(g) | Tok::Quoted(g) = &body[j] {
                                p.groups.push(g.clone());
                            }
                            j += 1;
                        }
                    }
                }
                _ => j += 1,
            }
        }
        out.push(p);
        i = close + 1;
    }
    out
}

/// What one field file's keys give the mesh's patches: the error (missing patches, naming the
/// file, the patches and the mesh's list) and the lines to print (warnings, notes).
pub fn compare(
    field: &Path,
    keys: &FieldKeys,
    boundary: &Path,
    patches: &[MeshPatch],
) -> (Option<String>, Vec<String>) {
    let mut lines = Vec::new();
    let mut regexes = Vec::new();
    let mut unreadable = Vec::new();
    for p in &keys.patterns {
        match regex::Regex::new(&format!("^(?:{p})$")) {
            Ok(r) => regexes.push(r),
            Err(_) => unreadable.push(format!("\"{p}\"")),
        }
    }
    let list = patches
        .iter()
        .map(|p| format!("{} ({})", p.name, p.kind))
        .collect::<Vec<_>>()
        .join(", ");
    let has_entry = |p: &MeshPatch| {
        p.kind == "empty"
            || keys.plain.iter().any(|k| *k == p.name || p.in_group(k))
            || keys.constraint_groups.iter().any(|k| p.in_group(k))
            || regexes.iter().any(|r| r.is_match(&p.name))
    };
    let missing: Vec<&MeshPatch> = patches.iter().filter(|p| !has_entry(p)).collect();
    let unknown: Vec<String> = keys.unknown.iter().chain(&unreadable).cloned().collect();
    let error = if missing.is_empty() {
        None
    } else if !unknown.is_empty() {
        lines.push(format!(
            "coupling: {}: its boundaryField holds {}, which check does not expand: whether it \
             gives the mesh's patch{} {} an entry is left to OpenFOAM",
            field.display(),
            unknown.join(", "),
            if missing.len() > 1 { "es" } else { "" },
            missing
                .iter()
                .map(|p| format!("`{}`", p.name))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        None
    } else {
        Some(format!(
            "{}: no boundaryField entry for the mesh's patch{} {} ({} lists {list}): OpenFOAM \
             refuses the field at start-up (\"Cannot find patchField entry for {}\"): expected \
             an entry `{} {{ type ...; }}` (or a group or a quoted regular expression matching \
             it), or the patch renamed in the mesh",
            field.display(),
            if missing.len() > 1 { "es" } else { "" },
            missing
                .iter()
                .map(|p| format!("`{}`", p.name))
                .collect::<Vec<_>>()
                .join(", "),
            boundary.display(),
            missing[0].name,
            missing[0].name
        ))
    };
    for k in &keys.plain {
        if !patches.iter().any(|p| p.name == *k || p.in_group(k)) {
            lines.push(format!(
                "coupling: warning: {}: boundaryField entry `{k}` names no patch or group of the \
                 mesh ({} lists {list}): OpenFOAM ignores it; a typo?",
                field.display(),
                boundary.display()
            ));
        }
    }
    (error, lines)
}

/// Compares every field file of `case/0` with `case/constant/polyMesh/boundary`: the lines to
/// print, or one error listing every field file with a patch missing. Nothing without the
/// boundary file (no mesh yet, or only a decomposed one) or without `0/`.
pub fn check_fields(case: &Path) -> Result<Vec<String>> {
    let boundary = case.join("constant").join("polyMesh").join("boundary");
    let Ok(text) = std::fs::read_to_string(&boundary) else {
        return Ok(vec![format!(
            "coupling: {} not found: the field files' patches are not compared with the mesh's",
            boundary.display()
        )]);
    };
    let patches = mesh_patches(&text);
    let mut files: Vec<_> = std::fs::read_dir(case.join("0"))
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let (mut errors, mut lines, mut compared) = (Vec::new(), Vec::new(), Vec::new());
    for f in files {
        // a binary or compressed file is not a text field file
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue;
        };
        let Some(keys) = field_keys(&text) else {
            continue;
        };
        let (e, l) = compare(&f, &keys, &boundary, &patches);
        errors.extend(e);
        lines.extend(l);
        compared.push(
            f.file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .to_string(),
        );
    }
    if !errors.is_empty() {
        bail!("{}", errors.join("\n"));
    }
    if !compared.is_empty() {
        lines.insert(
            0,
            format!(
                "coupling: the patches of 0/{{{}}} match the mesh's {} patches",
                compared.join(","),
                patches.len()
            ),
        );
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDARY: &str = "FoamFile { version 2.0; class polyBoundaryMesh; }\n3\n(\n\
        walls { type wall; inGroups List<word> 1(wall); nFaces 4; startFace 10; }\n\
        left { type cyclic; inGroups 1(cyclic); nFaces 2; startFace 14; neighbourPatch right; }\n\
        frontAndBack { type empty; nFaces 8; startFace 16; }\n)\n";

    fn run(field: &str) -> (Option<String>, Vec<String>) {
        let keys = field_keys(field).unwrap();
        compare(
            Path::new("c/0/p"),
            &keys,
            Path::new("c/constant/polyMesh/boundary"),
            &mesh_patches(BOUNDARY),
        )
    }

    #[test]
    fn reads_the_boundary_file() {
        let p = mesh_patches(BOUNDARY);
        assert_eq!(p.len(), 3);
        assert_eq!(p[0].name, "walls");
        assert_eq!(p[1].kind, "cyclic");
        assert_eq!(p[1].groups, vec!["cyclic".to_string()]);
        assert_eq!(p[2].kind, "empty");
    }

    #[test]
    fn names_groups_patterns_and_empty_patches_match() {
        // plain names; the empty patch needs nothing
        let (e, l) = run("boundaryField { walls { type zeroGradient; } left { type cyclic; } }");
        assert_eq!((e, l.len()), (None, 0));
        // a group (the cyclic's type) and a pattern
        let (e, _) =
            run("boundaryField { \"wal.*\" { type zeroGradient; } cyclic { type cyclic; } }");
        assert_eq!(e, None);
        let (e, _) = run("boundaryField { \"(walls|left)\" { type zeroGradient; } }");
        assert_eq!(e, None);
        let (e, _) = run(
            "boundaryField { #includeEtc \"caseDicts/setConstraintTypes\"\n wall { type x; } }",
        );
        assert_eq!(e, None);
    }

    #[test]
    fn a_missing_patch_is_an_error_naming_file_patch_and_list() {
        let (e, _) = run("boundaryField { sides { type zeroGradient; } left { type cyclic; } }");
        let e = e.expect("an error");
        for n in [
            "c/0/p",
            "`walls`",
            "c/constant/polyMesh/boundary",
            "walls (wall), left (cyclic)",
        ] {
            assert!(e.contains(n), "no `{n}` in {e}");
        }
    }

    #[test]
    fn an_unknown_name_is_a_warning_and_an_include_is_skipped_honestly() {
        let (e, l) = run("boundaryField { \".*\" { type zeroGradient; } wals { type x; } }");
        assert_eq!(e, None);
        assert!(
            l.len() == 1 && l[0].contains("warning") && l[0].contains("`wals`"),
            "{l:?}"
        );
        let (e, l) = run("boundaryField { #include \"walls.inc\" left { type cyclic; } }");
        assert_eq!(e, None);
        assert!(
            l[0].contains("#include \"walls.inc\"") && l[0].contains("`walls`"),
            "{l:?}"
        );
        let (e, l) = run("boundaryField { $defaults left { type cyclic; } }");
        assert_eq!(e, None);
        assert!(l[0].contains("$defaults"), "{l:?}");
    }

    #[test]
    fn entries_outside_boundary_field_are_not_keys() {
        let k = field_keys(
            "FoamFile { object p; }\ndimensions [0 2 -2 0 0 0 0];\ninternalField uniform 0;\n\
             boundaryField\n{\n    // a comment { }\n    top { type fixedValue; value uniform (0 0 1); }\n    \
             \"(a|b)\" { type zeroGradient; }\n    default 1;\n}\n",
        )
        .unwrap();
        assert_eq!(k.plain, vec!["top".to_string()]);
        assert_eq!(k.patterns, vec!["(a|b)".to_string()]);
        assert!(field_keys("FoamFile { object time; } value 1;").is_none());
    }
}
