//! The fluid mesh on the DEM side, read from OpenFOAM's polyMesh.
//!
//! Contract shared by the coupling modules: cells are numbered as the concatenation of the
//! OpenFOAM ranks' local cells in rank order (serial: the mesh's own order). Fields exchanged
//! with rank r are the slice `rank_offsets[r]..rank_offsets[r+1]` of a global cell array.
//!
//! Faces and points are numbered the same way: the ranks' local lists concatenated in rank
//! order, so a face on a processor boundary appears once per rank (each copy owned by its
//! rank's cell). `owner`/`neighbour` keep OpenFOAM's meaning (neighbour is [`NO_CELL`] on every
//! boundary face, processor faces included); [`FluidMesh::other_cell`] also crosses processor
//! faces, which is what a walk through the mesh needs.
//!
//! Geometry follows OpenFOAM's definitions so that values agree with what it writes:
//! - face centre and area vector: triangles (p_i, p_{i+1}, p_avg) about the mean point p_avg,
//!   A_f = 1/2 sum n_i, n_i = (p_{i+1} - p_i) x (p_avg - p_i),
//!   x_f = sum |n_i| (p_i + p_{i+1} + p_avg)/3 / sum |n_i|;
//! - cell centre and volume: pyramids from an estimated centre x_e (mean of the face
//!   centres) to each face, 3 V_p = A_f . (x_f - x_e) (sign by orientation),
//!   x_c = sum V_p (3/4 x_f + 1/4 x_e) / sum V_p, V = sum V_p.
//!
//! Supported files: `points`, `faces` (`faceList` or `faceCompactList`), `owner`, `neighbour`,
//! `boundary`, each `format ascii;` or `format binary;` (arch `LSB`, label 32 or 64, scalar 32
//! or 64), uncompressed. Decomposed cases: `processorN/constant/polyMesh` (uncollated).

use anyhow::{anyhow, bail, Context, Result};
use nalgebra::Vector3;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

mod foamfile;
use foamfile::{read_boundary, read_faces, read_labels_file, read_owner, read_points};

/// Marks "no cell": the neighbour of a boundary face, or a point outside the mesh.
pub const NO_CELL: u32 = u32::MAX;

/// A boundary patch as listed in a rank's `boundary` file, with faces in global numbering.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    /// Patch name (`inlet`, `procBoundary0to1`, ...).
    pub name: String,
    /// OpenFOAM patch type (`wall`, `patch`, `processor`, ...).
    pub kind: String,
    /// First face of the patch, global face numbering.
    pub start: usize,
    /// Number of faces.
    pub size: usize,
    /// Rank whose mesh lists this patch (0 when serial).
    pub rank: usize,
    /// For `processor` patches, the rank on the other side.
    pub neighbour_rank: Option<usize>,
}

/// Axis-aligned bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vector3<f64>,
    /// Upper corner.
    pub max: Vector3<f64>,
}

impl Aabb {
    /// The empty box (min = +inf, max = -inf), the neutral element of `grow`.
    pub fn empty() -> Self {
        Aabb {
            min: Vector3::repeat(f64::INFINITY),
            max: Vector3::repeat(f64::NEG_INFINITY),
        }
    }

    /// Grows the box to contain `p`.
    #[inline]
    pub fn grow(&mut self, p: &Vector3<f64>) {
        self.min = self.min.inf(p);
        self.max = self.max.sup(p);
    }

    /// True when `p` lies inside or on the box.
    #[inline]
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        p.x >= self.min.x
            && p.y >= self.min.y
            && p.z >= self.min.z
            && p.x <= self.max.x
            && p.y <= self.max.y
            && p.z <= self.max.z
    }
}

/// The fluid mesh: topology and geometry of all cells of all OpenFOAM ranks.
#[derive(Debug, Clone)]
pub struct FluidMesh {
    points: Vec<Vector3<f64>>,
    face_offsets: Vec<usize>,
    face_points: Vec<u32>,
    owner: Vec<u32>,
    neighbour: Vec<u32>,
    across: Vec<u32>,
    cell_face_offsets: Vec<usize>,
    cell_faces: Vec<u32>,
    face_centres: Vec<Vector3<f64>>,
    face_areas: Vec<Vector3<f64>>,
    cell_centres: Vec<Vector3<f64>>,
    cell_volumes: Vec<f64>,
    rank_offsets: Vec<usize>,
    rank_face_offsets: Vec<usize>,
    cell_rank: Vec<u32>,
    patches: Vec<Patch>,
    bounds: Aabb,
    decomposed: bool,
}

impl FluidMesh {
    /// Reads the case's mesh: decomposed if `processor*/constant/polyMesh` exist, else serial.
    pub fn read(case_dir: &Path) -> Result<FluidMesh> {
        let n = count_processor_meshes(case_dir)?;
        if n > 0 {
            Self::read_decomposed(case_dir, n)
        } else {
            Self::read_serial(case_dir)
        }
    }

    /// Reads `case_dir/constant/polyMesh` (one rank).
    pub fn read_serial(case_dir: &Path) -> Result<FluidMesh> {
        let dir = case_dir.join("constant").join("polyMesh");
        let rank = RankMesh::read(&dir)?;
        Self::assemble(vec![rank], false)
    }

    /// Reads `case_dir/processor{0..n_ranks}/constant/polyMesh` and joins them in rank order.
    pub fn read_decomposed(case_dir: &Path, n_ranks: usize) -> Result<FluidMesh> {
        if n_ranks == 0 {
            bail!(
                "{}: read_decomposed needs at least one rank, got 0",
                case_dir.display()
            );
        }
        let ranks: Vec<RankMesh> = (0..n_ranks)
            .into_par_iter()
            .map(|r| {
                let dir = case_dir
                    .join(format!("processor{r}"))
                    .join("constant")
                    .join("polyMesh");
                RankMesh::read(&dir)
            })
            .collect::<Result<_>>()?;
        Self::assemble(ranks, true)
    }

    /// Joins rank meshes, links processor faces across ranks and computes the geometry.
    fn assemble(ranks: Vec<RankMesh>, decomposed: bool) -> Result<FluidMesh> {
        let n_ranks = ranks.len();
        let mut rank_offsets = vec![0usize; n_ranks + 1];
        let mut rank_face_offsets = vec![0usize; n_ranks + 1];
        let mut point_offsets = vec![0usize; n_ranks + 1];
        for (r, m) in ranks.iter().enumerate() {
            rank_offsets[r + 1] = rank_offsets[r] + m.n_cells;
            rank_face_offsets[r + 1] = rank_face_offsets[r] + m.owner.len();
            point_offsets[r + 1] = point_offsets[r] + m.points.len();
        }
        let (n_cells, n_faces, n_points) = (
            rank_offsets[n_ranks],
            rank_face_offsets[n_ranks],
            point_offsets[n_ranks],
        );
        if n_cells >= NO_CELL as usize || n_points >= u32::MAX as usize {
            bail!("mesh too large: {n_cells} cells, {n_points} points (limit 2^32 - 1 each)");
        }

        let mut points = Vec::with_capacity(n_points);
        let mut face_offsets = Vec::with_capacity(n_faces + 1);
        face_offsets.push(0usize);
        let mut face_points = Vec::new();
        let mut owner = Vec::with_capacity(n_faces);
        let mut neighbour = Vec::with_capacity(n_faces);
        let mut patches = Vec::new();
        let mut internal = vec![false; n_faces];
        for (r, m) in ranks.iter().enumerate() {
            let (c0, p0, f0) = (
                rank_offsets[r] as u32,
                point_offsets[r] as u32,
                rank_face_offsets[r],
            );
            points.extend_from_slice(&m.points);
            let base = face_points.len();
            face_offsets.extend(m.face_offsets[1..].iter().map(|o| o + base));
            face_points.extend(m.face_points.iter().map(|p| p + p0));
            owner.extend(m.owner.iter().map(|c| c + c0));
            neighbour.extend(m.neighbour.iter().map(|c| c + c0));
            neighbour.resize(f0 + m.owner.len(), NO_CELL);
            internal[f0..f0 + m.neighbour.len()].fill(true);
            for p in &m.patches {
                patches.push(Patch {
                    name: p.name.clone(),
                    kind: p.kind.clone(),
                    start: f0 + p.start,
                    size: p.size,
                    rank: r,
                    neighbour_rank: p.neighbour_rank,
                });
            }
        }

        let mut across = neighbour.clone();
        link_processor_faces(&ranks, &patches, &owner, &mut across)?;

        let (cell_face_offsets, cell_faces) =
            build_cell_faces(n_cells, &owner, &neighbour, &internal);
        let (face_centres, face_areas): (Vec<_>, Vec<_>) = (0..n_faces)
            .into_par_iter()
            .map(|f| {
                face_centre_and_area(&points, &face_points[face_offsets[f]..face_offsets[f + 1]])
            })
            .unzip();
        let (cell_centres, cell_volumes): (Vec<_>, Vec<_>) = (0..n_cells)
            .into_par_iter()
            .map(|c| {
                let faces = &cell_faces[cell_face_offsets[c]..cell_face_offsets[c + 1]];
                cell_centre_and_volume(c as u32, faces, &owner, &face_centres, &face_areas)
            })
            .unzip();

        let mut cell_rank = Vec::with_capacity(n_cells);
        for r in 0..n_ranks {
            cell_rank.resize(rank_offsets[r + 1], r as u32);
        }
        let mut bounds = Aabb::empty();
        for p in &points {
            bounds.grow(p);
        }

        Ok(FluidMesh {
            points,
            face_offsets,
            face_points,
            owner,
            neighbour,
            across,
            cell_face_offsets,
            cell_faces,
            face_centres,
            face_areas,
            cell_centres,
            cell_volumes,
            rank_offsets,
            rank_face_offsets,
            cell_rank,
            patches,
            bounds,
            decomposed,
        })
    }

    /// Number of cells over all ranks.
    pub fn n_cells(&self) -> usize {
        self.cell_volumes.len()
    }
    /// Number of faces over all ranks (processor faces once per rank).
    pub fn n_faces(&self) -> usize {
        self.owner.len()
    }
    /// Number of points over all ranks (points on processor boundaries once per rank).
    pub fn n_points(&self) -> usize {
        self.points.len()
    }
    /// Number of OpenFOAM ranks (1 when serial).
    pub fn n_ranks(&self) -> usize {
        self.rank_offsets.len() - 1
    }
    /// True when read from `processor*` directories.
    pub fn is_decomposed(&self) -> bool {
        self.decomposed
    }
    /// Mesh points.
    pub fn points(&self) -> &[Vector3<f64>] {
        &self.points
    }
    /// Point labels of face `f`, in OpenFOAM's order (normal by the right-hand rule, out of the owner).
    #[inline]
    pub fn face_points(&self, f: usize) -> &[u32] {
        &self.face_points[self.face_offsets[f]..self.face_offsets[f + 1]]
    }
    /// Owner cell of every face.
    pub fn owner(&self) -> &[u32] {
        &self.owner
    }
    /// Neighbour cell of every face, [`NO_CELL`] on boundary (and processor) faces.
    pub fn neighbour(&self) -> &[u32] {
        &self.neighbour
    }
    /// Faces of cell `c`: the faces it owns in increasing order, then those it neighbours.
    #[inline]
    pub fn cell_faces(&self, c: usize) -> &[u32] {
        &self.cell_faces[self.cell_face_offsets[c]..self.cell_face_offsets[c + 1]]
    }
    /// Where cell `c`'s faces sit in the flat list of all cells' faces (for per-cell-face tables).
    #[inline]
    pub fn cell_face_range(&self, c: usize) -> std::ops::Range<usize> {
        self.cell_face_offsets[c]..self.cell_face_offsets[c + 1]
    }
    /// The cell across face `f` seen from cell `c` (crossing processor faces), if any.
    #[inline]
    pub fn other_cell(&self, f: usize, c: u32) -> Option<u32> {
        let o = if self.owner[f] == c {
            self.across[f]
        } else {
            self.owner[f]
        };
        (o != NO_CELL).then_some(o)
    }
    /// Face centres.
    pub fn face_centres(&self) -> &[Vector3<f64>] {
        &self.face_centres
    }
    /// Face area vectors (normal out of the owner, magnitude the area).
    pub fn face_areas(&self) -> &[Vector3<f64>] {
        &self.face_areas
    }
    /// Cell centres, as OpenFOAM's `C`.
    pub fn cell_centres(&self) -> &[Vector3<f64>] {
        &self.cell_centres
    }
    /// Cell volumes, as OpenFOAM's `V`.
    pub fn cell_volumes(&self) -> &[f64] {
        &self.cell_volumes
    }
    /// First global cell of each rank, and the total at the end (len `n_ranks + 1`).
    pub fn rank_offsets(&self) -> &[usize] {
        &self.rank_offsets
    }
    /// First global face of each rank, and the total at the end (len `n_ranks + 1`).
    pub fn rank_face_offsets(&self) -> &[usize] {
        &self.rank_face_offsets
    }
    /// Owning OpenFOAM rank of every cell.
    pub fn cell_rank(&self) -> &[u32] {
        &self.cell_rank
    }
    /// Owning OpenFOAM rank of cell `c`.
    #[inline]
    pub fn rank_of_cell(&self, c: usize) -> usize {
        self.cell_rank[c] as usize
    }
    /// Boundary patches of all ranks (processor patches included), in rank order.
    pub fn patches(&self) -> &[Patch] {
        &self.patches
    }
    /// Bounding box of all points.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }
    /// Bounding box of cell `c` (from its faces' points).
    pub fn cell_bounds(&self, c: usize) -> Aabb {
        let mut b = Aabb::empty();
        for &f in self.cell_faces(c) {
            for &p in self.face_points(f as usize) {
                b.grow(&self.points[p as usize]);
            }
        }
        b
    }
}

/// Number of `processorN/constant/polyMesh/faces` present, N = 0, 1, ... without gaps (0 if none).
pub fn count_processor_meshes(case_dir: &Path) -> Result<usize> {
    if case_dir.join("processors").exists()
        || std::fs::read_dir(case_dir)
            .with_context(|| format!("{}: cannot list the case directory", case_dir.display()))?
            .filter_map(|e| e.ok())
            .any(|e| {
                let n = e.file_name();
                let n = n.to_string_lossy();
                n.starts_with("processors") && n[10..].chars().all(|c| c.is_ascii_digit())
            })
    {
        bail!(
            "{}: collated decomposition (processorsN/) is not supported: decompose with \
             -fileHandler uncollated",
            case_dir.display()
        );
    }
    let mut found = Vec::new();
    for e in std::fs::read_dir(case_dir)
        .with_context(|| format!("{}: cannot list the case directory", case_dir.display()))?
    {
        let e =
            e.with_context(|| format!("{}: cannot list the case directory", case_dir.display()))?;
        let name = e.file_name();
        let name = name.to_string_lossy();
        if let Some(num) = name.strip_prefix("processor") {
            if let Ok(r) = num.parse::<usize>() {
                let dir = e.path().join("constant").join("polyMesh");
                if dir.join("faces").exists() || dir.join("faces.gz").exists() {
                    found.push(r);
                }
            }
        }
    }
    found.sort_unstable();
    for (i, &r) in found.iter().enumerate() {
        if i != r {
            bail!(
                "{}: processor{} has no constant/polyMesh but processor{} has: expected \
                 processor0..processor{} all with a mesh",
                case_dir.display(),
                i,
                r,
                found.len() - 1
            );
        }
    }
    Ok(found.len())
}

/// Links each processor face to the owner of its twin on the neighbouring rank.
///
/// OpenFOAM orders the faces of the patch `procBoundaryAtoB` like those of `procBoundaryBtoA`;
/// several patches between the same pair (processorCyclic) are paired in order of appearance.
fn link_processor_faces(
    ranks: &[RankMesh],
    patches: &[Patch],
    owner: &[u32],
    across: &mut [u32],
) -> Result<()> {
    let procs: Vec<&Patch> = patches
        .iter()
        .filter(|p| p.neighbour_rank.is_some())
        .collect();
    for (i, a) in procs.iter().enumerate() {
        let b_rank = a.neighbour_rank.unwrap_or(0);
        if b_rank >= ranks.len() {
            bail!(
                "{}: patch {}: neighbProcNo {} but only {} ranks were read",
                ranks[a.rank].boundary_path.display(),
                a.name,
                b_rank,
                ranks.len()
            );
        }
        // the k-th patch a->b pairs with the k-th patch b->a
        let k = procs[..i]
            .iter()
            .filter(|q| q.rank == a.rank && q.neighbour_rank == a.neighbour_rank)
            .count();
        let twin = procs
            .iter()
            .filter(|q| q.rank == b_rank && q.neighbour_rank == Some(a.rank))
            .nth(k)
            .ok_or_else(|| {
                anyhow!(
                    "{}: patch {} (rank {} to {}) has no matching processor patch in {}",
                    ranks[a.rank].boundary_path.display(),
                    a.name,
                    a.rank,
                    b_rank,
                    ranks[b_rank].boundary_path.display()
                )
            })?;
        if twin.size != a.size {
            bail!(
                "{}: patch {} has {} faces but its twin {} in {} has {}: expected equal sizes",
                ranks[a.rank].boundary_path.display(),
                a.name,
                a.size,
                twin.name,
                ranks[b_rank].boundary_path.display(),
                twin.size
            );
        }
        for j in 0..a.size {
            across[a.start + j] = owner[twin.start + j];
        }
    }
    Ok(())
}

/// Cell-to-face lists (CSR): per cell the faces it owns in increasing order, then the internal
/// faces it neighbours in increasing order (OpenFOAM's summation order for cell geometry).
fn build_cell_faces(
    n_cells: usize,
    owner: &[u32],
    neighbour: &[u32],
    internal: &[bool],
) -> (Vec<usize>, Vec<u32>) {
    let mut count = vec![0usize; n_cells + 1];
    for (f, &o) in owner.iter().enumerate() {
        count[o as usize + 1] += 1;
        if internal[f] {
            count[neighbour[f] as usize + 1] += 1;
        }
    }
    for c in 0..n_cells {
        count[c + 1] += count[c];
    }
    let offsets = count;
    let mut cursor = offsets[..n_cells].to_vec();
    let mut faces = vec![0u32; offsets[n_cells]];
    for (f, &o) in owner.iter().enumerate() {
        faces[cursor[o as usize]] = f as u32;
        cursor[o as usize] += 1;
    }
    for (f, &n) in neighbour.iter().enumerate() {
        if internal[f] {
            faces[cursor[n as usize]] = f as u32;
            cursor[n as usize] += 1;
        }
    }
    (offsets, faces)
}

/// Cross product written out, in OpenFOAM's component order (bitwise-reproducible results).
#[inline]
fn cross(a: &Vector3<f64>, b: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// Dot product summed x, y, z in order.
#[inline]
pub(crate) fn dot(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// Euclidean norm as sqrt(x^2 + y^2 + z^2).
#[inline]
fn mag(a: &Vector3<f64>) -> f64 {
    (a.x * a.x + a.y * a.y + a.z * a.z).sqrt()
}

/// Smallest triangle-area sum treated as a face with area (OpenFOAM's ROOTVSMALL).
const ROOT_VSMALL: f64 = 1.0e-150;
/// Smallest pyramid-volume sum treated as a cell with volume (OpenFOAM's VSMALL).
const VSMALL: f64 = 1.0e-300;

/// Face centre x_f and area vector A_f by triangle decomposition about the mean point.
///
/// Triangle: x_f = (p0 + p1 + p2)/3, A_f = (p1 - p0) x (p2 - p0) / 2. Otherwise with the mean
/// point p_a and n_i = (p_{i+1} - p_i) x (p_a - p_i): A_f = sum n_i / 2 and
/// x_f = sum |n_i| (p_i + p_{i+1} + p_a) / (3 sum |n_i|) (p_a when the face has no area).
pub fn face_centre_and_area(points: &[Vector3<f64>], face: &[u32]) -> (Vector3<f64>, Vector3<f64>) {
    let p = |i: usize| &points[face[i] as usize];
    let n = face.len();
    if n == 3 {
        let c = (p(0) + p(1) + p(2)) * (1.0 / 3.0);
        let a = cross(&(p(1) - p(0)), &(p(2) - p(0))) * 0.5;
        return (c, a);
    }
    let mut mean = *p(0);
    for i in 1..n {
        mean += p(i);
    }
    mean /= n as f64;
    let mut sum_n = Vector3::zeros();
    let mut sum_a = 0.0;
    let mut sum_ac = Vector3::zeros();
    for i in 0..n {
        let (a, b) = (p(i), p((i + 1) % n));
        let c = a + b + mean;
        let tri_n = cross(&(b - a), &(mean - a));
        let tri_a = mag(&tri_n);
        sum_n += tri_n;
        sum_a += tri_a;
        sum_ac += c * tri_a;
    }
    if sum_a < ROOT_VSMALL {
        (mean, Vector3::zeros())
    } else {
        ((sum_ac * (1.0 / 3.0)) / sum_a, sum_n * 0.5)
    }
}

/// Cell centre x_c and volume V by pyramid decomposition about the mean face centre x_e.
///
/// Per face, 3 V_p = A_f . (x_f - x_e) (negated where the cell is the neighbour);
/// x_c = sum 3V_p (3/4 x_f + 1/4 x_e) / sum 3V_p, V = sum 3V_p / 3 (x_c = x_e without volume).
pub fn cell_centre_and_volume(
    cell: u32,
    faces: &[u32],
    owner: &[u32],
    face_centres: &[Vector3<f64>],
    face_areas: &[Vector3<f64>],
) -> (Vector3<f64>, f64) {
    let mut est = Vector3::zeros();
    for &f in faces {
        est += face_centres[f as usize];
    }
    est /= faces.len().max(1) as f64;
    let mut centre = Vector3::zeros();
    let mut vol3 = 0.0;
    for &f in faces {
        let (xf, af) = (&face_centres[f as usize], &face_areas[f as usize]);
        let pyr3 = if owner[f as usize] == cell {
            dot(af, &(xf - est))
        } else {
            dot(af, &(est - xf))
        };
        let pc = xf * 0.75 + est * 0.25;
        centre += pc * pyr3;
        vol3 += pyr3;
    }
    if vol3.abs() > VSMALL {
        centre /= vol3;
    } else {
        centre = est;
    }
    (centre, vol3 * (1.0 / 3.0))
}

// ---------------------------------------------------------------------------------------------
// One rank's polyMesh as read from its files.

/// A boundary patch as read, faces in the rank's numbering.
#[derive(Debug, Clone)]
struct RawPatch {
    name: String,
    kind: String,
    start: usize,
    size: usize,
    neighbour_rank: Option<usize>,
}

/// One polyMesh directory, read and checked.
struct RankMesh {
    points: Vec<Vector3<f64>>,
    face_offsets: Vec<usize>,
    face_points: Vec<u32>,
    owner: Vec<u32>,
    neighbour: Vec<u32>,
    n_cells: usize,
    patches: Vec<RawPatch>,
    boundary_path: PathBuf,
}

/// Sizes announced in the `note` of `owner`: "nPoints:.. nCells:.. nFaces:.. nInternalFaces:..".
#[derive(Debug, Default, Clone, Copy)]
struct Note {
    n_points: Option<usize>,
    n_cells: Option<usize>,
    n_faces: Option<usize>,
    n_internal: Option<usize>,
}

impl Note {
    fn parse(s: &str) -> Note {
        let mut n = Note::default();
        for item in s.split_whitespace() {
            if let Some((k, v)) = item.split_once(':') {
                let v = v.parse::<usize>().ok();
                match k {
                    "nPoints" => n.n_points = v,
                    "nCells" => n.n_cells = v,
                    "nFaces" => n.n_faces = v,
                    "nInternalFaces" => n.n_internal = v,
                    _ => {}
                }
            }
        }
        n
    }
}

impl RankMesh {
    /// Reads and checks the five files of one polyMesh directory.
    fn read(dir: &Path) -> Result<RankMesh> {
        let (pf, ff, of, nf, bf) = (
            dir.join("points"),
            dir.join("faces"),
            dir.join("owner"),
            dir.join("neighbour"),
            dir.join("boundary"),
        );
        // the four big files are independent: read them two by two in parallel
        let ((points, faces), (owner_note, neighbour)) = rayon::join(
            || rayon::join(|| read_points(&pf), || read_faces(&ff)),
            || rayon::join(|| read_owner(&of), || read_labels_file(&nf, "neighbour")),
        );
        let (points, (face_offsets, face_points), (owner, note), neighbour) =
            (points?, faces?, owner_note?, neighbour?);
        let patches = read_boundary(&bf)?;

        let n_faces = face_offsets.len() - 1;
        let check = |path: &Path,
                     what: &str,
                     got: usize,
                     expected: Option<usize>,
                     src: &str|
         -> Result<()> {
            match expected {
                Some(e) if e != got => bail!(
                    "{}: count mismatch: {} has {} entries but {} says {}",
                    path.display(),
                    what,
                    got,
                    src,
                    e
                ),
                _ => Ok(()),
            }
        };
        check(
            &pf,
            "points",
            points.len(),
            note.n_points,
            "the note of owner (nPoints)",
        )?;
        check(
            &ff,
            "faces",
            n_faces,
            note.n_faces,
            "the note of owner (nFaces)",
        )?;
        check(
            &of,
            "owner",
            owner.len(),
            Some(n_faces),
            "faces (one owner per face)",
        )?;
        check(
            &nf,
            "neighbour",
            neighbour.len(),
            note.n_internal,
            "the note of owner (nInternalFaces)",
        )?;
        if neighbour.len() > n_faces {
            bail!(
                "{}: count mismatch: {} neighbours for {} faces",
                nf.display(),
                neighbour.len(),
                n_faces
            );
        }
        let max_cell = owner
            .iter()
            .chain(neighbour.iter())
            .copied()
            .max()
            .map_or(0, |m| m as usize + 1);
        let n_cells = note.n_cells.unwrap_or(max_cell);
        if max_cell > n_cells {
            bail!(
                "{}: cell label {} out of range: the note says nCells:{}",
                of.display(),
                max_cell - 1,
                n_cells
            );
        }
        if let Some(&p) = face_points.iter().find(|&&p| p as usize >= points.len()) {
            bail!(
                "{}: point label {} out of range: {} has {} points",
                ff.display(),
                p,
                pf.display(),
                points.len()
            );
        }
        if let Some(f) = (0..n_faces).find(|&f| face_offsets[f + 1] < face_offsets[f] + 3) {
            bail!(
                "{}: face {} has {} points: expected at least 3",
                ff.display(),
                f,
                face_offsets[f + 1] as i64 - face_offsets[f] as i64
            );
        }
        let mut next = neighbour.len();
        for p in &patches {
            if p.start != next || p.start + p.size > n_faces {
                bail!(
                    "{}: patch {}: startFace {} nFaces {}: expected startFace {} and the patches to \
                     end at face {}",
                    bf.display(),
                    p.name,
                    p.start,
                    p.size,
                    next,
                    n_faces
                );
            }
            next = p.start + p.size;
        }
        if next != n_faces {
            bail!(
                "{}: count mismatch: patches cover faces up to {} but the mesh has {} faces \
                 (each patch's startFace + nFaces)",
                bf.display(),
                next,
                n_faces
            );
        }
        Ok(RankMesh {
            points,
            face_offsets,
            face_points,
            owner,
            neighbour,
            n_cells,
            patches,
            boundary_path: bf,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(v: &[[f64; 3]]) -> Vec<Vector3<f64>> {
        v.iter().map(|p| Vector3::new(p[0], p[1], p[2])).collect()
    }

    /// A planar unit square has area 1 along +z and its centre at (0.5, 0.5, 0), exactly.
    #[test]
    fn unit_square_face() {
        let p = pts(&[
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ]);
        let (c, a) = face_centre_and_area(&p, &[0, 1, 2, 3]);
        assert_eq!(c, Vector3::new(0.5, 0.5, 0.0));
        assert_eq!(a, Vector3::new(0.0, 0.0, 1.0));
    }

    /// The centre of a planar polygon is its area centroid: an L-shape of three unit squares
    /// has area 3 and centroid (5/6, 5/6), to 1e-15.
    #[test]
    fn l_shape_centroid() {
        let p = pts(&[
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
            [1.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
        ]);
        let (c, a) = face_centre_and_area(&p, &[0, 1, 2, 3, 4, 5]);
        assert!((a.z - 3.0).abs() < 1e-15 && a.x == 0.0 && a.y == 0.0);
        assert!(
            (c.x - 5.0 / 6.0).abs() < 1e-15 && (c.y - 5.0 / 6.0).abs() < 1e-15,
            "{c:?}"
        );
    }

    /// Writes a one-tetrahedron polyMesh in the given form (ascii/binary, compact faces or not,
    /// 32/64-bit labels).
    fn write_tet(dir: &Path, binary: bool, compact: bool, label64: bool) {
        std::fs::create_dir_all(dir).expect("mkdir");
        let fmt = if binary { "binary" } else { "ascii" };
        let arch = if label64 {
            "LSB;label=64;scalar=64"
        } else {
            "LSB;label=32;scalar=64"
        };
        let head = |class: &str, obj: &str, note: &str| {
            format!(
                "/* banner */\nFoamFile\n{{\n    version 2.0;\n    format {fmt};\n    class {class};\n    \
                 arch \"{arch}\";\n{note}    object {obj};\n}}\n// * * //\n\n"
            )
            .into_bytes()
        };
        let lab = |v: &[u32]| -> Vec<u8> {
            let mut out = format!("{}\n(", v.len()).into_bytes();
            if binary {
                for &x in v {
                    if label64 {
                        out.extend_from_slice(&(x as i64).to_le_bytes());
                    } else {
                        out.extend_from_slice(&(x as i32).to_le_bytes());
                    }
                }
            } else {
                out.extend(
                    v.iter()
                        .map(|x| format!("{x} "))
                        .collect::<String>()
                        .into_bytes(),
                );
            }
            out.extend_from_slice(b")\n");
            out
        };
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut f = head("vectorField", "points", "");
        f.extend_from_slice(b"4\n(");
        for p in pts {
            if binary {
                for x in p {
                    f.extend_from_slice(&f64::to_le_bytes(x));
                }
            } else {
                f.extend(format!("({} {} {})\n", p[0], p[1], p[2]).into_bytes());
            }
        }
        f.extend_from_slice(b")\n");
        std::fs::write(dir.join("points"), f).expect("write");
        let faces: [[u32; 3]; 4] = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let mut f = head(
            if compact {
                "faceCompactList"
            } else {
                "faceList"
            },
            "faces",
            "",
        );
        if compact {
            f.extend(lab(&[0, 3, 6, 9, 12]));
            f.extend(lab(&faces.concat()));
        } else {
            f.extend_from_slice(b"4\n(\n");
            for face in &faces {
                f.extend(lab(face));
            }
            f.extend_from_slice(b")\n");
        }
        std::fs::write(dir.join("faces"), f).expect("write");
        let note = "    note \"nPoints:4  nCells:1  nFaces:4  nInternalFaces:0\";\n";
        let mut f = head("labelList", "owner", note);
        f.extend(lab(&[0, 0, 0, 0]));
        std::fs::write(dir.join("owner"), f).expect("write");
        let mut f = head("labelList", "neighbour", note);
        f.extend(lab(&[]));
        std::fs::write(dir.join("neighbour"), f).expect("write");
        let mut f = head("polyBoundaryMesh", "boundary", "");
        f.extend_from_slice(b"1\n(\n    walls\n    {\n        type wall;\n        inGroups List<word> 1(wall);\n        \
                              nFaces 4;\n        startFace 0;\n    }\n)\n");
        std::fs::write(dir.join("boundary"), f).expect("write");
    }

    /// Every file form reads the unit right tetrahedron: V = 1/6, centre (1/4, 1/4, 1/4), to 1e-15.
    #[test]
    fn tetrahedron_in_every_format() {
        let root =
            std::env::temp_dir().join(format!("foamdem-mesh-formats-{}", std::process::id()));
        for (binary, compact, label64) in [
            (false, false, false),
            (false, true, false),
            (true, true, false),
            (true, false, false),
            (true, true, true),
        ] {
            let case = root.join(format!(
                "b{}c{}l{}",
                binary as u8, compact as u8, label64 as u8
            ));
            write_tet(&case.join("constant/polyMesh"), binary, compact, label64);
            let m = FluidMesh::read(&case)
                .unwrap_or_else(|e| panic!("{binary} {compact} {label64}: {e:#}"));
            assert_eq!((m.n_cells(), m.n_faces(), m.n_points()), (1, 4, 4));
            assert!(
                (m.cell_volumes()[0] - 1.0 / 6.0).abs() < 1e-15,
                "{}",
                m.cell_volumes()[0]
            );
            assert!(
                (m.cell_centres()[0] - Vector3::repeat(0.25)).amax() < 1e-15,
                "{:?}",
                m.cell_centres()[0]
            );
            assert_eq!(m.patches()[0].size, 4);
            assert_eq!(m.cell_faces(0), &[0, 1, 2, 3]);
        }
        let _ = std::fs::remove_dir_all(&root);
    }
}
