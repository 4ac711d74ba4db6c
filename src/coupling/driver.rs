//! The coupled run: the DEM side of `mpirun -np N demPimpleFoam -parallel : -np 1 foamdem run`.
//!
//! Every coupling step, in named physical steps:
//!   receive the fluid fields (U, grad p, div tau, nu) for the interval that starts now;
//!   locate the particles in the fluid cells (walk from the last cell);
//!   voidage: particle volume onto cells, alpha = 1 - Vp/Vcell (floored);
//!   fluid forces on every particle (drag law, pressure gradient, ... as configured);
//!   averaging: Us, Ksl and the explicit remainder per cell (Newton's third law);
//!   send alpha, Ksl, Us, explicit force density to OpenFOAM, which solves the interval
//!   while the DEM advances its N steps.
//! Over the interval the non-drag fluid forces are held fixed; drag is beta (u_f - v) with
//! beta and u_f from the exchange and v the particle's velocity at each DEM step, integrated
//! exactly in every half kick, so fine particles whose relaxation time m/beta is shorter than
//! the coupling interval (or even the DEM step) stay stable and accurate.

use crate::coupling::averaging::{self, AveragingInputs, CellExchange};
use crate::coupling::forces::{
    CellValue, FluidCells, FluidVelocity, ForceSet, ParticleForces, ParticleInputs, WeightedCells,
    OUTSIDE,
};
use crate::coupling::link::{self, CouplingFields, DemSide, FluidFields, Link, Step};
use crate::coupling::locate::Locator;
use crate::coupling::voidage::Voidage;
use crate::dem::particles::V3;
use crate::dem::walls;
use crate::io::config::{CasePaths, Config, CouplingSpec};
use crate::io::progress::Progress;
use crate::io::vtk::VtkWriter;
use anyhow::{Context, Result};
use std::sync::Arc;
use std::time::Instant;

/// Runs a coupled case; any error aborts the whole MPI job with its message.
pub fn run_coupled(paths: &CasePaths, cfg: &Config, spec: &CouplingSpec) -> Result<()> {
    let universe = mpi::initialize().context("MPI was already initialised")?;
    let world = universe.world();
    if let Err(e) = drive(&world, paths, cfg, spec) {
        link::abort_job(&world, &e);
    }
    Ok(())
}

fn v3s(a: &[[f64; 3]], scale: f64, out: &mut Vec<V3>) {
    out.clear();
    out.extend(a.iter().map(|v| V3::new(v[0], v[1], v[2]) * scale));
}

fn drive(
    world: &mpi::topology::SimpleCommunicator,
    paths: &CasePaths,
    cfg: &Config,
    spec: &CouplingSpec,
) -> Result<()> {
    let t_run = Instant::now();
    let file = paths.json.display().to_string();
    spec.forces
        .validate()
        .with_context(|| format!("{file}: at `coupling.forces`"))?;
    let mut forces =
        ForceSet::new(&spec.forces).with_context(|| format!("{file}: at `coupling.forces`"))?;
    let mut sim = crate::run::prepare(paths, cfg)?;
    let dem = DemSide::new(&paths.case_dir, spec.coupling_time, cfg.dt);
    let t_link = Instant::now();
    let mut link = Link::connect(world, &dem)?;
    sim.timers.add("exchange", t_link.elapsed());
    let hs = link.handshake.clone();
    let n_cells = hs.n_cells();
    eprintln!(
        "coupled: {} OpenFOAM rank(s), {} cells, model {:?}, {} fluid / {} DEM steps per coupling step",
        hs.n_of_ranks, n_cells, hs.model, hs.fluid_steps_per_coupling, hs.dem_steps_per_coupling
    );
    report_binding();
    check_gravity(
        &file,
        &hs.gravity,
        &sim.gravity,
        spec.forces.hydrostatic_in_pressure,
    )?;
    let volumes = hs.volumes.clone();
    let locator = Locator::new(Arc::new(link.mesh.clone()));
    let mut voidage = Voidage::new(&spec.voidage, n_cells)
        .with_context(|| format!("{file}: at `coupling.voidage`"))?;
    let mut smoother =
        crate::coupling::smoothing::Smoother::from_case(&paths.case_dir, &link.mesh)?;
    let mut face_alpha = crate::coupling::face_alpha_sampler::FaceAlphaSampler::from_case(
        &paths.case_dir,
        &link.mesh,
    )?;
    anyhow::ensure!(
        face_alpha.is_none() || !matches!(forces.fluid_velocity(), FluidVelocity::Cell),
        "constant/couplingProperties sets dragVelocityFromFaces on, but {file} has \
         `coupling.forces.fluidVelocity` \"cell\": expected \"interpolated\""
    );

    // per-particle state the coupling needs, registered so it follows reorders
    let n = sim.particles.len();
    let fluid_force = sim
        .particles
        .props
        .register_vector("fluid_force", V3::zeros(), n);
    let cell_prop = sim.particles.props.register_scalar("cell", -1.0, n);
    let beta_prop = sim.particles.props.register_scalar("drag_beta", 0.0, n);
    let uf_prop = sim
        .particles
        .props
        .register_vector("fluid_velocity", V3::zeros(), n);
    // the external force holds the non-drag part; drag goes through the implicit kick
    let other_force = sim
        .particles
        .props
        .register_vector("_fluid_force_other", V3::zeros(), n);
    sim.external_force = Some(other_force);
    sim.implicit_drag = Some((beta_prop, uf_prop));

    let mut fluid = FluidFields::default();
    let mut out = CouplingFields::new(n_cells);
    let mut pforces = ParticleForces::default();
    let mut exch = CellExchange::default();
    let (mut u, mut grad_p, mut div_tau) = (Vec::new(), Vec::new(), Vec::new());
    let mut cells: Vec<i64> = Vec::new();
    let mut cells_u32: Vec<u32> = Vec::new();
    let gravity = sim.gravity;
    let vtk_every = cfg
        .output
        .interval
        .map(|iv| ((iv / spec.coupling_time).round() as u64).max(1));
    let mut vtk = match cfg.output.interval {
        Some(_) => Some(VtkWriter::new(&paths.case_dir.join(&cfg.output.dir))?),
        None => None,
    };
    let bounds = (sim.domain.min, sim.domain.max);
    let end_step = sim.step + sim.steps_to_end();
    let t_sim0 = sim.time;
    let mut prog = Progress::new(cfg.output.progress_seconds, sim.step);
    let mut outside_reported = 0usize;
    // post/dem_monitor.csv: one line per exchange, what users plot first
    let post = paths.case_dir.join("post");
    std::fs::create_dir_all(&post).with_context(|| format!("{}: cannot create", post.display()))?;
    let mon_path = post.join("dem_monitor.csv");
    // then per wall the mean force of the particles on it over the interval before the line
    let mut monitor = String::from("time,particles,mean_vx,mean_vy,mean_vz,mean_x,mean_y,mean_z,fluid_force_z,mean_slip_x,mean_slip_y,mean_slip_z,mean_eps");
    monitor += &walls::load_columns(&sim.walls);
    monitor.push('\n');
    loop {
        let t0 = Instant::now();
        let step = link.receive(&mut fluid)?;
        sim.timers.add("exchange", t0.elapsed());
        let (index, time) = match step {
            Step::Stop { fluid_wall } => {
                sim.timers.add("fluid (OpenFOAM)", fluid_wall);
                break;
            }
            Step::Exchange {
                index,
                time,
                fluid_wall,
            } => {
                sim.timers.add("fluid (OpenFOAM)", fluid_wall);
                (index, time)
            }
        };
        // locate: walk from each particle's last cell
        let t = Instant::now();
        let np = sim.particles.len();
        cells.clear();
        cells.extend(
            sim.particles
                .props
                .scalar(cell_prop)
                .iter()
                .map(|c| *c as i64),
        );
        let stats = locator.locate_all(&sim.particles.x, &mut cells);
        if stats.outside > outside_reported {
            eprintln!(
                "coupled: t = {time:.6e} s: {} particles outside the fluid mesh (no fluid force)",
                stats.outside
            );
            outside_reported = stats.outside;
        }
        for (c, p) in cells
            .iter()
            .zip(sim.particles.props.scalar_mut(cell_prop).iter_mut())
        {
            *p = *c as f64;
        }
        cells_u32.clear();
        cells_u32.extend(
            cells
                .iter()
                .map(|c| if *c < 0 { OUTSIDE } else { *c as u32 }),
        );
        sim.timers.add("locate", t.elapsed());

        // voidage
        let t = Instant::now();
        voidage.compute(&locator, &sim.particles.x, &sim.particles.radius, &cells)?;
        sim.timers.add("voidage", t.elapsed());

        // fluid forces on the particles (grad p and div tau arrive kinematic: times rho)
        let t = Instant::now();
        v3s(&fluid.u, 1.0, &mut u);
        v3s(&fluid.grad_p, hs.rho, &mut grad_p);
        v3s(&fluid.div_tau, hs.rho, &mut div_tau);
        let nu = fluid.nu.first().copied().unwrap_or(0.0);
        let fc = FluidCells {
            rho: hs.rho,
            nu,
            gravity,
            dt: spec.coupling_time,
            u: &u,
            eps: match smoother.as_mut() {
                Some(s) => s.voidage(voidage.alpha()),
                None => voidage.alpha(),
            },
            grad_p: Some(&grad_p),
            div_tau: Some(&div_tau),
            vorticity: None,
        };
        let pin = ParticleInputs {
            cell: &cells_u32,
            velocity: &sim.particles.v,
            radius: &sim.particles.radius,
        };
        match forces.fluid_velocity() {
            FluidVelocity::Cell => forces.compute(&fc, &pin, &CellValue, &mut pforces)?,
            // "interpolated": averaged over the particle with the voidage model's weights
            FluidVelocity::Interpolated if face_alpha.is_some() => {
                let s = face_alpha.as_mut().expect("checked");
                s.compute(fc.eps, fc.u);
                forces.compute(&fc, &pin, &*s, &mut pforces)?
            }
            FluidVelocity::Interpolated => {
                let w = voidage.weights();
                let s = WeightedCells {
                    offsets: w.offsets,
                    cells: w.cells,
                    weights: w.weights,
                };
                forces.compute(&fc, &pin, &s, &mut pforces)?
            }
        }
        {
            let props = &mut sim.particles.props;
            for (p, f) in props
                .vector_mut(fluid_force)
                .iter_mut()
                .enumerate()
                .take(np)
            {
                *f = pforces.total(p);
            }
            for (p, f) in props
                .vector_mut(other_force)
                .iter_mut()
                .enumerate()
                .take(np)
            {
                *f = pforces.exchanged[p] + pforces.local[p];
            }
            props.scalar_mut(beta_prop)[..np].copy_from_slice(&pforces.beta[..np]);
            props.vector_mut(uf_prop)[..np].copy_from_slice(&pforces.fluid_velocity[..np]);
        }
        sim.timers.add("forces", t.elapsed());

        // averaging onto cells
        let t = Instant::now();
        let w = voidage.weights();
        let map = averaging::CellWeights {
            offsets: w.offsets,
            cells: w.cells,
            weights: w.weights,
        };
        let ain = AveragingInputs {
            velocity: &sim.particles.v,
            radius: &sim.particles.radius,
            drag: &pforces.drag,
            exchanged: &pforces.exchanged,
        };
        averaging::average(&spec.averaging, &map, &ain, &u, &volumes, &mut exch)?;
        let alpha = voidage.alpha();
        for c in 0..n_cells {
            out.alpha[c] = alpha[c];
            out.ksl[c] = exch.ksl[c];
            out.us[c] = [exch.us[c][0], exch.us[c][1], exch.us[c][2]];
            // averaging gives the force density on the particles; the fluid gets its opposite
            out.f_explicit[c] = [
                -exch.f_explicit[c][0],
                -exch.f_explicit[c][1],
                -exch.f_explicit[c][2],
            ];
        }
        if let Some(s) = smoother.as_mut() {
            s.exchange(&mut out, &u);
        }
        sim.timers.add("averaging", t.elapsed());

        let t = Instant::now();
        link.send(&out)?;
        sim.timers.add("exchange", t.elapsed());

        if let (Some(v), Some(e)) = (vtk.as_mut(), vtk_every) {
            if index % e == 0 {
                let t = Instant::now();
                v.write(
                    (index / e) as usize,
                    sim.time,
                    &sim.particles,
                    &sim.walls,
                    bounds,
                )?;
                sim.timers.add("output", t.elapsed());
            }
        }
        {
            let p = &sim.particles;
            let n = p.len().max(1) as f64;
            let vm: V3 = p.v.iter().sum::<V3>() / n;
            let xm: V3 = p.x.iter().sum::<V3>() / n;
            let fz: f64 = p.props.vector(fluid_force).iter().map(|f| f[2]).sum();
            // slip = particle velocity - fluid velocity at the particle (what drag laws see)
            let slip: V3 =
                p.v.iter()
                    .zip(&pforces.fluid_velocity)
                    .map(|(v, u)| v - u)
                    .sum::<V3>()
                    / n;
            let eps: f64 = pforces.eps.iter().sum::<f64>() / n;
            monitor += &format!(
                "{:.9e},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                sim.time, p.len(), vm[0], vm[1], vm[2], xm[0], xm[1], xm[2], fz, slip[0], slip[1], slip[2], eps
            );
            monitor += &walls::load_values(&sim.take_wall_loads());
            monitor.push('\n');
        }
        // DEM over the interval, fluid forces held
        let steps = hs.dem_steps_per_coupling as u64;
        sim.advance(steps)?;
        prog.add(steps, sim.particles.len());
        prog.report(
            sim.step,
            end_step.max(sim.step),
            sim.time,
            sim.particles.len(),
            false,
        );
    }
    prog.report(
        sim.step,
        end_step.max(sim.step),
        sim.time,
        sim.particles.len(),
        true,
    );
    drop(link);
    std::fs::write(&mon_path, &monitor)
        .with_context(|| format!("{}: cannot write", mon_path.display()))?;
    let coupling: f64 = ["locate", "voidage", "forces", "averaging", "exchange"]
        .iter()
        .map(|s| sim.timers.get(s).as_secs_f64())
        .sum();
    eprintln!(
        "finished coupled run: {} steps, {} particles, {} removed; coupling overhead {:.1}% of the total",
        sim.step,
        sim.particles.len(),
        sim.removed,
        100.0 * coupling / sim.timers.total().as_secs_f64().max(1e-12)
    );
    // The table's total adds the fluid solve, which runs alongside the DEM: against the wall
    // clock of this process, `exchange` is mostly the DEM waiting for OpenFOAM.
    let wall = t_run.elapsed().as_secs_f64().max(1e-12);
    let exchange = sim.timers.get("exchange").as_secs_f64();
    eprintln!(
        "wall clock {:.3} s for {:.6e} s simulated: coupling (locate + voidage + forces + averaging + exchange) {:.1}% of the wall clock, of which exchange (including the wait for OpenFOAM) {:.1}%; locate + voidage + forces + averaging {:.1}%",
        wall,
        sim.time - t_sim0,
        100.0 * coupling / wall,
        100.0 * exchange / wall,
        100.0 * (coupling - exchange) / wall
    );
    eprint!("{}", sim.timers.table());
    Ok(())
}

/// OpenFOAM's pressure holds the hydrostatic part exactly when it has `constant/g`; the DEM's
/// force set must agree (`hydrostaticInPressure`), and both sides must use the same gravity.
fn check_gravity(file: &str, of_g: &[f64; 3], dem_g: &V3, hydrostatic: bool) -> Result<()> {
    let g = V3::new(of_g[0], of_g[1], of_g[2]);
    let of_has_g = g.norm() > 0.0;
    if of_has_g && (g - dem_g).norm() > 1e-9 * dem_g.norm().max(1.0) {
        anyhow::bail!(
            "{file}: at `gravity`: {:?} but OpenFOAM's constant/g is {:?}: expected the same gravity on both sides",
            dem_g.as_slice(),
            of_g
        );
    }
    if of_has_g != hydrostatic {
        anyhow::bail!(
            "{file}: at `coupling.forces.hydrostaticInPressure`: {hydrostatic}, but OpenFOAM's p {} the hydrostatic part ({}): expected {}",
            if of_has_g { "includes" } else { "excludes" },
            if of_has_g { "constant/g present" } else { "no constant/g" },
            if of_has_g { "true (and no buoyancy force)" } else { "false, with a buoyancy force" }
        );
    }
    Ok(())
}

/// Says how many CPUs the DEM may use: OpenMPI binds each process of a job of 2 processes or
/// fewer to one core by default, and the DEM's pool then has one thread.
fn report_binding() {
    let allowed = std::thread::available_parallelism().map_or(1, |n| n.get());
    if let Some(online) = online_cpus() {
        if allowed < online {
            eprintln!(
                "coupled: this process may use {allowed} of the machine's {online} CPUs (bound by mpirun): the DEM's threads share them"
            );
        }
    }
}

/// The number of online CPUs, from /sys/devices/system/cpu/online ("0-3,6").
fn online_cpus() -> Option<usize> {
    let s = std::fs::read_to_string("/sys/devices/system/cpu/online").ok()?;
    count_cpu_list(s.trim())
}

/// CPUs in a kernel CPU list such as "0-3,6".
fn count_cpu_list(s: &str) -> Option<usize> {
    let mut n = 0;
    for part in s.split(',').filter(|p| !p.is_empty()) {
        n += match part.split_once('-') {
            Some((a, b)) => {
                b.parse::<usize>()
                    .ok()?
                    .checked_sub(a.parse::<usize>().ok()?)?
                    + 1
            }
            None => {
                part.parse::<usize>().ok()?;
                1
            }
        };
    }
    Some(n)
}

#[cfg(test)]
mod cpu_list_tests {
    #[test]
    fn kernel_cpu_lists_count() {
        assert_eq!(super::count_cpu_list("0-1"), Some(2));
        assert_eq!(super::count_cpu_list("0-3,6,8-9"), Some(7));
        assert_eq!(super::count_cpu_list("0"), Some(1));
        assert_eq!(super::count_cpu_list("x"), None);
    }
}
