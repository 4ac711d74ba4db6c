//! The `foamdem` command: run or check a case.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use foamdem::case::{CasePaths, Config, Insertion, RollingSpec};
use foamdem::dem::contact::EpsdSpec;
use foamdem::dem::insertion::{region_volume, Template};
use foamdem::dem::materials::MaterialTable;
use std::path::PathBuf;

#[derive(Parser)]
#[command(
    name = "foamdem",
    version,
    about = "DEM engine coupled to OpenFOAM (CFD-DEM)"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the case in CASE (a case folder with DEM/dem.json, or the JSON file itself).
    Run {
        #[arg(default_value = ".")]
        case: PathBuf,
    },
    /// Validate the input without running: models, particle count, time-step limits, memory.
    Check {
        #[arg(default_value = ".")]
        case: PathBuf,
    },
    /// Test DEM side of the OpenFOAM coupling: prescribes coupling fields from
    /// DEM/prescribed.json (verifies the solver and the link without particles).
    #[cfg(feature = "mpi")]
    Prescribe {
        #[arg(default_value = ".")]
        case: PathBuf,
    },
}

fn main() {
    let cli = Cli::parse();
    let r = match cli.cmd {
        Cmd::Run { case } => run(case),
        Cmd::Check { case } => check(case),
        #[cfg(feature = "mpi")]
        Cmd::Prescribe { case } => foamdem::coupling::prescribed::run_prescribed(&case),
    };
    if let Err(e) = r {
        // a run stopped by a signal ends as the shells expect (128 + signal)
        if let Some(i) = e.downcast_ref::<foamdem::run::Interrupted>() {
            eprintln!("foamdem: {i}");
            std::process::exit(i.exit_code());
        }
        eprintln!("foamdem: error: {e:#}");
        std::process::exit(1);
    }
}

fn run(case: PathBuf) -> Result<()> {
    let paths = CasePaths::resolve(&case)?;
    let cfg = Config::load(&paths.json)?;
    match &cfg.coupling {
        None => {
            foamdem::run::run_dem(&paths, &cfg)?;
        }
        #[cfg(feature = "mpi")]
        Some(spec) => foamdem::coupling::driver::run_coupled(&paths, &cfg, spec)?,
        #[cfg(not(feature = "mpi"))]
        Some(_) => anyhow::bail!(
            "{}: has a `coupling` section, but this foamdem was built without MPI",
            paths.json.display()
        ),
    }
    Ok(())
}

/// Particles a case will hold (estimated for volume fractions and rates).
fn particle_estimate(cfg: &Config, templates: &[Template]) -> f64 {
    cfg.insertion
        .iter()
        .map(|ins| {
            let tpl = |name: &str| {
                templates
                    .iter()
                    .find(|t| t.name == name)
                    .expect("validated")
            };
            match ins {
                Insertion::Pack { count: Some(c), .. } => *c as f64,
                Insertion::Pack {
                    template,
                    region,
                    volume_fraction,
                    ..
                } => {
                    volume_fraction.unwrap_or(0.0) * region_volume(region)
                        / tpl(template).mean_volume()
                }
                Insertion::Lattice { count: Some(c), .. } => *c as f64,
                Insertion::Lattice {
                    region, spacing, ..
                } => region_volume(region) / spacing.powi(3),
                Insertion::Rate {
                    template,
                    particles_per_second,
                    kg_per_second,
                    start,
                    end,
                    ..
                } => {
                    let t = tpl(template);
                    match (particles_per_second, kg_per_second) {
                        (Some(r), _) => r * (end - start),
                        (_, Some(r)) => r * (end - start) / (t.density * t.mean_volume()),
                        _ => 0.0,
                    }
                }
            }
        })
        .sum()
}

fn check(case: PathBuf) -> Result<()> {
    let paths = CasePaths::resolve(&case)?;
    let cfg = Config::load(&paths.json)?;
    let mats = MaterialTable::new(&cfg.materials, &cfg.pair_overrides)?;
    let templates = Template::all(&cfg.templates, &mats);
    let lim = foamdem::case::build::limits(&cfg, &mats, &templates, &cfg.contact.build());
    println!("case: {}", paths.json.display());
    println!("contact model: {:?}", cfg.contact);
    println!(
        "rolling model: {}",
        match &cfg.rolling {
            None => "none".to_string(),
            Some(RollingSpec::Cdt(_)) => "cdt".into(),
            Some(RollingSpec::Epsd(EpsdSpec { damping_ratio })) =>
                format!("epsd (damping ratio {damping_ratio})"),
        }
    );
    println!("materials: {}", mats.names.join(", "));
    println!("walls: {}", cfg.walls.len());
    let n = particle_estimate(&cfg, &templates);
    println!("particles: about {:.0}", n);
    println!(
        "dt: {:.3e} s, end time {:.3e} s ({:.0} steps)",
        cfg.dt,
        cfg.end_time,
        cfg.end_time / cfg.dt
    );
    if let Some(tr) = lim.rayleigh {
        println!(
            "Rayleigh time T_R: {:.3e} s (dt = {:.3} T_R; practice <= 0.2, refused above 0.5)",
            tr,
            cfg.dt / tr
        );
    }
    println!(
        "contact time at {:.3} m/s: {:.3e} s ({:.1} steps per contact; practice >= 20)",
        lim.impact_speed,
        lim.contact_time,
        lim.steps_per_contact()
    );
    // per particle: state arrays ~ 160 B, wall springs 24 B per wall, ~7 listed pairs of ~110 B
    let per = 160.0 + 24.0 * cfg.walls.len() as f64 + 7.0 * 110.0;
    println!("memory: about {:.1} MB", n * per / 1e6);
    if let Some(line) = foamdem::run::check_restart(&paths, &cfg)
        .with_context(|| format!("{}: restart.from", paths.json.display()))?
    {
        println!("{line}");
    }
    if let Some(c) = &cfg.coupling {
        let lines = foamdem::coupling::case_check::check_case(
            &paths.case_dir,
            &paths.json,
            c.forces.model_type,
            c.coupling_time,
        )?;
        for l in lines {
            println!("{l}");
        }
    }
    for w in lim.warnings() {
        println!("warning: {w}");
    }
    if let Some(msg) = lim.refuse(cfg.accept_large_dt) {
        anyhow::bail!("{}: {msg}", paths.json.display());
    }
    println!("check passed");
    Ok(())
}
