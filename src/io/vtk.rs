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

impl VtkWriter {
    pub fn new(dir: &Path) -> Result<VtkWriter> {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the VTK folder", dir.display()))?;
        Ok(VtkWriter {
            dir: dir.to_path_buf(),
            entries: Vec::new(),
        })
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
