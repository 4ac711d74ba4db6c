//! Running a DEM case: output and restart schedule, progress, the stage-timer table.

use crate::dem::sim::Simulation;
use crate::dem::walls;
use crate::io::config::{CasePaths, Config};
use crate::io::progress::Progress;
use crate::io::restart;
use crate::io::vtk::VtkWriter;
use anyhow::{bail, Context, Result};

/// What a finished run reports.
#[derive(Debug, Clone)]
pub struct RunSummary {
    pub steps: u64,
    pub particles: usize,
    pub removed: u64,
    pub wall_seconds: f64,
    pub particle_steps_per_second: f64,
}

/// Builds the run of a case: fresh, or resumed from `restart.from`. `foamdem check` calls it
/// too (and drops the result), so what `run` refuses `check` refuses.
pub fn prepare(paths: &CasePaths, cfg: &Config) -> Result<Simulation> {
    let file = paths.json.display().to_string();
    // what the machine must offer (memory, steps, threads, output folders), before building
    crate::case::preflight::check(paths, cfg)?;
    for w in cfg.warnings() {
        eprintln!("warning: {}: {w}", paths.json.display());
    }
    let limits_sim = Simulation::from_config_unstarted(cfg).context(file.clone())?;
    let lim = &limits_sim.limits;
    if let Some(msg) = lim.refuse(cfg.accept_large_dt) {
        bail!("{}: {msg}", paths.json.display());
    }
    for w in lim.warnings() {
        eprintln!("warning: {}: {w}", paths.json.display());
    }
    match &cfg.restart.from {
        Some(f) => {
            let mut sim = limits_sim;
            let path = paths.case_dir.join(f);
            restart::read(&mut sim, &path).context(file)?;
            eprintln!(
                "resumed from {} at step {} (t = {:.6e} s)",
                path.display(),
                sim.step,
                sim.time
            );
            Ok(sim)
        }
        None => {
            let mut sim = limits_sim;
            sim.start().context(file)?;
            Ok(sim)
        }
    }
}

/// Runs a case to its end time, writing VTK and restart files on their schedules.
pub fn run_dem(paths: &CasePaths, cfg: &Config) -> Result<RunSummary> {
    let mut sim = prepare(paths, cfg)?;
    let vtk_dir = paths.case_dir.join(&cfg.output.dir);
    let mut vtk = match cfg.output.interval {
        Some(_) => Some(VtkWriter::new(&vtk_dir)?),
        None => None,
    };
    let restart_dir = paths
        .case_dir
        .join(cfg.restart.dir.as_deref().unwrap_or("restart"));
    if cfg.restart.interval.is_some() {
        std::fs::create_dir_all(&restart_dir).map_err(|e| {
            anyhow::anyhow!(
                "{}: cannot create the restart folder: {e}",
                restart_dir.display()
            )
        })?;
    }
    let end_step = sim.step + sim.steps_to_end();
    let steps_of = |iv: f64| ((iv / sim.dt).round() as u64).max(1);
    let out_every = cfg.output.interval.map(steps_of);
    let rst_every = cfg.restart.interval.map(steps_of);
    let bounds = (sim.domain.min, sim.domain.max);
    let mut out_index = out_every.map(|e| sim.step / e).unwrap_or(0) as usize;
    if let (Some(v), Some(e)) = (vtk.as_mut(), out_every) {
        if sim.step % e == 0 {
            v.write(out_index, sim.time, &sim.particles, &sim.walls, bounds)?;
            out_index += 1;
        }
    }
    // post/wall_loads.csv, a line per output: the mean force of the particles on each wall
    // since the previous line (what load cells under the walls would read)
    let mut loads = (out_every.is_some() && !sim.walls.is_empty())
        .then(|| format!("time{}\n", walls::load_columns(&sim.walls)));
    let loads_path = paths.case_dir.join("post").join("wall_loads.csv");
    if loads.is_some() {
        let dir = paths.case_dir.join("post");
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
    }
    sim.take_wall_loads();
    let mut prog = Progress::new(cfg.output.progress_seconds, sim.step);
    let start_step = sim.step;
    while sim.step < end_step {
        // run up to the next event, in chunks short enough for progress lines
        let mut next = end_step.min(sim.step + 200);
        for e in [out_every, rst_every].into_iter().flatten() {
            next = next.min((sim.step / e + 1) * e);
        }
        let n = next - sim.step;
        sim.advance(n)?;
        prog.add(n, sim.particles.len());
        if let (Some(v), Some(e)) = (vtk.as_mut(), out_every) {
            if sim.step % e == 0 {
                let t0 = std::time::Instant::now();
                v.write(out_index, sim.time, &sim.particles, &sim.walls, bounds)?;
                sim.timers.add("output", t0.elapsed());
                out_index += 1;
            }
        }
        if let (Some(text), Some(e)) = (loads.as_mut(), out_every) {
            if sim.step % e == 0 {
                let values = walls::load_values(&sim.take_wall_loads());
                *text += &format!("{:.9e}{values}\n", sim.time);
                std::fs::write(&loads_path, text.as_bytes())
                    .with_context(|| format!("{}: cannot write", loads_path.display()))?;
            }
        }
        if let Some(e) = rst_every {
            if sim.step % e == 0 {
                let t0 = std::time::Instant::now();
                restart::write(
                    &sim,
                    &restart_dir.join(format!("restart_{:012}.bin", sim.step)),
                )?;
                sim.timers.add("output", t0.elapsed());
            }
        }
        prog.report(sim.step, end_step, sim.time, sim.particles.len(), false);
    }
    prog.report(sim.step, end_step, sim.time, sim.particles.len(), true);
    let summary = RunSummary {
        steps: sim.step - start_step,
        particles: sim.particles.len(),
        removed: sim.removed,
        wall_seconds: prog.elapsed(),
        particle_steps_per_second: prog.rate(),
    };
    eprintln!(
        "finished: {} steps, {} particles, {} removed for leaving the domain, {} neighbour builds, {:.3e} particle-steps/s",
        summary.steps, summary.particles, summary.removed, sim.nbr.builds, summary.particle_steps_per_second
    );
    eprint!("{}", sim.timers.table());
    Ok(summary)
}
