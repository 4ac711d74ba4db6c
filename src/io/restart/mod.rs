//! Restart files: the whole state of a DEM run (particles in their current order, every
//! column of the state registry by name and kind, pair and wall-contact springs, the
//! neighbour list as built, walls, insertion generators, step and time), so a resumed run is
//! bit-identical to one that never stopped.
//!
//! Format 5, little-endian:
//! - header: the magic word (16 bytes), the format number (u64), the number of sections (u64);
//! - sections, in the order of [`SECTIONS`]: a 16-byte name, the payload's length (u64), the
//!   payload, a CRC-32 of name, length and payload (u32);
//! - trailer: `FOAMDEM-END`, the file's length (u64), a CRC-32 of everything before it (u32).
//!
//! With dust or openings, the clock section ends with the dust account and the openings'
//! counts (`write_counts`; files of other cases keep the older layout).
//!
//! A damaged file (a flipped bit, a truncation, bytes appended, sections swapped) is refused
//! before anything is read into the run, naming the file and the section. Every length and
//! index in a payload is checked against the run before use, so no file makes foamdem panic.
//!
//! The case's identity (see [`identity`]: dt, gravity, domain, skin, contact and rolling laws,
//! materials and their pair constants, templates, walls, insertion commands) is stored in the
//! file and compared on resume; every field that differs is listed with both values. The
//! rule for what may change between the run that wrote a file and the one that resumes it:
//! end time, output, restart and progress settings, threads, the time-step checks
//! (`max_impact_speed`, `accept_large_dt`) and the coupling section are not part of the
//! identity and change freely; any other field may change only when the case lists it (or a
//! prefix of it) in `restart.accept_changes`, except the structural ones (`dt`, the list of
//! materials, templates, walls and insertion commands), which never may: the state refers to
//! them by index and step number.
//!
//! Format 4 (no `mesh loads` section), 3 (no checksums, no identity) and older are refused
//! with the format numbers.

use crate::dem::particles::V3;
use crate::dem::sim::Simulation;
use crate::dem::state::{packed_size, Column, ColumnRef, Kind, Storage};
use crate::dem::walls::ElementId;
use anyhow::{bail, Context, Result};
use std::path::Path;

const MAGIC: &[u8; 16] = b"FOAMDEM-RESTART\0";
const END: &[u8; 16] = b"FOAMDEM-END\0\0\0\0\0";
const VERSION: u32 = 5;

/// The sections of a restart file, in file order.
pub const SECTIONS: [&str; 8] = [
    "identity",
    "clock",
    "particles",
    "neighbours",
    "wall contacts",
    "walls",
    "insertion",
    "mesh loads",
];

/// Identity fields a case can never accept a change of (`restart.accept_changes`): the
/// state refers to them by index or by step.
const STRUCTURAL: [&str; 5] = ["dt", "materials", "templates", "walls", "insertion"];

/// Bytes of the header (magic, version, section count).
const HEADER: usize = 32;
/// Bytes around a section's payload (name, length, checksum).
const FRAME: usize = 16 + 8 + 4;
/// Bytes of the trailer (end marker, length, checksum).
const TRAILER: usize = 16 + 8 + 4;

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

/// A section's 16-byte name.
fn tag(name: &str) -> [u8; 16] {
    let mut t = [0u8; 16];
    t[..name.len()].copy_from_slice(name.as_bytes());
    t
}

/// Reads one section's payload; every error names the file and the section.
struct R<'a> {
    b: &'a [u8],
    at: usize,
    file: &'a str,
    section: &'static str,
}

impl<'a> R<'a> {
    fn new(b: &'a [u8], file: &'a str, section: &'static str) -> R<'a> {
        R {
            b,
            at: 0,
            file,
            section,
        }
    }
    /// "file: section `name`: " for messages.
    fn at(&self) -> String {
        format!("{}: section `{}`", self.file, self.section)
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        match self.at.checked_add(n) {
            Some(end) if end <= self.b.len() => {
                let s = &self.b[self.at..end];
                self.at = end;
                Ok(s)
            }
            _ => bail!(
                "{}: corrupt: {n} bytes wanted at byte {} of {}",
                self.at(),
                self.at,
                self.b.len()
            ),
        }
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// A list length, at most the bytes left (each entry takes at least one byte).
    fn len(&mut self) -> Result<usize> {
        let n = self.u64()?;
        if n > (self.b.len() - self.at) as u64 {
            bail!(
                "{}: corrupt: list length {n} at byte {}",
                self.at(),
                self.at
            );
        }
        Ok(n as usize)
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
        (0..n)
            .map(|_| {
                let v = self.u64()?;
                u32::try_from(v).map_err(|_| {
                    anyhow::anyhow!("{}: corrupt: index {v} beyond 32 bits", self.at())
                })
            })
            .collect()
    }
    /// Pairs of u32 (a list of even length).
    fn u32_pairs(&mut self) -> Result<Vec<[u32; 2]>> {
        let v = self.u32s()?;
        if v.len() % 2 != 0 {
            bail!(
                "{}: corrupt: a list of pairs of odd length {}",
                self.at(),
                v.len()
            );
        }
        Ok(v.chunks(2).map(|c| [c[0], c[1]]).collect())
    }
    fn str(&mut self) -> Result<String> {
        let n = self.len()?;
        Ok(String::from_utf8_lossy(self.take(n)?).into_owned())
    }
    /// A column's name, kind and packed entries.
    fn column(&mut self) -> Result<(String, Kind, usize, &'a [u8])> {
        let name = self.str()?;
        let tag = self.u64()?;
        let Some(kind) = Kind::from_tag(tag) else {
            bail!(
                "{}: corrupt: column `{name}` of unknown kind {tag}",
                self.at()
            );
        };
        let n = self.len()?;
        let bytes = self.take(n * packed_size(kind))?;
        Ok((name, kind, n, bytes))
    }
    /// Checks that the payload was read to its end.
    fn finish(&self) -> Result<()> {
        if self.at != self.b.len() {
            bail!(
                "{}: corrupt: {} bytes left over after byte {}",
                self.at(),
                self.b.len() - self.at,
                self.at
            );
        }
        Ok(())
    }
}

mod identity;
pub use identity::{differences, identity};

/// The restart file of `sim`, as bytes.
pub fn to_bytes(sim: &Simulation) -> Vec<u8> {
    let mut sections: Vec<W> = Vec::with_capacity(SECTIONS.len());
    // identity
    let mut w = W::default();
    let id = identity(sim);
    w.u64(id.len() as u64);
    for (k, v) in &id {
        w.str(k);
        w.str(v);
    }
    sections.push(w);
    // clock
    let mut w = W::default();
    w.u64(sim.step);
    w.f64(sim.time);
    w.u64(sim.removed);
    // the dust account and what left through each opening (only with dust or openings:
    // files of cases without keep the older layout)
    write_counts(&mut w, sim);
    sections.push(w);
    // particles
    let mut w = W::default();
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
    sections.push(w);
    // neighbour list exactly as built
    let mut w = W::default();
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
    sections.push(w);
    // wall contacts with their springs
    let mut w = W::default();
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
    sections.push(w);
    // walls (moving walls have moved)
    let mut w = W::default();
    w.u64(sim.walls.len() as u64);
    for wall in &sim.walls {
        w.str(wall.shape.name());
        w.f64s(&wall.shape.get().state());
    }
    sections.push(w);
    // insertion generators
    let mut w = W::default();
    w.u64(sim.inserters.len() as u64);
    for ins in &sim.inserters {
        w.u64(ins.rng.state);
        w.u64(ins.inserted);
        w.f64(ins.inserted_mass);
        w.u64(ins.done as u64);
        w.f64(ins.next_time);
        // a stream's carried remainder and its count of particles not inserted (only a
        // stream's: files of cases without one keep format 4's layout)
        if matches!(ins.spec, crate::dem::insertion::Insertion::Stream(_)) {
            w.f64(ins.carry);
            w.u64(ins.missed);
            w.f64(ins.missed_mass);
        }
    }
    sections.push(w);
    // per-triangle loads and wear of the mesh walls (none: a count of 0)
    let mut w = W::default();
    let loads = sim.mesh_loads.as_ref().map_or(&[][..], |l| &l.meshes[..]);
    w.u64(loads.len() as u64);
    for m in loads {
        w.u64(m.wall as u64);
        w.f64(m.wear.time);
        w.v3s(&[m.impulse]);
        w.f64s(&m.wear.erosion);
        w.f64s(&m.wear.abrasion);
        w.u64(m.wear.impacts.len() as u64);
        m.wear.impacts.iter().for_each(|&i| w.u64(i));
        w.f64s(&m.wear.normal_impulse);
        w.f64s(&m.wear.shear_impulse);
    }
    sections.push(w);

    let mut out = W::default();
    out.0.extend_from_slice(MAGIC);
    out.u64(VERSION as u64);
    out.u64(SECTIONS.len() as u64);
    for (name, s) in SECTIONS.iter().zip(&sections) {
        let start = out.0.len();
        out.0.extend_from_slice(&tag(name));
        out.u64(s.0.len() as u64);
        out.0.extend_from_slice(&s.0);
        let crc = crc32fast::hash(&out.0[start..]);
        out.0.extend_from_slice(&crc.to_le_bytes());
    }
    out.0.extend_from_slice(END);
    let total = out.0.len() + 8 + 4;
    out.u64(total as u64);
    let crc = crc32fast::hash(&out.0);
    out.0.extend_from_slice(&crc.to_le_bytes());
    out.0
}

/// Writes the state of `sim` to `path` (through a temporary file in the same folder renamed
/// into place, so no half-written restart file ever carries the name).
pub fn write(sim: &Simulation, path: &Path) -> Result<()> {
    crate::io::atomic::write(path, &to_bytes(sim))
        .with_context(|| format!("{}: cannot write restart file", path.display()))
}

fn le64(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().expect("8 bytes"))
}

fn le32(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().expect("4 bytes"))
}

/// Reads and checks the magic word and format version at the start of a restart file.
fn header(b: &[u8], file: &str) -> Result<()> {
    if b.len() < 16 || &b[..16] != MAGIC {
        bail!("{file}: not a foamdem restart file (bad magic word)");
    }
    if b.len() < 24 {
        bail!(
            "{file}: restart file truncated in the header: {} bytes, expected at least {HEADER}",
            b.len()
        );
    }
    let v = le64(b, 16);
    if v != VERSION as u64 {
        let why = if v < VERSION as u64 {
            "written by an older foamdem (4: without the mesh-wall loads, 3 and older: without checksums): resume it with that version, or run the case afresh"
        } else {
            "written by a newer foamdem, or damaged"
        };
        bail!("{file}: restart version {v}: expected {VERSION} ({why})");
    }
    Ok(())
}

/// Checks the whole frame of a restart file (header, every section's name, length and
/// checksum, the trailer and the file's checksum) and returns the sections' payloads.
fn split<'a>(b: &'a [u8], file: &str) -> Result<Vec<&'a [u8]>> {
    header(b, file)?;
    if b.len() < HEADER {
        bail!(
            "{file}: restart file truncated in the header: {} bytes, expected at least {HEADER}",
            b.len()
        );
    }
    let count = le64(b, 24);
    if count != SECTIONS.len() as u64 {
        bail!(
            "{file}: damaged restart file: the header counts {count} sections: expected {}",
            SECTIONS.len()
        );
    }
    let mut out = Vec::with_capacity(SECTIONS.len());
    let mut at = HEADER;
    for (k, name) in SECTIONS.iter().enumerate() {
        if b.len() < at + 24 {
            bail!(
                "{file}: restart file truncated in section `{name}`: it starts at byte {at}, the file ends at byte {}",
                b.len()
            );
        }
        if b[at..at + 16] != tag(name) {
            let found: String = String::from_utf8_lossy(&b[at..at + 16])
                .chars()
                .filter(|c| !c.is_control())
                .collect();
            bail!(
                "{file}: damaged restart file: section {} at byte {at} is `{found}`: expected `{name}` (sections out of order, or bytes changed)",
                k + 1
            );
        }
        let n = le64(b, at + 16);
        let end = (n <= b.len() as u64).then(|| at + n as usize + FRAME);
        let Some(end) = end.filter(|&e| e <= b.len()) else {
            bail!(
                "{file}: restart file truncated in section `{name}`: it needs bytes {at}..{}, the file has {}",
                (at as u64 + FRAME as u64).saturating_add(n),
                b.len()
            );
        };
        let stored = le32(b, end - 4);
        let crc = crc32fast::hash(&b[at..end - 4]);
        if stored != crc {
            bail!(
                "{file}: damaged restart file: section `{name}` (bytes {at}..{end}) fails its checksum (stored {stored:08x}, computed {crc:08x})"
            );
        }
        out.push(&b[at + 24..end - 4]);
        at = end;
    }
    if b.len() < at + TRAILER {
        bail!(
            "{file}: restart file truncated after its last section: {} bytes, expected {}",
            b.len(),
            at + TRAILER
        );
    }
    if b[at..at + 16] != *END {
        bail!("{file}: damaged restart file: no end marker at byte {at}");
    }
    if b.len() > at + TRAILER {
        bail!(
            "{file}: damaged restart file: {} bytes after its end (appended to?)",
            b.len() - at - TRAILER
        );
    }
    let stated = le64(b, at + 16);
    let stored = le32(b, at + 24);
    let crc = crc32fast::hash(&b[..at + 24]);
    if stated != b.len() as u64 || stored != crc {
        bail!(
            "{file}: damaged restart file: the trailer states {stated} bytes and checksum {stored:08x}; the file has {} bytes and checksum {crc:08x}",
            b.len()
        );
    }
    Ok(out)
}

/// Checks that `path` is a restart file this build can resume from: format version, every
/// section's checksum and the file's (for `foamdem check`; the case's identity is compared
/// when the run resumes).
pub fn check_header(path: &Path) -> Result<()> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{}: cannot read restart file", path.display()))?;
    split(&bytes, &path.display().to_string()).map(|_| ())
}

/// Loads a restart file into a run built from the same case (`Simulation::from_config_unstarted`):
/// checks the file's integrity, then that the case is the one that wrote it (no change
/// accepted beyond those the identity leaves out).
pub fn read(sim: &mut Simulation, path: &Path) -> Result<()> {
    read_accepting(sim, path, &[])
}

/// As [`read`], accepting changes of the identity fields that `accept` covers (the case's
/// `restart.accept_changes`; each accepted change is printed as a warning).
pub fn read_accepting(sim: &mut Simulation, path: &Path, accept: &[String]) -> Result<()> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{}: cannot read restart file", path.display()))?;
    let file = path.display().to_string();
    let s = split(&bytes, &file)?;

    // identity, compared before anything of the file enters the run
    let mut r = R::new(s[0], &file, SECTIONS[0]);
    let n_id = r.len()?;
    let mut stored = Vec::with_capacity(n_id);
    for _ in 0..n_id {
        stored.push((r.str()?, r.str()?));
    }
    r.finish()?;
    let (refused, accepted) = differences(&stored, &identity(sim), accept);
    if !refused.is_empty() {
        bail!(
            "{file}: written by another case, or the case changed since: {} field{} differ{} (end time, output, restart, progress and threads may change; other fields only when listed in restart.accept_changes, never {}):\n  {}",
            refused.len(),
            if refused.len() == 1 { "" } else { "s" },
            if refused.len() == 1 { "s" } else { "" },
            STRUCTURAL.join(", "),
            refused.join("\n  ")
        );
    }
    for a in accepted {
        eprintln!("warning: {file}: changed since the restart file (restart.accept_changes): {a}");
    }

    let mut r = R::new(s[1], &file, SECTIONS[1]);
    let step = r.u64()?;
    let time = r.f64()?;
    let removed = r.u64()?;
    let counts = read_counts(&mut r, sim)?;
    r.finish()?;
    if !time.is_finite() || time < 0.0 {
        bail!("{}: corrupt: time {time}", r.at());
    }

    let mut r = R::new(s[2], &file, SECTIONS[2]);
    let n = r.u64()? as usize;
    let p = &mut sim.particles;
    p.next_id = r.u64()?;
    // the core columns: the same names and kinds in the same order as this build declares
    let n_core = r.u64()?;
    let mut core = p.core_columns_mut();
    if n_core != core.len() as u64 {
        bail!(
            "{}: {n_core} core particle columns: expected {} ({})",
            r.at(),
            core.len(),
            core.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
        );
    }
    for c in core.iter_mut() {
        let (name, kind, len, bytes) = r.column()?;
        if name != c.name || kind != c.col.kind() {
            bail!(
                "{}: particle column `{name}` ({}): expected `{}` ({})",
                r.at(),
                kind.name(),
                c.name,
                c.col.kind().name()
            );
        }
        if len != n {
            bail!(
                "{}: corrupt: column `{name}` has {len} entries for {n} particles",
                r.at()
            );
        }
        c.col.clear();
        let s = packed_size(kind);
        for k in 0..len {
            c.col.unpack_push(&bytes[k * s..(k + 1) * s]);
        }
    }
    drop(core);
    // every value the step divides by or indexes with (a file with valid checksums may still
    // have been made by something other than foamdem)
    for i in 0..n {
        let bad = if p.material[i] as usize >= sim.materials.len() {
            Some(format!(
                "material index {} beyond the case's {} materials",
                p.material[i],
                sim.materials.len()
            ))
        } else if [p.x[i], p.v[i], p.w[i], p.f[i], p.t[i]]
            .iter()
            .any(|v| !v.iter().all(|c| c.is_finite()))
        {
            Some("a position, velocity, spin, force or torque that is not finite".into())
        } else if [p.radius[i], p.mass[i]]
            .iter()
            .any(|&v| !(v.is_finite() && v > 0.0))
            // 0: a held particle (template `motion`)
            || [p.inv_mass[i], p.inv_inertia[i]]
                .iter()
                .any(|&v| !(v.is_finite() && v >= 0.0))
        {
            Some(format!(
                "radius {:e}, mass {:e}, inverse mass {:e}, inverse inertia {:e}: expected finite, positive (inverse mass and inertia: 0 for a held particle, or positive)",
                p.radius[i], p.mass[i], p.inv_mass[i], p.inv_inertia[i]
            ))
        } else {
            None
        };
        if let Some(what) = bad {
            bail!("{}: particle {i} (id {}): {what}", r.at(), p.id[i]);
        }
    }
    // the registered columns: those this run registered must be in the file with their kind;
    // the file's others are kept for the models that register them later
    let mut reg: Vec<Column> = Vec::new();
    for _ in 0..r.len()? {
        let output = r.u64()? != 0;
        let (name, kind, len, bytes) = r.column()?;
        if len != 1 {
            bail!("{}: corrupt: column `{name}` has {len} defaults", r.at());
        }
        let Some(mut data) = Storage::empty(kind, bytes) else {
            bail!(
                "{}: registered column `{name}` of kind {}: not a registrable kind",
                r.at(),
                kind.name()
            );
        };
        let (name2, kind2, len, bytes) = r.column()?;
        if name2 != name || kind2 != kind || len != n {
            bail!(
                "{}: corrupt: column `{name}` ({} entries for {n} particles)",
                r.at(),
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
    r.finish()?;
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

    let mut r = R::new(s[3], &file, SECTIONS[3]);
    let nb = &mut sim.nbr;
    nb.skin = r.f64()?;
    nb.builds = r.u64()?;
    nb.pairs = r.u32_pairs()?;
    nb.shear = r.v3s()?;
    nb.roll = r.v3s()?;
    nb.first = r.u32s()?;
    nb.slab_start = r.u32s()?;
    nb.slab_wrap = r.u64()? != 0;
    nb.x0 = r.v3s()?;
    r.finish()?;
    let m = nb.pairs.len();
    if nb
        .pairs
        .iter()
        .any(|p| p[0] as usize >= n || p[1] as usize >= n)
        || nb.first.len() != n + 1
        || nb.first.first() != Some(&0)
        || nb.first.windows(2).any(|w| w[0] > w[1])
        || nb.first.last().map(|&l| l as usize) != Some(m)
        || nb.shear.len() != m
        || nb.roll.len() != if nb.roll_on { m } else { 0 }
        || nb.slab_start.last().copied() != Some(n as u32)
        || nb.slab_start.windows(2).any(|w| w[0] > w[1])
        || nb.x0.len() != n
        || nb.skin.is_nan()
        || nb.skin <= 0.0
    {
        bail!(
            "{}: corrupt: neighbour list does not match {n} particles",
            r.at()
        );
    }
    nb.check_slabs().with_context(|| r.at())?;

    let mut r = R::new(s[4], &file, SECTIONS[4]);
    let wc = &mut sim.wall_contacts;
    let roll_on = r.u64()? != 0;
    if roll_on != wc.roll_on {
        bail!(
            "{}: the restart file and the case disagree on the rolling model's history",
            r.at()
        );
    }
    wc.first = r.u32s()?;
    wc.element = r
        .u32_pairs()?
        .into_iter()
        .map(|c| ElementId {
            wall: c[0],
            element: c[1],
        })
        .collect();
    wc.shear = r.v3s()?;
    wc.roll = r.v3s()?;
    r.finish()?;
    wc.check(n, &sim.walls).with_context(|| r.at())?;

    let mut r = R::new(s[5], &file, SECTIONS[5]);
    let nwall = r.u64()?;
    if nwall != sim.walls.len() as u64 {
        bail!("{}: {nwall} walls: expected {}", r.at(), sim.walls.len());
    }
    for (k, wall) in sim.walls.iter_mut().enumerate() {
        let kind = r.str()?;
        if kind != wall.shape.name() {
            bail!(
                "{}: wall {k} is a {kind} in the restart file: expected a {} as in the case",
                r.at(),
                wall.shape.name()
            );
        }
        let v = r.f64s()?;
        if !wall.shape.get_mut().set_state(&v) {
            bail!(
                "{}: corrupt: {} numbers for wall {k} ({kind})",
                r.at(),
                v.len()
            );
        }
    }
    r.finish()?;

    let mut r = R::new(s[6], &file, SECTIONS[6]);
    let nins = r.u64()?;
    if nins != sim.inserters.len() as u64 {
        bail!(
            "{}: {nins} insertion commands: expected {} as in the case",
            r.at(),
            sim.inserters.len()
        );
    }
    for ins in &mut sim.inserters {
        ins.rng.state = r.u64()?;
        ins.inserted = r.u64()?;
        ins.inserted_mass = r.f64()?;
        ins.done = r.u64()? != 0;
        ins.next_time = r.f64()?;
        if matches!(ins.spec, crate::dem::insertion::Insertion::Stream(_)) {
            ins.carry = r.f64()?;
            ins.missed = r.u64()?;
            ins.missed_mass = r.f64()?;
        }
    }
    r.finish()?;

    let mut r = R::new(s[7], &file, SECTIONS[7]);
    let nmesh = r.u64()?;
    let loads = sim
        .mesh_loads
        .as_mut()
        .map_or(&mut [][..], |l| &mut l.meshes[..]);
    if nmesh != loads.len() as u64 {
        bail!(
            "{}: loads of {nmesh} mesh walls: expected {} as in the case (mesh walls with a wear coefficient)",
            r.at(),
            loads.len()
        );
    }
    for m in loads.iter_mut() {
        let wall = r.u64()?;
        if wall != m.wall as u64 {
            bail!(
                "{}: loads of wall {wall}: expected wall {} (`{}`) as in the case",
                r.at(),
                m.wall,
                m.name
            );
        }
        let time = r.f64()?;
        let impulse = r.v3s()?;
        let erosion = r.f64s()?;
        let abrasion = r.f64s()?;
        let ni = r.len()?;
        let impacts = (0..ni).map(|_| r.u64()).collect::<Result<Vec<u64>>>()?;
        let normal = r.f64s()?;
        let shear = r.f64s()?;
        let nt = m.wear.area.len();
        if impulse.len() != 1
            || [erosion.len(), abrasion.len(), ni, normal.len(), shear.len()]
                .iter()
                .any(|&l| l != nt)
            || !(time >= 0.0)
        {
            bail!(
                "{}: corrupt: the loads of wall {wall} (`{}`) do not match its {nt} triangles",
                r.at(),
                m.name
            );
        }
        m.wear.time = time;
        m.impulse = impulse[0];
        m.wear.erosion = erosion;
        m.wear.abrasion = abrasion;
        m.wear.impacts = impacts;
        m.wear.normal_impulse = normal;
        m.wear.shear_impulse = shear;
    }
    r.finish()?;
    sim.step = step;
    sim.time = time;
    sim.removed = removed;
    if let Some((account, left, left_mass)) = counts {
        if let Some(d) = sim.dust.as_mut() {
            d.account = account;
        }
        sim.openings.left = left;
        sim.openings.left_mass = left_mass;
    }
    // between calls of `advance` the dust stands where it was last checked (openings.rs)
    if !sim.openings.is_empty() && sim.dust.is_some() {
        sim.openings.prev = sim.particles.x.clone();
    }
    // the particles with pairs come first, the dust block after (as the build left them)
    sim.nbr.n_pairing = match &sim.dust {
        Some(d) => {
            let np = d.no_pairs(&sim.particles);
            np.len() - np.iter().rev().take_while(|b| **b).count()
        }
        None => sim.particles.len(),
    };
    Ok(())
}

/// Counts and masses (u64, f64) of a list, its length first.
fn write_pairs(w: &mut W, n: &[u64], m: &[f64]) {
    w.u64(n.len() as u64);
    for (a, b) in n.iter().zip(m) {
        w.u64(*a);
        w.f64(*b);
    }
}

/// The dust account (`dem/dust.rs`) and the openings' counts of other particles: a flag (1),
/// then emitted, per wall, per face, per opening (dust) and per opening (others).
fn write_counts(w: &mut W, sim: &Simulation) {
    if sim.dust.is_none() && sim.openings.is_empty() {
        return;
    }
    w.u64(1);
    let n_open = sim.openings.list.len();
    let a = sim.dust.as_ref().map_or_else(
        || crate::dem::dust::DustAccount {
            deposited: vec![0; sim.walls.len()],
            deposited_mass: vec![0.0; sim.walls.len()],
            left_opening: vec![0; n_open],
            left_opening_mass: vec![0.0; n_open],
            ..Default::default()
        },
        |d| d.account.clone(),
    );
    write_pairs(w, &[a.emitted], &[a.emitted_mass]);
    write_pairs(w, &a.deposited, &a.deposited_mass);
    write_pairs(w, &a.left, &a.left_mass);
    write_pairs(w, &a.left_opening, &a.left_opening_mass);
    write_pairs(w, &sim.openings.left, &sim.openings.left_mass);
}

type Counts = (crate::dem::dust::DustAccount, Vec<u64>, Vec<f64>);

/// Reads what `write_counts` wrote (None: a file without them), each list's length checked
/// against the run's walls and openings.
fn read_counts(r: &mut R, sim: &Simulation) -> Result<Option<Counts>> {
    if r.at == r.b.len() {
        return Ok(None);
    }
    if r.u64()? != 1 {
        bail!("{}: corrupt: the dust counts' flag is not 1", r.at());
    }
    let mut pairs = |what: &str, expected: usize| -> Result<(Vec<u64>, Vec<f64>)> {
        let n = r.len()?;
        if n != expected {
            bail!(
                "{}: dust counts for {n} {what}: expected {expected} as in the case",
                r.at()
            );
        }
        let mut c = Vec::with_capacity(n);
        let mut m = Vec::with_capacity(n);
        for _ in 0..n {
            c.push(r.u64()?);
            m.push(r.f64()?);
        }
        Ok((c, m))
    };
    let n_open = sim.openings.list.len();
    let (e, em) = pairs("emitted", 1)?;
    let (dep, dep_m) = pairs("walls", sim.walls.len())?;
    let (faces, faces_m) = pairs("domain faces", 6)?;
    let (op, op_m) = pairs("openings", n_open)?;
    let (other, other_m) = pairs("openings (other particles)", n_open)?;
    let account = crate::dem::dust::DustAccount {
        emitted: e[0],
        emitted_mass: em[0],
        deposited: dep,
        deposited_mass: dep_m,
        left: faces.try_into().expect("6 faces"),
        left_mass: faces_m.try_into().expect("6 faces"),
        left_opening: op,
        left_opening_mass: op_m,
    };
    Ok(Some((account, other, other_m)))
}
