//! STL reader: ASCII and binary, placed by a scale, a rotation and a translation, welded
//! into an indexed [`TriMesh`].
//!
//! Format detection: a file of exactly `84 + 50 n` bytes, n the little-endian u32 at byte
//! 80, is binary (even when its 80-byte header starts with "solid", as many exporters write);
//! otherwise a file starting with "solid" is ASCII; otherwise it is a binary file of the wrong
//! size (truncated or padded), an error.
//!
//! Placement of each vertex x: `x' = R (s x) + t`: scale s first (unit conversion, e.g.
//! 0.001 for millimetres), then a rotation R by `angle` degrees about the unit `axis` through
//! the origin (right-hand rule, Rodrigues' formula), then the translation t.
//!
//! ASCII grammar (one keyword group per line, case-insensitive, any number of solids):
//! `solid [name]`, `facet normal nx ny nz`, `outer loop`, `vertex x y z` (3x), `endloop`,
//! `endfacet`, `endsolid [name]`. Stored facet normals are only compared with the winding
//! (counted, reported by the checks); the mesh's normals come from the winding.

use crate::dem::walls::mesh::{TriMesh, TriangleSoup};
use crate::dem::walls::V3;
use anyhow::{bail, Context, Result};
use nalgebra::{Matrix3, Rotation3, Unit};
use std::path::Path;

/// Placement of a mesh: `x' = R(axis, angle) (scale x) + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placement {
    /// Scale factor (0.001 for a file in millimetres).
    pub scale: f64,
    /// Rotation axis (any length > 0; ignored when the angle is 0).
    pub axis: [f64; 3],
    /// Rotation angle [deg], right-hand rule about `axis`.
    pub angle_deg: f64,
    /// Translation [m], applied last.
    pub translation: [f64; 3],
}

impl Default for Placement {
    fn default() -> Self {
        Placement {
            scale: 1.0,
            axis: [0.0, 0.0, 1.0],
            angle_deg: 0.0,
            translation: [0.0; 3],
        }
    }
}

impl Placement {
    /// The rotation matrix R, or an error naming the bad field.
    pub fn rotation(&self) -> Result<Matrix3<f64>> {
        if !(self.scale > 0.0 && self.scale.is_finite()) {
            bail!("scale = {}: expected a finite number > 0", self.scale);
        }
        if !self.angle_deg.is_finite() || !self.translation.iter().all(|c| c.is_finite()) {
            bail!(
                "angle = {}, translation = {:?}: expected finite numbers",
                self.angle_deg,
                self.translation
            );
        }
        if self.angle_deg == 0.0 {
            return Ok(Matrix3::identity());
        }
        let a = V3::from(self.axis);
        if !(a.norm() > 0.0 && a.norm().is_finite()) {
            bail!("axis = {:?}: expected a non-zero finite vector", self.axis);
        }
        Ok(
            *Rotation3::from_axis_angle(&Unit::new_normalize(a), self.angle_deg.to_radians())
                .matrix(),
        )
    }

    /// Applies the placement to a soup's corners.
    pub fn apply(&self, soup: &mut TriangleSoup) -> Result<()> {
        let r = self.rotation()?;
        let t = V3::from(self.translation);
        for tri in &mut soup.triangles {
            for p in tri.iter_mut() {
                *p = r * (*p * self.scale) + t;
            }
        }
        Ok(())
    }
}

/// Reads an STL file into a soup (coordinates as in the file, not placed).
pub fn read_soup(path: &Path) -> Result<TriangleSoup> {
    let bytes = std::fs::read(path)
        .with_context(|| format!("{}: cannot read the STL file", path.display()))?;
    parse_soup(&bytes, &path.display().to_string())
}

/// Parses STL bytes (`name` for the messages), ASCII or binary, into a soup.
pub fn parse_soup(bytes: &[u8], name: &str) -> Result<TriangleSoup> {
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as u64;
        if bytes.len() as u64 == 84 + 50 * n {
            return parse_binary(bytes, n as usize, name);
        }
    }
    let head = &bytes[..bytes.len().min(512)];
    let text_start = head
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .map(|i| &head[i..])
        .unwrap_or(&[]);
    if text_start.len() >= 5 && text_start[..5].eq_ignore_ascii_case(b"solid") {
        let text = std::str::from_utf8(bytes).with_context(|| {
            format!("{name}: starts with \"solid\" but is not text (nor a binary STL of 84 + 50 n bytes)")
        })?;
        return parse_ascii(text, name);
    }
    if bytes.len() < 84 {
        bail!(
            "{name}: {} bytes: not an STL file (expected an ASCII file starting with \"solid\" \
             or a binary file of at least 84 bytes)",
            bytes.len()
        );
    }
    let n = u32::from_le_bytes(bytes[80..84].try_into().unwrap()) as u64;
    bail!(
        "{name}: binary STL of {} bytes, but its header says {n} triangles, which need \
         84 + 50 x {n} = {} bytes (truncated or corrupt file; triangle {} is the first incomplete one)",
        bytes.len(),
        84 + 50 * n,
        (bytes.len() as u64).saturating_sub(84) / 50
    );
}

fn finite(p: &[f64; 3], name: &str, t: usize, k: usize, line: Option<usize>) -> Result<V3> {
    if p.iter().all(|c| c.is_finite()) {
        Ok(V3::from(*p))
    } else {
        let at = line.map(|l| format!(" (line {l})")).unwrap_or_default();
        bail!("{name}: triangle {t}, vertex {k}{at}: coordinates {p:?}: expected finite numbers")
    }
}

fn parse_binary(bytes: &[u8], n: usize, name: &str) -> Result<TriangleSoup> {
    let mut soup = TriangleSoup {
        triangles: Vec::with_capacity(n),
        region: vec![0; n],
        region_names: vec![String::new()],
        normal_mismatches: 0,
    };
    let f = |o: usize| f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap()) as f64;
    for t in 0..n {
        let o = 84 + 50 * t;
        let normal = [f(o), f(o + 4), f(o + 8)];
        let mut tri = [V3::zeros(); 3];
        for (k, p) in tri.iter_mut().enumerate() {
            let b = o + 12 + 12 * k;
            *p = finite(&[f(b), f(b + 4), f(b + 8)], name, t, k, None)?;
        }
        count_mismatch(&mut soup, &normal, &tri);
        soup.triangles.push(tri);
    }
    Ok(soup)
}

fn count_mismatch(soup: &mut TriangleSoup, normal: &[f64; 3], tri: &[V3; 3]) {
    let w = (tri[1] - tri[0]).cross(&(tri[2] - tri[0]));
    if V3::from(*normal).dot(&w) < 0.0 {
        soup.normal_mismatches += 1;
    }
}

fn parse_ascii(text: &str, name: &str) -> Result<TriangleSoup> {
    let mut soup = TriangleSoup::default();
    // where the parser is: outside a solid, in one, after "facet normal", in a loop with k
    // vertices read, after "endloop"
    #[derive(PartialEq)]
    enum S {
        Out,
        Solid,
        Facet,
        Loop(usize),
        EndFacet,
    }
    let mut s = S::Out;
    let mut normal = [0.0; 3];
    let mut tri = [V3::zeros(); 3];
    let nums = |w: &[&str], line: usize, what: &str| -> Result<[f64; 3]> {
        let bad = || {
            anyhow::anyhow!(
                "{name}: line {line}: expected \"{what} x y z\" with three numbers, found \"{}\"",
                w.join(" ")
            )
        };
        let o = what.split(' ').count();
        if w.len() != 3 + o {
            return Err(bad());
        }
        let mut v = [0.0; 3];
        for k in 0..3 {
            v[k] = w[o + k].parse::<f64>().map_err(|_| bad())?;
        }
        Ok(v)
    };
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let w: Vec<&str> = raw.split_whitespace().collect();
        if w.is_empty() {
            continue;
        }
        let key = w[0].to_ascii_lowercase();
        let expect = |what: &str| {
            anyhow::anyhow!(
                "{name}: line {line}: expected {what}, found \"{}\"",
                raw.trim()
            )
        };
        s = match (s, key.as_str()) {
            (S::Out, "solid") => {
                soup.region_names.push(w[1..].join(" "));
                S::Solid
            }
            (S::Out, _) => return Err(expect("\"solid [name]\"")),
            (S::Solid, "facet") if w.len() > 1 && w[1].eq_ignore_ascii_case("normal") => {
                normal = nums(&w, line, "facet normal")?;
                S::Facet
            }
            (S::Solid, "endsolid") => S::Out,
            (S::Solid, _) => return Err(expect("\"facet normal nx ny nz\" or \"endsolid\"")),
            (S::Facet, "outer") if w.len() == 2 && w[1].eq_ignore_ascii_case("loop") => S::Loop(0),
            (S::Facet, _) => return Err(expect("\"outer loop\"")),
            (S::Loop(k), "vertex") if k < 3 => {
                let t = soup.triangles.len();
                tri[k] = finite(&nums(&w, line, "vertex")?, name, t, k, Some(line))?;
                S::Loop(k + 1)
            }
            (S::Loop(3), "endloop") => {
                count_mismatch(&mut soup, &normal, &tri);
                soup.triangles.push(tri);
                soup.region.push((soup.region_names.len() - 1) as u16);
                S::EndFacet
            }
            (S::Loop(3), _) => return Err(expect("\"endloop\" after three vertices")),
            (S::Loop(k), _) => {
                return Err(expect(&format!("\"vertex x y z\" (vertex {} of 3)", k + 1)))
            }
            (S::EndFacet, "endfacet") => S::Solid,
            (S::EndFacet, _) => return Err(expect("\"endfacet\"")),
        };
    }
    if s != S::Out {
        bail!("{name}: the file ends inside a solid (expected \"endsolid\" at the end)");
    }
    if soup.triangles.is_empty() {
        bail!("{name}: no facets found (expected \"facet normal ... endfacet\" blocks)");
    }
    Ok(soup)
}

/// Reads, places and welds an STL file into an indexed mesh. `weld_rel` and
/// `smooth_angle_deg` as in [`TriMesh::from_soup`].
pub fn read_stl(
    path: &Path,
    placement: &Placement,
    weld_rel: f64,
    smooth_angle_deg: f64,
) -> Result<TriMesh> {
    let mut soup = read_soup(path)?;
    placement
        .apply(&mut soup)
        .with_context(|| format!("{}: bad placement", path.display()))?;
    Ok(TriMesh::from_soup(&soup, weld_rel, smooth_angle_deg))
}

/// Writes triangles as a binary STL (header text, facet normals from the winding).
pub fn write_binary(path: &Path, header: &str, triangles: &[[V3; 3]]) -> Result<()> {
    let mut b = Vec::with_capacity(84 + 50 * triangles.len());
    let mut h = [b' '; 80];
    for (i, c) in header.bytes().take(80).enumerate() {
        h[i] = c;
    }
    b.extend_from_slice(&h);
    b.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        let n = (t[1] - t[0]).cross(&(t[2] - t[0])).normalize();
        for v in std::iter::once(&n).chain(t.iter()) {
            for c in v.iter() {
                b.extend_from_slice(&(*c as f32).to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    crate::io::atomic::write(path, &b)
}

/// Writes triangles as an ASCII STL with one solid.
pub fn write_ascii(path: &Path, solid: &str, triangles: &[[V3; 3]]) -> Result<()> {
    use std::fmt::Write as _;
    let mut s = format!("solid {solid}\n");
    for t in triangles {
        let n = (t[1] - t[0]).cross(&(t[2] - t[0])).normalize();
        let _ = writeln!(
            s,
            "  facet normal {:e} {:e} {:e}\n    outer loop",
            n[0], n[1], n[2]
        );
        for v in t {
            let _ = writeln!(s, "      vertex {:e} {:e} {:e}", v[0], v[1], v[2]);
        }
        s += "    endloop\n  endfacet\n";
    }
    let _ = writeln!(s, "endsolid {solid}");
    crate::io::atomic::write(path, s.as_bytes())
}
