//! Running a DEM case: output and restart schedule, progress, the stage-timer table.

use crate::dem::sim::Simulation;
use crate::dem::walls;
use crate::io::atomic::LineLog;
use crate::io::config::{CasePaths, Config};
use crate::io::progress::Progress;
use crate::io::restart;
use crate::io::vtk::VtkWriter;
use crate::io::vtp::{write_wear_totals, WearOutput};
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

/// A run stopped by SIGINT or SIGTERM after writing its restart file and summary; `foamdem`
/// exits with 128 + `signal` (130, 143).
#[derive(Debug, Clone)]
pub struct Interrupted {
    pub signal: i32,
    pub step: u64,
    pub time: f64,
    pub restart: std::path::PathBuf,
}

impl std::fmt::Display for Interrupted {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        write!(
            f,
            "interrupted by {} at step {}, t = {:.6e} s; restart written to {}",
            crate::signals::name(self.signal),
            self.step,
            self.time,
            self.restart.display()
        )
    }
}

impl std::error::Error for Interrupted {}

impl Interrupted {
    /// The exit status of a process stopped so (the shells' 128 + signal).
    pub fn exit_code(&self) -> i32 {
        128 + self.signal
    }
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
    // what the mesh checks found (their errors refused the build above)
    for w in &limits_sim.walls {
        if let Some(m) = w.mesh() {
            for l in &m.report {
                eprintln!("{}: {l}", paths.json.display());
            }
        }
    }
    let lim = &limits_sim.limits;
    // the dt limits resolve collisions: a case where none can happen has none to resolve
    if crate::case::advice::no_contact(cfg).is_none() {
        if let Some(msg) = lim.refuse(cfg.accept_large_dt) {
            bail!("{}: {msg}", paths.json.display());
        }
        for w in lim.warnings() {
            eprintln!("warning: {}: {w}", paths.json.display());
        }
    }
    match &cfg.restart.from {
        Some(f) => {
            let mut sim = limits_sim;
            let path = paths.case_dir.join(f);
            restart::read_accepting(&mut sim, &path, &cfg.restart.accept_changes).context(file)?;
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

/// What `foamdem check` says of `restart.from`: the file's integrity and that it belongs to
/// this case (the same comparison as the resume, on a run built but not started).
pub fn check_restart(paths: &CasePaths, cfg: &Config) -> Result<Option<String>> {
    let Some(f) = &cfg.restart.from else {
        return Ok(None);
    };
    let path = paths.case_dir.join(f);
    let mut sim = Simulation::from_config_unstarted(cfg)?;
    restart::read_accepting(&mut sim, &path, &cfg.restart.accept_changes)?;
    Ok(Some(format!(
        "restart: resumes from {} at step {} (t = {:.6e} s)",
        path.display(),
        sim.step,
        sim.time
    )))
}

/// Whether `name` is one the run loop gives restart files (`restart_` and 12 digits, `.bin`)
/// or a temporary of one.
fn is_restart_file(name: &str) -> bool {
    let name = name
        .strip_prefix('.')
        .and_then(|n| n.split_once(".tmp").map(|(n, _)| n))
        .unwrap_or(name);
    name.strip_prefix("restart_")
        .and_then(|r| r.strip_suffix(".bin"))
        .is_some_and(|d| d.len() == 12 && d.bytes().all(|b| b.is_ascii_digit()))
}

/// Removes the restart files an earlier run left in `dir` (only the names the run loop
/// writes; copies under other names stay); returns how many.
fn clear_restart_files(dir: &std::path::Path) -> Result<usize> {
    let mut removed = 0;
    for e in std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list", dir.display()))?
        .flatten()
    {
        if is_restart_file(&e.file_name().to_string_lossy()) {
            std::fs::remove_file(e.path())
                .with_context(|| format!("{}: cannot remove", e.path().display()))?;
            removed += 1;
        }
    }
    Ok(removed)
}

/// Runs a case to its end time, writing VTK and restart files on their schedules. On SIGINT
/// or SIGTERM it finishes the step, writes a restart file and the summary, and returns
/// [`Interrupted`] as the error.
pub fn run_dem(paths: &CasePaths, cfg: &Config) -> Result<RunSummary> {
    crate::signals::install().context("cannot install the SIGINT/SIGTERM handlers")?;
    let mut sim = prepare(paths, cfg)?;
    let resumed = cfg.restart.from.is_some();
    // half a step: output times of two runs of the case agree to far better than that
    let tol = 0.5 * sim.dt;
    let vtk_dir = paths.case_dir.join(&cfg.output.dir);
    // a fresh run clears the series an earlier run left (the names foamdem writes, nothing
    // else); a resumed one keeps the entries before its start and appends
    let mut vtk = match (cfg.output.interval, resumed) {
        (None, _) => None,
        (Some(_), false) => {
            let (w, removed) = VtkWriter::fresh(&vtk_dir)?;
            if removed > 0 {
                eprintln!(
                    "removed {removed} VTK files of an earlier run from {}",
                    vtk_dir.display()
                );
            }
            Some(w)
        }
        (Some(_), true) => Some(VtkWriter::resume(&vtk_dir, sim.time, tol)?),
    };
    // mesh walls' per-triangle loads and wear: a .vtp series each next to the VTK files
    let mut wear_out = match (&sim.mesh_loads, cfg.output.interval) {
        (Some(l), Some(_)) => Some(WearOutput::new(
            &vtk_dir,
            l,
            resumed.then_some((sim.time, tol)),
        )?),
        _ => None,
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
        if !resumed {
            let removed = clear_restart_files(&restart_dir)?;
            if removed > 0 {
                eprintln!(
                    "removed {removed} restart files of an earlier run from {}",
                    restart_dir.display()
                );
            }
        }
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
            write_wear(&mut wear_out, out_index, &sim)?;
            out_index += 1;
        }
    }
    // post/wall_loads.csv, a line per output: the mean force of the particles on each wall
    // since the previous line (what load cells under the walls would read)
    // (the header written whole, then a line appended per output: a stopped run keeps every
    // line written)
    let loads_path = paths.case_dir.join("post").join("wall_loads.csv");
    // (a resumed run keeps the lines up to its start and appends)
    let loads_header = format!("time{}\n", walls::load_columns(&sim.walls));
    let mut loads = match (out_every.is_some() && !sim.walls.is_empty(), resumed) {
        (false, _) => None,
        (true, false) => Some(LineLog::create(&loads_path, &loads_header)?),
        (true, true) => {
            let until = sim.time + tol;
            let (log, _) = LineLog::resume(&loads_path, &loads_header, |line| {
                line.split(',')
                    .next()
                    .and_then(|t| t.trim().parse::<f64>().ok())
                    .is_some_and(|t| t < until)
            })?;
            Some(log)
        }
    };
    sim.take_wall_loads();
    // post/dust.csv, a line per output: dust emitted, airborne, deposited per wall, left per
    // face and opening (src/dem/dust.rs); a resumed run continues the counts (the restart
    // file holds them)
    let mut dust_log = match (&sim.dust, out_every) {
        (Some(d), Some(_)) if d.has_dust() => {
            let path = paths.case_dir.join("post").join("dust.csv");
            let header = format!("{}\n", d.csv_header(&sim.walls));
            Some(LineLog::create(&path, &header)?)
        }
        _ => None,
    };
    // an analytic air flow (dust studies): its drag refreshed before every step
    let analytic = match &cfg.fluid {
        Some(f) => Some(crate::coupling::analytic::AnalyticFluid::attach(
            &mut sim, f,
        )?),
        None => None,
    };
    let mut prog = Progress::new(cfg.output.progress_seconds, sim.step);
    let start_step = sim.step;
    // steps per call of `advance`: at most 200, and about 0.25 s of work, so progress lines
    // and a stop request are seen soon (how a run is cut into calls changes no result; each
    // call costs one integration pass more: about 1% with 20 steps a call)
    let mut chunk = 1u64;
    let mut stop = crate::signals::requested();
    while sim.step < end_step && stop.is_none() {
        // run up to the next event
        let mut next = end_step.min(sim.step + chunk);
        for e in [out_every, rst_every].into_iter().flatten() {
            next = next.min((sim.step / e + 1) * e);
        }
        let n = next - sim.step;
        let t0 = std::time::Instant::now();
        let advanced = match &analytic {
            Some(a) => a.advance(&mut sim, n),
            None => sim.advance(n),
        };
        if let Err(e) = advanced {
            // a guard stopped the run: what was computed is written as a last output first
            if let (true, Some(v)) = (e.is::<crate::dem::guards::Stop>(), vtk.as_mut()) {
                v.write(out_index, sim.time, &sim.particles, &sim.walls, bounds)?;
                eprintln!(
                    "wrote the state at the stop as output {out_index} (t = {:.6e} s)",
                    sim.time
                );
            }
            return Err(e);
        }
        let per_step = t0.elapsed().as_secs_f64() / n as f64;
        chunk = ((0.25 / per_step.max(1e-9)) as u64).clamp(1, 200);
        prog.add(n, sim.particles.len());
        prog.set_lost(sim.removed, sim.guards.lost_where());
        prog.set_uninserted(crate::dem::insertion::uninserted(&sim.inserters).0);
        if let (Some(v), Some(e)) = (vtk.as_mut(), out_every) {
            if sim.step % e == 0 {
                let t0 = std::time::Instant::now();
                v.write(out_index, sim.time, &sim.particles, &sim.walls, bounds)?;
                write_wear(&mut wear_out, out_index, &sim)?;
                sim.timers.add("output", t0.elapsed());
                out_index += 1;
            }
        }
        if let (Some(log), Some(e)) = (loads.as_mut(), out_every) {
            if sim.step % e == 0 {
                let values = walls::load_values(&sim.take_wall_loads());
                log.line(&format!("{:.9e}{values}\n", sim.time))?;
            }
        }
        if let (Some(log), Some(d), Some(e)) = (dust_log.as_mut(), sim.dust.as_ref(), out_every) {
            if sim.step % e == 0 {
                log.line(&format!("{}\n", d.csv_line(&sim.particles, sim.time)))?;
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
        stop = crate::signals::requested();
    }
    prog.report(sim.step, end_step, sim.time, sim.particles.len(), true);
    if let Some(l) = &sim.mesh_loads {
        let post = paths.case_dir.join("post");
        let mesh = |k: u32| &*sim.walls[k as usize].mesh().expect("a mesh wall").wall.mesh;
        for f in write_wear_totals(&post, l, mesh)? {
            eprintln!("wrote {}", f.display());
        }
    }
    let interrupted = match stop {
        Some(signal) => {
            let path = restart_dir.join(format!("restart_{:012}.bin", sim.step));
            std::fs::create_dir_all(&restart_dir).with_context(|| {
                format!(
                    "{}: cannot create the restart folder",
                    restart_dir.display()
                )
            })?;
            restart::write(&sim, &path)?;
            Some(Interrupted {
                signal,
                step: sim.step,
                time: sim.time,
                restart: path,
            })
        }
        None => None,
    };
    let summary = RunSummary {
        steps: sim.step - start_step,
        particles: sim.particles.len(),
        removed: sim.removed,
        wall_seconds: prog.elapsed(),
        particle_steps_per_second: prog.rate(),
    };
    eprintln!(
        "{}: {} steps, {} particles, {} removed for leaving the domain, {} neighbour builds, {:.3e} particle-steps/s",
        if interrupted.is_some() { "stopped" } else { "finished" },
        summary.steps, summary.particles, summary.removed, sim.nbr.builds, summary.particle_steps_per_second
    );
    for line in crate::dem::insertion::uninserted_lines(&sim.inserters) {
        eprintln!("{line}");
    }
    eprint!("{}", sim.timers.table());
    match interrupted {
        Some(i) => Err(i.into()),
        None => Ok(summary),
    }
}

/// Writes output `index` of the mesh walls' loads and wear (if the run has them), each mesh at
/// its vertices now.
fn write_wear(out: &mut Option<WearOutput>, index: usize, sim: &Simulation) -> Result<()> {
    if let (Some(w), Some(l)) = (out.as_mut(), sim.mesh_loads.as_ref()) {
        w.write(index, sim.time, l, |k| {
            let m = &sim.walls[k as usize].mesh().expect("a mesh wall").wall;
            (&*m.mesh, m.world_vertices())
        })?;
    }
    Ok(())
}
