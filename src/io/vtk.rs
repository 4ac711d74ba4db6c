//! VTK output through vtkio: one `.vtu` per output time for the particles (id, radius,
//! velocity, angular velocity, force: the core columns marked for output, and every
//! registered column marked for output) and one for the walls,
//! plus `.pvd` series files that ParaView opens as time series.

use crate::dem::particles::{ColumnRef, Particles, V3};
use crate::dem::walls::Wall;
use crate::io::atomic;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtkio::model::*;

/// Writes the VTK series of a run into one folder.
pub struct VtkWriter {
    dir: PathBuf,
    entries: Vec<(f64, String, String)>,
}

fn flat(v: &[V3]) -> Vec<f64> {
    v.iter().flat_map(|a| [a[0], a[1], a[2]]).collect()
}

/// A point attribute from a column: scalars, or vectors for V3 columns (flags as 0/1).
fn attribute(name: &str, c: ColumnRef) -> Attribute {
    match c {
        ColumnRef::F64(v) => Attribute::scalars(name, 1).with_data(v.to_vec()),
        ColumnRef::V3(v) => Attribute::vectors(name).with_data(flat(v)),
        ColumnRef::U64(v) => Attribute::scalars(name, 1).with_data(v.to_vec()),
        ColumnRef::U32(v) => Attribute::scalars(name, 1).with_data(v.to_vec()),
        ColumnRef::U16(v) => Attribute::scalars(name, 1).with_data(v.to_vec()),
        ColumnRef::Flag(v) => {
            Attribute::scalars(name, 1).with_data(v.iter().map(|&b| b as u8).collect::<Vec<u8>>())
        }
    }
}

fn piece(
    points: Vec<f64>,
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    types: Vec<CellType>,
    point: Vec<Attribute>,
) -> DataSet {
    DataSet::inline(UnstructuredGridPiece {
        points: IOBuffer::F64(points),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity,
                offsets,
            },
            types,
        },
        data: Attributes {
            point,
            cell: vec![],
        },
    })
}

/// Writes a VTK XML file atomically (a temporary name in the same folder, then renamed).
pub(crate) fn export(path: &Path, title: &str, data: DataSet) -> Result<()> {
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: title.into(),
        byte_order: ByteOrder::LittleEndian,
        data,
        file_path: None,
    };
    atomic::write_with(path, |tmp| {
        vtk.export(tmp).map_err(|e| anyhow::anyhow!("{e:?}"))
    })
    .with_context(|| format!("{}: cannot write VTK file", path.display()))
}

/// The text of a `.pvd` series: one entry per (time, file).
pub(crate) fn pvd_text<'a>(entries: impl Iterator<Item = (f64, &'a str)>) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, f) in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{t:.9e}\" group=\"\" part=\"0\" file=\"{f}\"/>"
        );
    }
    s += "  </Collection>\n</VTKFile>\n";
    s
}

/// Whether `name` is one a run's VTK series writes: `particles_NNNNNN.vtu`,
/// `walls_NNNNNN.vtu`, `particles.pvd`, `walls.pvd`, or a temporary of one (`.tmpPID.<name>`).
pub fn is_series_file(name: &str) -> bool {
    let name = match name.strip_prefix(".tmp") {
        Some(rest) => match rest.split_once('.') {
            Some((pid, n)) if pid.bytes().all(|b| b.is_ascii_digit()) => n,
            _ => return false,
        },
        None => name,
    };
    if name == "particles.pvd" || name == "walls.pvd" {
        return true;
    }
    ["particles_", "walls_"].iter().any(|p| {
        name.strip_prefix(p)
            .and_then(|r| r.strip_suffix(".vtu"))
            .is_some_and(|d| d.len() >= 6 && d.bytes().all(|b| b.is_ascii_digit()))
    })
}

/// The (time, file) entries of a `.pvd` series file; none if it does not exist.
pub fn read_pvd(path: &Path) -> Result<Vec<(f64, String)>> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(e).with_context(|| format!("{}: cannot read", path.display())),
    };
    let attr = |line: &str, key: &str| -> Option<String> {
        let at = line.find(&format!("{key}=\""))? + key.len() + 2;
        Some(line[at..].split('"').next()?.to_string())
    };
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if !line.contains("<DataSet") {
            continue;
        }
        let t = attr(line, "timestep").and_then(|t| t.parse::<f64>().ok());
        match (t, attr(line, "file")) {
            (Some(t), Some(f)) => out.push((t, f)),
            _ => anyhow::bail!(
                "{}: line {}: a DataSet without a timestep or file",
                path.display(),
                k + 1
            ),
        }
    }
    Ok(out)
}

impl VtkWriter {
    /// An empty series in `dir` (created if needed); files already there are left alone.
    pub fn new(dir: &Path) -> Result<VtkWriter> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the VTK folder", dir.display()))?;
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        })
    }

    /// The series of a fresh run: the files an earlier run's series left in `dir` (only the
    /// names `is_series_file` matches) are removed first. Returns the writer and the count
    /// removed.
    pub fn fresh(dir: &Path) -> Result<(VtkWriter, usize)> {
        let w = Self::new(dir)?;
        let mut removed = 0;
        for e in std::fs::read_dir(dir)
            .with_context(|| format!("{}: cannot list", dir.display()))?
            .flatten()
        {
            if is_series_file(&e.file_name().to_string_lossy()) {
                std::fs::remove_file(e.path())
                    .with_context(|| format!("{}: cannot remove", e.path().display()))?;
                removed += 1;
            }
        }
        Ok((w, removed))
    }

    /// The series of a run resumed at `time`: the entries of `particles.pvd` and `walls.pvd`
    /// before `time - tol` are kept (the run appends to them), the files of later entries
    /// (a longer earlier run's) are removed.
    pub fn resume(dir: &Path, time: f64, tol: f64) -> Result<VtkWriter> {
        let mut w = Self::new(dir)?;
        let parts = read_pvd(&dir.join("particles.pvd"))?;
        let walls = read_pvd(&dir.join("walls.pvd"))?;
        for (t, f) in parts.iter().chain(&walls) {
            if *t >= time - tol && is_series_file(f) {
                let _ = std::fs::remove_file(dir.join(f));
            }
        }
        for (t, pn) in parts {
            if t < time - tol {
                let wn = walls
                    .iter()
                    .find(|(tw, _)| *tw == t)
                    .map(|(_, f)| f.clone())
                    .unwrap_or_else(|| pn.replacen("particles_", "walls_", 1));
                w.entries.push((t, pn, wn));
            }
        }
        Ok(w)
    }

    /// Particles and walls at one output time; the `.pvd` files are rewritten each time so a
    /// run stopped early still has a readable series.
    pub fn write(
        &mut self,
        index: usize,
        time: f64,
        p: &Particles,
        walls: &[Wall],
        bounds: (V3, V3),
    ) -> Result<()> {
        // a name the series already holds (a resumed run whose output interval changed) moves
        // on to the next free index, so no earlier entry's file is overwritten
        let mut index = index;
        while self
            .entries
            .iter()
            .any(|(_, pn, _)| *pn == format!("particles_{index:06}.vtu"))
        {
            index += 1;
        }
        let pname = format!("particles_{index:06}.vtu");
        let n = p.len() as u64;
        // every column marked for output: the core ones in their declared order, then the
        // registered ones
        let mut point: Vec<Attribute> = p
            .core_columns()
            .into_iter()
            .filter(|c| c.output)
            .map(|c| attribute(c.name, c.col))
            .collect();
        for c in p.props.columns() {
            if c.output {
                point.push(attribute(&c.name, c.data.column()));
            }
        }
        let data = piece(
            flat(&p.x),
            (0..n).collect(),
            (1..=n).collect(),
            vec![CellType::Vertex; n as usize],
            point,
        );
        export(&self.dir.join(&pname), "foamdem particles", data)?;

        let wname = format!("walls_{index:06}.vtu");
        let (pts, conn, offs) = wall_surfaces(walls, bounds);
        let nc = offs.len();
        let data = piece(pts, conn, offs, vec![CellType::Polygon; nc], vec![]);
        export(&self.dir.join(&wname), "foamdem walls", data)?;

        self.entries.push((time, pname, wname));
        self.write_pvd()
    }

    fn write_pvd(&self) -> Result<()> {
        for (which, file) in [(0, "particles.pvd"), (1, "walls.pvd")] {
            let s = pvd_text(
                self.entries
                    .iter()
                    .map(|(t, pn, wn)| (*t, if which == 0 { pn.as_str() } else { wn.as_str() })),
            );
            atomic::write(&self.dir.join(file), s.as_bytes())?;
        }
        Ok(())
    }
}

/// Polygons for the walls: planes clipped to a square spanning the domain, cylinders as
/// 48-sided prisms.
fn wall_surfaces(walls: &[Wall], (lo, hi): (V3, V3)) -> (Vec<f64>, Vec<u64>, Vec<u64>) {
    let mut pts: Vec<f64> = Vec::new();
    let mut conn = Vec::new();
    let mut offs = Vec::new();
    let mut add = |poly: &[V3], pts: &mut Vec<f64>| {
        let base = (pts.len() / 3) as u64;
        for q in poly {
            pts.extend_from_slice(&[q[0], q[1], q[2]]);
        }
        conn.extend(base..base + poly.len() as u64);
        offs.push(conn.len() as u64);
    };
    for w in walls {
        for poly in w.shape.get().polygons(&lo, &hi) {
            add(&poly, &mut pts);
        }
    }
    (pts, conn, offs)
}
