//! Restart files: the whole state of a DEM run (particles in their current order, every
//! per-particle property, contact and wall springs, the neighbour list as built, walls,
//! insertion generators, step and time), so a resumed run is bit-identical to one that never
//! stopped. Little-endian binary, a magic word and a version first.

use crate::dem::particles::V3;
use crate::dem::sim::Simulation;
use crate::dem::walls::Shape;
use anyhow::{bail, Context, Result};
use std::path::Path;

const MAGIC: &[u8; 16] = b"FOAMDEM-RESTART\0";
const VERSION: u32 = 2;

#[derive(Default)]
struct W(Vec<u8>);

impl W {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|x| self.f64(*x));
    }
    fn v3s(&mut self, v: &[V3]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|x| x.iter().for_each(|c| self.f64(*c)));
    }
    fn u32s(&mut self, v: &[u32]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|x| self.u64(*x as u64));
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
}

struct R<'a> {
    b: &'a [u8],
    at: usize,
    file: String,
}

impl R<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.at + n > self.b.len() {
            bail!(
                "{}: restart file truncated at byte {}: expected {} more bytes",
                self.file,
                self.at,
                n
            );
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.take(8)?.try_into().unwrap()))
    }
    fn len(&mut self) -> Result<usize> {
        let n = self.u64()? as usize;
        if n > self.b.len() {
            bail!(
                "{}: corrupt restart file: list length {n} at byte {}",
                self.file,
                self.at
            );
        }
        Ok(n)
    }
    fn f64s(&mut self) -> Result<Vec<f64>> {
        let n = self.len()?;
        (0..n).map(|_| self.f64()).collect()
    }
    fn v3s(&mut self) -> Result<Vec<V3>> {
        let n = self.len()?;
        (0..n)
            .map(|_| Ok(V3::new(self.f64()?, self.f64()?, self.f64()?)))
            .collect()
    }
    fn u32s(&mut self) -> Result<Vec<u32>> {
        let n = self.len()?;
        (0..n).map(|_| Ok(self.u64()? as u32)).collect()
    }
    fn str(&mut self) -> Result<String> {
        let n = self.len()?;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
}

/// Writes the state of `sim` to `path` (through a temporary file, so no half-written restart).
pub fn write(sim: &Simulation, path: &Path) -> Result<()> {
    let mut w = W::default();
    w.0.extend_from_slice(MAGIC);
    w.u64(VERSION as u64);
    w.u64(sim.step);
    w.f64(sim.time);
    w.u64(sim.removed);
    let p = &sim.particles;
    w.u64(p.len() as u64);
    w.u64(p.next_id);
    w.u64(p.n_walls as u64);
    w.u64(p.wall_roll_on as u64);
    w.u64(p.id.len() as u64);
    p.id.iter().for_each(|x| w.u64(*x));
    for a in [&p.x, &p.v, &p.w, &p.f, &p.t] {
        w.v3s(a);
    }
    for a in [&p.radius, &p.mass, &p.inv_mass, &p.inv_inertia] {
        w.f64s(a);
    }
    w.u32s(&p.material.iter().map(|m| *m as u32).collect::<Vec<_>>());
    w.v3s(&p.wall_shear);
    w.v3s(&p.wall_roll);
    w.u64(p.props.scalars.len() as u64);
    for (name, def, vals) in &p.props.scalars {
        w.str(name);
        w.f64(*def);
        w.f64s(vals);
    }
    w.u64(p.props.vectors.len() as u64);
    for (name, def, vals) in &p.props.vectors {
        w.str(name);
        w.v3s(&[*def]);
        w.v3s(vals);
    }
    // neighbour list exactly as built
    let nb = &sim.nbr;
    w.f64(nb.skin);
    w.u64(nb.builds);
    w.u32s(
        &nb.pairs
            .iter()
            .flat_map(|p| [p[0], p[1]])
            .collect::<Vec<_>>(),
    );
    w.v3s(&nb.shear);
    w.v3s(&nb.roll);
    w.u32s(&nb.first);
    w.u32s(&nb.slab_start);
    w.u64(nb.slab_wrap as u64);
    w.v3s(&nb.x0);
    // walls (moving walls have moved)
    w.u64(sim.walls.len() as u64);
    for wall in &sim.walls {
        match &wall.shape {
            Shape::Plane(pl) => w.v3s(&[pl.point, pl.normal]),
            Shape::Cylinder(c) => w.f64s(&[c.centre[0], c.centre[1], c.min, c.max]),
        }
    }
    // insertion generators
    w.u64(sim.inserters.len() as u64);
    for ins in &sim.inserters {
        w.u64(ins.rng.state);
        w.u64(ins.inserted);
        w.f64(ins.inserted_mass);
        w.u64(ins.done as u64);
        w.f64(ins.next_time);
    }
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, &w.0)
        .with_context(|| format!("{}: cannot write restart file", tmp.display()))?;
    std::fs::rename(&tmp, path)
        .with_context(|| format!("{}: cannot write restart file", path.display()))?;
    Ok(())
}

/// Loads a restart file into a run built from the same case (`Simulation::from_config` with
/// no insertion done yet); checks that the case and the file agree.
/// Reads and checks the magic word and format version at the start of a restart file.
fn header(r: &mut R) -> Result<()> {
    if r.take(16)? != MAGIC {
        bail!("{}: not a foamdem restart file (bad magic word)", r.file);
    }
    let v = r.u64()?;
    if v != VERSION as u64 {
        bail!(
            "{}: restart version {v}: expected {VERSION} (written by another foamdem version)",
            r.file
        );
    }
    Ok(())
}

/// Checks that `path` is a restart file this build can resume from (magic word and format
/// version only), for `foamdem check`.
pub fn check_header(path: &Path) -> Result<()> {
    use std::io::Read;
    let mut bytes = Vec::with_capacity(24);
    std::fs::File::open(path)
        .and_then(|f| f.take(24).read_to_end(&mut bytes))
        .with_context(|| format!("{}: cannot read restart file", path.display()))?;
    header(&mut R {
        b: &bytes,
        at: 0,
        file: path.display().to_string(),
    })
}

pub fn read(sim: &mut Simulation, path: &Path) -> Result<()> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{}: cannot read restart file", path.display()))?;
    let file = path.display().to_string();
    let mut r = R {
        b: &bytes,
        at: 0,
        file: file.clone(),
    };
    header(&mut r)?;
    sim.step = r.u64()?;
    sim.time = r.f64()?;
    sim.removed = r.u64()?;
    let n = r.u64()? as usize;
    let p = &mut sim.particles;
    p.next_id = r.u64()?;
    let nw = r.u64()? as usize;
    if nw != p.n_walls {
        bail!(
            "{file}: {nw} walls in the restart file: expected {} as in the case",
            p.n_walls
        );
    }
    let roll_on = r.u64()? != 0;
    if roll_on != p.wall_roll_on {
        bail!("{file}: the restart file and the case disagree on the rolling model's history");
    }
    let nid = r.len()?;
    p.id = (0..nid).map(|_| r.u64()).collect::<Result<_>>()?;
    p.x = r.v3s()?;
    p.v = r.v3s()?;
    p.w = r.v3s()?;
    p.f = r.v3s()?;
    p.t = r.v3s()?;
    p.radius = r.f64s()?;
    p.mass = r.f64s()?;
    p.inv_mass = r.f64s()?;
    p.inv_inertia = r.f64s()?;
    p.material = r.u32s()?.into_iter().map(|m| m as u16).collect();
    p.wall_shear = r.v3s()?;
    p.wall_roll = r.v3s()?;
    if p.x.len() != n || p.id.len() != n || p.material.len() != n || p.wall_shear.len() != n * nw {
        bail!("{file}: corrupt restart file: per-particle arrays disagree with the count {n}");
    }
    if p.material
        .iter()
        .any(|m| *m as usize >= sim.materials.len())
    {
        bail!(
            "{file}: a particle's material index is beyond the case's {} materials",
            sim.materials.len()
        );
    }
    p.props.scalars.clear();
    for _ in 0..r.u64()? {
        let name = r.str()?;
        let def = r.f64()?;
        p.props.scalars.push((name, def, r.f64s()?));
    }
    p.props.vectors.clear();
    for _ in 0..r.u64()? {
        let name = r.str()?;
        let def = r.v3s()?[0];
        p.props.vectors.push((name, def, r.v3s()?));
    }
    let nb = &mut sim.nbr;
    nb.skin = r.f64()?;
    nb.builds = r.u64()?;
    nb.pairs = r.u32s()?.chunks(2).map(|c| [c[0], c[1]]).collect();
    nb.shear = r.v3s()?;
    nb.roll = r.v3s()?;
    nb.first = r.u32s()?;
    nb.slab_start = r.u32s()?;
    nb.slab_wrap = r.u64()? != 0;
    nb.x0 = r.v3s()?;
    if nb
        .pairs
        .iter()
        .any(|p| p[0] as usize >= n || p[1] as usize >= n)
        || nb.first.len() != n + 1
        || nb.slab_start.last().copied() != Some(n as u32)
    {
        bail!("{file}: corrupt restart file: neighbour list does not match {n} particles");
    }
    nb.check_slabs()
        .with_context(|| format!("{file}: corrupt restart file"))?;
    let nwall = r.u64()? as usize;
    if nwall != sim.walls.len() {
        bail!("{file}: {nwall} walls: expected {}", sim.walls.len());
    }
    for wall in &mut sim.walls {
        match &mut wall.shape {
            Shape::Plane(pl) => {
                let v = r.v3s()?;
                pl.point = v[0];
                pl.normal = v[1];
            }
            Shape::Cylinder(c) => {
                let v = r.f64s()?;
                c.centre = [v[0], v[1]];
                c.min = v[2];
                c.max = v[3];
            }
        }
    }
    let nins = r.u64()? as usize;
    if nins != sim.inserters.len() {
        bail!(
            "{file}: {nins} insertion commands: expected {} as in the case",
            sim.inserters.len()
        );
    }
    for ins in &mut sim.inserters {
        ins.rng.state = r.u64()?;
        ins.inserted = r.u64()?;
        ins.inserted_mass = r.f64()?;
        ins.done = r.u64()? != 0;
        ins.next_time = r.f64()?;
    }
    sim.mark_near_walls();
    Ok(())
}
