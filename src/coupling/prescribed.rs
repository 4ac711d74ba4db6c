//! A DEM side without particles for tests of the OpenFOAM side: `foamdem prescribe [CASE]`
//! connects like `foamdem run`, and every coupling step sends coupling fields prescribed by
//! `CASE/DEM/prescribed.json` instead of computing them from particles.
//!
//! ```json
//! { "coupling_time": 0.02, "dem_dt": 0.001,
//!   "fields": { "pattern": "Slab", "axis": 0, "start": 0.4, "end": 0.6, "ramp": 0.05,
//!               "alpha": 0.5, "ksl": 1e5 } }
//! ```
//! Patterns: `Uniform` (alpha, ksl, us, f_explicit everywhere; alpha may change in time at
//! `alpha_rate`), `Slab` (alpha and ksl in a
//! slab along an axis with linear ramps of width `ramp` outside [start, end], Us = 0) and
//! `RoundTrip` (values that name their global cell, for numbering tests; also writes what it
//! received at the first exchange to `DEM/roundtrip.json`).

use crate::coupling::link::{self, CouplingFields, DemSide, FluidFields, Link, Step};
use crate::timers::StageTimers;
use anyhow::{bail, Context, Result};
use serde::Deserialize;
use std::path::Path;
use std::time::Instant;

/// `DEM/prescribed.json`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Prescribed {
    /// Simulated time between exchanges, s (OpenFOAM's couplingTime).
    pub coupling_time: f64,
    /// The DEM time step it pretends to take, s.
    pub dem_dt: f64,
    /// The coupling fields.
    pub fields: Pattern,
    /// Protocol version to announce (tests of the version check only).
    #[serde(default = "default_version")]
    pub protocol_version: i64,
}

fn default_version() -> i64 {
    link::PROTOCOL_VERSION
}

/// How the prescribed coupling fields vary over the cells.
#[derive(Debug, Deserialize)]
#[serde(tag = "pattern", deny_unknown_fields)]
pub enum Pattern {
    /// The same values in every cell; alpha changes at `alpha_rate` (1/s) from time 0.
    Uniform {
        alpha: f64,
        #[serde(default)]
        alpha_rate: f64,
        ksl: f64,
        #[serde(default)]
        us: [f64; 3],
        #[serde(default)]
        f_explicit: [f64; 3],
    },
    /// A porous slab: alpha and ksl on [start, end] along `axis`, ramped linearly to 1 and 0
    /// over `ramp` on either side; Us = 0.
    Slab {
        axis: usize,
        start: f64,
        end: f64,
        #[serde(default)]
        ramp: f64,
        alpha: f64,
        ksl: f64,
    },
    /// alpha = 0.5 + 0.5 (g + 1)/n, Ksl = g, Us = (g, -g, g/2), f = (g/1000, 0, 0) in global cell g.
    RoundTrip,
}

impl Pattern {
    /// Checks values a user can get wrong, naming the JSON field.
    fn validate(&self, file: &Path) -> Result<()> {
        let bad_alpha = |a: f64| !(a > 0.0 && a <= 1.0);
        match *self {
            Pattern::Uniform { alpha, ksl, .. } => {
                if bad_alpha(alpha) {
                    bail!(
                        "{}: fields.alpha = {alpha}, expected 0 < alpha <= 1",
                        file.display()
                    );
                }
                if !(ksl >= 0.0) {
                    bail!("{}: fields.ksl = {ksl}, expected >= 0", file.display());
                }
            }
            Pattern::Slab {
                axis,
                start,
                end,
                ramp,
                alpha,
                ksl,
            } => {
                if axis > 2 {
                    bail!(
                        "{}: fields.axis = {axis}, expected 0, 1 or 2",
                        file.display()
                    );
                }
                if !(end > start) || !(ramp >= 0.0) {
                    bail!(
                        "{}: fields.start = {start}, end = {end}, ramp = {ramp}: expected start < end, ramp >= 0",
                        file.display()
                    );
                }
                if bad_alpha(alpha) {
                    bail!(
                        "{}: fields.alpha = {alpha}, expected 0 < alpha <= 1",
                        file.display()
                    );
                }
                if !(ksl >= 0.0) {
                    bail!("{}: fields.ksl = {ksl}, expected >= 0", file.display());
                }
            }
            Pattern::RoundTrip => {}
        }
        Ok(())
    }

    /// The coupling fields on cells with centres `centres` at time `time`.
    fn fields(&self, centres: &[[f64; 3]], time: f64) -> CouplingFields {
        let n = centres.len();
        let mut f = CouplingFields::new(n);
        match *self {
            Pattern::Uniform {
                alpha,
                alpha_rate,
                ksl,
                us,
                f_explicit,
            } => {
                f.alpha.fill(alpha + alpha_rate * time);
                f.ksl.fill(ksl);
                f.us.fill(us);
                f.f_explicit.fill(f_explicit);
            }
            Pattern::Slab {
                axis,
                start,
                end,
                ramp,
                alpha,
                ksl,
            } => {
                for (g, c) in centres.iter().enumerate() {
                    let s = slab_shape(c[axis], start, end, ramp);
                    f.alpha[g] = 1.0 - (1.0 - alpha) * s;
                    f.ksl[g] = ksl * s;
                }
            }
            Pattern::RoundTrip => {
                for g in 0..n {
                    let x = g as f64;
                    f.alpha[g] = 0.5 + 0.5 * (x + 1.0) / n as f64;
                    f.ksl[g] = x;
                    f.us[g] = [x, -x, 0.5 * x];
                    f.f_explicit[g] = [x / 1000.0, 0.0, 0.0];
                }
            }
        }
        f
    }
}

/// 1 on [start, end], 0 beyond `ramp` outside it, linear in between.
pub fn slab_shape(x: f64, start: f64, end: f64, ramp: f64) -> f64 {
    if x >= start && x <= end {
        1.0
    } else if ramp > 0.0 {
        let d = if x < start { start - x } else { x - end };
        (1.0 - d / ramp).max(0.0)
    } else {
        0.0
    }
}

/// Reads `case/DEM/prescribed.json`.
pub fn read_prescribed(case: &Path) -> Result<Prescribed> {
    let file = case.join("DEM").join("prescribed.json");
    let text = std::fs::read_to_string(&file).with_context(|| {
        format!(
            "{}: cannot read the prescribed coupling fields",
            file.display()
        )
    })?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    let p: Prescribed = serde_path_to_error::deserialize(de)
        .map_err(|e| anyhow::anyhow!("{}: {} at {}", file.display(), e.inner(), e.path()))?;
    if !(p.coupling_time > 0.0) || !(p.dem_dt > 0.0) {
        bail!(
            "{}: coupling_time = {}, dem_dt = {}: expected both > 0 (s)",
            file.display(),
            p.coupling_time,
            p.dem_dt
        );
    }
    p.fields.validate(&file)?;
    Ok(p)
}

/// Runs the prescribed DEM side of a coupled run of `case`; any error aborts the whole job.
pub fn run_prescribed(case: &Path) -> Result<()> {
    let watch = link::mpi_init_watch(&link::LinkTimeouts::from_case(case).unwrap_or_default());
    let universe = mpi::initialize().context("MPI was already initialised")?;
    drop(watch);
    let world = universe.world();
    // Before connecting too: OpenFOAM blocks in the handshake until we abort.
    let result = read_prescribed(case).and_then(|p| drive(&world, case, &p));
    if let Err(e) = result {
        link::abort_job(&world, &e);
    }
    Ok(())
}

fn drive(world: &mpi::topology::SimpleCommunicator, case: &Path, p: &Prescribed) -> Result<()> {
    let mut dem = DemSide::new(case, p.coupling_time, p.dem_dt);
    dem.protocol_version = p.protocol_version;
    dem.timeouts = link::LinkTimeouts::from_case(case)?;
    let mut timers = StageTimers::new();
    let t0 = Instant::now();
    let mut link = Link::connect(world, &dem)?;
    timers.add("exchange", t0.elapsed());
    let hs = &link.handshake;
    println!(
        "prescribe: linked to {} OpenFOAM rank(s), {} cells, model {:?}, {} fluid / {} DEM steps per coupling step",
        hs.n_of_ranks,
        hs.n_cells(),
        hs.model,
        hs.fluid_steps_per_coupling,
        hs.dem_steps_per_coupling
    );
    let mut fluid = FluidFields::default();
    let mut n_exchanges = 0u64;
    loop {
        let t = Instant::now();
        let step = link.receive(&mut fluid)?;
        match step {
            Step::Stop { fluid_wall } => {
                timers.add("fluid", fluid_wall);
                break;
            }
            Step::Interrupted { signal, rank, .. } => {
                anyhow::bail!("OpenFOAM rank {rank} was stopped by signal {signal}");
            }
            Step::Exchange {
                index,
                time,
                fluid_wall,
                ..
            } => {
                timers.add("fluid", fluid_wall);
                if index == 0 && matches!(p.fields, Pattern::RoundTrip) {
                    write_roundtrip(case, &link, &fluid)?;
                }
                link.send(&p.fields.fields(&link.handshake.centres, time))?;
                timers.add("exchange", t.elapsed());
                println!("prescribe: exchange {index} at t = {time}");
                n_exchanges += 1;
            }
        }
    }
    println!(
        "prescribe: {n_exchanges} exchanges, OpenFOAM stopped\n{}",
        timers.table()
    );
    Ok(())
}

/// What arrived at the first exchange, per global cell, for the numbering test.
fn write_roundtrip(case: &Path, link: &Link, fluid: &FluidFields) -> Result<()> {
    let file = case.join("DEM").join("roundtrip.json");
    let mesh_centres: Vec<[f64; 3]> = link
        .mesh
        .cell_centres()
        .iter()
        .map(|c| [c.x, c.y, c.z])
        .collect();
    let json = serde_json::json!({
        "rank_offsets": link.handshake.rank_offsets,
        "u": fluid.u,
        "grad_p": fluid.grad_p,
        "nu": fluid.nu,
        "of_centres": link.handshake.centres,
        "mesh_centres": mesh_centres,
    });
    std::fs::write(&file, serde_json::to_string(&json)?)
        .with_context(|| format!("{}: cannot write", file.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slab_shape_is_one_inside_zero_far_and_linear_on_ramps() {
        assert_eq!(slab_shape(0.5, 0.4, 0.6, 0.1), 1.0);
        assert_eq!(slab_shape(0.2, 0.4, 0.6, 0.1), 0.0);
        assert!((slab_shape(0.35, 0.4, 0.6, 0.1) - 0.5).abs() < 1e-12);
        assert!((slab_shape(0.65, 0.4, 0.6, 0.1) - 0.5).abs() < 1e-12);
    }
}
