//! Restart files: the whole state of a DEM run (particles in their current order, every
//! column of the state registry by name and kind, pair and wall-contact springs, the
//! neighbour list as built, walls, insertion generators, step and time), so a resumed run is
//! bit-identical to one that never stopped. Little-endian binary, a magic word and a version
//! first. Version 3: columns by name and kind (the core ones from `Particles::core_columns`,
//! then the registered ones), the wall-contact list keyed by (particle, wall element).

use crate::dem::particles::V3;
use crate::dem::sim::Simulation;
use crate::dem::state::{packed_size, Column, ColumnRef, Kind, Storage};
use crate::dem::walls::ElementId;
use anyhow::{bail, Context, Result};
use std::path::Path;

const MAGIC: &[u8; 16] = b"FOAMDEM-RESTART\0";
const VERSION: u32 = 3;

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
    /// A column: its name, kind, length and entries (8 bytes per number, 24 per vector).
    fn column(&mut self, name: &str, c: ColumnRef) {
        self.str(name);
        self.u64(c.kind().tag());
        self.u64(c.len() as u64);
        for i in 0..c.len() {
            c.pack(i, &mut self.0);
        }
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
    /// A column's name, kind and packed entries.
    fn column(&mut self) -> Result<(String, Kind, usize, &[u8])> {
        let name = self.str()?;
        let tag = self.u64()?;
        let Some(kind) = Kind::from_tag(tag) else {
            bail!(
                "{}: corrupt restart file: column `{name}` of unknown kind {tag}",
                self.file
            );
        };
        let n = self.len()?;
        let bytes = self.take(n * packed_size(kind))?;
        Ok((name, kind, n, bytes))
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
    let core = p.core_columns();
    w.u64(core.len() as u64);
    for c in &core {
        w.column(c.name, c.col);
    }
    let reg = p.props.columns();
    w.u64(reg.len() as u64);
    for c in reg {
        w.u64(c.output as u64);
        w.column(&c.name, c.data.default_column());
        w.column(&c.name, c.data.column());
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
    // wall contacts with their springs
    let wc = &sim.wall_contacts;
    w.u64(wc.roll_on as u64);
    w.u32s(&wc.first);
    w.u32s(
        &wc.element
            .iter()
            .flat_map(|e| [e.wall, e.element])
            .collect::<Vec<_>>(),
    );
    w.v3s(&wc.shear);
    w.v3s(&wc.roll);
    // walls (moving walls have moved)
    w.u64(sim.walls.len() as u64);
    for wall in &sim.walls {
        w.str(wall.shape.name());
        w.f64s(&wall.shape.get().state());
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
    // the core columns: the same names and kinds in the same order as this build declares
    let n_core = r.u64()? as usize;
    let mut core = p.core_columns_mut();
    if n_core != core.len() {
        bail!(
            "{file}: {n_core} core particle columns: expected {} ({})",
            core.len(),
            core.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
        );
    }
    for c in core.iter_mut() {
        let (name, kind, len, bytes) = r.column()?;
        if name != c.name || kind != c.col.kind() {
            bail!(
                "{file}: particle column `{name}` ({}): expected `{}` ({})",
                kind.name(),
                c.name,
                c.col.kind().name()
            );
        }
        if len != n {
            bail!(
                "{file}: corrupt restart file: column `{name}` has {len} entries for {n} particles"
            );
        }
        c.col.clear();
        let s = packed_size(kind);
        for k in 0..len {
            c.col.unpack_push(&bytes[k * s..(k + 1) * s]);
        }
    }
    drop(core);
    if p.material
        .iter()
        .any(|m| *m as usize >= sim.materials.len())
    {
        bail!(
            "{file}: a particle's material index is beyond the case's {} materials",
            sim.materials.len()
        );
    }
    // the registered columns: those this run registered must be in the file with their kind;
    // the file's others are kept for the models that register them later
    let mut reg: Vec<Column> = Vec::new();
    for _ in 0..r.u64()? {
        let output = r.u64()? != 0;
        let (name, kind, len, bytes) = r.column()?;
        if len != 1 {
            bail!("{file}: corrupt restart file: column `{name}` has {len} defaults");
        }
        let Some(mut data) = Storage::empty(kind, bytes) else {
            bail!(
                "{file}: registered column `{name}` of kind {}: not a registrable kind",
                kind.name()
            );
        };
        let (name2, kind2, len, bytes) = r.column()?;
        if name2 != name || kind2 != kind || len != n {
            bail!(
                "{file}: corrupt restart file: column `{name}` ({} entries for {n} particles)",
                len
            );
        }
        let s = packed_size(kind);
        let mut col = data.column_mut();
        for k in 0..len {
            col.unpack_push(&bytes[k * s..(k + 1) * s]);
        }
        reg.push(Column { name, output, data });
    }
    for c in p.props.columns_mut() {
        match reg.iter().position(|f| f.name == c.name) {
            Some(k) if reg[k].data.kind() == c.data.kind() => {
                c.data = reg.remove(k).data;
            }
            Some(k) => bail!(
                "{file}: per-particle property `{}`: {} in the file: expected {}",
                c.name,
                reg[k].data.kind().name(),
                c.data.kind().name()
            ),
            None => bail!(
                "{file}: per-particle property `{}` that this case's models need is not in the restart file",
                c.name
            ),
        }
    }
    reg.into_iter().for_each(|c| p.props.adopt(c));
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
    let wc = &mut sim.wall_contacts;
    let roll_on = r.u64()? != 0;
    if roll_on != wc.roll_on {
        bail!("{file}: the restart file and the case disagree on the rolling model's history");
    }
    wc.first = r.u32s()?;
    wc.element = r
        .u32s()?
        .chunks(2)
        .map(|c| ElementId {
            wall: c[0],
            element: c[1],
        })
        .collect();
    wc.shear = r.v3s()?;
    wc.roll = r.v3s()?;
    wc.check(n, &sim.walls)
        .with_context(|| format!("{file}: corrupt restart file"))?;
    let nwall = r.u64()? as usize;
    if nwall != sim.walls.len() {
        bail!("{file}: {nwall} walls: expected {}", sim.walls.len());
    }
    for (k, wall) in sim.walls.iter_mut().enumerate() {
        let kind = r.str()?;
        if kind != wall.shape.name() {
            bail!(
                "{file}: wall {k} is a {kind} in the restart file: expected a {} as in the case",
                wall.shape.name()
            );
        }
        let v = r.f64s()?;
        if !wall.shape.get_mut().set_state(&v) {
            bail!(
                "{file}: corrupt restart file: {} numbers for wall {k} ({kind})",
                v.len()
            );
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
    Ok(())
}
