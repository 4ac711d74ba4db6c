//! What `foamdem check` can compare between the DEM's input and the OpenFOAM case before any
//! run: OpenFOAM's `constant/couplingProperties` (`model`, `couplingTime`) against the DEM's
//! `coupling.forces.modelType` and `coupling.coupling_time`. The handshake compares them again
//! at run time (see `link`); this catches the mistake without starting MPI.

use crate::coupling::forces::ModelType;
use anyhow::{bail, Context, Result};
use std::path::Path;

/// The top-level `key value;` entries of an OpenFOAM dictionary that `check` reads.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CouplingProperties {
    /// `model` (A or B), if present.
    pub model: Option<String>,
    /// `couplingTime` [s], if present.
    pub coupling_time: Option<f64>,
}

/// Reads the top-level entries `model` and `couplingTime` of an OpenFOAM dictionary text
/// (comments removed; entries inside sub-dictionaries such as FoamFile are skipped).
pub fn parse_coupling_properties(text: &str, file: &Path) -> Result<CouplingProperties> {
    let text = strip_comments(text);
    let mut out = CouplingProperties::default();
    let mut depth = 0usize;
    for stmt in split_statements(&text) {
        let s = stmt.trim();
        let opens = s.matches('{').count();
        let closes = s.matches('}').count();
        // a statement after the last brace of its text is at the depth reached there
        let tail = s.rsplit(['{', '}']).next().unwrap_or("").trim();
        depth = (depth + opens).saturating_sub(closes);
        if depth != 0 {
            continue;
        }
        let mut words = tail.split_whitespace();
        match (words.next(), words.next()) {
            (Some("model"), Some(v)) => out.model = Some(v.to_string()),
            (Some("couplingTime"), Some(v)) => {
                out.coupling_time = Some(v.parse().with_context(|| {
                    format!(
                        "{}: couplingTime {v}: expected a number (s)",
                        file.display()
                    )
                })?)
            }
            _ => {}
        }
    }
    Ok(out)
}

fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.find('\n').map_or("", |i| &r[i..]);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.find("*/").map_or("", |i| &r[i + 2..]);
        } else {
            let c = rest.chars().next().unwrap();
            out.push(c);
            rest = &rest[c.len_utf8()..];
        }
    }
    out
}

/// Splits at `;` and at braces, keeping the braces with the text before them.
fn split_statements(text: &str) -> Vec<String> {
    let mut v = Vec::new();
    let mut cur = String::new();
    for c in text.chars() {
        cur.push(c);
        if c == ';' || c == '{' || c == '}' {
            v.push(std::mem::take(&mut cur).trim_end_matches(';').to_string());
        }
    }
    v.push(cur);
    v
}

/// Compares `case/constant/couplingProperties` with the DEM's settings; returns the lines to
/// print, or an error naming both files and both values.
pub fn check_case(
    case: &Path,
    dem_file: &Path,
    model_type: ModelType,
    coupling_time: f64,
) -> Result<Vec<String>> {
    let file = case.join("constant").join("couplingProperties");
    let Ok(text) = std::fs::read_to_string(&file) else {
        return Ok(vec![format!(
            "coupling: {} not found: the model type and coupling time are compared at the \
             handshake",
            file.display()
        )]);
    };
    let props = parse_coupling_properties(&text, &file)?;
    let mine = match model_type {
        ModelType::A => "A",
        ModelType::B => "B",
    };
    let mut lines = Vec::new();
    match props.model.as_deref() {
        // demPimpleFoam requires the entry; the function object would take A
        None => bail!(
            "{}: no `model` entry: expected `model {mine};` as the DEM's {} has \
             `coupling.forces.modelType` \"{mine}\"",
            file.display(),
            dem_file.display()
        ),
        Some(of) if of != mine => bail!(
            "model type mismatch: {} has `model {of};` but {} has \
             `coupling.forces.modelType` \"{mine}\": both sides must use the same formulation \
             (A: the fluid carries -alpha grad p and the particles get the pressure-gradient \
             force; B: the fluid carries -grad p), else the pressure gradient is counted twice \
             or not at all",
            file.display(),
            dem_file.display()
        ),
        Some(_) => lines.push(format!(
            "coupling: model {mine} in {} and {}",
            dem_file.display(),
            file.display()
        )),
    }
    if let Some(ct) = props.coupling_time {
        let rel = (ct - coupling_time).abs() / ct.abs().max(1e-300);
        if !(rel <= 1e-9) {
            bail!(
                "coupling interval mismatch: {} has couplingTime {ct} s but {} has \
                 `coupling.coupling_time` {coupling_time} s: expected the same interval",
                file.display(),
                dem_file.display()
            );
        }
        lines.push(format!("coupling: interval {ct:e} s on both sides"));
    }
    Ok(lines)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_top_level_entries_only() {
        let text = "FoamFile\n{\n    version 2.0;\n    model X;\n}\n// model C;\n/* model D; */\n\
                    model           B;      // comment\ncouplingTime    1e-4;\nsub { model E; }\n";
        let p = parse_coupling_properties(text, Path::new("cp")).unwrap();
        assert_eq!(p.model.as_deref(), Some("B"));
        assert_eq!(p.coupling_time, Some(1e-4));
    }
}
