//! The coupled run's output stage: VTK on its schedule, post/dem_monitor.csv, restart files
//! beside OpenFOAM's time folders, progress and the closing summary. A child of the driver:
//! it reads the driver's `Coupling` and the DEM through `dem_api`.

use super::*;

/// What the coupled run writes: VTK on its schedule, post/dem_monitor.csv (one line per
/// exchange, what users plot first, written through at once so a killed run keeps every line
/// up to its last exchange), restart files beside OpenFOAM's time folders, progress and the
/// closing summary.
pub(super) struct Output {
    vtk: Option<(VtkWriter, u64)>,
    bounds: (V3, V3),
    monitor: std::fs::File,
    monitor_path: std::path::PathBuf,
    line: String,
    progress: Progress,
    end_step: u64,
    t_sim0: f64,
    /// OpenFOAM's time at the first exchange [s].
    of_t0: f64,
    restart_dir: std::path::PathBuf,
    /// restart.interval [s] and the fluid time the next restart is due at [s].
    pub(super) restart_due: Option<(f64, f64)>,
    /// The DEM's time of the last restart written [s] (not written twice at one time).
    last_restart: Option<f64>,
    /// post/dust.csv, a line per exchange (with dust: dem/dust.rs).
    dust: Option<crate::io::atomic::LineLog>,
}

impl Output {
    pub(super) fn new(
        paths: &CasePaths,
        cfg: &Config,
        spec: &CouplingSpec,
        sim: &Simulation,
        c: &Coupling,
    ) -> Result<Self> {
        let vtk = match cfg.output.interval {
            Some(iv) => Some((
                VtkWriter::new(&paths.case_dir.join(&cfg.output.dir))?,
                ((iv / spec.coupling_time).round() as u64).max(1),
            )),
            None => None,
        };
        let post = paths.case_dir.join("post");
        std::fs::create_dir_all(&post)
            .with_context(|| format!("{}: cannot create", post.display()))?;
        // then per wall the mean force of the particles on it over the interval before the line
        let mut header = String::from("time,particles,mean_vx,mean_vy,mean_vz,mean_x,mean_y,mean_z,fluid_force_z,mean_slip_x,mean_slip_y,mean_slip_z,mean_eps");
        header += &walls::load_columns(&sim.walls);
        header.push('\n');
        let monitor_path = post.join("dem_monitor.csv");
        // a resumed run keeps the earlier run's lines before its start and continues the file
        let mut text = header.clone();
        if cfg.restart.from.is_some() {
            if let Ok(old) = std::fs::read_to_string(&monitor_path) {
                if old.starts_with(&header) {
                    for l in old[header.len()..].lines() {
                        let t = l.split(',').next().and_then(|t| t.parse::<f64>().ok());
                        if t.is_some_and(|t| t < sim.time - 0.5 * sim.dt)
                            && l.matches(',').count() == header.matches(',').count()
                        {
                            text += l;
                            text.push('\n');
                        }
                    }
                }
            }
        }
        let mut monitor = std::fs::File::create(&monitor_path)
            .with_context(|| format!("{}: cannot write", monitor_path.display()))?;
        use std::io::Write;
        monitor
            .write_all(text.as_bytes())
            .with_context(|| format!("{}: cannot write", monitor_path.display()))?;
        let restart_dir = paths
            .case_dir
            .join(cfg.restart.dir.as_deref().unwrap_or("restart"));
        if let Some(iv) = cfg.restart.interval {
            std::fs::create_dir_all(&restart_dir).with_context(|| {
                format!(
                    "{}: cannot create the restart folder",
                    restart_dir.display()
                )
            })?;
            eprintln!(
                "coupled: a DEM restart file every {iv} s of fluid time, each at a time OpenFOAM \
                 writes its fields (system/controlDict writeInterval), into {}",
                restart_dir.display()
            );
        }
        // post/dust.csv: the dust account at every exchange; a resumed run keeps the lines
        // before its start (the restart file holds the counts, so they continue)
        let dust = match sim.dust.as_ref().filter(|d| d.has_dust()) {
            Some(d) => {
                let path = post.join("dust.csv");
                let header = format!("{}\n", d.csv_header(&sim.walls));
                let before = |l: &str| {
                    let t = l.split(',').next().and_then(|t| t.parse::<f64>().ok());
                    t.is_some_and(|t| t < sim.time - 0.5 * sim.dt)
                };
                Some(if cfg.restart.from.is_some() {
                    crate::io::atomic::LineLog::resume(&path, &header, before)?.0
                } else {
                    crate::io::atomic::LineLog::create(&path, &header)?
                })
            }
            None => None,
        };
        let of_t0 = c.time0.1;
        // the run ends at OpenFOAM's endTime, which the handshake checked against end_time
        let of_end = c.link.handshake.end_time;
        let end_step = sim.step + ((of_end - of_t0) / sim.dt).round().max(0.0) as u64;
        Ok(Output {
            vtk,
            bounds: (sim.domain.min, sim.domain.max),
            monitor,
            monitor_path,
            line: String::new(),
            progress: Progress::new(cfg.output.progress_seconds, sim.step),
            end_step,
            t_sim0: sim.time,
            of_t0,
            restart_dir,
            restart_due: cfg.restart.interval.map(|iv| (iv, of_t0 + iv)),
            last_restart: None,
            dust,
        })
    }

    /// A restart file at this exchange (the DEM's state at the start of the interval), when
    /// restart.interval is due and OpenFOAM has just written its fields, or `always` (an
    /// interrupt); returns its path.
    pub(super) fn restart(
        &mut self,
        sim: &mut Simulation,
        always: bool,
    ) -> Result<Option<std::path::PathBuf>> {
        if self.last_restart == Some(sim.time) {
            return Ok(None);
        }
        let t = self.fluid_time(sim.time);
        let due = match self.restart_due.as_mut() {
            Some((iv, next)) => {
                if t >= *next - 0.5 * sim.dt {
                    while *next <= t + 0.5 * sim.dt {
                        *next += *iv;
                    }
                    true
                } else {
                    false
                }
            }
            None => false,
        };
        if !(due || always) {
            return Ok(None);
        }
        let t = Instant::now();
        std::fs::create_dir_all(&self.restart_dir).with_context(|| {
            format!(
                "{}: cannot create the restart folder",
                self.restart_dir.display()
            )
        })?;
        let path = self
            .restart_dir
            .join(format!("restart_{:012}.bin", sim.step));
        crate::io::restart::write(sim, &path)?;
        sim.timers.add("output", t.elapsed());
        self.last_restart = Some(sim.time);
        eprintln!(
            "coupled: restart {} at DEM t = {:.9e} s, beside OpenFOAM's time folder {:.9e}",
            path.display(),
            sim.time,
            self.fluid_time(sim.time)
        );
        Ok(Some(path))
    }

    /// The fluid time matching the DEM's time `t` [s].
    pub(super) fn fluid_time(&self, t: f64) -> f64 {
        t - self.t_sim0 + self.of_t0
    }

    /// output: the VTK file when due, and the monitor line of this exchange.
    pub(super) fn output(&mut self, sim: &mut Simulation, c: &Coupling, index: u64) -> Result<()> {
        if let Some((v, every)) = self.vtk.as_mut() {
            if index % *every == 0 {
                let t = Instant::now();
                v.write(
                    (index / *every) as usize,
                    sim.time,
                    &sim.particles,
                    &sim.walls,
                    self.bounds,
                )?;
                sim.timers.add("output", t.elapsed());
            }
        }
        let p = dem_api::view(sim);
        let n = p.x.len().max(1) as f64;
        let vm: V3 = p.v.iter().sum::<V3>() / n;
        let xm: V3 = p.x.iter().sum::<V3>() / n;
        let fz: f64 = dem_api::fluid_forces(sim, &c.props)
            .iter()
            .map(|f| f[2])
            .sum();
        // slip = particle velocity - fluid velocity at the particle (what drag laws see)
        let slip: V3 =
            p.v.iter()
                .zip(&c.pforces.fluid_velocity)
                .map(|(v, u)| v - u)
                .sum::<V3>()
                / n;
        let eps: f64 = c.pforces.eps.iter().sum::<f64>() / n;
        self.line = format!(
            "{:.9e},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
            sim.time, p.x.len(), vm[0], vm[1], vm[2], xm[0], xm[1], xm[2], fz, slip[0], slip[1], slip[2], eps
        );
        self.line += &walls::load_values(&sim.take_wall_loads());
        self.line.push('\n');
        // one write per line, unbuffered: on disk (page cache) even if the process is killed
        use std::io::Write;
        self.monitor
            .write_all(self.line.as_bytes())
            .with_context(|| format!("{}: cannot write", self.monitor_path.display()))?;
        if let (Some(log), Some(d)) = (self.dust.as_mut(), sim.dust.as_ref()) {
            log.line(&format!("{}\n", d.csv_line(&sim.particles, sim.time)))?;
        }
        Ok(())
    }

    /// The progress line, every few seconds.
    pub(super) fn progress(&mut self, sim: &Simulation, steps: u64) {
        let n = sim.particles.len();
        self.progress.add(steps, n);
        // the lost particles on the line as they go (a closed domain stops at the first)
        let (lost, lost_where) = dem_api::lost(sim);
        self.progress.set_lost(lost, lost_where);
        self.progress
            .set_uninserted(crate::dem::insertion::uninserted(&sim.inserters).0);
        self.progress
            .report(sim.step, self.end_step.max(sim.step), sim.time, n, false);
    }

    /// The last progress line, the monitor file and the stage-timer summary.
    pub(super) fn finish(&mut self, sim: &mut Simulation, t_run: Instant) -> Result<()> {
        let n = sim.particles.len();
        self.progress
            .report(sim.step, self.end_step.max(sim.step), sim.time, n, true);
        self.monitor
            .sync_data()
            .with_context(|| format!("{}: cannot write", self.monitor_path.display()))?;
        let seconds = |stages: &[&str]| -> f64 {
            stages.iter().map(|s| sim.timers.get(s).as_secs_f64()).sum()
        };
        let resolved = seconds(&RESOLVED_STAGES);
        let coupling =
            seconds(&["locate", "voidage", "forces", "averaging", "exchange"]) + resolved;
        eprintln!(
            "finished coupled run: {} steps, {} particles, {} removed; coupling overhead {:.1}% of the total",
            sim.step,
            n,
            sim.removed,
            100.0 * coupling / sim.timers.total().as_secs_f64().max(1e-12)
        );
        for line in crate::dem::insertion::uninserted_lines(&sim.inserters) {
            eprintln!("{line}");
        }
        // The table's total adds the fluid solve, which runs alongside the DEM: against the wall
        // clock of this process, `exchange` is mostly the DEM waiting for OpenFOAM.
        let wall = t_run.elapsed().as_secs_f64().max(1e-12);
        let exchange = sim.timers.get("exchange").as_secs_f64();
        eprintln!(
            "wall clock {:.3} s for {:.6e} s simulated: coupling (locate + voidage + forces + averaging + exchange) {:.1}% of the wall clock, of which exchange (including the wait for OpenFOAM) {:.1}%; locate + voidage + forces + averaging {:.1}%",
            wall,
            sim.time - self.t_sim0,
            100.0 * coupling / wall,
            100.0 * exchange / wall,
            100.0 * (coupling - exchange) / wall
        );
        if resolved > 0.0 {
            eprintln!(
                "resolved coupling overhead (coverage + resolved fields + resolved force + resolved exchange, the time OpenFOAM waits for the DEM at an exchange) {:.2}% of the wall clock ({:.3} s of {:.3} s)",
                100.0 * resolved / wall,
                resolved,
                wall
            );
        }
        eprint!("{}", sim.timers.table());
        Ok(())
    }
}
