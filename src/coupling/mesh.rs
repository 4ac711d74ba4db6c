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
use memmap2::Mmap;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::fs::File;
use std::path::{Path, PathBuf};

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
                "{}: count mismatch: patches cover faces up to {} but the mesh has {} faces",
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

// ---------------------------------------------------------------------------------------------
// OpenFOAM file reading: header, ASCII and binary lists.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Ascii,
    Binary,
}

/// The `FoamFile` dictionary of a file.
#[derive(Debug, Clone)]
struct Header {
    format: Format,
    class: String,
    label_bytes: usize,
    scalar_bytes: usize,
    note: Option<String>,
}

/// Maps a file into memory, with errors naming it (missing, compressed, empty).
fn map_file(path: &Path) -> Result<Mmap> {
    let file = File::open(path).map_err(|e| {
        let gz = PathBuf::from(format!("{}.gz", path.display()));
        if gz.exists() {
            anyhow!(
                "{}: missing file; {} exists but compressed meshes are not supported: run \
                 `foamFormatConvert` with `writeCompression off;`",
                path.display(),
                gz.display()
            )
        } else {
            anyhow!("{}: missing file ({e})", path.display())
        }
    })?;
    let len = file
        .metadata()
        .with_context(|| format!("{}: cannot stat", path.display()))?
        .len();
    if len == 0 {
        bail!(
            "{}: empty file: expected an OpenFOAM header and a list",
            path.display()
        );
    }
    // SAFETY: the mesh files are not modified while being read (OpenFOAM writes them before).
    unsafe { Mmap::map(&file) }
        .with_context(|| format!("{}: cannot map into memory", path.display()))
}

/// A cursor over one mapped OpenFOAM file.
struct Reader<'a> {
    path: &'a Path,
    bytes: &'a [u8],
    pos: usize,
    header: Header,
}

#[inline]
fn is_delim(b: u8) -> bool {
    b.is_ascii_whitespace() || matches!(b, b'(' | b')' | b'{' | b'}' | b';' | b'"')
}

impl<'a> Reader<'a> {
    /// Opens the cursor and reads the header; `classes` are the accepted `class` values.
    fn new(path: &'a Path, bytes: &'a [u8], classes: &[&str]) -> Result<Reader<'a>> {
        let mut r = Reader {
            path,
            bytes,
            pos: 0,
            header: Header {
                format: Format::Ascii,
                class: String::new(),
                label_bytes: 4,
                scalar_bytes: 8,
                note: None,
            },
        };
        r.read_header()?;
        if !classes.contains(&r.header.class.as_str()) {
            bail!(
                "{}: header entry class is `{}`: expected {}",
                path.display(),
                r.header.class,
                classes.join(" or ")
            );
        }
        Ok(r)
    }

    /// Line number of the cursor (computed only for error messages).
    fn line(&self) -> usize {
        1 + self.bytes[..self.pos.min(self.bytes.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
    }

    /// Error at the cursor: file, line, and what was expected.
    fn err(&self, what: &str) -> anyhow::Error {
        let found = if self.pos >= self.bytes.len() {
            "the end of the file".to_string()
        } else {
            let end = (self.pos + 16).min(self.bytes.len());
            format!(
                "`{}`",
                String::from_utf8_lossy(&self.bytes[self.pos..end]).replace('\n', " ")
            )
        };
        anyhow!(
            "{}: line {}: {}; found {}",
            self.path.display(),
            self.line(),
            what,
            found
        )
    }

    /// Skips white space and C/C++ comments.
    fn skip_space(&mut self) {
        let b = self.bytes;
        loop {
            while self.pos < b.len() && b[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            if self.pos + 1 < b.len() && b[self.pos] == b'/' {
                if b[self.pos + 1] == b'/' {
                    while self.pos < b.len() && b[self.pos] != b'\n' {
                        self.pos += 1;
                    }
                    continue;
                } else if b[self.pos + 1] == b'*' {
                    match b[self.pos + 2..].windows(2).position(|w| w == b"*/") {
                        Some(k) => self.pos += 2 + k + 2,
                        None => self.pos = b.len(),
                    }
                    continue;
                }
            }
            break;
        }
    }

    /// The next byte after white space and comments.
    fn peek(&mut self) -> Option<u8> {
        self.skip_space();
        self.bytes.get(self.pos).copied()
    }

    /// Consumes `c` (after white space), or fails naming `ctx`.
    fn expect(&mut self, c: u8, ctx: &str) -> Result<()> {
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.err(&format!("{ctx}: expected `{}`", c as char)))
        }
    }

    /// A word (run of non-delimiter bytes) or a quoted string without its quotes.
    fn token(&mut self, ctx: &str) -> Result<&'a str> {
        self.skip_space();
        let b = self.bytes;
        let start;
        let end;
        if b.get(self.pos) == Some(&b'"') {
            start = self.pos + 1;
            let k = b[start..]
                .iter()
                .position(|&c| c == b'"')
                .ok_or_else(|| self.err(&format!("{ctx}: unterminated string")))?;
            end = start + k;
            self.pos = end + 1;
        } else {
            start = self.pos;
            while self.pos < b.len() && !is_delim(b[self.pos]) {
                self.pos += 1;
            }
            end = self.pos;
            if end == start {
                return Err(self.err(&format!("{ctx}: expected a word")));
            }
        }
        std::str::from_utf8(&b[start..end])
            .map_err(|_| self.err(&format!("{ctx}: expected ASCII text")))
    }

    /// Reads `FoamFile { format ..; class ..; arch ..; note ..; ... }`.
    fn read_header(&mut self) -> Result<()> {
        let w = self
            .token("header")
            .map_err(|_| self.err("expected the OpenFOAM header `FoamFile {`"))?;
        if w != "FoamFile" {
            bail!(
                "{}: expected the OpenFOAM header `FoamFile {{`, found `{}`",
                self.path.display(),
                w
            );
        }
        self.expect(b'{', "header FoamFile")?;
        let mut format = None;
        loop {
            if self.peek() == Some(b'}') {
                self.pos += 1;
                break;
            }
            let key = self.token("header entry")?;
            let mut value = String::new();
            loop {
                match self.peek() {
                    Some(b';') => {
                        self.pos += 1;
                        break;
                    }
                    None | Some(b'}') => {
                        return Err(self.err(&format!("header entry {key}: expected `;`")))
                    }
                    _ => {
                        let t = self.token(&format!("header entry {key}"))?;
                        if !value.is_empty() {
                            value.push(' ');
                        }
                        value.push_str(t);
                    }
                }
            }
            match key {
                "format" => {
                    format = Some(match value.as_str() {
                        "ascii" => Format::Ascii,
                        "binary" => Format::Binary,
                        v => bail!(
                            "{}: header entry format is `{v}`: expected ascii or binary",
                            self.path.display()
                        ),
                    })
                }
                "class" => self.header.class = value,
                "note" => self.header.note = Some(value),
                "arch" => self.parse_arch(&value)?,
                _ => {}
            }
        }
        self.header.format = format.ok_or_else(|| {
            anyhow!(
                "{}: header has no entry format: expected ascii or binary",
                self.path.display()
            )
        })?;
        Ok(())
    }

    /// Reads `arch "LSB;label=32;scalar=64"`.
    fn parse_arch(&mut self, arch: &str) -> Result<()> {
        for item in arch.split(';').map(str::trim) {
            match item.split_once('=') {
                Some(("label", "32")) => self.header.label_bytes = 4,
                Some(("label", "64")) => self.header.label_bytes = 8,
                Some(("scalar", "32")) => self.header.scalar_bytes = 4,
                Some(("scalar", "64")) => self.header.scalar_bytes = 8,
                Some((k @ ("label" | "scalar"), v)) => {
                    bail!(
                        "{}: header entry arch: {k}={v}: expected {k}=32 or {k}=64",
                        self.path.display()
                    )
                }
                None if item == "MSB" => {
                    bail!(
                        "{}: header entry arch is big-endian (MSB): expected LSB",
                        self.path.display()
                    )
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// An ASCII integer.
    fn ascii_label(&mut self, ctx: &str) -> Result<i64> {
        self.skip_space();
        let b = self.bytes;
        let start = self.pos;
        let neg = b.get(self.pos) == Some(&b'-');
        if neg {
            self.pos += 1;
        }
        let mut v: i64 = 0;
        let d0 = self.pos;
        while self.pos < b.len() && b[self.pos].is_ascii_digit() {
            v = v.wrapping_mul(10).wrapping_add((b[self.pos] - b'0') as i64);
            self.pos += 1;
        }
        if self.pos == d0 || self.pos - d0 > 18 || (self.pos < b.len() && !is_delim(b[self.pos])) {
            self.pos = start;
            return Err(self.err(&format!("{ctx}: expected an integer")));
        }
        Ok(if neg { -v } else { v })
    }

    /// An ASCII floating-point number.
    fn ascii_scalar(&mut self, ctx: &str) -> Result<f64> {
        self.skip_space();
        let b = self.bytes;
        let start = self.pos;
        while self.pos < b.len() && !is_delim(b[self.pos]) {
            self.pos += 1;
        }
        // ASCII digits only here, so the bytes are valid UTF-8 whenever parse succeeds
        let s = std::str::from_utf8(&b[start..self.pos]).ok();
        match s.and_then(|s| s.parse::<f64>().ok()) {
            Some(v) => Ok(v),
            None => {
                self.pos = start;
                Err(self.err(&format!("{ctx}: expected a number")))
            }
        }
    }

    /// A list size: a non-negative integer.
    fn list_size(&mut self, ctx: &str) -> Result<usize> {
        let n = self.ascii_label(&format!("{ctx}: list size"))?;
        usize::try_from(n).map_err(|_| {
            self.err(&format!(
                "{ctx}: list size {n}: expected a non-negative integer"
            ))
        })
    }

    /// `n` raw bytes of a binary list, bounds-checked.
    fn raw(&mut self, n_items: usize, item_bytes: usize, ctx: &str) -> Result<&'a [u8]> {
        let len = n_items * item_bytes;
        if self.pos + len > self.bytes.len() {
            bail!(
                "{}: {ctx}: truncated list: expected {n_items} items of {item_bytes} bytes from byte {} but the \
                 file has {} bytes",
                self.path.display(),
                self.pos,
                self.bytes.len()
            );
        }
        let s = &self.bytes[self.pos..self.pos + len];
        self.pos += len;
        Ok(s)
    }

    /// Converts a label to u32, naming the entry and index when negative or too large.
    fn to_u32(&self, v: i64, ctx: &str, i: usize) -> Result<u32> {
        if (0..u32::MAX as i64).contains(&v) {
            Ok(v as u32)
        } else {
            bail!(
                "{}: {ctx}: entry {i} is {v}: expected a label in 0..2^32-1",
                self.path.display()
            )
        }
    }

    /// A list of labels, `N(...)` or `N{v}`, ASCII or binary per the header.
    fn label_list(&mut self, ctx: &str, out: &mut Vec<u32>) -> Result<usize> {
        let n = self.list_size(ctx)?;
        out.reserve(n);
        match self.peek() {
            Some(b'{') => {
                self.pos += 1;
                let v = if self.header.format == Format::Binary {
                    let raw = self.raw(1, self.header.label_bytes, ctx)?;
                    decode_label(raw, self.header.label_bytes)
                } else {
                    self.ascii_label(ctx)?
                };
                let v = self.to_u32(v, ctx, 0)?;
                out.extend(std::iter::repeat_n(v, n));
                self.expect(b'}', ctx)?;
                return Ok(n);
            }
            Some(b'(') => self.pos += 1,
            _ => return Err(self.err(&format!("{ctx}: expected `(` after the list size {n}"))),
        }
        if self.header.format == Format::Binary {
            let lb = self.header.label_bytes;
            let raw = self.raw(n, lb, ctx)?;
            for (i, chunk) in raw.chunks_exact(lb).enumerate() {
                out.push(self.to_u32(decode_label(chunk, lb), ctx, i)?);
            }
        } else {
            for i in 0..n {
                let v = self
                    .ascii_label(ctx)
                    .map_err(|e| e.context(format!("{ctx}: item {i} of {n}")))?;
                out.push(self.to_u32(v, ctx, i)?);
            }
        }
        self.expect(b')', &format!("{ctx}: end of a list of {n}"))?;
        Ok(n)
    }
}

/// A little-endian label of 4 or 8 bytes.
#[inline]
fn decode_label(b: &[u8], size: usize) -> i64 {
    if size == 4 {
        i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64
    } else {
        i64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
    }
}

/// A little-endian scalar of 4 or 8 bytes.
#[inline]
fn decode_scalar(b: &[u8], size: usize) -> f64 {
    if size == 8 {
        f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]])
    } else {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64
    }
}

/// Reads `points` (vectorField).
fn read_points(path: &Path) -> Result<Vec<Vector3<f64>>> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["vectorField"])?;
    let ctx = "points";
    let n = r.list_size(ctx)?;
    r.expect(b'(', &format!("{ctx}: after the list size {n}"))?;
    let mut pts = Vec::with_capacity(n);
    if r.header.format == Format::Binary {
        let sb = r.header.scalar_bytes;
        let raw = r.raw(3 * n, sb, ctx)?;
        for c in raw.chunks_exact(3 * sb) {
            pts.push(Vector3::new(
                decode_scalar(&c[..sb], sb),
                decode_scalar(&c[sb..2 * sb], sb),
                decode_scalar(&c[2 * sb..], sb),
            ));
        }
    } else {
        for i in 0..n {
            let ictx = format!("points: point {i} of {n}");
            r.expect(b'(', &ictx)?;
            let x = r.ascii_scalar(&ictx)?;
            let y = r.ascii_scalar(&ictx)?;
            let z = r.ascii_scalar(&ictx)?;
            r.expect(b')', &ictx)?;
            pts.push(Vector3::new(x, y, z));
        }
    }
    r.expect(b')', &format!("{ctx}: end of a list of {n}"))?;
    Ok(pts)
}

/// Reads `faces` (faceList or faceCompactList), as CSR offsets and point labels.
fn read_faces(path: &Path) -> Result<(Vec<usize>, Vec<u32>)> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["faceList", "faceCompactList"])?;
    let mut offsets = Vec::new();
    let mut labels = Vec::new();
    if r.header.class == "faceCompactList" {
        // offsets (n_faces + 1) then the concatenated point labels
        let mut off = Vec::new();
        r.label_list("faces: offsets", &mut off)?;
        r.label_list("faces: point labels", &mut labels)?;
        if off.is_empty() {
            off.push(0);
        }
        if off[0] != 0
            || off.windows(2).any(|w| w[1] < w[0])
            || *off.last().unwrap_or(&0) as usize != labels.len()
        {
            bail!(
                "{}: faces: the offsets list is not increasing from 0 to the number of point labels ({})",
                path.display(),
                labels.len()
            );
        }
        offsets = off.into_iter().map(|o| o as usize).collect();
    } else {
        let n = r.list_size("faces")?;
        r.expect(b'(', &format!("faces: after the list size {n}"))?;
        offsets.reserve(n + 1);
        offsets.push(0);
        labels.reserve(4 * n);
        for i in 0..n {
            r.label_list(&format!("faces: face {i} of {n}"), &mut labels)?;
            offsets.push(labels.len());
        }
        r.expect(b')', &format!("faces: end of a list of {n}"))?;
    }
    Ok((offsets, labels))
}

/// Reads `owner`, with the sizes in its note.
fn read_owner(path: &Path) -> Result<(Vec<u32>, Note)> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["labelList"])?;
    let note = r
        .header
        .note
        .as_deref()
        .map(Note::parse)
        .unwrap_or_default();
    let mut v = Vec::new();
    r.label_list("owner", &mut v)?;
    Ok((v, note))
}

/// Reads a labelList file such as `neighbour`.
fn read_labels_file(path: &Path, ctx: &str) -> Result<Vec<u32>> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["labelList"])?;
    let mut v = Vec::new();
    r.label_list(ctx, &mut v)?;
    Ok(v)
}

/// Reads `boundary` (polyBoundaryMesh): name, type, nFaces, startFace, neighbProcNo per patch.
fn read_boundary(path: &Path) -> Result<Vec<RawPatch>> {
    let map = map_file(path)?;
    let mut r = Reader::new(path, &map, &["polyBoundaryMesh"])?;
    let n = r.list_size("boundary")?;
    r.expect(b'(', &format!("boundary: after the list size {n}"))?;
    let mut patches = Vec::with_capacity(n);
    for _ in 0..n {
        let name = r.token("boundary: patch name")?.to_string();
        let ctx = format!("boundary: patch {name}");
        r.expect(b'{', &ctx)?;
        let (mut kind, mut size, mut start, mut nbr) = (None, None, None, None);
        loop {
            if r.peek() == Some(b'}') {
                r.pos += 1;
                break;
            }
            let key = r.token(&ctx)?;
            let mut value = Vec::new();
            let mut depth = 0i32;
            loop {
                match r.peek() {
                    Some(b';') if depth == 0 => {
                        r.pos += 1;
                        break;
                    }
                    Some(c @ (b'(' | b')' | b'{' | b'}' | b';')) => {
                        if c == b'}' && depth == 0 {
                            return Err(r.err(&format!("{ctx}: entry {key}: expected `;`")));
                        }
                        depth += match c {
                            b'(' | b'{' => 1,
                            b')' | b'}' => -1,
                            _ => 0,
                        };
                        r.pos += 1;
                    }
                    None => return Err(r.err(&format!("{ctx}: entry {key}: expected `;`"))),
                    _ => value.push(r.token(&ctx)?),
                }
            }
            let num = |v: &[&str]| -> Result<usize> {
                match v {
                    [s] => s.parse::<usize>().map_err(|_| {
                        anyhow!(
                            "{}: {ctx}: entry {key} is `{s}`: expected a non-negative integer",
                            path.display()
                        )
                    }),
                    _ => bail!(
                        "{}: {ctx}: entry {key} is `{}`: expected one integer",
                        path.display(),
                        v.join(" ")
                    ),
                }
            };
            match key {
                "type" => kind = value.first().map(|s| s.to_string()),
                "nFaces" => size = Some(num(&value)?),
                "startFace" => start = Some(num(&value)?),
                "neighbProcNo" => nbr = Some(num(&value)?),
                _ => {}
            }
        }
        let missing = |k: &str| anyhow!("{}: {ctx}: missing entry {k}", path.display());
        let kind = kind.ok_or_else(|| missing("type"))?;
        let neighbour_rank = if kind == "processor" || kind == "processorCyclic" {
            Some(nbr.ok_or_else(|| missing("neighbProcNo"))?)
        } else {
            None
        };
        patches.push(RawPatch {
            name,
            kind,
            size: size.ok_or_else(|| missing("nFaces"))?,
            start: start.ok_or_else(|| missing("startFace"))?,
            neighbour_rank,
        });
    }
    r.expect(b')', &format!("boundary: end of a list of {n}"))?;
    Ok(patches)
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

    /// A parse error names the file, the line and what was expected.
    #[test]
    fn truncated_ascii_list_error() {
        let text =
            b"FoamFile { version 2.0; format ascii; class labelList; object owner; }\n3\n(\n0 1\n";
        let path = Path::new("/case/constant/polyMesh/owner");
        let mut r = Reader::new(path, text, &["labelList"]).expect("header");
        let mut v = Vec::new();
        let e = format!("{:#}", r.label_list("owner", &mut v).unwrap_err());
        assert!(
            e.contains("/case/constant/polyMesh/owner") && e.contains("item 2 of 3"),
            "{e}"
        );
        assert!(
            e.contains("expected an integer") && e.contains("end of the file"),
            "{e}"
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

    /// Binary labels with 64-bit arch, uniform `N{v}` lists and one-line short lists all read.
    #[test]
    fn list_forms() {
        let mut text =
            b"FoamFile { format binary; class labelList; arch \"LSB;label=64;scalar=64\"; }\n2\n("
                .to_vec();
        text.extend_from_slice(&7i64.to_le_bytes());
        text.extend_from_slice(&9i64.to_le_bytes());
        text.extend_from_slice(b")\n");
        let mut r = Reader::new(Path::new("x"), &text, &["labelList"]).expect("header");
        let mut v = Vec::new();
        r.label_list("t", &mut v).expect("binary list");
        assert_eq!(v, vec![7, 9]);
        let text = b"FoamFile { format ascii; class labelList; } 3{4} 2(5 6)";
        let mut r = Reader::new(Path::new("x"), text, &["labelList"]).expect("header");
        let mut v = Vec::new();
        r.label_list("t", &mut v).expect("uniform");
        r.label_list("t", &mut v).expect("short");
        assert_eq!(v, vec![4, 4, 4, 5, 6]);
    }
}
