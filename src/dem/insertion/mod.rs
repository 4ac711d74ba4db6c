//! Particle insertion: random non-overlapping packing of a count or a volume fraction into a box
//! or cylinder region at t = 0, a reproducible lattice, insertion at a rate (particles or kg
//! per second) into a region over a time window, and a stream through a planar face
//! (`stream.rs`). New particles never overlap each other, existing particles or walls.
//!
//! At a region face a sphere's centre stays one radius inside (so next to a wall the first
//! layer touches the wall, as in a poured bed). Where a region face lies on a periodic face of
//! the domain the packing continues through it: no margin there, overlaps tested by minimum
//! image (images of the spheres near the face are kept in the overlap grid), a lattice's
//! spacing along an axis the region spans periodically rounded up to divide the period.

use crate::dem::neighbours::Domain;
use crate::dem::particles::{Particles, V3};
use crate::dem::rng::Rng;
use crate::dem::spec::Vec3;
use crate::dem::walls::Wall;
use anyhow::{bail, Result};
use serde::Deserialize;
use std::collections::HashMap;

mod region;
pub mod stream;
mod template;
use region::{inside_region, sample_in_region};
pub use region::{region_bounds, region_volume, Region, Seams};
pub use stream::{uninserted, uninserted_lines, Face, StreamSpec};
pub use template::{Distribution, Motion, SizeSpec, Template, TemplateSpec};

/// An insertion command of the case.
#[derive(Debug, Clone, Deserialize)]
#[serde(remote = "Self", rename_all = "camelCase", deny_unknown_fields)]
pub enum Insertion {
    /// Random non-overlapping packing at t = 0 of a count or a solid volume fraction.
    Pack {
        template: String,
        region: Region,
        #[serde(default)]
        count: Option<usize>,
        #[serde(default)]
        volume_fraction: Option<f64>,
        #[serde(default)]
        velocity: Option<Vec3>,
        #[serde(default = "default_seed")]
        seed: u64,
    },
    /// A simple cubic lattice with the given spacing filling the region (reproducible starts,
    /// e.g. for benchmarks against other codes).
    Lattice {
        template: String,
        region: Region,
        spacing: f64,
        #[serde(default)]
        count: Option<usize>,
        #[serde(default)]
        velocity: Option<Vec3>,
    },
    /// Insertion at a rate over a time window, at random non-overlapping positions.
    Rate {
        template: String,
        region: Region,
        #[serde(default)]
        particles_per_second: Option<f64>,
        #[serde(default)]
        kg_per_second: Option<f64>,
        start: f64,
        end: f64,
        #[serde(default)]
        velocity: Option<Vec3>,
        #[serde(default = "default_seed")]
        seed: u64,
    },
    /// Particles entering through a planar face at a rate (stream.rs).
    Stream(StreamSpec),
}

// `{"type": ...}` objects whose errors keep the path of the bad field
crate::internally_tagged!(Insertion, "type");

/// The largest insertion speed of the commands [m/s] (0 without any).
pub fn max_speed(specs: &[Insertion]) -> f64 {
    specs
        .iter()
        .filter_map(|i| match i {
            Insertion::Pack { velocity, .. }
            | Insertion::Lattice { velocity, .. }
            | Insertion::Rate { velocity, .. } => {
                velocity.map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt())
            }
            Insertion::Stream(s) => Some(s.max_speed()),
        })
        .fold(0.0, f64::max)
}

/// The centres of the regions the commands insert into (a stream has none): where particles
/// start, for the guards' closed-domain test (`guards::closed_domain`).
pub fn region_centres(inserters: &[Inserter]) -> Vec<crate::dem::particles::V3> {
    inserters
        .iter()
        .filter_map(|i| match &i.spec {
            Insertion::Pack { region, .. }
            | Insertion::Lattice { region, .. }
            | Insertion::Rate { region, .. } => {
                let (lo, hi) = region_bounds(region);
                Some(crate::dem::particles::V3::from(lo).lerp(&hi.into(), 0.5))
            }
            Insertion::Stream(_) => None,
        })
        .collect()
}

fn default_seed() -> u64 {
    12345
}

/// The sphere volume of `crate::formulas` (the same expression: insertion counts stay
/// bit-identical).
pub use crate::formulas::sphere_volume;

/// Hash grid of spheres for overlap checks while inserting.
struct OverlapGrid {
    size: f64,
    cells: HashMap<(i64, i64, i64), Vec<(V3, f64)>>,
}

impl OverlapGrid {
    fn new(size: f64) -> Self {
        OverlapGrid {
            size,
            cells: HashMap::new(),
        }
    }
    fn key(&self, p: &V3) -> (i64, i64, i64) {
        (
            (p[0] / self.size).floor() as i64,
            (p[1] / self.size).floor() as i64,
            (p[2] / self.size).floor() as i64,
        )
    }
    fn insert(&mut self, p: V3, r: f64) {
        let k = self.key(&p);
        self.cells.entry(k).or_default().push((p, r));
    }

    /// Inserts the sphere and those of its periodic images that lie within `reach` of the
    /// region's bounds `lo`, `hi` (across a seam they are the neighbours a new sphere sees).
    fn insert_images(&mut self, p: V3, r: f64, seams: &Seams, bounds: &(Vec3, Vec3), reach: f64) {
        let (lo, hi) = bounds;
        let mut sh = [[0.0; 3]; 3];
        let mut n = [0usize; 3];
        for k in 0..3 {
            n[k] = seams.shifts(k, p[k], lo[k] - reach, hi[k] + reach, &mut sh[k]);
            if n[k] == 0 {
                return;
            }
        }
        for sx in &sh[0][..n[0]] {
            for sy in &sh[1][..n[1]] {
                for sz in &sh[2][..n[2]] {
                    self.insert(p + V3::new(*sx, *sy, *sz), r);
                }
            }
        }
    }

    /// True when a sphere (p, r) overlaps a stored sphere; valid for r <= size/2 and stored radii <= size/2.
    fn overlaps(&self, p: &V3, r: f64) -> bool {
        let (a, b, c) = self.key(p);
        for i in a - 1..=a + 1 {
            for j in b - 1..=b + 1 {
                for k in c - 1..=c + 1 {
                    if let Some(v) = self.cells.get(&(i, j, k)) {
                        for (q, rq) in v {
                            // touching is not overlapping, to round-off (a lattice beside
                            // another at spacing = diameter)
                            let d = (r + rq) * (1.0 - 1e-12);
                            if (p - q).norm_squared() < d * d {
                                return true;
                            }
                        }
                    }
                }
            }
        }
        false
    }
}

fn touches_wall(walls: &[Wall], p: &V3, r: f64) -> bool {
    walls.iter().any(|w| w.contact(p, r).is_some())
}

/// Grid of the particles already present near a region (expanded by the largest diameter),
/// with their periodic images there; and that reach.
fn grid_with_existing(
    parts: &Particles,
    reg: &Region,
    r_new_max: f64,
    seams: &Seams,
) -> (OverlapGrid, f64) {
    let rmax = parts.max_radius().max(r_new_max);
    let mut g = OverlapGrid::new(2.0 * rmax * 1.0001);
    let bounds = region_bounds(reg);
    let reach = 2.0 * rmax;
    let (lo, hi) = &bounds;
    let near = |x: &V3, k: usize| x[k] >= lo[k] - reach && x[k] <= hi[k] + reach;
    for i in 0..parts.len() {
        let x = &parts.x[i];
        // the cheap test first (most particles are far from a small region), images only
        // for what may reach it through a periodic face
        if (0..3).all(|k| seams.domain.periodic[k] || near(x, k)) {
            let dom = &seams.domain;
            let imaged = (0..3).any(|k| {
                let l = dom.max[k] - dom.min[k];
                dom.periodic[k]
                    && (!near(x, k) || x[k] + l <= hi[k] + reach || x[k] - l >= lo[k] - reach)
            });
            if imaged {
                g.insert_images(*x, parts.radius[i], seams, &bounds, reach);
            } else {
                g.insert(*x, parts.radius[i]);
            }
        }
    }
    (g, reach)
}

/// Runtime state of one insertion command.
#[derive(Debug, Clone)]
pub struct Inserter {
    pub spec: Insertion,
    pub template: usize,
    pub rng: Rng,
    /// Particles and mass inserted so far by this command.
    pub inserted: u64,
    pub inserted_mass: f64,
    /// Done (packs and lattices run once).
    pub done: bool,
    /// Next time a rate insertion looks for due particles (a stream: its next interval).
    pub next_time: f64,
    /// A stream's particles not inserted for lack of room, and their mass [kg].
    pub missed: u64,
    pub missed_mass: f64,
    /// A stream's remainder carried to its next interval (particles or kg; see stream.rs).
    pub carry: f64,
    /// A stream has warned of its first miss (not saved: a resumed run warns again).
    pub warned: bool,
    /// A stream's face geometry, built at its first interval (an STL face's triangles, area
    /// table and rim are then not rebuilt every interval).
    pub face: Option<stream::FaceGeom>,
}

impl Inserter {
    /// The case's insertion commands (validated: templates exist).
    pub fn all(specs: &[Insertion], templates: &[Template]) -> Vec<Inserter> {
        specs
            .iter()
            .map(|spec| {
                let tname = match spec {
                    Insertion::Pack { template, .. }
                    | Insertion::Lattice { template, .. }
                    | Insertion::Rate { template, .. } => template,
                    Insertion::Stream(s) => &s.template,
                };
                let seed = match spec {
                    Insertion::Pack { seed, .. } | Insertion::Rate { seed, .. } => *seed,
                    Insertion::Stream(s) => s.seed,
                    Insertion::Lattice { .. } => 0,
                };
                let start = match spec {
                    Insertion::Rate { start, .. } => *start,
                    Insertion::Stream(s) => s.start,
                    _ => 0.0,
                };
                Inserter {
                    spec: spec.clone(),
                    template: templates
                        .iter()
                        .position(|t| &t.name == tname)
                        .expect("validated"),
                    rng: Rng::new(seed),
                    inserted: 0,
                    inserted_mass: 0.0,
                    done: false,
                    next_time: start,
                    missed: 0,
                    missed_mass: 0.0,
                    carry: 0.0,
                    warned: false,
                    face: None,
                }
            })
            .collect()
    }

    /// Inserts what is due at time t; returns the number inserted. `index` names the command
    /// in errors; `dom` gives the periodic faces a packing continues through.
    #[allow(clippy::too_many_arguments)]
    pub fn insert_due(
        &mut self,
        index: usize,
        t: f64,
        dt: f64,
        parts: &mut Particles,
        templates: &[Template],
        walls: &[Wall],
        dom: &Domain,
    ) -> Result<usize> {
        if self.done {
            return Ok(0);
        }
        let tpl = &templates[self.template];
        match self.spec.clone() {
            Insertion::Stream(s) => self.stream_due(&s, index, t, dt, parts, tpl, walls, dom),
            Insertion::Pack {
                region,
                count,
                volume_fraction,
                velocity,
                ..
            } => {
                self.done = true;
                let v = velocity.map(V3::from).unwrap_or_else(V3::zeros);
                let target_volume = volume_fraction.map(|f| f * region_volume(&region));
                let target_count = count.unwrap_or(usize::MAX);
                let seams = Seams::of(&region, dom);
                let bounds = region_bounds(&region);
                let (mut grid, reach) =
                    grid_with_existing(parts, &region, tpl.max_radius(), &seams);
                let mut placed = 0usize;
                let mut volume = 0.0;
                let mut misses = 0usize;
                let mut r = tpl.sample_radius(&mut self.rng);
                while placed < target_count
                    && target_volume
                        .map(|tv| volume + 0.5 * sphere_volume(r) < tv)
                        .unwrap_or(true)
                {
                    let Some(p) = sample_in_region(&region, r, &mut self.rng, &seams) else {
                        bail!(
                            "insertion[{index}]: a particle of radius {r:e} m does not fit in the region: expected a region larger than the particle diameter"
                        );
                    };
                    if grid.overlaps(&p, r) || touches_wall(walls, &p, r) {
                        misses += 1;
                        if misses > 20000 + 200 * placed.max(1).min(1000) {
                            let want =
                                count.map(|c| format!("{c} particles")).unwrap_or_else(|| {
                                    format!("volume fraction {}", volume_fraction.unwrap_or(0.0))
                                });
                            bail!(
                                "insertion[{index}]: could place only {placed} particles (volume fraction {:.3}) of the {want} asked for in its region without overlaps: expected fewer particles or a larger region (random packing reaches about 0.3)",
                                volume / region_volume(&region)
                            );
                        }
                        continue;
                    }
                    misses = 0;
                    grid.insert_images(p, r, &seams, &bounds, reach);
                    parts.push(p, v, r, tpl.density, tpl.material);
                    tpl.place(parts);
                    self.inserted += 1;
                    self.inserted_mass += *parts.mass.last().unwrap();
                    volume += sphere_volume(r);
                    placed += 1;
                    r = tpl.sample_radius(&mut self.rng);
                }
                Ok(placed)
            }
            Insertion::Lattice {
                region,
                spacing,
                count,
                velocity,
                ..
            } => {
                self.done = true;
                let v = velocity.map(V3::from).unwrap_or_else(V3::zeros);
                let r = tpl.max_radius();
                if spacing < 2.0 * r {
                    bail!("insertion[{index}].spacing: {spacing:e} m: expected at least the particle diameter {:e} m", 2.0 * r);
                }
                let (lo, hi) = region_bounds(&region);
                let seams = Seams::of(&region, dom);
                let mut n: Vec<usize> = (0..3)
                    .map(|k| ((hi[k] - lo[k]) / spacing).floor().max(0.0) as usize)
                    .collect();
                // along an axis the region spans periodically the lattice continues through the
                // seam: as many sites as fit, the spacing stretched to divide the period
                let mut step = [spacing; 3];
                for k in 0..3 {
                    if seams.lo[k] && seams.hi[k] {
                        let l = hi[k] - lo[k];
                        n[k] = (l / spacing * (1.0 + 1e-12)).floor().max(1.0) as usize;
                        step[k] = l / n[k] as f64;
                    }
                }
                let limit = count.unwrap_or(usize::MAX);
                // sites taken by particles already present (an earlier insertion) are skipped,
                // as a pack skips them: no insertion places a particle into another
                let (grid, _) = grid_with_existing(parts, &region, r, &seams);
                let mut taken = 0usize;
                let mut placed = 0;
                'outer: for kz in 0..n[2] {
                    for ky in 0..n[1] {
                        for kx in 0..n[0] {
                            let p = V3::new(
                                lo[0] + (kx as f64 + 0.5) * step[0],
                                lo[1] + (ky as f64 + 0.5) * step[1],
                                lo[2] + (kz as f64 + 0.5) * step[2],
                            );
                            if !inside_region(&region, &p, r, &seams) || touches_wall(walls, &p, r)
                            {
                                continue;
                            }
                            if placed >= limit {
                                break 'outer;
                            }
                            if grid.overlaps(&p, r) {
                                taken += 1;
                                continue;
                            }
                            parts.push(
                                p,
                                v,
                                tpl.sample_radius(&mut self.rng),
                                tpl.density,
                                tpl.material,
                            );
                            self.inserted += 1;
                            self.inserted_mass += *parts.mass.last().unwrap();
                            placed += 1;
                        }
                    }
                }
                if placed == 0 && taken > 0 {
                    bail!("insertion[{index}]: every one of the {taken} sites of the lattice overlaps particles already present (an earlier insertion into the same region?): expected a region apart from them");
                }
                if placed == 0 {
                    bail!("insertion[{index}]: the lattice of spacing {spacing:e} m has no site in its region: expected a region larger than the spacing");
                }
                if let Some(c) = count {
                    if placed < c {
                        bail!("insertion[{index}]: the lattice holds only {placed} free sites of the {c} asked for ({taken} overlap particles already present): expected a smaller spacing or a larger region");
                    }
                }
                if taken > 0 {
                    eprintln!("warning: insertion[{index}]: {taken} of the lattice's sites overlap particles already present and stay empty; {placed} placed");
                }
                Ok(placed)
            }
            Insertion::Rate {
                region,
                particles_per_second,
                kg_per_second,
                start,
                end,
                velocity,
                ..
            } => {
                if t + 0.5 * dt < self.next_time {
                    return Ok(0);
                }
                // batches: at most 200 over the window, so overlap grids are built rarely
                self.next_time = (self.next_time + (end - start) / 200.0).max(t + dt);
                let tt = t.min(end) - start;
                let v = velocity.map(V3::from).unwrap_or_else(V3::zeros);
                let seams = Seams::of(&region, dom);
                let bounds = region_bounds(&region);
                let (mut grid, reach) =
                    grid_with_existing(parts, &region, tpl.max_radius(), &seams);
                let mut placed = 0;
                let mut misses = 0;
                loop {
                    let due = match (particles_per_second, kg_per_second) {
                        (Some(rate), _) => (self.inserted as f64) < (rate * tt).floor(),
                        (_, Some(rate)) => self.inserted_mass < rate * tt,
                        _ => false,
                    };
                    if !due {
                        break;
                    }
                    let r = tpl.sample_radius(&mut self.rng);
                    let Some(p) = sample_in_region(&region, r, &mut self.rng, &seams) else {
                        bail!("insertion[{index}]: a particle of radius {r:e} m does not fit in the region");
                    };
                    if grid.overlaps(&p, r) || touches_wall(walls, &p, r) {
                        misses += 1;
                        if misses > 2000 {
                            // region full for now: try again next batch
                            eprintln!(
                                "warning: insertion[{index}] at t = {t:.4e} s: region full, {} particles behind schedule",
                                match particles_per_second {
                                    Some(rate) => ((rate * tt).floor() - self.inserted as f64).max(0.0) as u64,
                                    None => 0,
                                }
                            );
                            break;
                        }
                        continue;
                    }
                    misses = 0;
                    grid.insert_images(p, r, &seams, &bounds, reach);
                    parts.push(p, v, r, tpl.density, tpl.material);
                    tpl.place(parts);
                    self.inserted += 1;
                    self.inserted_mass += *parts.mass.last().unwrap();
                    placed += 1;
                }
                if t >= end {
                    self.done = true;
                }
                Ok(placed)
            }
        }
    }
}
