//! The case schema: the input `DEM/dem.json` as one `Config` aggregating each model's spec
//! (each spec type lives beside its model in `dem/` or `coupling/` and is re-exported here),
//! validated once here (cross-field checks: names that must exist, regions inside the
//! domain, coupling against dt), then turned into the DEM's objects (`build`). SI units,
//! unknown fields rejected, every error naming the file, the JSON path of the field, the bad
//! value and what was expected.
//!
//! May import: `dem`, `coupling` (their spec types); nothing in `dem` imports this module.

pub mod advice;
pub mod build;
pub mod preflight;

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use crate::dem::contact::{ContactSpec, HertzMindlinSpec, HookeSpec, RollingSpec};
pub use crate::dem::insertion::{
    region_bounds, Distribution, Insertion, Region, SizeSpec, TemplateSpec as Template,
};
pub use crate::dem::materials::{Material, PairOverride};
pub use crate::dem::neighbours::NeighbourSpec;
use crate::dem::spec::{join_path, split_marked_path};
pub use crate::dem::spec::{non_negative, positive, restitution, Axis, Vec3};
pub use crate::dem::walls::{CylinderSide, CylinderSpec, PlaneSpec, WallSpec};

/// The whole DEM input.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    pub domain: Domain,
    pub materials: BTreeMap<String, Material>,
    /// Restitution/friction for particular material pairs, overriding the pair's mixing rule.
    #[serde(default)]
    pub pair_overrides: Vec<PairOverride>,
    pub templates: BTreeMap<String, Template>,
    #[serde(default)]
    pub insertion: Vec<Insertion>,
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    pub contact: ContactSpec,
    #[serde(default)]
    pub rolling: Option<RollingSpec>,
    #[serde(default = "default_gravity")]
    pub gravity: Vec3,
    /// DEM time step [s].
    pub dt: f64,
    /// Simulated end time [s].
    pub end_time: f64,
    /// Accept a time step above 0.5 Rayleigh times (otherwise `run` refuses it).
    #[serde(default)]
    pub accept_large_dt: bool,
    /// Highest impact speed expected [m/s], for the Hertz contact-time check. Default: free fall
    /// over the domain height plus the largest insertion speed.
    #[serde(default)]
    pub max_impact_speed: Option<f64>,
    #[serde(default)]
    pub neighbours: NeighbourSpec,
    #[serde(default)]
    pub output: OutputSpec,
    #[serde(default)]
    pub restart: RestartSpec,
    /// Worker threads for the force and integration loops (default: all cores).
    #[serde(default)]
    pub threads: Option<usize>,
    /// Coupling to OpenFOAM; without it the case runs DEM alone.
    #[serde(default)]
    pub coupling: Option<CouplingSpec>,
    /// Limits of the run-time guards (accepted overlap, lost-particle fraction).
    #[serde(default)]
    pub guards: crate::dem::guards::GuardSpec,
    /// An analytic air flow for a DEM-only run (dust studies; `coupling/analytic.rs`).
    #[serde(default)]
    pub fluid: Option<crate::coupling::analytic::AnalyticSpec>,
    /// Named openings particles leave the run through (`dem/openings.rs`).
    #[serde(default)]
    pub openings: Vec<crate::dem::openings::OpeningSpec>,
    /// The case folder (set by `load`; empty: the working directory), where relative input
    /// files (mesh walls' STL files) are found.
    #[serde(skip)]
    pub case_dir: PathBuf,
}

/// The `coupling` section: how particles and fluid exchange.
#[derive(Debug, Clone, Deserialize)]
#[serde(try_from = "CouplingSpecText")]
pub struct CouplingSpec {
    /// Simulated time between exchanges [s]; equals OpenFOAM's couplingTime.
    pub coupling_time: f64,
    /// `unresolved` (default: cells of several diameters, drag from a correlation) or
    /// `resolved` (cells much smaller than the particles, the flow around each resolved).
    pub mode: crate::coupling::resolved::CouplingMode,
    /// Required in the unresolved mode. The resolved mode has none (its solid fraction is
    /// the exact coverage): the case must leave it out, and this holds `centre`, never used.
    pub voidage: crate::coupling::voidage::VoidageModel,
    /// Required in the unresolved mode. The resolved mode has none (the force is the
    /// momentum-exchange integral of the resolved flow, buoyancy added): the case must leave
    /// it out, and this holds `resolved_placeholder_forces`, never applied.
    pub forces: crate::coupling::forces::ForcesConfig,
    pub averaging: crate::coupling::averaging::AveragingConfig,
}

/// The `coupling` section as written, before the mode decides what it must hold.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CouplingSpecText {
    coupling_time: f64,
    #[serde(default)]
    mode: crate::coupling::resolved::CouplingMode,
    #[serde(default)]
    voidage: Option<crate::coupling::voidage::VoidageModel>,
    #[serde(default)]
    forces: Option<crate::coupling::forces::ForcesConfig>,
    #[serde(default)]
    averaging: crate::coupling::averaging::AveragingConfig,
}

/// What the driver builds in the resolved mode in place of the force set it does not use:
/// model A (the handshake compares OpenFOAM's couplingProperties `model`) and the forces model
/// A requires (a drag law, the pressure gradient, the viscous stress, buoyancy), so that it is a
/// valid set.
fn resolved_placeholder_forces() -> crate::coupling::forces::ForcesConfig {
    crate::coupling::forces::ForcesConfig {
        model_type: crate::coupling::forces::ModelType::A,
        forces: serde_json::from_str(
            r#"[{"model": "DiFelice"}, {"model": "pressureGradient"},
                {"model": "viscousStress"}, {"model": "buoyancy"}]"#,
        )
        .expect("the placeholder force list parses"),
        fluid_velocity: Default::default(),
        hydrostatic_in_pressure: None,
    }
}

impl TryFrom<CouplingSpecText> for CouplingSpec {
    type Error = String;

    fn try_from(t: CouplingSpecText) -> std::result::Result<Self, String> {
        use crate::coupling::resolved::CouplingMode;
        let (voidage, forces) = match t.mode {
            CouplingMode::Unresolved => (
                t.voidage.ok_or(
                    "missing field `voidage`: the unresolved mode needs a voidage model \
                        (e.g. {\"model\": \"divided\"})",
                )?,
                t.forces.ok_or(
                    "missing field `forces`: the unresolved mode needs the fluid forces (a \
                        drag law at least)",
                )?,
            ),
            CouplingMode::Resolved => {
                if t.voidage.is_some() {
                    return Err("`voidage` given with `mode` \"resolved\": the resolved \
                        mode's solid fraction is each sphere's exact coverage of the cells, no \
                        voidage model is used: remove `voidage`"
                        .into());
                }
                if t.forces.is_some() {
                    return Err(
                        "`forces` given with `mode` \"resolved\": the resolved mode's \
                        force is the momentum-exchange integral of the resolved flow (buoyancy \
                        added), no drag law or force model is used: remove `forces`"
                            .into(),
                    );
                }
                let centre = serde_json::from_str(r#"{"model": "centre"}"#)
                    .expect("the placeholder voidage parses");
                (centre, resolved_placeholder_forces())
            }
        };
        Ok(CouplingSpec {
            coupling_time: t.coupling_time,
            mode: t.mode,
            voidage,
            forces,
            averaging: t.averaging,
        })
    }
}

/// The largest accepted |gravity| [m/s^2] (see `validate`).
const MAX_GRAVITY: f64 = 1e4;

/// A Coulomb friction coefficient in [0, 10]: measured sliding friction of solids lies below
/// about 1.5 (clean metals in vacuum reach a few); above 10 the Coulomb limit is never reached.
fn friction(path: &str, mu: f64) -> Result<()> {
    if (0.0..=10.0).contains(&mu) {
        Ok(())
    } else {
        bail!(
            "at `{path}`: {mu}: expected a Coulomb friction coefficient in [0, 10] (measured \
             values lie below about 1.5; above 10 the sliding limit is never reached)"
        )
    }
}

/// A rolling friction coefficient in [0, 1]: negative values inject energy; the resisting
/// torque mu_r R F_n above R F_n would exceed what tips a sphere over a step of its radius.
fn rolling_friction(path: &str, mu: f64) -> Result<()> {
    if (0.0..=1.0).contains(&mu) {
        Ok(())
    } else {
        bail!(
            "at `{path}`: {mu}: expected a rolling friction coefficient in [0, 1] (a negative \
             one injects energy; measured values lie below about 0.3)"
        )
    }
}

/// The least and largest signed distance from a plane wall of the corners of the box
/// [lo, hi] (positive on the particles' side) [m].
fn plane_extent(pl: &PlaneSpec, lo: Vec3, hi: Vec3) -> (f64, f64) {
    let n = pl.normal;
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    let mut ext = (f64::INFINITY, f64::NEG_INFINITY);
    for c in 0..8 {
        let x = [0, 1, 2].map(|k| if c >> k & 1 == 0 { lo[k] } else { hi[k] });
        let d = (0..3).map(|k| (x[k] - pl.point[k]) * n[k]).sum::<f64>() / len;
        ext = (ext.0.min(d), ext.1.max(d));
    }
    ext
}

/// Axis-aligned bounds of a cylinder wall.
fn cylinder_bounds(c: &CylinderSpec) -> (Vec3, Vec3) {
    region_bounds(&Region::Cylinder {
        axis: c.axis,
        centre: c.centre,
        radius: c.radius,
        min: c.min,
        max: c.max,
    })
}

/// An insertion's template name and region (a stream's: the box of its face and the slab
/// behind it, for time step dt and largest radius r_max).
fn insertion_parts(ins: &Insertion, dt: f64, r_max: f64) -> (&str, Region) {
    let (template, region) = match ins {
        Insertion::Stream(s) => {
            let Ok(face) = crate::dem::insertion::stream::FaceGeom::of(&s.face, "") else {
                // (a bad face is refused by `validate` first)
                return (
                    &s.template,
                    Region::Box {
                        min: [0.0; 3],
                        max: [0.0; 3],
                    },
                );
            };
            let (min, max) = s.slab_bounds(&face, r_max, dt);
            return (&s.template, Region::Box { min, max });
        }
        Insertion::Pack {
            template, region, ..
        }
        | Insertion::Lattice {
            template, region, ..
        }
        | Insertion::Rate {
            template, region, ..
        } => (template, region),
    };
    (template, region.clone())
}

fn default_gravity() -> Vec3 {
    [0.0, 0.0, -9.81]
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    pub min: Vec3,
    pub max: Vec3,
    #[serde(default)]
    pub periodic: [bool; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Simulated time between VTK outputs [s]; none: no VTK output.
    #[serde(default)]
    pub interval: Option<f64>,
    /// Folder for VTK output, relative to the case folder.
    #[serde(default = "default_vtk_dir")]
    pub dir: String,
    /// Wall-clock seconds between progress lines when not on a terminal.
    #[serde(default = "default_progress")]
    pub progress_seconds: f64,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            interval: None,
            dir: default_vtk_dir(),
            progress_seconds: default_progress(),
        }
    }
}

fn default_vtk_dir() -> String {
    "VTK".into()
}
fn default_progress() -> f64 {
    10.0
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RestartSpec {
    /// Simulated time between restart files [s].
    #[serde(default)]
    pub interval: Option<f64>,
    /// Folder for restart files, relative to the case folder.
    #[serde(default)]
    pub dir: Option<String>,
    /// Resume from this restart file (relative to the case folder).
    #[serde(default)]
    pub from: Option<String>,
    /// Identity fields that may differ from the run that wrote `from` (a field or a prefix,
    /// e.g. `material_pairs`); see `io::restart` for the rule.
    #[serde(default)]
    pub accept_changes: Vec<String>,
}

/// The camelCase keys of earlier versions and their snake_case names.
pub const RENAMED_KEYS: &[(&str, &str)] = &[
    ("alphaMin", "alpha_min"),
    ("pointsPerDiameter", "points_per_diameter"),
    ("modelType", "model_type"),
    ("hydrostaticInPressure", "hydrostatic_in_pressure"),
    ("fluidVelocity", "fluid_velocity"),
    ("kslMax", "ksl_max"),
    ("Cvm", "cvm"),
];

/// The renamed key an "unknown field `x`" error is about, if it is one.
fn renamed_key(msg: &str) -> Option<(&'static str, &'static str)> {
    let rest = msg.strip_prefix("unknown field `")?;
    let key = &rest[..rest.find('`')?];
    RENAMED_KEYS.iter().copied().find(|(old, _)| *old == key)
}

/// Where a case lives: the case folder (for relative outputs) and the JSON file.
#[derive(Debug, Clone)]
pub struct CasePaths {
    pub case_dir: PathBuf,
    pub json: PathBuf,
}

impl CasePaths {
    /// `arg` is a case folder holding `DEM/dem.json`, or the JSON file itself.
    pub fn resolve(arg: &Path) -> Result<CasePaths> {
        if arg.is_dir() {
            let json = arg.join("DEM").join("dem.json");
            if !json.is_file() {
                bail!("{}: no DEM/dem.json in this case folder", arg.display());
            }
            Ok(CasePaths {
                case_dir: arg.to_path_buf(),
                json,
            })
        } else if arg.is_file() {
            let parent = arg.parent().unwrap_or(Path::new("."));
            // A file inside DEM/ belongs to the case one level up.
            let case_dir = if parent.file_name().map(|n| n == "DEM").unwrap_or(false) {
                parent.parent().unwrap_or(Path::new(".")).to_path_buf()
            } else {
                parent.to_path_buf()
            };
            Ok(CasePaths {
                case_dir,
                json: arg.to_path_buf(),
            })
        } else {
            bail!("{}: no such case folder or file", arg.display())
        }
    }
}

impl Config {
    /// Reads and validates a DEM input file.
    pub fn load(path: &Path) -> Result<Config> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read the DEM input", path.display()))?;
        let case_dir = CasePaths::resolve(path)?.case_dir;
        let mut cfg = Self::parse_in(&text, &path.display().to_string(), Some(&case_dir))?;
        cfg.case_dir = case_dir;
        Ok(cfg)
    }

    /// Parses and validates; `origin` names the file in error messages. Files the input names
    /// (an STL face) need the case folder: [`Config::parse_in`].
    pub fn parse(text: &str, origin: &str) -> Result<Config> {
        Self::parse_in(text, origin, None)
    }

    /// Parses, reads the files the input names relative to `case_dir` (STL faces of streams
    /// and openings; mesh walls are read when the walls are built), and validates.
    pub fn parse_in(text: &str, origin: &str, case_dir: Option<&Path>) -> Result<Config> {
        // a UTF-8 byte-order mark (some Windows editors write one) is not JSON, but harmless
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let de = &mut serde_json::Deserializer::from_str(text);
        let cfg: Config = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
            let msg = e.inner().to_string();
            // errors below a tagged object (`{"type": ...}`) carry the rest of their path
            let (below, msg) = split_marked_path(&msg);
            let path = join_path(&e.path().to_string(), below);
            let path = if path.is_empty() { ".".into() } else { path };
            match renamed_key(msg) {
                Some((old, new)) => anyhow!(
                    "{origin}: at `{path}`: `{old}` is now `{new}` (the DEM input's keys are snake_case)"
                ),
                None => anyhow!("{origin}: at `{path}`: {msg}"),
            }
        })?;
        // what follows the object (a second object, a stray brace) would be silently ignored
        de.end().map_err(|e| {
            anyhow!(
                "{origin}: text after the JSON object at line {} column {}: expected the file to end after the object's closing `}}`",
                e.line(),
                e.column()
            )
        })?;
        let mut cfg = cfg;
        cfg.resolve_files(case_dir)
            .map_err(|e| anyhow!("{origin}: {e}"))?;
        cfg.validate().map_err(|e| anyhow!("{origin}: {e}"))?;
        Ok(cfg)
    }

    /// Reads the STL faces of streams and openings (relative to `case_dir`).
    fn resolve_files(&mut self, case_dir: Option<&Path>) -> Result<()> {
        let faces = self
            .insertion
            .iter_mut()
            .enumerate()
            .filter_map(|(i, ins)| match ins {
                Insertion::Stream(s) => Some((format!("insertion[{i}].face"), &mut s.face)),
                _ => None,
            })
            .chain(
                self.openings
                    .iter_mut()
                    .enumerate()
                    .map(|(i, o)| (format!("openings[{i}].face"), &mut o.face)),
            );
        for (path, face) in faces {
            if let crate::dem::insertion::Face::Stl { file, .. } = face {
                let Some(dir) = case_dir else {
                    bail!("at `{path}.file`: \"{file}\": an STL face is read relative to the case folder, and this input has none (read it from a file)");
                };
                face.resolve(dir, &path)?;
            }
        }
        Ok(())
    }

    /// Physical checks serde cannot do. Errors read `at `path`: value ...: expected ...`.
    pub fn validate(&self) -> Result<()> {
        let d = &self.domain;
        for k in 0..3 {
            if !(d.max[k] > d.min[k]) {
                bail!(
                    "at `domain`: max[{k}] = {} is not above min[{k}] = {}: expected a box with positive extent",
                    d.max[k],
                    d.min[k]
                );
            }
        }
        self.guards.validate("guards")?;
        crate::dem::openings::validate(&self.openings, self.domain.min, self.domain.max)?;
        if self.materials.is_empty() {
            bail!("at `materials`: empty: expected at least one material");
        }
        for (name, m) in &self.materials {
            let p = format!("materials.{name}");
            positive(&format!("{p}.youngs_modulus"), m.youngs_modulus)?;
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                bail!(
                    "at `{p}.poisson_ratio`: {}: expected a value in (-1, 0.5)",
                    m.poisson_ratio
                );
            }
            restitution(&format!("{p}.restitution"), m.restitution)?;
            friction(&format!("{p}.friction"), m.friction)?;
            rolling_friction(&format!("{p}.rolling_friction"), m.rolling_friction)?;
            if let Some(rho) = m.density {
                positive(&format!("{p}.density"), rho)?;
            }
        }
        for (i, o) in self.pair_overrides.iter().enumerate() {
            for (k, name) in o.materials.iter().enumerate() {
                self.material_exists(&format!("pair_overrides[{i}].materials[{k}]"), name)?;
            }
            if let Some(e) = o.restitution {
                restitution(&format!("pair_overrides[{i}].restitution"), e)?;
            }
            if let Some(mu) = o.friction {
                friction(&format!("pair_overrides[{i}].friction"), mu)?;
            }
            if let Some(mu) = o.rolling_friction {
                rolling_friction(&format!("pair_overrides[{i}].rolling_friction"), mu)?;
            }
        }
        crate::dem::materials::validate_wear(&self.materials, &self.pair_overrides)?;
        if self.templates.is_empty() && !self.insertion.is_empty() {
            bail!("at `templates`: empty: expected at least one particle template");
        }
        let cg: Vec<(&str, &str, f64)> = self
            .templates
            .iter()
            .map(|(n, t)| {
                (
                    n.as_str(),
                    t.material.as_str(),
                    t.coarse_grain.unwrap_or(1.0),
                )
            })
            .collect();
        crate::dem::coarse_grain::one_k_per_material(&cg)?;
        for (name, t) in &self.templates {
            let p = format!("templates.{name}");
            self.material_exists(&format!("{p}.material"), &t.material)?;
            if self.materials[&t.material].density.is_none() {
                bail!(
                    "at `{p}.material`: \"{}\" has no density: expected a density for a particle material",
                    t.material
                );
            }
            if t.radius.is_some() == t.distribution.is_some() {
                bail!("at `{p}`: expected exactly one of `radius` or `distribution`");
            }
            if let Some(k) = t.coarse_grain {
                crate::dem::coarse_grain::validate(&format!("{p}.coarse_grain"), k)?;
            }
            if t.wall == Some(crate::dem::dust::WallBehaviour::Deposit)
                && t.pair_contacts != Some(false)
            {
                bail!(
                    "at `{p}.wall`: \"deposit\" with pair contacts: expected `\"pair_contacts\": false` beside it (only contact-free particles such as dust deposit; a sticking grain of a bulk would leave a hole in it)"
                );
            }
            match &t.size() {
                SizeSpec::Radius { radius } => positive(&format!("{p}.radius"), *radius)?,
                SizeSpec::Distribution { distribution } => {
                    match distribution {
                        Distribution::Uniform { min, max } => {
                            positive(&format!("{p}.distribution.min"), *min)?;
                            if !(max >= min) {
                                bail!("at `{p}.distribution.max`: {max}: expected a value >= min = {min}");
                            }
                        }
                        Distribution::Normal { mean, std_dev } => {
                            positive(&format!("{p}.distribution.mean"), *mean)?;
                            non_negative(&format!("{p}.distribution.std_dev"), *std_dev)?;
                        }
                        Distribution::Discrete {
                            radii,
                            mass_fractions,
                        } => {
                            if radii.is_empty() || radii.len() != mass_fractions.len() {
                                bail!(
                                "at `{p}.distribution`: {} radii and {} mass fractions: expected the same non-zero number",
                                radii.len(),
                                mass_fractions.len()
                            );
                            }
                            for (k, r) in radii.iter().enumerate() {
                                positive(&format!("{p}.distribution.radii[{k}]"), *r)?;
                            }
                            let s: f64 = mass_fractions.iter().sum();
                            if (s - 1.0).abs() > 1e-6 || mass_fractions.iter().any(|f| *f < 0.0) {
                                bail!("at `{p}.distribution.mass_fractions`: sum {s}: expected non-negative fractions summing to 1");
                            }
                        }
                    }
                }
            }
        }
        for (i, ins) in self.insertion.iter().enumerate() {
            let p = format!("insertion[{i}]");
            let template = match ins {
                Insertion::Pack { template, .. }
                | Insertion::Lattice { template, .. }
                | Insertion::Rate { template, .. } => template,
                Insertion::Stream(s) => &s.template,
            };
            if !self.templates.contains_key(template) {
                bail!(
                    "at `{p}.template`: \"{template}\" is not defined: expected one of [{}] from `templates`",
                    self.templates.keys().cloned().collect::<Vec<_>>().join(", ")
                );
            }
            let r = self.template_max_radius(template);
            if let Insertion::Stream(s) = ins {
                let d = &self.domain;
                s.validate(&p, r, self.dt, self.end_time, d.min, d.max)?;
                continue;
            }
            let (_, region) = insertion_parts(ins, self.dt, r);
            let region = &region;
            self.check_region(&format!("{p}.region"), region)?;
            // the largest particle must fit in the region (and so in the domain)
            let (lo, hi) = region_bounds(region);
            let room = match region {
                Region::Box { .. } => (0..3).map(|k| hi[k] - lo[k]).fold(f64::INFINITY, f64::min),
                Region::Cylinder {
                    radius, min, max, ..
                } => (2.0 * radius).min(max - min),
            };
            if room < 2.0 * r {
                bail!(
                    "at `{p}.region`: {room:.3e} m across at its narrowest: expected room for a particle of \
                     `templates.{template}` (diameter {:e} m)",
                    2.0 * r
                );
            }
            if let Insertion::Lattice { spacing, .. } = ins {
                if *spacing < 2.0 * r {
                    bail!(
                        "at `{p}.spacing`: {spacing:e} m: expected at least the diameter {:e} m of \
                         `templates.{template}` (closer lattice sites overlap)",
                        2.0 * r
                    );
                }
            }
            match ins {
                Insertion::Pack {
                    count,
                    volume_fraction,
                    ..
                } => match (count, volume_fraction) {
                    (Some(0), _) => bail!("at `{p}.count`: 0: expected a positive count"),
                    (Some(_), None) => {}
                    (None, Some(f)) => {
                        if !(*f > 0.0 && *f < 0.6) {
                            bail!("at `{p}.volume_fraction`: {f}: expected a value in (0, 0.6) for random packing");
                        }
                    }
                    _ => bail!("at `{p}`: expected exactly one of `count` or `volume_fraction`"),
                },
                Insertion::Lattice { spacing, .. } => positive(&format!("{p}.spacing"), *spacing)?,
                Insertion::Stream(_) => {}
                Insertion::Rate {
                    particles_per_second,
                    kg_per_second,
                    start,
                    end,
                    ..
                } => {
                    match (particles_per_second, kg_per_second) {
                        (Some(r), None) => positive(&format!("{p}.particles_per_second"), *r)?,
                        (None, Some(r)) => positive(&format!("{p}.kg_per_second"), *r)?,
                        _ => bail!("at `{p}`: expected exactly one of `particles_per_second` or `kg_per_second`"),
                    }
                    if !(end > start) || *start < 0.0 {
                        bail!("at `{p}.end`: {end}: expected a time window with 0 <= start ({start}) < end");
                    }
                }
            }
        }
        for (i, w) in self.walls.iter().enumerate() {
            let p = format!("walls[{i}]");
            self.material_exists(&format!("{p}.material"), w.common().material)?;
            w.validate(&p)?;
            self.check_wall_sides(i, w)?;
        }
        self.contact.validate()?;
        if let Some(r) = &self.rolling {
            r.validate()?;
        }
        let g = self.gravity;
        let g_norm = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
        if !(g_norm <= MAX_GRAVITY) {
            bail!(
                "at `gravity`: {g:?} (|g| = {g_norm:e} m/s^2): expected at most 1e4 m/s^2 \
                 (about 1000 g; geotechnical centrifuges reach a few hundred g): a larger value \
                 is most likely a unit mistake"
            );
        }
        positive("dt", self.dt)?;
        positive("end_time", self.end_time)?;
        positive("output.progress_seconds", self.output.progress_seconds)?;
        if let Some(v) = self.max_impact_speed {
            positive("max_impact_speed", v)?;
        }
        positive("neighbours.skin", self.neighbours.skin)?;
        if let Some(iv) = self.output.interval {
            positive("output.interval", iv)?;
        }
        if let Some(iv) = self.restart.interval {
            positive("restart.interval", iv)?;
        }
        if let Some(f) = &self.fluid {
            if self.coupling.is_some() {
                bail!("at `fluid`: an analytic flow beside `coupling`: expected one of the two (the coupled run's fluid is OpenFOAM's)");
            }
            f.flow()?;
        }
        if let Some(c) = &self.coupling {
            positive("coupling.coupling_time", c.coupling_time)?;
            if c.coupling_time > self.end_time {
                bail!(
                    "at `coupling.coupling_time`: {:e} s: expected at most the end time {:e} s \
                     (a longer interval never exchanges)",
                    c.coupling_time,
                    self.end_time
                );
            }
            let k = c.coupling_time / self.dt;
            if (k - k.round()).abs() > 1e-6 * k.max(1.0) || k.round() < 1.0 {
                bail!(
                    "at `coupling.coupling_time`: {:e} s is {k:.6} DEM steps of {:e} s: expected a whole number of DEM steps",
                    c.coupling_time,
                    self.dt
                );
            }
            c.voidage
                .validate()
                .map_err(|e| anyhow!("at `coupling.voidage`: {e}"))?;
            c.forces
                .validate()
                .map_err(|e| anyhow!("at `coupling.forces`: {e}"))?;
            c.averaging
                .validate()
                .map_err(|e| anyhow!("at `coupling.averaging`: {e}"))?;
        }
        if self.threads == Some(0) {
            bail!("at `threads`: 0: expected a positive number of threads");
        }
        Ok(())
    }

    /// What is accepted but probably not meant: a wall outside the domain (no particle can
    /// reach it before leaving the domain). Printed by `check` and `run`.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let (lo, hi) = (self.domain.min, self.domain.max);
        for (i, w) in self.walls.iter().enumerate() {
            let outside = match w {
                WallSpec::Plane(pl) => {
                    let (dmin, _) = plane_extent(pl, lo, hi);
                    dmin > self.length_tolerance()
                }
                WallSpec::Cylinder(c) => {
                    let (clo, chi) = cylinder_bounds(c);
                    (0..3).any(|k| clo[k] > hi[k] || chi[k] < lo[k])
                }
                // the mesh checks warn of a mesh outside the domain (the triangles are read
                // when the run is built)
                WallSpec::Mesh(_) => false,
            };
            if outside {
                out.push(format!(
                    "at `walls[{i}]`: lies outside the domain [{lo:?}, {hi:?}]: particles leave \
                     the domain (and are removed) before they can touch it"
                ));
            }
        }
        out
    }

    /// Lengths below this are round-off of the domain's coordinates [m].
    fn length_tolerance(&self) -> f64 {
        let d = &self.domain;
        1e-9 * (0..3).map(|k| d.max[k] - d.min[k]).fold(0.0, f64::max)
    }

    /// A plane wall must have part of the domain in front of it (its normal points to the
    /// particles' side), and no insertion region may reach behind a wall by a particle's
    /// diameter (a particle placed there starts behind the wall and never meets it).
    fn check_wall_sides(&self, i: usize, w: &WallSpec) -> Result<()> {
        let (lo, hi) = (self.domain.min, self.domain.max);
        let tol = self.length_tolerance();
        if let WallSpec::Plane(pl) = w {
            let (_, dmax) = plane_extent(pl, lo, hi);
            if dmax <= tol {
                bail!(
                    "at `walls[{i}]`: the plane through {:?} with normal {:?} faces out of the \
                     domain (the normal points to the side where particles live, and the whole \
                     domain is behind it): every particle would start behind it; expected the \
                     normal to point into the domain",
                    pl.point,
                    pl.normal
                );
            }
        }
        for (j, ins) in self.insertion.iter().enumerate() {
            let (template, _) = insertion_parts(ins, self.dt, 0.0);
            let d = 2.0 * self.template_max_radius(template);
            let (_, region) = insertion_parts(ins, self.dt, 0.5 * d);
            let region = &region;
            let (rlo, rhi) = region_bounds(region);
            let behind = match w {
                // the deepest point of the region behind the plane (its box's corners)
                WallSpec::Plane(pl) => -plane_extent(pl, rlo, rhi).0,
                // how far the region reaches outside the tube the particles live in
                WallSpec::Cylinder(c) if matches!(c.side, CylinderSide::Inside) => {
                    let a = c.axis.index();
                    let (u, v) = c.axis.others();
                    let overlaps_axially = rlo[a] < c.max && rhi[a] > c.min;
                    let reach = match region {
                        Region::Cylinder {
                            axis,
                            centre,
                            radius,
                            ..
                        } if *axis == c.axis => {
                            ((centre[0] - c.centre[0]).powi(2) + (centre[1] - c.centre[1]).powi(2))
                                .sqrt()
                                + radius
                        }
                        _ => [rlo[u], rhi[u]]
                            .iter()
                            .flat_map(|&x| [rlo[v], rhi[v]].map(|y| (x, y)))
                            .map(|(x, y)| {
                                ((x - c.centre[0]).powi(2) + (y - c.centre[1]).powi(2)).sqrt()
                            })
                            .fold(0.0, f64::max),
                    };
                    if overlaps_axially {
                        reach - c.radius
                    } else {
                        0.0
                    }
                }
                WallSpec::Cylinder(_) | WallSpec::Mesh(_) => 0.0,
            };
            if behind > d + tol {
                bail!(
                    "at `insertion[{j}].region`: reaches {behind:e} m behind the wall `walls[{i}]` \
                     (more than a particle diameter, {d:e} m): particles inserted there would start \
                     behind the wall and never meet it; expected the region on the particles' side \
                     of the wall"
                );
            }
        }
        Ok(())
    }

    /// The largest radius of a template [m] (0 if unknown: checked elsewhere).
    fn template_max_radius(&self, name: &str) -> f64 {
        let Some(t) = self.templates.get(name) else {
            return 0.0;
        };
        // a coarse-grained template inserts parcels k^(1/3) times the real size
        let scale = crate::dem::coarse_grain::length_scale(t.coarse_grain.unwrap_or(1.0));
        scale
            * match t.size() {
                SizeSpec::Radius { radius } => radius,
                SizeSpec::Distribution { distribution } => match distribution {
                    Distribution::Uniform { max, .. } => max,
                    Distribution::Normal { mean, std_dev } => mean + 3.0 * std_dev,
                    Distribution::Discrete { radii, .. } => {
                        radii.iter().cloned().fold(0.0, f64::max)
                    }
                },
            }
    }

    fn material_exists(&self, path: &str, name: &str) -> Result<()> {
        if self.materials.contains_key(name) {
            Ok(())
        } else {
            bail!(
                "at `{path}`: \"{name}\" is not defined: expected one of [{}] from `materials`",
                self.materials
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    }

    fn check_region(&self, path: &str, r: &Region) -> Result<()> {
        let (lo, hi) = region_bounds(r);
        match r {
            Region::Box { min, max } => {
                for k in 0..3 {
                    if !(max[k] > min[k]) {
                        bail!(
                            "at `{path}`: max[{k}] = {} is not above min[{k}] = {}: expected a non-empty region",
                            max[k],
                            min[k]
                        );
                    }
                }
            }
            Region::Cylinder {
                radius, min, max, ..
            } => {
                if !(*radius > 0.0) || !(max > min) {
                    bail!(
                        "at `{path}`: radius {radius}, min {min}, max {max}: expected a non-empty region (radius > 0, max > min)"
                    );
                }
            }
        }
        let d = &self.domain;
        for k in 0..3 {
            if lo[k] < d.min[k] - 1e-12 || hi[k] > d.max[k] + 1e-12 {
                bail!(
                    "at `{path}`: extends over [{}, {}] along axis {k}: expected it inside the domain [{}, {}]",
                    lo[k],
                    hi[k],
                    d.min[k],
                    d.max[k]
                );
            }
        }
        Ok(())
    }
}
