//! What `foamdem check` can compare between the DEM's input and the OpenFOAM case before any
//! run: OpenFOAM's `constant/couplingProperties` (`model`, `couplingTime`) against the DEM's
//! `coupling.forces.model_type` and `coupling.coupling_time`, controlDict's deltaT, constant/g
//! against `gravity`, the mesh as the DEM reads it. The handshake compares them again at run
//! time (see `link`, `driver`); this catches the mistake without starting MPI.

use crate::case::{CasePaths, Config, CouplingSpec};
use crate::coupling::forces::{ForcesConfig, ModelType};
use crate::coupling::mesh::FluidMesh;
use crate::dem::particles::V3;
use anyhow::{bail, Context, Result};
use std::path::Path;

pub mod patches;
pub mod periodic;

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
    let entries = top_level_entries(text);
    let mut out = CouplingProperties {
        model: entries.get("model").cloned(),
        coupling_time: None,
    };
    if let Some(v) = entries.get("couplingTime") {
        out.coupling_time = Some(v.parse().with_context(|| {
            format!(
                "{}: couplingTime {v}: expected a number (s)",
                file.display()
            )
        })?);
    }
    Ok(out)
}

/// The top-level `key value;` entries of an OpenFOAM dictionary text, value as written
/// (comments removed; entries inside sub-dictionaries such as FoamFile are skipped).
pub fn top_level_entries(text: &str) -> std::collections::BTreeMap<String, String> {
    let text = strip_comments(text);
    let mut out = std::collections::BTreeMap::new();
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
        if let Some((k, v)) = tail.split_once(char::is_whitespace) {
            out.insert(k.to_string(), v.trim().to_string());
        }
    }
    out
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

/// What `foamdem check` compares between a coupled case's DEM input and its OpenFOAM files
/// (what the handshake compares again at run time): `constant/couplingProperties` (model,
/// couplingTime) against the DEM's; `system/controlDict` deltaT dividing couplingTime;
/// `constant/g` against `gravity` and `hydrostatic_in_pressure`; the mesh read as the DEM side
/// reads it. Returns the lines to print, or an error naming both files and both values.
pub fn check_case(paths: &CasePaths, cfg: &Config, spec: &CouplingSpec) -> Result<Vec<String>> {
    let case = &paths.case_dir;
    let dem_file = &paths.json;
    let mut lines = Vec::new();
    let file = case.join("constant").join("couplingProperties");
    let Ok(text) = std::fs::read_to_string(&file) else {
        return Ok(vec![format!(
            "coupling: {} not found: the model type and coupling time are compared at the \
             handshake",
            file.display()
        )]);
    };
    let props = parse_coupling_properties(&text, &file)?;
    // demPimpleFoam refuses these together at its start; say it before the launch
    let entries = top_level_entries(&text);
    check_openfoam_entries(&entries, &file, case, spec)?;
    let on = |k: &str| {
        matches!(
            entries.get(k).map(String::as_str),
            Some("on" | "true" | "yes")
        )
    };
    if on("faceFluxVelocity") && on("dragVelocityFromFaces") {
        bail!(
            "{}: faceFluxVelocity on and dragVelocityFromFaces on: both give the drag the face \
             fluxes' interstitial velocity, together they apply abar/alpha twice: expected at \
             most one of them on",
            file.display()
        );
    }
    // the trilinear and kernel voidages give the drag its fluid velocity by their own weights (the driver
    // refuses these at the run too)
    if spec.voidage.gathers_with_weights() {
        if on("dragVelocityFromFaces") {
            bail!(
                "{}: dragVelocityFromFaces on with {}'s `coupling.voidage.model` \"{}\", \
                 whose weights give the drag its fluid velocity: expected dragVelocityFromFaces off",
                file.display(),
                dem_file.display(),
                spec.voidage.name()
            );
        }
        if spec.forces.fluid_velocity != crate::coupling::forces::FluidVelocity::Interpolated {
            bail!(
                "{}: `coupling.voidage.model` \"{}\" with `coupling.forces.fluid_velocity` \
                 \"cell\": expected \"interpolated\" (the fluid at the particle by the voidage's \
                 weights)",
                dem_file.display(),
                spec.voidage.name()
            );
        }
    }
    let mine = match spec.forces.model_type {
        ModelType::A => "A",
        ModelType::B => "B",
    };
    match props.model.as_deref() {
        // demPimpleFoam requires the entry; the function object would take A
        None => bail!(
            "{}: no `model` entry: expected `model {mine};` as the DEM's {} has \
             `coupling.forces.model_type` \"{mine}\"",
            file.display(),
            dem_file.display()
        ),
        Some(of) if of != mine => bail!(
            "model type mismatch: {} has `model {of};` but {} has \
             `coupling.forces.model_type` \"{mine}\": both sides must use the same formulation \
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
    let coupling_time = spec.coupling_time;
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
        // the function object's own rule: a fixed fluid step dividing the interval
        let control = case.join("system").join("controlDict");
        if let Ok(text) = std::fs::read_to_string(&control) {
            let e = top_level_entries(&text);
            if let Some(dt) = e.get("deltaT").and_then(|v| v.parse::<f64>().ok()) {
                let ratio = ct / dt;
                if ratio.round() < 1.0 || (ratio - ratio.round()).abs() > 1e-6 * ratio {
                    bail!(
                        "{}: couplingTime {ct} s is not a whole multiple of {} deltaT {dt} s \
                         (ratio {ratio}): expected deltaT = couplingTime / N for a whole N",
                        file.display(),
                        control.display()
                    );
                }
            }
            if matches!(
                e.get("adjustTimeStep").map(String::as_str),
                Some("yes" | "on" | "true")
            ) {
                bail!(
                    "{}: adjustTimeStep on: expected off in a coupled run (the fluid step must be \
                     fixed and divide couplingTime)",
                    control.display()
                );
            }
        }
    }
    // OpenFOAM's gravity: constant/g if present (demPimpleFoam's p then holds the hydrostatic
    // part), else none
    let g_file = case.join("constant").join("g");
    let of_g = match std::fs::read_to_string(&g_file) {
        Ok(text) => read_g(&text).with_context(|| format!("{}", g_file.display()))?,
        Err(_) => [0.0; 3],
    };
    if spec.mode == crate::coupling::resolved::CouplingMode::Resolved {
        check_same_gravity(
            &dem_file.display().to_string(),
            &of_g,
            &V3::from(cfg.gravity),
        )?;
    } else {
        check_gravity(
            &dem_file.display().to_string(),
            &of_g,
            &V3::from(cfg.gravity),
            &spec.forces,
        )?;
    }
    // the mesh as the DEM side reads it (a compressed or incomplete mesh fails here)
    if has_mesh(case) {
        let mesh = FluidMesh::read(case).with_context(|| {
            format!(
                "{}: the DEM side reads the mesh of the case {}",
                dem_file.display(),
                case.display()
            )
        })?;
        lines.push(format!(
            "coupling: mesh of {} cells on {} rank(s) read",
            mesh.n_cells(),
            mesh.n_ranks()
        ));
        // OpenFOAM refuses a field file without an entry for a patch of the mesh
        lines.extend(patches::check_fields(case)?);
        // the DEM's periodic axes against the mesh's cyclic patches (the run checks it again)
        lines.extend(periodic::check_axes(
            &mesh,
            &mesh_label(case),
            &dem_file.display().to_string(),
            cfg.domain.min,
            cfg.domain.max,
            cfg.domain.periodic,
            periodic::held_axes(cfg.templates.values().map(|t| &t.motion)),
        )?);
    }
    Ok(lines)
}

/// What the OpenFOAM side refuses at its start, refused by `check` (the coupled fuzz test
/// found each accepted by `check` and refused only once the job ran): couplingProperties'
/// required `couplingTime` and `rho` (positive numbers), `mode` (known, and the DEM's), the
/// switches (OpenFOAM's Switch words), `linkTimeout`/`linkStartTimeout` (as the DEM reads
/// them); controlDict's `writeInterval` (positive); and a `cyclic` patch of the mesh's
/// boundary file without its `neighbourPatch`.
fn check_openfoam_entries(
    entries: &std::collections::BTreeMap<String, String>,
    file: &Path,
    case: &Path,
    spec: &CouplingSpec,
) -> Result<()> {
    let f = file.display();
    for key in ["couplingTime", "rho"] {
        match entries.get(key) {
            None => bail!(
                "{f}: no `{key}` entry: expected {} (demPimpleFoam requires it)",
                if key == "rho" {
                    "the fluid density in kg/m^3, e.g. `rho 1000;`"
                } else {
                    "the fluid time between exchanges in s, e.g. `couplingTime 1e-4;`"
                }
            ),
            Some(v) => {
                if !v.parse::<f64>().is_ok_and(|x| x > 0.0 && x.is_finite()) {
                    bail!("{f}: {key} {v}: expected a positive number");
                }
            }
        }
    }
    if let Some(m) = entries.get("mode") {
        let of = match m.as_str() {
            "unresolved" => crate::coupling::resolved::CouplingMode::Unresolved,
            "resolved" => crate::coupling::resolved::CouplingMode::Resolved,
            _ => {
                bail!("{f}: mode {m}: expected unresolved (demPimpleFoam) or resolved (demIBFoam)")
            }
        };
        if of != spec.mode {
            bail!(
                "coupling mode mismatch: {f} has `mode {m};` but the DEM's `coupling.mode` is                  \"{}\": expected the same mode on both sides",
                spec.mode.name()
            );
        }
    }
    const SWITCH: [&str; 10] = [
        "on", "off", "yes", "no", "true", "false", "y", "n", "t", "f",
    ];
    for key in [
        "ddtAlpha",
        "explicitSource",
        "faceFluxVelocity",
        "dragVelocityFromFaces",
        "ddtAlphaParticleFlux",
    ] {
        if let Some(v) = entries.get(key) {
            if !SWITCH.contains(&v.as_str()) {
                bail!("{f}: {key} {v}: expected on or off");
            }
        }
    }
    // the link (and its timeouts) exist only in a build with MPI; a DEM-only build (bench-dem
    // builds one) runs no coupled case
    #[cfg(feature = "mpi")]
    crate::coupling::link::LinkTimeouts::from_case(case)?;
    let control = case.join("system").join("controlDict");
    if let Ok(text) = std::fs::read_to_string(&control) {
        if let Some(v) = top_level_entries(&text).get("writeInterval") {
            if !v.parse::<f64>().is_ok_and(|x| x > 0.0 && x.is_finite()) {
                bail!(
                    "{}: writeInterval {v}: expected a positive number",
                    control.display()
                );
            }
        }
    }
    let boundary = case.join("constant").join("polyMesh").join("boundary");
    if let Ok(text) = std::fs::read_to_string(&boundary) {
        // each patch `name { ... }` of the list: a cyclic one names its partner
        let text = strip_comments(&text);
        let mut rest = text.as_str();
        while let Some(open) = rest.find('{') {
            let name = rest[..open]
                .split_whitespace()
                .last()
                .unwrap_or("")
                .to_string();
            let Some(close) = rest[open..].find('}') else {
                break;
            };
            let body = &rest[open + 1..open + close];
            let typ = body
                .split(';')
                .find_map(|e| e.trim().strip_prefix("type").map(str::trim));
            if typ == Some("cyclic") && !body.contains("neighbourPatch") {
                bail!(
                    "{}: patch `{name}` has type cyclic but no neighbourPatch: expected                      `neighbourPatch <the other half>;` (or type wall/patch)",
                    boundary.display()
                );
            }
            rest = &rest[open + close + 1..];
        }
    }
    Ok(())
}

/// The boundary file(s) the mesh of `case` is read from, for messages.
pub fn mesh_label(case: &Path) -> String {
    if case
        .join("processor0")
        .join("constant")
        .join("polyMesh")
        .is_dir()
    {
        format!("{}/processor*/constant/polyMesh/boundary", case.display())
    } else {
        case.join("constant/polyMesh/boundary")
            .display()
            .to_string()
    }
}

/// Whether the case has an OpenFOAM mesh the DEM side can read (serial or decomposed).
fn has_mesh(case: &std::path::Path) -> bool {
    case.join("constant").join("polyMesh").is_dir()
        || case
            .join("processor0")
            .join("constant")
            .join("polyMesh")
            .is_dir()
}

/// `check`'s resolution figure and mode check: cells per particle diameter d/h (min, median,
/// max) over the particles inserted at t = 0 (`x`, `r`), each against the cell of its centre,
/// or, with none, over the templates' diameter range `d_range` against every cell; then the
/// refusal of the mode that cannot hold there (`resolved::resolution`). Nothing without a mesh.
pub fn check_resolution(
    paths: &CasePaths,
    spec: &CouplingSpec,
    x: &[V3],
    r: &[f64],
    d_range: Option<(f64, f64)>,
) -> Result<Vec<String>> {
    use crate::coupling::resolved::resolution::Resolution;
    let case = &paths.case_dir;
    if !has_mesh(case) {
        return Ok(vec![format!(
            "coupling: no mesh in {}: cells per particle diameter not checked (mode {})",
            case.display(),
            spec.mode.name()
        )]);
    }
    let mesh = FluidMesh::read(case)?;
    let res = if x.is_empty() {
        d_range.and_then(|(lo, hi)| Resolution::of_diameters(&mesh, lo, hi))
    } else {
        let loc = crate::coupling::locate::Locator::new(mesh);
        Resolution::of_particles(&loc, x, r)
    };
    let Some(res) = res else {
        return Ok(vec![
            "coupling: no particle in the mesh: cells per particle diameter not checked"
                .to_string(),
        ]);
    };
    let verdict = res.check_mode(spec.mode, &paths.json.display().to_string())?;
    Ok(vec![res.line(), verdict])
}

/// The `value (x y z)` of OpenFOAM's constant/g [m/s^2].
fn read_g(text: &str) -> Result<[f64; 3]> {
    let e = top_level_entries(text);
    let v = e
        .get("value")
        .ok_or_else(|| anyhow::anyhow!("no `value` entry: expected `value (gx gy gz);`"))?;
    let nums: Vec<f64> = v
        .trim_matches(|c| c == '(' || c == ')' || char::is_whitespace(c))
        .split_whitespace()
        .map(|w| w.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| anyhow::anyhow!("value {v}: expected `(gx gy gz)` in m/s^2"))?;
    let g: [f64; 3] = nums
        .try_into()
        .map_err(|_| anyhow::anyhow!("value {v}: expected three numbers"))?;
    Ok(g)
}

/// OpenFOAM's pressure holds the hydrostatic part exactly when it has `constant/g`; the DEM's
/// force set must agree (`hydrostatic_in_pressure`: unset, it follows `constant/g`; set, it
/// must match it; model A then takes `buoyancy` exactly when p excludes that part), and both
/// sides must use the same gravity.
pub fn check_gravity(file: &str, of_g: &[f64; 3], dem_g: &V3, forces: &ForcesConfig) -> Result<()> {
    check_same_gravity(file, of_g, dem_g)?;
    let g = V3::new(of_g[0], of_g[1], of_g[2]);
    let of_has_g = g.norm() > 0.0;

    let of_says = if of_has_g {
        "constant/g present"
    } else {
        "no constant/g"
    };
    match forces.hydrostatic_in_pressure {
        Some(h) if h != of_has_g => bail!(
            "{file}: at `coupling.forces.hydrostatic_in_pressure`: {h}, but OpenFOAM's p {} the hydrostatic part ({of_says}): expected {} (or leave the key out: it follows constant/g)",
            if of_has_g { "includes" } else { "excludes" },
            if of_has_g { "true (and no buoyancy force)" } else { "false, with a buoyancy force" }
        ),
        Some(h) => forces.check_buoyancy(h, ""),
        None => forces.check_buoyancy(
            of_has_g,
            &format!(" (unset: taken from the case, {of_says})"),
        ),
    }
    .with_context(|| format!("{file}: at `coupling.forces`"))
}

/// The DEM's gravity equals OpenFOAM's constant/g where that file exists (the resolved
/// mode's whole check: it has no force models).
pub fn check_same_gravity(file: &str, of_g: &[f64; 3], dem_g: &V3) -> Result<()> {
    let g = V3::new(of_g[0], of_g[1], of_g[2]);
    if g.norm() > 0.0 && (g - dem_g).norm() > 1e-9 * dem_g.norm().max(1.0) {
        bail!(
            "{file}: at `gravity`: {:?} but OpenFOAM's constant/g is {:?}: expected the same gravity on both sides",
            dem_g.as_slice(),
            of_g
        );
    }
    Ok(())
}

/// The coupled run ends at OpenFOAM's endTime: the span OpenFOAM runs (`of_start` to
/// `of_end`, from `control_dict`) must equal the DEM's (its time now, `dem_now`, which is a
/// restart's time on a resume, to `end_time` `dem_end` of `dem_file`) within half a DEM step
/// `dem_dt`. The error names both files, both spans and the end_time that would agree.
pub fn compare_spans(
    of_start: f64,
    of_end: f64,
    control_dict: &Path,
    dem_now: f64,
    dem_end: f64,
    dem_file: &Path,
    dem_dt: f64,
) -> Result<()> {
    if ((dem_end - dem_now) - (of_end - of_start)).abs() > 0.5 * dem_dt {
        bail!(
            "end time mismatch: OpenFOAM runs from t = {of_start} s (its startFrom, startTime) \
             to endTime {of_end} s ({}), {:.9} s; the DEM from t = {dem_now} s to end_time {dem_end} s ({}), {:.9} s: \
             the coupled run follows OpenFOAM's endTime, so the two spans must be equal; set \
             end_time to {} s",
            control_dict.display(),
            of_end - of_start,
            dem_file.display(),
            dem_end - dem_now,
            dem_now + (of_end - of_start)
        );
    }
    Ok(())
}

/// OpenFOAM's start and end times from `case/system/controlDict` (`startFrom` startTime,
/// firstTime or latestTime, the latter two from the case's time folders, or processor0's
/// when decomposed), for [`compare_spans`] before any run.
pub fn openfoam_span(case: &Path) -> Result<(f64, f64)> {
    let file = case.join("system").join("controlDict");
    let text = std::fs::read_to_string(&file)
        .with_context(|| format!("{}: cannot read", file.display()))?;
    let text = strip_comments(&text);
    let mut depth = 0usize;
    let mut entries = std::collections::HashMap::new();
    for stmt in split_statements(&text) {
        let s = stmt.trim();
        let tail = s.rsplit(['{', '}']).next().unwrap_or("").trim().to_string();
        depth = (depth + s.matches('{').count()).saturating_sub(s.matches('}').count());
        let mut w = tail.split_whitespace();
        if let (0, Some(k), Some(v)) = (depth, w.next(), w.next()) {
            entries
                .entry(k.to_string())
                .or_insert_with(|| v.to_string());
        }
    }
    let number = |k: &str| -> Result<f64> {
        let v = entries
            .get(k)
            .ok_or_else(|| anyhow::anyhow!("{}: no `{k}` entry", file.display()))?;
        v.parse()
            .with_context(|| format!("{}: {k} {v}: expected a number (s)", file.display()))
    };
    let end = number("endTime")?;
    let times = || -> Vec<f64> {
        let dir = if case.join("processor0").is_dir() {
            case.join("processor0")
        } else {
            case.to_path_buf()
        };
        std::fs::read_dir(dir)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter(|e| e.path().is_dir())
                    .filter_map(|e| e.file_name().to_str()?.parse::<f64>().ok())
                    .collect()
            })
            .unwrap_or_default()
    };
    let start = match entries.get("startFrom").map(String::as_str) {
        Some("latestTime") => times().into_iter().fold(f64::NEG_INFINITY, f64::max),
        Some("firstTime") => times().into_iter().fold(f64::INFINITY, f64::min),
        _ => number("startTime")?,
    };
    if !start.is_finite() {
        bail!("{}: startFrom finds no time folder", file.display());
    }
    Ok((start, end))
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
    #[test]
    fn spans_must_agree_within_half_a_step() {
        let (cd, dj) = (
            Path::new("case/system/controlDict"),
            Path::new("case/DEM/dem.json"),
        );
        // a DEM resumed from a bed settled at 0.3 s beside a fluid from 0 to 1.2 s
        compare_spans(0.0, 1.2, cd, 0.3, 1.5, dj, 1e-5).unwrap();
        compare_spans(0.0, 1.2, cd, 0.3, 1.5 + 0.4e-5, dj, 1e-5).unwrap();
        let e = compare_spans(0.0, 1.2, cd, 0.3, 1.4, dj, 1e-5).unwrap_err();
        let m = format!("{e}");
        for n in [
            "end time mismatch",
            "case/system/controlDict",
            "case/DEM/dem.json",
            "set end_time to 1.5 s",
        ] {
            assert!(m.contains(n), "no `{n}` in {m}");
        }
    }

    #[test]
    fn openfoam_span_reads_start_and_end_and_the_latest_time_folder() {
        let dir = std::env::temp_dir().join(format!("foamdem-span-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("system")).unwrap();
        for t in ["0", "0.05", "0.1"] {
            std::fs::create_dir_all(dir.join(t)).unwrap();
        }
        let cd = "FoamFile { version 2.0; object controlDict; }\nstartFrom startTime; // x\n\
                  startTime 0;\nendTime 0.15;\nfunctions { f { endTime 9; } }\n";
        std::fs::write(dir.join("system/controlDict"), cd).unwrap();
        assert_eq!(openfoam_span(&dir).unwrap(), (0.0, 0.15));
        std::fs::write(
            dir.join("system/controlDict"),
            cd.replace("startTime;", "latestTime;"),
        )
        .unwrap();
        assert_eq!(openfoam_span(&dir).unwrap(), (0.1, 0.15));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
