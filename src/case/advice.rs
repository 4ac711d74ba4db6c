//! What `foamdem check` advises before a run: for each knob a user tunes by folklore, the
//! figure that decides it, the choice it gives, and whether the case's own choice holds.
//!
//! DEM (every case), per template against each material it may touch, at the case's impact
//! speed v (`max_impact_speed`, else free fall over the domain plus the insertion speed):
//! ```text
//! delta_max / r = peak elastic overlap at v over the radius (the law's `peak_overlap`)
//! Y_soft        = Y (q / q_max)^(5/2)      Hertz: delta ~ Y^(-2/5), so this Y gives q_max
//! dt_safe       = min(0.2 T_R, t_c / 20)  the practice limits of `dem::timestep`
//! ```
//! q_max = 1% of the radius: overlaps of 1-5% change packing and wave speeds (issue 15's
//! stability map); softening to Y_soft lengthens the largest safe dt by (Y / Y_soft)^(2/5).
//! Both limits resolve a collision, so they bind only where one can happen (`no_contact`): a
//! case of at most one particle (a counted pack or lattice, no rate or stream, no restart) and
//! no wall has nothing to collide with, and neither overlap nor dt limit applies (`run` then
//! neither warns nor refuses on them). Any wall keeps them: a sphere that only settles onto a
//! floor at its terminal velocity still contacts it, at the case's impact speed.
//!
//! Coupled cases, with the OpenFOAM mesh (cell size h = V_c^(1/3)), rho_f from
//! constant/couplingProperties and nu from constant/transportProperties, d the smallest
//! template diameter:
//! ```text
//! h / d < 1          unresolved voidage undefined per cell: cells of >= 2-3 d, or resolved
//! h / d < 3, centre  one cell takes the whole sphere: `divided` (or `bigParticle` below 1.5 d)
//! u_t                Schiller-Naumann terminal velocity: (rho_p - rho_f) g V = Cd rho_f u^2 A / 2
//! tau = rho_p u_t / ((rho_p - rho_f) g)     the drag relaxation time at u_t (m / beta)
//! virtual mass / weight ~ C_vm rho_f / rho_p   (accelerations of order g, C_vm = 1/2)
//! Saffman lift / drag  = 1.615 / (3 pi) d sqrt(gamma / nu)   (Re << 1; 1% at gamma_1)
//! ```
//! ```text
//! Co = (U_in / eps_bed) dt_f / h_min   the fluid Courant number of the gas through a bed:
//!                                       U_in the largest velocity in 0/U (the inlet's
//!                                       superficial value), eps_bed = 0.4 (a settled bed: the
//!                                       fastest interstitial gas at that inlet; bubbles aside)
//! ```
//! Co above 1 is warned: the gas then crosses more than a cell per fluid step, outside where the
//! PIMPLE step with one outer corrector stays stable (fluidisedBed at a 2e-3 s fluid step, Co
//! 1.6, blew up at 0.42 s; at 5e-4 s, Co 0.41, it holds: issue 15's study over 0.3-1.0 s).
//! A force below 1% of the weight is suggested off, one above it on. The lift's shear rate is
//! the flow's, unknown before the run: the advice gives gamma_1 instead of a verdict.
//! The drag is integrated exactly over every DEM step (see `dem::integration`), so a coupling
//! interval longer than 2 tau, where an explicit drag would be unstable, is stable here; the
//! advice states the ratio so that a user comparing with an explicit code sees why.
//!
//! Cost, one core's CPU seconds per simulated second, calibrated on the bundled cases
//! (`scripts/study --cost`, the table in the project guide):
//! ```text
//! DEM      (1/dt) [ c_step + N (c_p + c_pair n_pair + c_build b) ]
//!          n_pair = phi (2 + s/r)^3 / 2   neighbour-list pairs per particle (centres within
//!                   d + skin s at packing fraction phi: 0.6 for a bed under gravity, else N V_p / V)
//!          b      = min(1, 2 v dt / s)    neighbour rebuilds per step (a rebuild when a particle
//!                   has moved half the skin; v the case's impact speed)
//! coupled  + (1/t_x) (N c_x + C c_xc)      each exchange: locate, voidage, forces, averaging, the
//!                                          cell fields both ways (C cells, t_x the coupling time)
//!          + (1/dt_f) (c_f0 + C c_cell)    the PIMPLE solve per fluid step dt_f
//! ```
//! N the particles held on average (an open domain's stream holds what has not left yet: at
//! most its rate times 2 L / v, the time a fall from rest to the impact speed v takes over the
//! domain's longest side L). The
//! figure is one core's CPU seconds at one DEM thread (DEM alone on T threads takes about
//! 1/(0.95 T) of it in wall time; a coupled run's two sides mostly take turns, each polling while
//! the other works, so its wall time is about the sum and its CPU time up to twice it).
//!
//! May import: the case schema, `dem`, `coupling` (mesh, forces, voidage), `formulas`.

use super::{CasePaths, Config, CouplingSpec};
use crate::coupling::case_check::top_level_entries;
use crate::coupling::forces::schiller_naumann::drag_coefficient;
use crate::coupling::mesh::FluidMesh;
use crate::coupling::voidage::VoidageModel;
use crate::dem::contact::{ContactModel, LawLimits};
use crate::dem::insertion::Template;
use crate::dem::materials::MaterialTable;
use crate::dem::timestep::StepLimits;
use crate::formulas::{sphere_reynolds, sphere_volume};
use anyhow::Result;
use std::fmt;
use std::path::Path;

/// Overlap over radius above which softening changes the physics (issue 15: 1-5% fail).
pub const MAX_OVERLAP: f64 = 0.01;
/// The fluid fraction of a settled bed, for the interstitial gas velocity of the Courant rule.
pub const BED_FLUID_FRACTION: f64 = 0.4;
/// A fluid force below this share of the weight (or of the drag) is suggested off.
pub const NEGLIGIBLE: f64 = 0.01;
/// The cost model's constants, CPU seconds of one core (see the module doc), from the bundled
/// cases' CPU times measured by `scripts/study --cost` on 2026-12-19 on the project's 2-core
/// machine while it was shared (load 8-19; the quiet machine of scripts/bench-dem ran the bed
/// about 2.6x faster per particle-step) and `scripts/study --fit`: FLUID_CELL and
/// EXCHANGE_PARTICLE from the beds' stage timers (median of the three), the others by least
/// squares on the relative errors. A per-step drag term came out at zero (the exact drag per
/// step is inside the particle-step's cost) and was left out.
pub mod cost {
    /// Per DEM step: the phases' fixed work (at one thread).
    pub const STEP: f64 = 2.14e-6;
    /// Per particle-step: integration, body forces and walls.
    pub const PARTICLE: f64 = 25.8e-9;
    /// Per neighbour pair and step: the contact test and force; tied to PARTICLE by the bench
    /// bed's split (contacts 77 % of a particle-step at 5.27 pairs per particle: 0.635 PARTICLE).
    pub const PAIR: f64 = 0.635 * PARTICLE;
    /// Per particle and neighbour rebuild.
    pub const BUILD: f64 = 213e-9;
    /// Per particle and exchange: locate, voidage samples, forces, averaging.
    pub const EXCHANGE_PARTICLE: f64 = 184e-9;
    /// Per cell and exchange: the cell fields sent and received (a tenth of a fluid cell-step).
    pub const EXCHANGE_CELL: f64 = 0.1 * FLUID_CELL;
    /// Per fluid step: PIMPLE's fixed work (solver set-up, the time loop, output checks).
    pub const FLUID_STEP: f64 = 0.766e-3;
    /// Per cell and fluid step: the momentum and pressure solves.
    pub const FLUID_CELL: f64 = 3.31e-6;
    /// Packing fraction of a bed under gravity.
    pub const BED_PACKING: f64 = 0.6;
}

/// The cost model's inputs and its parts, one core's CPU seconds per simulated second.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Particles held on average.
    pub particles: f64,
    pub threads: f64,
    /// Neighbour-list pairs per particle.
    pub pairs: f64,
    /// Neighbour rebuilds per step.
    pub builds: f64,
    pub dem: f64,
    /// Exchanges and the fluid solve (0 for DEM alone).
    pub exchange: f64,
    pub fluid: f64,
    /// Fluid cells (0 for DEM alone).
    pub cells: f64,
}

impl Cost {
    pub fn total(&self) -> f64 {
        self.dem + self.exchange + self.fluid
    }
}

/// The DEM part of the cost model (see the module doc).
pub fn dem_cost(cfg: &Config, templates: &[Template], lim: &StepLimits) -> Option<Cost> {
    let est = super::preflight::Estimate::of(cfg).ok()?;
    let n_in = est.particles;
    let r = templates
        .iter()
        .map(|t| t.max_radius())
        .fold(0.0f64, f64::max);
    if r <= 0.0 {
        return None;
    }
    let mean_v = templates.iter().map(|t| t.mean_volume()).sum::<f64>() / templates.len() as f64;
    let d = &cfg.domain;
    let size = [
        d.max[0] - d.min[0],
        d.max[1] - d.min[1],
        d.max[2] - d.min[2],
    ];
    let volume = size[0] * size[1] * size[2];
    let g = (cfg.gravity[0].powi(2) + cfg.gravity[1].powi(2) + cfg.gravity[2].powi(2)).sqrt();
    // a stream through an open domain holds what has not left yet: at most its rate times the
    // time to cross the domain's longest side L falling from rest to the impact speed, 2 L / v
    let streams: f64 = cfg
        .insertion
        .iter()
        .filter_map(|i| match i {
            super::Insertion::Rate { start, end, .. } => Some((*start, *end)),
            super::Insertion::Stream(st) => Some((st.start, st.end)),
            _ => None,
        })
        .map(|(a, b)| (b.min(cfg.end_time) - a).max(0.0))
        .fold(0.0, f64::max);
    let particles = if streams > 0.0 && lim.impact_speed > 0.0 {
        let longest = size.iter().cloned().fold(0.0, f64::max);
        let crossing = 2.0 * longest / lim.impact_speed;
        let rate = n_in / streams;
        // held on average over the run: filling for a crossing time, then level
        let held = rate * crossing.min(streams);
        let t = cfg.end_time.max(1e-300);
        if crossing >= t {
            0.5 * rate * t.min(streams)
        } else {
            (0.5 * held * crossing + held * (t - crossing)) / t
        }
    } else {
        n_in
    };
    let phi = if g > 0.0 && particles >= 100.0 {
        cost::BED_PACKING
    } else {
        (particles * mean_v / volume.max(1e-300)).min(cost::BED_PACKING)
    };
    let skin = cfg.neighbours.skin * 2.0 * r;
    let pairs = 0.5 * phi * (2.0 + skin / r).powi(3);
    let builds = (2.0 * lim.impact_speed * cfg.dt / skin).min(1.0);
    let threads = cfg
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        as f64;
    let per_step =
        cost::STEP + particles * (cost::PARTICLE + cost::PAIR * pairs + cost::BUILD * builds);
    Some(Cost {
        particles,
        threads,
        pairs,
        builds,
        dem: per_step / cfg.dt,
        exchange: 0.0,
        fluid: 0.0,
        cells: 0.0,
    })
}

/// Adds the coupled parts: the exchanges and the fluid solve of `cells` cells at
/// fluid step `fluid_dt`.
pub fn coupled_cost(mut c: Cost, coupling_time: f64, cells: f64, fluid_dt: f64) -> Cost {
    c.cells = cells;
    c.exchange =
        (c.particles * cost::EXCHANGE_PARTICLE + cells * cost::EXCHANGE_CELL) / coupling_time;
    c.fluid = (cost::FLUID_STEP + cells * cost::FLUID_CELL) / fluid_dt;
    c
}

/// The cost line: the total, its parts and the inputs behind them.
fn cost_advice(c: &Cost, coupled: bool) -> Advice {
    // DEM threads share the particle work (the bed scaled 1.92x on 2 threads, project guide);
    // a coupled run's two sides mostly take turns, so its wall time is about the sum
    let speedup = if c.threads >= 2.0 && !coupled {
        1.9
    } else {
        1.0
    };
    let mut text = format!(
        "about {} core s per simulated s (one core's CPU seconds at one DEM thread; as \
         this machine ran the bundled cases while shared{}): DEM {} ({:.0} particles held on average, {} \
         neighbour pairs per particle, {} rebuilds per step)",
        G(c.total()),
        if speedup > 1.0 {
            format!(
                ", about {} wall s on {} threads",
                G(c.total() / speedup),
                c.threads
            )
        } else {
            String::new()
        },
        G(c.dem),
        c.particles,
        G(c.pairs),
        G(c.builds)
    );
    if c.cells > 0.0 {
        text += &format!(
            ", exchanges {}, fluid {} ({:.0} cells)",
            G(c.exchange),
            G(c.fluid),
            c.cells
        );
    }
    text += "; the model is calibrated on the bundled cases (project guide, Benchmarks)";
    advice("cost", Level::Holds, text)
}
/// Saffman's (1965) lift constant, F_L = 1.615 mu d^2 |u_rel| sqrt(gamma / nu).
const SAFFMAN: f64 = 1.615;

/// How a piece of advice weighs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// The case's choice holds.
    Holds,
    /// A cheaper or better choice holds too.
    Suggest,
    /// The case's choice is outside where the method holds.
    Warn,
}

/// One piece of advice: its topic, weight and the reason with its figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Advice {
    pub topic: &'static str,
    pub level: Level,
    pub text: String,
}

impl fmt::Display for Advice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let tag = match self.level {
            Level::Holds => "holds",
            Level::Suggest => "suggest",
            Level::Warn => "warning",
        };
        write!(f, "advice: {} ({tag}): {}", self.topic, self.text)
    }
}

/// A number with three significant digits, as C's %.3g prints it.
struct G(f64);

impl fmt::Display for G {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() {
            return write!(f, "{x}");
        }
        let e = x.abs().log10().floor() as i32;
        if (-4..6).contains(&e) {
            let decimals = (2 - e).max(0) as usize;
            write!(f, "{x:.decimals$}")
        } else {
            write!(f, "{x:.2e}")
        }
    }
}

fn advice(topic: &'static str, level: Level, text: String) -> Advice {
    Advice { topic, level, text }
}

/// The largest peak overlap over the radius, over the templates and what each may touch
/// (particles of its own template, each wall material), at impact speed v.
pub fn peak_overlap_ratio(
    mats: &MaterialTable,
    templates: &[Template],
    contact: &ContactModel,
    v: f64,
) -> f64 {
    let mut worst = 0.0f64;
    for t in templates {
        for r in [t.min_radius(), t.max_radius()] {
            let m = t.density * sphere_volume(r);
            let own = mats.pair(t.material as usize, t.material as usize).y_eff;
            let mut pairs = vec![(0.5 * m, 0.5 * r, own)];
            for w in 0..mats.len() {
                pairs.push((m, r, mats.pair(t.material as usize, w).y_eff));
            }
            for (m_eff, r_eff, y_eff) in pairs {
                worst = worst.max(contact.peak_overlap(m_eff, r_eff, y_eff, v) / r);
            }
        }
    }
    worst
}

/// Why no contact can happen in the case, if none can: at most one particle (counted packs
/// and lattices only: a rate, a stream or a restart may hold more) and no wall. Then the
/// contact limits on dt and stiffness resolve nothing (see the module doc).
pub fn no_contact(cfg: &Config) -> Option<String> {
    use super::Insertion;
    if !cfg.walls.is_empty() || cfg.restart.from.is_some() {
        return None;
    }
    let mut n = 0usize;
    for ins in &cfg.insertion {
        match ins {
            Insertion::Pack { count: Some(c), .. } | Insertion::Lattice { count: Some(c), .. } => {
                n += *c
            }
            _ => return None,
        }
    }
    (n <= 1).then(|| {
        format!(
            "no contact can happen ({n} particle, no wall): the contact limits (0.2 T_R, 20 steps \
             per contact, the overlap) do not bind; a wall would bring them back, even for a \
             sphere that only settles onto it"
        )
    })
}

/// The DEM advice: overlap and softening, the largest safe dt, the estimated cost.
pub fn dem(
    cfg: &Config,
    mats: &MaterialTable,
    templates: &[Template],
    contact: &ContactModel,
    lim: &StepLimits,
) -> Vec<Advice> {
    let mut out = Vec::new();
    let v = lim.impact_speed;
    let q = peak_overlap_ratio(mats, templates, contact, v);
    let dt_safe = lim
        .rayleigh
        .map_or(f64::INFINITY, |tr| 0.2 * tr)
        .min(lim.contact_time / 20.0);
    let hertz = contact.rayleigh_applies();
    let guard = cfg.guards.accepted_overlap;
    let stiffer = |target: f64| {
        if hertz {
            format!(
                "Young's modulus {}x higher (delta ~ Y^(-2/5))",
                G((q / target).powf(2.5))
            )
        } else {
            format!("kn {}x higher (delta ~ kn^(-1/2))", G((q / target).powi(2)))
        }
    };
    let pct = G(100.0 * q);
    if let Some(why) = no_contact(cfg) {
        out.push(advice("stiffness", Level::Holds, why.clone()));
        out.push(advice("dt", Level::Holds, why));
        if cfg.coupling.is_none() {
            if let Some(c) = dem_cost(cfg, templates, lim) {
                out.push(cost_advice(&c, false));
            }
        }
        return out;
    }
    if q > guard {
        out.push(advice(
            "stiffness",
            Level::Warn,
            format!(
                "peak overlap at {v:.3} m/s is {pct}% of the radius, above the {}% the overlap \
                 guard accepts (`guards.accepted_overlap`): the packing and the contact forces \
                 are those of a softer material; {} gives {}%",
                G(100.0 * guard),
                stiffer(MAX_OVERLAP),
                G(100.0 * MAX_OVERLAP)
            ),
        ));
    } else if q > MAX_OVERLAP {
        out.push(advice(
            "stiffness",
            Level::Holds,
            format!(
                "peak overlap at {v:.3} m/s is {pct}% of the radius: within the guard's {}%, \
                 above {}% (packing fractions and wave speeds start to follow the softening; \
                 {} gives {}%)",
                G(100.0 * guard),
                G(100.0 * MAX_OVERLAP),
                stiffer(MAX_OVERLAP),
                G(100.0 * MAX_OVERLAP)
            ),
        ));
    } else if hertz && q > 0.0 {
        let soften = (MAX_OVERLAP / q).powf(2.5);
        let gain = soften.powf(0.4);
        let level = if soften >= 10.0 {
            Level::Suggest
        } else {
            Level::Holds
        };
        out.push(advice(
            "stiffness",
            level,
            format!(
                "peak overlap at {v:.3} m/s is {pct}% of the radius; Young's modulus could be \
                 softened {}x (overlap {}%), which lengthens the safe dt {}x",
                G(soften),
                G(100.0 * MAX_OVERLAP),
                G(gain)
            ),
        ));
    } else {
        out.push(advice(
            "stiffness",
            Level::Holds,
            format!("peak overlap at {v:.3} m/s is {pct}% of the radius"),
        ));
    }
    let ratio = cfg.dt / dt_safe;
    let (level, what) = if ratio > 1.0 {
        (Level::Warn, "above the practice limit".to_string())
    } else if ratio < 0.5 {
        (
            Level::Suggest,
            format!("a dt {}x longer holds", G(1.0 / ratio)),
        )
    } else {
        (Level::Holds, "near the limit".to_string())
    };
    out.push(advice(
        "dt",
        level,
        format!(
            "largest safe dt {dt_safe:.3e} s (0.2 T_R and 20 steps per contact); the case's \
             {:.3e} s is {ratio:.2} of it: {what}",
            cfg.dt
        ),
    ));
    // a coupled case's cost line comes with the fluid's parts (`coupled`)
    if cfg.coupling.is_none() {
        if let Some(c) = dem_cost(cfg, templates, lim) {
            out.push(cost_advice(&c, false));
        }
    }
    out
}

/// The fluid's density and viscosity as the OpenFOAM case gives them: `rho` in
/// constant/couplingProperties, `nu` in constant/transportProperties (the last number of the
/// entry, so that a dimensioned form `nu [0 2 -1 0 0 0 0] 1e-5;` reads too).
pub fn fluid_properties(case: &Path) -> Option<(f64, f64)> {
    let last_number = |file: &str, key: &str| -> Option<f64> {
        let text = std::fs::read_to_string(case.join("constant").join(file)).ok()?;
        let e = top_level_entries(&text);
        e.get(key)?.split_whitespace().last()?.parse().ok()
    };
    Some((
        last_number("couplingProperties", "rho")?,
        last_number("transportProperties", "nu")?,
    ))
}

/// Terminal velocity of a single sphere (diameter d, density rho_p) in a fluid (rho_f, nu)
/// under gravity g, with Schiller-Naumann drag: the root of
/// (rho_p - rho_f) g V = Cd(Re) rho_f u^2 (pi d^2 / 4) / 2, by bisection (the drag grows with u).
pub fn terminal_velocity(d: f64, rho_p: f64, rho_f: f64, nu: f64, g: f64) -> f64 {
    let weight = (rho_p - rho_f).abs() * g * sphere_volume(0.5 * d);
    let drag = |u: f64| {
        let re = sphere_reynolds(d, nu, u).max(1e-300);
        0.5 * drag_coefficient(re) * rho_f * u * u * std::f64::consts::PI * d * d / 4.0
    };
    let (mut lo, mut hi) = (0.0f64, 1e4f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if drag(mid) < weight {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The coupled advice: cell size against the particles, the voidage model, the drag's
/// relaxation time against the steps, which fluid forces matter.
pub fn coupled(
    paths: &CasePaths,
    cfg: &Config,
    spec: &CouplingSpec,
    templates: &[Template],
    lim: &StepLimits,
) -> Result<Vec<Advice>> {
    let case = &paths.case_dir;
    let mut out = Vec::new();
    if spec.mode == crate::coupling::resolved::CouplingMode::Resolved {
        // no voidage, drag or force models (the mode's check is case_check's)
        return Ok(out);
    }
    let Some(t) = templates
        .iter()
        .min_by(|a, b| a.min_radius().total_cmp(&b.min_radius()))
    else {
        return Ok(out);
    };
    let d = 2.0 * t.min_radius();
    let rho_p = t.density;
    let g = (cfg.gravity[0].powi(2) + cfg.gravity[1].powi(2) + cfg.gravity[2].powi(2)).sqrt();
    // the cell size the particles see
    let mut cells = 0.0;
    let mut h_smallest = None;
    let meshed = case
        .join("constant")
        .join("polyMesh")
        .join("owner")
        .exists()
        || case.join("processor0").is_dir();
    if !meshed {
        out.push(advice(
            "voidage",
            Level::Holds,
            "no OpenFOAM mesh yet (constant/polyMesh; run blockMesh first): cell size against \
             particle size not checked"
                .to_string(),
        ));
    } else {
        let mesh = FluidMesh::read(case)?;
        cells = mesh.n_cells() as f64;
        let mut h: Vec<f64> = mesh.cell_volumes().iter().map(|v| v.cbrt()).collect();
        h.sort_by(f64::total_cmp);
        if !h.is_empty() {
            let (h_min, h_med) = (h[0], h[h.len() / 2]);
            h_smallest = Some(h_min);
            let r = h_min / d;
            let voidage = spec.voidage.name();
            let alt = match spec.voidage {
                VoidageModel::Centre { .. } => "divided",
                _ => "bigParticle",
            };
            let (level, text) = if r < 1.0 {
                (
                    Level::Warn,
                    "cells smaller than the particles: a particle's volume is not one cell's \
                     business; use cells of at least 2-3 diameters, or the resolved coupling"
                        .to_string(),
                )
            } else if voidage == "centre" && r < 3.0 {
                (
                    Level::Warn,
                    format!(
                        "`centre` puts a whole sphere into one cell, so alpha jumps as centres \
                         cross faces; with cells under 3 diameters use `{alt}`"
                    ),
                )
            } else if voidage == "divided" && r < 1.5 {
                (
                    Level::Warn,
                    "`divided`'s 29 samples span the sphere only; with cells under 1.5 \
                     diameters use `bigParticle`"
                        .to_string(),
                )
            } else if voidage == "divided" && r >= 8.0 {
                (
                    Level::Suggest,
                    "cells of 8 or more diameters: `centre` gives the same alpha within about \
                     1/(h/d) and costs less"
                        .to_string(),
                )
            } else {
                (Level::Holds, format!("`{voidage}` suits these cells"))
            };
            out.push(advice(
                "voidage",
                level,
                format!(
                    "cells {h_min:.3e} m (smallest) to {h_med:.3e} m (median) for d = {d:.3e} m: \
                     h/d = {r:.2} to {:.2}; {text}",
                    h_med / d
                ),
            ));
        }
    }
    let fluid_dt = std::fs::read_to_string(case.join("system").join("controlDict"))
        .ok()
        .and_then(|t| top_level_entries(&t).get("deltaT")?.parse::<f64>().ok())
        .unwrap_or(spec.coupling_time);
    if let (Some(h), Some(u_in)) = (h_smallest, largest_velocity(&case.join("0").join("U"))) {
        if u_in > 0.0 {
            let co = u_in / BED_FLUID_FRACTION * fluid_dt / h;
            let (level, what) = if co > 1.0 {
                (
                    Level::Warn,
                    format!(
                        "above 1: the gas crosses more than a cell per fluid step (a fluid step \
                         of {:.3e} s or less gives 1)",
                        h * BED_FLUID_FRACTION / u_in
                    ),
                )
            } else {
                (Level::Holds, "at most 1".to_string())
            };
            out.push(advice(
                "courant",
                level,
                format!(
                    "fluid Courant number through a bed {} (inlet {u_in:.3} m/s over a fluid \
                     fraction {BED_FLUID_FRACTION}, fluid step {fluid_dt:.3e} s, smallest cell \
                     {h:.3e} m): {what}",
                    G(co)
                ),
            ));
        }
    }
    // the cost: the DEM's part, the exchanges and the fluid solve
    if let Some(c) = dem_cost(cfg, templates, lim) {
        if cells > 0.0 {
            let c = coupled_cost(c, spec.coupling_time, cells, fluid_dt);
            out.push(cost_advice(&c, true));
        } else {
            out.push(advice(
                "cost",
                Level::Holds,
                format!(
                    "DEM alone about {} core s per simulated s; the fluid's part needs the mesh",
                    G(c.total())
                ),
            ));
        }
    }
    let Some((rho_f, nu)) = fluid_properties(case) else {
        out.push(advice(
            "fluid forces",
            Level::Holds,
            "no rho in constant/couplingProperties or nu in constant/transportProperties: the \
             drag time and force sizes are not estimated"
                .to_string(),
        ));
        return Ok(out);
    };
    if g > 0.0 {
        // a coarse-grained parcel settles and relaxes as one real particle (coarse_grain.rs)
        let d_real = 2.0 * t.real_min_radius();
        let u_t = terminal_velocity(d_real, rho_p, rho_f, nu, g);
        let tau = rho_p * u_t / ((rho_p - rho_f).abs() * g);
        let re_t_g = G(sphere_reynolds(d_real, nu, u_t));
        out.push(advice(
            "drag",
            Level::Holds,
            format!(
                "terminal velocity {u_t:.3e} m/s (Re_t {re_t_g}), relaxation time tau = \
                 {tau:.3e} s: DEM dt = {} tau, coupling interval = {} tau; the drag is \
                 integrated exactly over each DEM step, so intervals above 2 tau (where an \
                 explicit drag is unstable) hold",
                G(cfg.dt / tau),
                G(spec.coupling_time / tau)
            ),
        ));
        let has = |name: &str| spec.forces.forces.iter().any(|f| f.name() == name);
        let vm = 0.5 * rho_f / rho_p;
        out.push(force_advice(
            "virtualMass",
            has("virtualMass"),
            vm,
            "of the weight at accelerations of g (C_vm rho_f / rho_p)",
        ));
        // lift needs the shear rate the flow develops, which check does not know: state
        // the rate at which Saffman's lift reaches 1% of the drag instead
        let gamma_1 = nu * (NEGLIGIBLE / (SAFFMAN / (3.0 * std::f64::consts::PI) * d_real)).powi(2);
        out.push(advice(
            "lift",
            Level::Holds,
            format!(
                "{}: Saffman's lift over Stokes drag is {} d sqrt(gamma / nu), 1% at a shear \
                 rate gamma = {} 1/s (at particle Reynolds numbers above about 1 Mei's \
                 correction lowers it)",
                if has("lift") { "on" } else { "off" },
                G(SAFFMAN / (3.0 * std::f64::consts::PI)),
                G(gamma_1)
            ),
        ));
        let buoy = rho_f / rho_p;
        out.push(advice(
            "buoyancy",
            Level::Holds,
            format!(
                "the hydrostatic part is {}% of the weight (rho_f / rho_p); with model A it \
                 comes with the pressure gradient force, which in a bed also carries the \
                 drag's share of the weight: keep it",
                G(100.0 * buoy)
            ),
        ));
    }
    Ok(out)
}

/// The largest magnitude of a `uniform (a b c)` vector in an OpenFOAM field file (0/U: the
/// inlet's velocity); None if the file is missing or has none.
fn largest_velocity(path: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut best: Option<f64> = None;
    for part in text.split("uniform").skip(1) {
        let Some(body) = part.trim_start().strip_prefix('(') else {
            continue;
        };
        let Some(end) = body.find(')') else { continue };
        let v: Vec<f64> = body[..end]
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        if v.len() == 3 {
            let m = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
            best = Some(best.map_or(m, |b: f64| b.max(m)));
        }
    }
    best
}

fn force_advice(name: &'static str, on: bool, size: f64, of_what: &str) -> Advice {
    let pct_g = G(100.0 * size);
    let (level, text) = match (on, size < NEGLIGIBLE) {
        (true, true) => (
            Level::Suggest,
            format!("`{name}` is about {pct_g}% {of_what}: below 1%, it could be off"),
        ),
        (false, false) => (
            Level::Suggest,
            format!("`{name}` would be about {pct_g}% {of_what}: above 1%, consider it"),
        ),
        (true, false) => (
            Level::Holds,
            format!("`{name}` is about {pct_g}% {of_what}: on, as it should be"),
        ),
        (false, true) => (
            Level::Holds,
            format!("`{name}` would be about {pct_g}% {of_what}: off, as it may be"),
        ),
    };
    Advice {
        topic: name,
        level,
        text,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminal_velocity_balances_weight_and_stokes_drag_at_low_re() {
        // 50 um glass in water: Re << 1, u_t ~ Stokes (rho_p - rho_f) g d^2 / (18 mu) times
        // 1 / (1 + 0.15 Re^0.687)
        let (d, rp, rf, nu, g) = (50e-6, 2500.0, 1000.0, 1e-6, 9.81);
        let u = terminal_velocity(d, rp, rf, nu, g);
        let stokes = (rp - rf) * g * d * d / (18.0 * rf * nu);
        let re = d * u / nu;
        let expect = stokes / (1.0 + 0.15 * re.powf(0.687));
        assert!(
            (u - expect).abs() / expect < 1e-9,
            "u {u}, expected {expect}"
        );
    }
}
