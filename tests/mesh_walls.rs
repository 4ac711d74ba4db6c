//! Mesh walls: STL reading, mesh checks, the sphere-mesh contact set against plane walls and
//! closed forms, triangle binning against brute force, polydata output.

use foamdem::dem::contact::{pair_force, rotate_into_plane, ContactInput, HertzMindlin, NoRolling};
use foamdem::dem::materials::PairMaterial;
use foamdem::dem::rng::Rng;
use foamdem::dem::walls::mesh::check::check_mesh;
use foamdem::dem::walls::mesh::closest::closest_point;
use foamdem::dem::walls::mesh::contact::{
    inherited, mesh_contacts, ContactRule, ContactScratch, Feature, MeshContact,
};
use foamdem::dem::walls::mesh::grid::TriangleGrid;
use foamdem::dem::walls::mesh::motion::MeshMotion;
use foamdem::dem::walls::mesh::wall::MeshWall;
use foamdem::dem::walls::mesh::{
    TriMesh, TriangleSoup, DEFAULT_SMOOTH_ANGLE_DEG, DEFAULT_WELD_REL,
};
use foamdem::dem::walls::{Plane, WallShape, V3};
use foamdem::dem::wear::TriangleWear;
use foamdem::io::stl::{self, Placement};
use foamdem::io::vtp;
use nalgebra::{Rotation3, Unit};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("foamdem_mesh_walls_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn mesh_of(tris: Vec<[V3; 3]>) -> TriMesh {
    let soup = TriangleSoup {
        region: vec![0; tris.len()],
        region_names: vec![String::new()],
        triangles: tris,
        normal_mismatches: 0,
    };
    TriMesh::from_soup(&soup, DEFAULT_WELD_REL, DEFAULT_SMOOTH_ANGLE_DEG)
}

/// The square [0, L]^2 in z = 0 cut into 2 n^2 triangles, interior vertices jittered in the
/// plane and diagonals chosen at random, windings mixed.
fn random_plane(n: usize, l: f64, seed: u64) -> TriMesh {
    let mut rng = Rng::new(seed);
    let h = l / n as f64;
    let mut v = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (mut x, mut y) = (i as f64 * h, j as f64 * h);
            if i > 0 && i < n && j > 0 && j < n {
                x += rng.range(-0.3, 0.3) * h;
                y += rng.range(-0.3, 0.3) * h;
            }
            v.push(V3::new(x, y, 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let pair = if rng.range(0.0, 1.0) < 0.5 {
                [[a, b, c], [a, c, d]]
            } else {
                [[a, b, d], [b, c, d]]
            };
            for mut tri in pair {
                if rng.range(0.0, 1.0) < 0.3 {
                    tri.swap(1, 2);
                }
                t.push(tri);
            }
        }
    }
    TriMesh::from_indexed(v, t, DEFAULT_SMOOTH_ANGLE_DEG)
}

fn contacts(mesh: &TriMesh, x: &V3, r: f64) -> Vec<MeshContact> {
    let all: Vec<u32> = (0..mesh.triangles.len() as u32).collect();
    let mut out = Vec::new();
    mesh_contacts(
        mesh,
        &all,
        x,
        r,
        &ContactRule::for_mesh(mesh),
        &mut ContactScratch::default(),
        &mut out,
    );
    out
}

#[test]
fn flat_tessellation_gives_one_contact_equal_to_the_plane() {
    let mesh = random_plane(20, 1.0, 1);
    assert_eq!(mesh.n_patches, 1);
    assert!(mesh.misoriented_edges > 0); // mixed windings are seen through
    let plane = Plane {
        point: V3::zeros(),
        normal: V3::z(),
    };
    let mut rng = Rng::new(2);
    let r = 0.08; // larger than the triangles: many candidates, edges, vertices
    let mut tested = 0;
    let mut pts: Vec<V3> = (0..20000)
        .map(|_| {
            V3::new(
                rng.range(0.1, 0.9),
                rng.range(0.1, 0.9),
                rng.range(0.001, 0.079),
            )
        })
        .collect();
    // centres exactly over vertices and edge midpoints
    for v in 0..mesh.vertices.len() {
        let p = mesh.vertices[v];
        if p[0] > 0.1 && p[0] < 0.9 && p[1] > 0.1 && p[1] < 0.9 {
            pts.push(p + V3::z() * 0.05);
        }
    }
    for e in &mesh.edges {
        let p = (mesh.vertices[e[0] as usize] + mesh.vertices[e[1] as usize]) * 0.5;
        if p[0] > 0.1 && p[0] < 0.9 && p[1] > 0.1 && p[1] < 0.9 {
            pts.push(p + V3::z() * 0.03);
        }
    }
    for x in &pts {
        let c = contacts(&mesh, x, r);
        let p = plane.contact(x, r).unwrap();
        assert_eq!(c.len(), 1, "at {x:?}: {c:?}");
        assert!((c[0].n - p.n).norm() < 1e-15, "{:?}", c[0]);
        assert!((c[0].overlap - p.overlap).abs() <= 1e-15 * r);
        // under the sphere, on the plane
        assert!((c[0].point - (x - V3::z() * x[2])).norm() < 1e-15);
        tested += 1;
    }
    eprintln!(
        "flat tessellation: {tested} spheres, one contact each, plane normal and overlap to 1e-15"
    );
}

/// A roof: two triangles-pairs meeting at the convex ridge x = 0, z = 0, sloping down at 30
/// degrees on each side.
fn roof() -> TriMesh {
    let s = 30f64.to_radians();
    let (dx, dz) = (s.cos(), -s.sin());
    let p = |x: f64, y: f64, z: f64| V3::new(x, y, z);
    mesh_of(vec![
        [p(0.0, -1.0, 0.0), p(0.0, 1.0, 0.0), p(-dx, 1.0, dz)],
        [p(0.0, -1.0, 0.0), p(-dx, 1.0, dz), p(-dx, -1.0, dz)],
        [p(0.0, -1.0, 0.0), p(dx, -1.0, dz), p(dx, 1.0, dz)],
        [p(0.0, -1.0, 0.0), p(dx, 1.0, dz), p(0.0, 1.0, 0.0)],
    ])
}

#[test]
fn convex_edge_one_contact_normal_from_the_edge_point() {
    let mesh = roof();
    let r = 0.1;
    // in the wedge between the two face normals (within 30 deg of vertical): edge contact
    for a in [-25.0f64, -10.0, 0.0, 7.0, 29.0] {
        let a = a.to_radians();
        let x = V3::new(a.sin() * 0.08, 0.3, a.cos() * 0.08);
        let c = contacts(&mesh, &x, r);
        assert_eq!(c.len(), 1, "{c:?}");
        assert!(matches!(c[0].feature, Feature::Edge(_)));
        let edge_pt = V3::new(0.0, 0.3, 0.0);
        assert!((c[0].point - edge_pt).norm() < 1e-15);
        assert!((c[0].n - (x - edge_pt).normalize()).norm() < 1e-15);
        assert!((c[0].overlap - (r - 0.08)).abs() < 1e-15);
    }
    // beyond the wedge: one face contact, the slope's normal
    let s = 30f64.to_radians();
    let nf = V3::new(s.sin(), 0.0, s.cos());
    let x = V3::new(0.2 * s.cos(), -0.4, -0.2 * s.sin()) + nf * 0.05;
    let c = contacts(&mesh, &x, r);
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(matches!(c[0].feature, Feature::Face(_)));
    assert!((c[0].n - nf).norm() < 1e-15 && (c[0].overlap - 0.05).abs() < 1e-15);
}

#[test]
fn cube_corner_is_one_vertex_contact_and_inside_corner_is_three_planes() {
    // the unit cube, 12 triangles, outward
    let v: Vec<V3> = (0..8)
        .map(|i| V3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let t: Vec<[u32; 3]> = quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect();
    let cube = TriMesh::from_indexed(v, t, DEFAULT_SMOOTH_ANGLE_DEG);
    let r = 0.1;
    let x = V3::new(1.05, 1.04, 1.03);
    let c = contacts(&cube, &x, r);
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(matches!(c[0].feature, Feature::Vertex(7)));
    assert!((c[0].n - (x - V3::repeat(1.0)).normalize()).norm() < 1e-15);
    // inside, in a corner: three contacts, each exactly a plane wall
    let x = V3::new(0.05, 0.07, 0.09);
    let c = contacts(&cube, &x, r);
    assert_eq!(c.len(), 3, "{c:?}");
    for (axis, d) in [(0, 0.05), (1, 0.07), (2, 0.09)] {
        let mut n = V3::zeros();
        n[axis] = 1.0;
        let p = Plane {
            point: V3::zeros(),
            normal: n,
        }
        .contact(&x, r)
        .unwrap();
        let k = c.iter().find(|k| k.n == n).expect("a contact per wall");
        assert_eq!(k.overlap, p.overlap);
        assert!((k.overlap - (r - d)).abs() < 1e-15);
    }
    // along an inside edge, away from the corner: two contacts
    let c = contacts(&cube, &V3::new(0.5, 0.06, 0.08), r);
    assert_eq!(c.len(), 2);
}

/// The inside of a cylinder of radius R tessellated with 72 segments (5 degrees, below the
/// smooth angle): a sphere resting against the wall near an edge gets one contact.
#[test]
fn tessellated_drum_inside_one_contact() {
    let (rad, nseg) = (0.5, 72);
    let mut tris = Vec::new();
    for k in 0..nseg {
        let a0 = 2.0 * std::f64::consts::PI * k as f64 / nseg as f64;
        let a1 = 2.0 * std::f64::consts::PI * (k + 1) as f64 / nseg as f64;
        let p = |a: f64, y: f64| V3::new(rad * a.cos(), y, rad * a.sin());
        tris.push([p(a0, 0.0), p(a1, 0.0), p(a1, 1.0)]);
        tris.push([p(a0, 0.0), p(a1, 1.0), p(a0, 1.0)]);
    }
    let mesh = mesh_of(tris);
    assert_eq!(mesh.n_patches, 1);
    let r = 0.02;
    let mut rng = Rng::new(9);
    for _ in 0..2000 {
        let a = rng.range(0.0, 2.0 * std::f64::consts::PI);
        let d = rad - r + rng.range(0.0, 0.005); // overlapping the analytic cylinder
        let x = V3::new(d * a.cos(), rng.range(0.1, 0.9), d * a.sin());
        let c = contacts(&mesh, &x, r);
        assert_eq!(c.len(), 1, "{c:?}");
        // the normal points inwards, within the segment's half angle of the radial direction
        let radial = -V3::new(a.cos(), 0.0, a.sin());
        assert!(c[0].n.dot(&radial) > (2.5f64).to_radians().cos() - 1e-12);
    }
}

/// Grid candidates against brute force on a 100,352-triangle terrain, then a throughput figure.
#[test]
fn triangle_grid_equals_brute_force_and_benchmark() {
    let n = 224;
    let l = 2.0;
    let h = l / n as f64;
    let z = |x: f64, y: f64| {
        0.1 * (3.0 * x).sin() * (2.0 * y).cos() + 0.02 * (17.0 * x + 11.0 * y).sin()
    };
    let mut v = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f64 * h, j as f64 * h);
            v.push(V3::new(x, y, z(x, y)));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let mesh = TriMesh::from_indexed(v, t, DEFAULT_SMOOTH_ANGLE_DEG);
    assert_eq!(mesh.triangles.len(), 100_352);
    let rmax = 0.01;
    let reach = rmax * 1.2;
    let grid = TriangleGrid::build(&mesh, reach);
    let mut rng = Rng::new(4);
    let rule = ContactRule::for_mesh(&mesh);
    let mut scratch = ContactScratch::default();
    let (mut out_g, mut out_b) = (Vec::new(), Vec::new());
    let all: Vec<u32> = (0..mesh.triangles.len() as u32).collect();
    let mut touching = 0;
    let mut max_cands = 0;
    let n_spheres = 3000;
    for _ in 0..n_spheres {
        let (x, y) = (rng.range(-0.05, l + 0.05), rng.range(-0.05, l + 0.05));
        let x = V3::new(x, y, z(x, y) + rng.range(-0.02, 0.02));
        let r = rng.range(0.3, 1.0) * rmax;
        let cand = grid.candidates(&x);
        max_cands = max_cands.max(cand.len());
        let mut near_g: Vec<u32> = cand
            .iter()
            .copied()
            .filter(|&t| {
                closest_point(&x, &mesh.corners(t), &mesh.normals[t as usize]).dist2 < r * r
            })
            .collect();
        let near_b: Vec<u32> = all
            .iter()
            .copied()
            .filter(|&t| {
                closest_point(&x, &mesh.corners(t), &mesh.normals[t as usize]).dist2 < r * r
            })
            .collect();
        near_g.sort_unstable();
        // no duplicates in a cell's list
        let mut c2 = cand.to_vec();
        c2.sort_unstable();
        c2.dedup();
        assert_eq!(c2.len(), cand.len());
        assert_eq!(near_g, near_b, "at {x:?} r {r}");
        touching += (!near_b.is_empty()) as usize;
        mesh_contacts(&mesh, cand, &x, r, &rule, &mut scratch, &mut out_g);
        mesh_contacts(&mesh, &all, &x, r, &rule, &mut scratch, &mut out_b);
        assert_eq!(out_g.len(), out_b.len());
        for (a, b) in out_g.iter().zip(&out_b) {
            assert_eq!(
                (a.element, a.feature, a.overlap),
                (b.element, b.feature, b.overlap)
            );
        }
    }
    assert!(
        touching > n_spheres / 4,
        "{touching} spheres touch: the test needs contacts"
    );
    eprintln!(
        "grid: {n_spheres} spheres ({touching} touching) equal brute force over {} triangles; \
         cell {:.4} m, {} entries, at most {max_cands} candidates",
        mesh.triangles.len(),
        grid.cell(),
        grid.entries()
    );

    // throughput (not asserted; the machine is shared and loaded): spheres over the terrain,
    // from 1% overlap to a radius clear of it, as the near-wall particles of a bed
    let pts: Vec<(V3, f64)> = (0..20000)
        .map(|_| {
            let (x, y) = (rng.range(0.0, l), rng.range(0.0, l));
            (V3::new(x, y, z(x, y) + rmax * rng.range(0.99, 2.0)), rmax)
        })
        .collect();
    // in the order of a neighbour build (sorted by cell: rows of 2 cm, then x), as the DEM
    // visits its particles
    let mut pts = pts;
    pts.sort_by(|a, b| {
        let (ra, rb) = ((a.0[1] / 0.02).floor(), (b.0[1] / 0.02).floor());
        ra.total_cmp(&rb).then(a.0[0].total_cmp(&b.0[0]))
    });
    let reps = 20;
    let mut sum = 0.0;
    let mut mesh_rate = 0.0;
    for factor in [2.0, 1.0, 0.5] {
        let g = TriangleGrid::with_cell(&mesh, reach, factor * reach);
        let mut ncand = 0usize;
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            for (x, r) in &pts {
                let c = g.candidates(x);
                ncand += c.len();
                mesh_contacts(&mesh, c, x, *r, &rule, &mut scratch, &mut out_g);
                sum += out_g.iter().map(|c| c.overlap).sum::<f64>();
            }
        }
        let rate = (reps * pts.len()) as f64 / t0.elapsed().as_secs_f64();
        if factor == 2.0 {
            mesh_rate = rate;
        }
        eprintln!(
            "bench (loaded machine, not asserted): cell {factor} x reach: {rate:.3e} queries/s, \
             {:.1} candidates per query, {} grid entries",
            ncand as f64 / (reps * pts.len()) as f64,
            g.entries()
        );
    }
    {
        // split of the cost: the grid lookup and bounding-sphere rejections alone
        let t0 = std::time::Instant::now();
        let mut kept = 0usize;
        for _ in 0..reps {
            for (x, r) in &pts {
                for &t in grid.candidates(x) {
                    let (m, rb) = mesh.bsphere[t as usize];
                    kept += ((x - m).norm_squared() < (r + rb) * (r + rb)) as usize;
                }
            }
        }
        let rate = (reps * pts.len()) as f64 / t0.elapsed().as_secs_f64();
        eprintln!(
            "bench (loaded machine, not asserted): lookup + bounding spheres only {rate:.3e} queries/s, \
             {:.1} triangles pass per query",
            kept as f64 / (reps * pts.len()) as f64
        );
    }
    let plane = Plane {
        point: V3::zeros(),
        normal: V3::z(),
    };
    let t0 = std::time::Instant::now();
    for _ in 0..reps {
        for (x, r) in &pts {
            let y = x - V3::z() * (x[2] - rmax * 0.5);
            sum += std::hint::black_box(&plane)
                .contact(&y, *r)
                .map(|c| c.overlap)
                .unwrap_or(0.0);
        }
    }
    let plane_rate = (reps * pts.len()) as f64 / t0.elapsed().as_secs_f64();
    eprintln!(
        "bench (loaded machine, not asserted): 100k-triangle mesh {:.3e} sphere queries/s \
         (grid + contact set), plane {:.3e}/s, ratio {:.1} [{sum:.3}]",
        mesh_rate,
        plane_rate,
        plane_rate / mesh_rate
    );
}

// --- a sphere on a tessellated plane against the plane wall, through the project's law ---

#[derive(Clone, Copy)]
struct Body {
    x: V3,
    v: V3,
    w: V3,
}

fn material() -> PairMaterial {
    let e: f64 = 0.5;
    let y_eff = 5e6;
    let g_eff = y_eff / (2.0 * (1.0 + 0.3)) * 0.5;
    PairMaterial {
        y_eff,
        g_eff,
        restitution: e,
        beta: e.ln() / (e.ln().powi(2) + std::f64::consts::PI.powi(2)).sqrt(),
        mu: 0.3,
        mu_r: 0.0,
        st_sn_sqrt: (8.0 * g_eff / (2.0 * y_eff)).sqrt(),
    }
}

/// Velocity Verlet (kick-drift-kick) of one sphere for `steps` steps; `walls` gives the
/// contacts at x and keeps the history per contact key.
fn run(
    mut b: Body,
    g: V3,
    steps: usize,
    dt: f64,
    mut walls: impl FnMut(&V3, &mut Vec<(u32, V3, f64, V3)>),
    carries: impl Fn(u32, &[u32]) -> Option<usize>,
    mut record: impl FnMut(usize, &Body),
) -> Body {
    let (r, rho) = (0.01, 2500.0);
    let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let inertia = 0.4 * m * r * r;
    let pm = material();
    let mut hist: Vec<(u32, V3)> = Vec::new();
    let mut contacts = Vec::new();
    let mut force = |b: &Body, hist: &mut Vec<(u32, V3)>| -> (V3, V3) {
        walls(&b.x, &mut contacts);
        let (mut f, mut tq) = (g * m, V3::zeros());
        let mut next = Vec::new();
        let old: Vec<u32> = hist.iter().map(|h| h.0).collect();
        for &(key, n, overlap, u) in contacts.iter() {
            // the history this contact continues (same key, or as the wall says)
            let mut shear = carries(key, &old).map(|i| hist[i].1).unwrap_or_default();
            rotate_into_plane(&mut shear, &n);
            let arm = r - overlap;
            let v_rel = b.v + b.w.cross(&(-n * arm)) - u;
            let c = ContactInput {
                n,
                overlap,
                r_eff: r,
                m_eff: m,
                v_rel,
                w_rel: b.w,
            };
            let mut roll = V3::zeros();
            let pf = pair_force(
                &HertzMindlin,
                &NoRolling,
                &pm,
                &c,
                arm,
                0.0,
                &mut shear,
                &mut roll,
                dt,
            );
            f += pf.f;
            tq += pf.t_i;
            next.push((key, shear));
        }
        *hist = next;
        (f, tq)
    };
    let (mut f, mut tq) = force(&b, &mut hist);
    for s in 0..steps {
        b.v += f * (0.5 * dt / m);
        b.w += tq * (0.5 * dt / inertia);
        b.x += b.v * dt;
        (f, tq) = force(&b, &mut hist);
        b.v += f * (0.5 * dt / m);
        b.w += tq * (0.5 * dt / inertia);
        record(s, &b);
    }
    b
}

/// A plane wall's contact continues the previous one with its key.
fn exact(key: u32, old: &[u32]) -> Option<usize> {
    old.iter().position(|&e| e == key)
}

/// Contacts of the mesh as (history key = element, normal, overlap, wall velocity).
fn mesh_walls<'a>(
    mesh: &'a TriMesh,
    grid: &'a TriangleGrid,
) -> impl FnMut(&V3, &mut Vec<(u32, V3, f64, V3)>) + 'a {
    let rule = ContactRule::for_mesh(mesh);
    let mut scratch = ContactScratch::default();
    let mut out = Vec::new();
    move |x, c| {
        c.clear();
        mesh_contacts(
            mesh,
            grid.candidates(x),
            x,
            0.01,
            &rule,
            &mut scratch,
            &mut out,
        );
        c.extend(out.iter().map(|k| (k.element, k.n, k.overlap, V3::zeros())));
    }
}

fn plane_walls(planes: Vec<Plane>) -> impl FnMut(&V3, &mut Vec<(u32, V3, f64, V3)>) {
    moving_plane_walls(planes, V3::zeros())
}

/// Plane walls whose surfaces move at velocity u (a belt).
fn moving_plane_walls(planes: Vec<Plane>, u: V3) -> impl FnMut(&V3, &mut Vec<(u32, V3, f64, V3)>) {
    move |x, c| {
        c.clear();
        for (k, p) in planes.iter().enumerate() {
            if let Some(w) = p.contact(x, 0.01) {
                c.push((k as u32, w.n, w.overlap, u));
            }
        }
    }
}

/// Sliding then rolling across a randomly tessellated plane (many edge crossings) against the
/// plane wall over 1 s, axis-aligned and tilted; and the rolling speed 5/7 of the initial one.
#[test]
fn sphere_slides_and_rolls_across_a_tessellated_plane_as_on_a_plane() {
    let flat = random_plane(60, 3.0, 17); // triangles of ~5 cm under a 1 cm sphere
    for tilt_deg in [0.0, 23.0] {
        let rot = Rotation3::from_axis_angle(
            &Unit::new_normalize(V3::new(1.0, -2.0, 0.5)),
            f64::to_radians(tilt_deg),
        );
        let mut mesh = flat.clone();
        for v in &mut mesh.vertices {
            *v = rot * *v;
        }
        mesh.update_normals();
        let grid = TriangleGrid::build(&mesh, 0.012);
        let normal = rot * V3::z();
        let plane = Plane {
            point: V3::zeros(),
            normal,
        };
        let g = rot * V3::new(0.0, 0.0, -9.81);
        let v0 = rot * V3::new(1.2, 0.7, 0.0);
        let b0 = Body {
            x: rot * V3::new(0.3, 0.2, 0.0099),
            v: v0 + normal * -0.05,
            w: V3::zeros(),
        };
        let dt = 2e-6;
        let steps = 500_000; // 1 s
        let mut traj_p = Vec::new();
        let bp = run(b0, g, steps, dt, plane_walls(vec![plane]), exact, |s, b| {
            if s % 1000 == 0 {
                traj_p.push(*b)
            }
        });
        let mut worst: f64 = 0.0;
        let mut k = 0;
        let handovers = std::cell::Cell::new(0usize);
        let carries = |k: u32, old: &[u32]| {
            let i = inherited(&mesh, k, old);
            if let Some(i) = i {
                handovers.set(handovers.get() + (old[i] != k) as usize);
            }
            i
        };
        let bm = run(
            b0,
            g,
            steps,
            dt,
            mesh_walls(&mesh, &grid),
            carries,
            |s, b| {
                if s % 1000 == 0 {
                    let p = traj_p[k];
                    k += 1;
                    let dx = (b.x - p.x).norm() / p.x.norm();
                    let dv = (b.v - p.v).norm() / p.v.norm();
                    worst = worst.max(dx).max(dv);
                }
            },
        );
        let travelled = (bm.x - b0.x).norm();
        let speed = bp.v.norm();
        let rolling = 5.0 / 7.0 * v0.norm();
        eprintln!(
            "figure: meshWalls/tessellated_plane_tilt{tilt_deg}_max_rel_diff = {worst:.3e}; reference 0 \
             (plane wall); tolerance 1e-9; {}",
            if worst <= 1e-9 { "pass" } else { "MISS" }
        );
        eprintln!(
            "figure: meshWalls/rolling_speed_tilt{tilt_deg} = {:.6} m/s; reference {rolling:.6} \
             (5/7 v0, Coulomb sliding then rolling); tolerance 1%; {}",
            bm.v.norm(),
            if ((bm.v.norm() - rolling) / rolling).abs() < 0.01 {
                "pass"
            } else {
                "MISS"
            }
        );
        eprintln!(
            "tessellated plane: {} contact handovers between triangles",
            handovers.get()
        );
        assert!(travelled > 0.5, "crossed many triangles: {travelled} m");
        assert!(
            handovers.get() > 10,
            "the history crossed edges: {}",
            handovers.get()
        );
        assert!(worst <= 1e-9, "tilt {tilt_deg}: {worst}");
        assert!(
            ((speed - rolling) / rolling).abs() < 0.01,
            "{speed} vs {rolling}"
        );
        // rolling without slip about the contact point, at distance r - overlap = x . n
        let slip = bm.v + bm.w.cross(&(-normal * bm.x.dot(&normal)));
        eprintln!(
            "rolling: slip speed {:.3e} m/s at speed {speed:.4} m/s, normal speed {:.3e}",
            slip.norm(),
            bm.v.dot(&normal)
        );
        assert!(slip.norm() < 1e-3 * speed);
    }
}

/// A drop onto a square of two triangles equals the drop onto the plane to 1e-12 (restitution).
#[test]
fn bounce_on_two_triangles_equals_the_plane_wall() {
    let p = |x: f64, y: f64| V3::new(x, y, 0.0);
    let mesh = mesh_of(vec![
        [p(-1.0, -1.0), p(1.0, -1.0), p(1.0, 1.0)],
        [p(-1.0, -1.0), p(1.0, 1.0), p(-1.0, 1.0)],
    ]);
    let grid = TriangleGrid::build(&mesh, 0.012);
    let plane = Plane {
        point: V3::zeros(),
        normal: V3::z(),
    };
    // hit the shared diagonal, obliquely
    let b0 = Body {
        x: V3::new(0.1, 0.1 - 1e-3, 0.0101),
        v: V3::new(0.2, 0.3, -1.0),
        w: V3::zeros(),
    };
    let g = V3::zeros();
    let (steps, dt) = (20_000, 1e-6);
    let bp = run(b0, g, steps, dt, plane_walls(vec![plane]), exact, |_, _| {});
    let bm = run(
        b0,
        g,
        steps,
        dt,
        mesh_walls(&mesh, &grid),
        |k, o: &[u32]| inherited(&mesh, k, o),
        |_, _| {},
    );
    let d = (bm.v - bp.v).norm() / bp.v.norm();
    let e = bp.v[2] / 1.0;
    eprintln!(
        "bounce: restitution plane {e:.9}, mesh {:.9}, rel diff {d:.1e}",
        bm.v[2]
    );
    assert!(bp.v[2] > 0.0 && bp.x[2] > 0.0101, "rebounded");
    assert!(d <= 1e-12 && (bm.x - bp.x).norm() <= 1e-12 * bp.x.norm());
}

/// A sphere in a concave corner of two perpendicular plates equals the same sphere between two
/// plane walls; settling there under gravity ends in the same state.
#[test]
fn concave_corner_equals_two_plane_walls() {
    let p = V3::new;
    // floor z = 0 and wall x = 0, each two triangles, sharing the edge along y
    let mesh = mesh_of(vec![
        [p(0.0, -1.0, 0.0), p(1.0, -1.0, 0.0), p(1.0, 1.0, 0.0)],
        [p(0.0, -1.0, 0.0), p(1.0, 1.0, 0.0), p(0.0, 1.0, 0.0)],
        [p(0.0, -1.0, 0.0), p(0.0, 1.0, 1.0), p(0.0, -1.0, 1.0)],
        [p(0.0, -1.0, 0.0), p(0.0, 1.0, 0.0), p(0.0, 1.0, 1.0)],
    ]);
    assert_eq!(mesh.n_patches, 2);
    let grid = TriangleGrid::build(&mesh, 0.012);
    let planes = vec![
        Plane {
            point: V3::zeros(),
            normal: V3::z(),
        },
        Plane {
            point: V3::zeros(),
            normal: V3::x(),
        },
    ];
    // pressed into the corner while sliding and spinning along it
    let b0 = Body {
        x: V3::new(0.0099, 0.0, 0.0099),
        v: V3::new(-0.05, 0.4, -0.02),
        w: V3::new(2.0, 3.0, 0.0),
    };
    let g = V3::new(-3.0, 0.0, -9.81);
    let (steps, dt) = (200_000, 2e-6);
    let mut both = 0;
    let mut pw = plane_walls(planes);
    let counting = |x: &V3, c: &mut Vec<(u32, V3, f64, V3)>| {
        pw(x, c);
        both += (c.len() == 2) as usize;
    };
    let bp = run(b0, g, steps, dt, counting, exact, |_, _| {});
    let bm = run(
        b0,
        g,
        steps,
        dt,
        mesh_walls(&mesh, &grid),
        |k, o: &[u32]| inherited(&mesh, k, o),
        |_, _| {},
    );
    let d = (bm.x - bp.x).norm() / bp.x.norm();
    eprintln!(
        "concave corner: {both} force evaluations touching both walls; final x mesh {:?} \
         plane {:?}, rel diff {d:.1e}",
        bm.x, bp.x
    );
    assert!(
        both > 10_000,
        "the sphere must work both walls at once: {both}"
    );
    assert!(d <= 1e-12);
}

/// A sphere dropped (frictionless) onto a convex ridge of two 30-degree slopes rebounds along
/// the reflection of its velocity about the edge normal at first touch.
#[test]
fn drop_on_a_convex_edge_rebounds_about_the_edge_normal() {
    let mesh = roof();
    let grid = TriangleGrid::build(&mesh, 0.012);
    let rule = ContactRule::for_mesh(&mesh);
    let (r, m) = (0.01, 1e-3);
    let k = 1e7; // stiff linear spring, frictionless, elastic
    let off = 0.004; // centre 4 mm to the side of the ridge: edge region (24 deg < 30)
    let mut x = V3::new(off, 0.0, 0.0115);
    let mut v = V3::new(0.0, 0.0, -1.0);
    let dt = 1e-7;
    let mut scratch = ContactScratch::default();
    let mut out = Vec::new();
    let mut n_first = None;
    let mut f_of = |x: &V3, n_first: &mut Option<V3>| {
        mesh_contacts(
            &mesh,
            grid.candidates(x),
            x,
            r,
            &rule,
            &mut scratch,
            &mut out,
        );
        let mut f = V3::zeros();
        for c in &out {
            assert!(matches!(c.feature, Feature::Edge(_)), "{c:?}");
            n_first.get_or_insert(c.n);
            f += c.n * (k * c.overlap);
        }
        f
    };
    let mut f = f_of(&x, &mut n_first);
    for _ in 0..200_000 {
        v += f * (0.5 * dt / m);
        x += v * dt;
        f = f_of(&x, &mut n_first);
        v += f * (0.5 * dt / m);
        if n_first.is_some() && f == V3::zeros() && v[2] > 0.0 {
            break;
        }
    }
    // the first touch is at |x| = r on the line from the ridge: n0 = (off, 0, z) / r
    let z0 = (r * r - off * off).sqrt();
    let n0 = V3::new(off, 0.0, z0) / r;
    let v0 = V3::new(0.0, 0.0, -1.0);
    let reflected = v0 - n0 * (2.0 * v0.dot(&n0));
    let angle = v
        .normalize()
        .dot(&reflected.normalize())
        .min(1.0)
        .acos()
        .to_degrees();
    eprintln!(
        "convex edge: first normal {:?}, rebound {:?}, reflection {:?}, angle {angle:.3} deg",
        n_first.unwrap(),
        v,
        reflected
    );
    assert!((n_first.unwrap() - n0).norm() < 1e-3);
    assert!((v.norm() - 1.0).abs() < 1e-6, "elastic: |v| = {}", v.norm());
    assert!(angle < 0.5, "rebound {angle} deg off the reflection");
}

// --- STL files ---

fn cube_soup(side: f64) -> Vec<[V3; 3]> {
    let c = |i: usize| V3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64) * side;
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    quads
        .iter()
        .flat_map(|q| [[c(q[0]), c(q[1]), c(q[2])], [c(q[0]), c(q[2]), c(q[3])]])
        .collect()
}

#[test]
fn stl_binary_with_solid_header_and_ascii_read_the_same_cube() {
    let soup = cube_soup(0.5);
    let b = tmp("cube_bin.stl");
    let a = tmp("cube_ascii.stl");
    stl::write_binary(&b, "solid cube exported by a tool that lies", &soup).unwrap();
    stl::write_ascii(&a, "cube", &soup).unwrap();
    assert!(std::fs::read(&b).unwrap().starts_with(b"solid"));
    for path in [&b, &a] {
        let m = stl::read_stl(path, &Placement::default(), 1e-7, DEFAULT_SMOOTH_ANGLE_DEG).unwrap();
        assert_eq!(
            (m.triangles.len(), m.vertices.len(), m.edges.len()),
            (12, 8, 18)
        );
        let rep = check_mesh(&m, &path.display().to_string(), None);
        assert!(
            rep.ok() && rep.open_edges == 0 && rep.non_manifold_edges == 0,
            "{rep:?}"
        );
        assert!((m.area() - 1.5).abs() < 1e-15);
    }
    // placement: scale 0.001, a quarter turn about z, then translation
    let pl = Placement {
        scale: 0.001,
        axis: [0.0, 0.0, 2.0],
        angle_deg: 90.0,
        translation: [1.0, 2.0, 3.0],
    };
    let m = stl::read_stl(&b, &pl, 1e-7, DEFAULT_SMOOTH_ANGLE_DEG).unwrap();
    let (lo, hi) = m.bounds();
    // x in [0, 0.5] mm -> y in [0, 0.5e-3]; y -> -x
    assert!(
        (lo - V3::new(1.0 - 0.5e-3, 2.0, 3.0)).norm() < 1e-15,
        "{lo:?}"
    );
    assert!(
        (hi - V3::new(1.0, 2.0 + 0.5e-3, 3.0 + 0.5e-3)).norm() < 1e-15,
        "{hi:?}"
    );
}

#[test]
fn stl_errors_name_the_file_and_what_was_expected() {
    let err = |p: &PathBuf| format!("{:#}", stl::read_soup(p).unwrap_err());
    let missing = tmp("no_such.stl");
    let e = err(&missing);
    assert!(
        e.contains("no_such.stl") && e.contains("cannot read"),
        "{e}"
    );

    let b = tmp("trunc.stl");
    stl::write_binary(&b, "binary", &cube_soup(1.0)).unwrap();
    let bytes = std::fs::read(&b).unwrap();
    std::fs::write(&b, &bytes[..bytes.len() - 20]).unwrap();
    let e = err(&b);
    assert!(
        e.contains("trunc.stl")
            && e.contains("12 triangles")
            && e.contains("684 bytes")
            && e.contains("triangle 11"),
        "{e}"
    );

    let mut soup = cube_soup(1.0);
    soup[5][2][1] = f64::NAN;
    stl::write_binary(&b, "binary", &soup).unwrap();
    let e = err(&b);
    assert!(
        e.contains("triangle 5, vertex 2") && e.contains("finite"),
        "{e}"
    );

    let a = tmp("bad.stl");
    std::fs::write(
        &a,
        "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 zero\n",
    )
    .unwrap();
    let e = err(&a);
    assert!(
        e.contains("bad.stl: line 5") && e.contains("vertex x y z"),
        "{e}"
    );
    std::fs::write(
        &a,
        "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 inf\n",
    )
    .unwrap();
    let e = err(&a);
    assert!(
        e.contains("triangle 0, vertex 1 (line 5)") && e.contains("finite"),
        "{e}"
    );
    std::fs::write(
        &a,
        "solid x\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n endloop\n",
    )
    .unwrap();
    let e = err(&a);
    assert!(e.contains("line 5") && e.contains("vertex 2 of 3"), "{e}");
}

#[test]
fn mesh_checks_degenerate_open_nonmanifold_and_units() {
    let mut soup = cube_soup(1.0);
    soup.truncate(10); // the x = 1 face missing: 4 open edges
    soup.push([
        V3::new(0.0, 0.0, 0.0),
        V3::new(0.5, 0.5, 0.5),
        V3::new(1.0, 1.0, 1.0),
    ]); // on a line
    let m = mesh_of(soup);
    let rep = check_mesh(&m, "liner.stl", None);
    assert_eq!(rep.degenerate, 1);
    assert!(
        !rep.ok() && rep.errors[0].contains("liner.stl") && rep.errors[0].contains("degenerate")
    );
    // open: the 4 edges round the missing face, plus the degenerate triangle's 3 edges are
    // open too (two of its edges are new, the long diagonal (0,0,0)-(1,1,1) is no cube edge)
    assert_eq!(rep.open_edges, 4 + 3);

    let mut soup = cube_soup(1.0);
    soup.push([
        V3::new(0.0, 0.0, 0.0),
        V3::new(1.0, 0.0, 0.0),
        V3::new(0.5, -0.5, 0.5),
    ]); // a fin
    let rep = check_mesh(&mesh_of(soup), "fin.stl", None);
    assert_eq!(rep.non_manifold_edges, 1);
    assert!(rep.warnings.iter().any(|w| w.contains("non-manifold")));

    // a 1 m hopper drawn in millimetres inside a 2 m domain
    let mm = mesh_of(cube_soup(1000.0));
    let rep = check_mesh(&mm, "hopper.stl", Some((V3::zeros(), V3::repeat(2.0))));
    let w = rep.warnings.join("\n");
    assert!(
        w.contains("hopper.stl") && w.contains("millimetres") && w.contains("set scale 0.001"),
        "{w}"
    );
    assert!((rep.scale_ratio - 500.0).abs() < 1e-9);
    let lines = rep.lines("hopper.stl");
    assert!(
        lines[0].starts_with("mesh hopper.stl: 12 triangles, 8 vertices, 6 smooth patches, 0 open"),
        "{}",
        lines[0]
    );
    assert!(
        lines[1].starts_with("warning: hopper.stl: the mesh is 500.000x"),
        "{}",
        lines[1]
    );
    let ok = check_mesh(
        &mesh_of(cube_soup(1.0)),
        "box.stl",
        Some((V3::zeros(), V3::repeat(2.0))),
    );
    assert!(ok.ok() && ok.warnings.is_empty(), "{ok:?}");
}

#[test]
fn vtp_and_csv_round_trip() {
    let m = mesh_of(cube_soup(1.0));
    let mut wear = TriangleWear::new(&m.areas);
    for t in 0..12u32 {
        wear.add_impact(t, 1e-9 * t as f64);
        wear.add_contact_step(t, 10.0 + t as f64, 1.0, 0.5, 1e-3, 1e9, 1e-3);
    }
    wear.advance(1e-3);
    let dir = tmp("vtp");
    let mut series = vtp::VtpSeries::new(&dir, "liner").unwrap();
    let data = wear.cell_data();
    series.write(0, 0.0, &m, &m.vertices, &data).unwrap();
    let path = series.write(1, 0.5, &m, &m.vertices, &data).unwrap();
    let pvd = std::fs::read_to_string(dir.join("liner.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 2);
    let vtk = vtkio::Vtk::import(&path).unwrap();
    let vtkio::model::DataSet::PolyData { pieces, .. } = vtk.data else {
        panic!("not polydata")
    };
    let vtkio::model::Piece::Inline(p) = &pieces[0] else {
        panic!("not inline")
    };
    assert_eq!(p.num_points(), 8);
    let (conn, offs) = p.polys.clone().unwrap().into_xml();
    assert_eq!(offs.len(), 12);
    assert_eq!(conn[3..6], m.triangles[1].map(|v| v as u64));
    let depth = p
        .data
        .cell
        .iter()
        .find_map(|a| match a {
            vtkio::model::Attribute::DataArray(d) if d.name == "wear_depth" => {
                d.data.clone().cast_into::<f64>()
            }
            _ => None,
        })
        .unwrap();
    for t in 0..12 {
        assert!((depth[t] - wear.depth(t)).abs() <= 1e-15 * wear.depth(t));
    }
    let csv_path = dir.join("liner_wear.csv");
    vtp::write_wear_csv(&csv_path, &m, &wear).unwrap();
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 13);
    assert_eq!(lines[0], vtp::WEAR_CSV_HEADER);
    let f: Vec<f64> = lines[6].split(',').map(|s| s.parse().unwrap()).collect();
    // triangle 5: pressure = F_n dt / (A T) = 15 / 0.5
    assert!((f[10] - 30.0).abs() < 1e-8, "{}", lines[6]);
    assert!((f[8] - wear.depth(5)).abs() <= 1e-9 * wear.depth(5));
}

/// The case generators (Python, stdlib) write STL files that read back without errors,
/// consistently wound, of the named size; the cone's normals point to the particles inside.
#[test]
fn case_geometry_generators_write_clean_meshes() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let gen = |case: &str, out: &PathBuf, args: &[&str]| {
        let st = std::process::Command::new("python3")
            .arg(root.join("cases").join(case).join("generateGeometry"))
            .arg("--out")
            .arg(out)
            .args(args)
            .output()
            .expect("python3 runs");
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        String::from_utf8_lossy(&st.stdout).to_string()
    };
    let read = |p: PathBuf| {
        let m = stl::read_stl(&p, &Placement::default(), 1e-7, DEFAULT_SMOOTH_ANGLE_DEG).unwrap();
        let rep = check_mesh(
            &m,
            &p.display().to_string(),
            Some((V3::new(-2.5, -1.5, 0.0), V3::new(2.0, 1.5, 2.5))),
        );
        assert!(rep.ok(), "{:?}", rep.errors);
        assert_eq!(rep.misoriented_edges, 0, "{}", p.display());
        assert!(rep.warnings.is_empty(), "{:?}", rep.warnings);
        m
    };
    let dir = tmp("chute");
    let log = gen("transferChute", &dir, &[]);
    assert!(
        log.contains("meets") || log.contains("reaches the hood"),
        "{log}"
    );
    for part in [
        "feedBelt",
        "headPulley",
        "hood",
        "spoon",
        "receivingBelt",
        "sideWalls",
    ] {
        let m = read(dir.join(format!("{part}.stl")));
        // the flat parts are a few large triangles (a sphere tests each triangle within its
        // reach); the hood and spoon are fine: their wear is mapped per triangle
        let least = if part == "hood" || part == "spoon" {
            100
        } else {
            2
        };
        assert!(
            m.triangles.len() >= least,
            "{part}: {} triangles",
            m.triangles.len()
        );
    }
    // the pulley is a half cylinder of radius 0.25 about the axis x = 0, z = 1.5
    let p = read(dir.join("headPulley.stl"));
    for v in &p.vertices {
        assert!(((v[0] * v[0] + (v[2] - 1.5).powi(2)).sqrt() - 0.25).abs() < 1e-6);
    }
    for shape in ["cone", "wedge"] {
        let dir = tmp(&format!("hopper_{shape}"));
        gen("hopper", &dir, &[&format!("shape={shape}")]);
        let m = read(dir.join("hopper.stl"));
        let (lo, hi) = m.bounds();
        // bin diameter 0.3, converging height 0.125 / tan 30 + bin 0.4
        let h = 0.125 / 30f64.to_radians().tan() + 0.4;
        assert!(
            (hi[2] - lo[2] - h).abs() < 1e-6 && (hi[0] - lo[0] - 0.3).abs() < 1e-6,
            "{lo:?} {hi:?}"
        );
        if shape == "cone" {
            for t in 0..m.triangles.len() {
                let c = m.corners(t as u32);
                let mid = (c[0] + c[1] + c[2]) / 3.0;
                assert!(m.normals[t].dot(&V3::new(mid[0], mid[1], 0.0)) < 0.0);
            }
            // the orifice rim (60 edges) and the top rim are the only open edges
            assert_eq!(
                m.edge_kind
                    .iter()
                    .filter(|&&k| k == foamdem::dem::walls::mesh::EdgeKind::Open)
                    .count(),
                120
            );
        }
    }
}

/// A sphere dropped at rest onto a belt (a tessellated plane whose surface moves at U along
/// x): Coulomb sliding, then rolling at v = 2/7 U (momentum and angular momentum about the
/// contact point); the same run on a moving plane wall to 1e-9.
#[test]
fn sphere_dropped_on_a_belt_rolls_at_two_sevenths_of_its_speed() {
    let speed = 2.0;
    let wall = MeshWall::new(
        "belt",
        random_plane(40, 2.0, 5),
        MeshMotion::Belt {
            direction: V3::x(),
            speed,
        },
        0.012,
    );
    let rec = |_: usize, _: &Body| {};
    let walls = {
        let mut scratch = ContactScratch::default();
        let mut out = Vec::new();
        let wall = &wall;
        move |x: &V3, c: &mut Vec<(u32, V3, f64, V3)>| {
            c.clear();
            wall.contacts(x, 0.01, &mut scratch, &mut out);
            c.extend(out.iter().map(|k| {
                (
                    k.element,
                    k.n,
                    k.overlap,
                    wall.surface_velocity(&k.point, &k.n),
                )
            }));
        }
    };
    let b0 = Body {
        x: V3::new(0.5, 1.0, 0.0101),
        v: V3::zeros(),
        w: V3::zeros(),
    };
    let g = V3::new(0.0, 0.0, -9.81);
    let (steps, dt) = (250_000, 2e-6);
    let bm = run(
        b0,
        g,
        steps,
        dt,
        walls,
        |k, o: &[u32]| inherited(&wall.mesh, k, o),
        rec,
    );
    let plane = Plane {
        point: V3::zeros(),
        normal: V3::z(),
    };
    let bp = run(
        b0,
        g,
        steps,
        dt,
        moving_plane_walls(vec![plane], V3::x() * speed),
        exact,
        rec,
    );
    let want = 2.0 / 7.0 * speed;
    let rel = (bm.v[0] - want) / want;
    let d = (bm.v - bp.v).norm() / bp.v.norm();
    eprintln!(
        "figure: meshWalls/belt_rolling_speed = {:.6} m/s; reference {want:.6} (2/7 U, sliding then rolling); tolerance 1%; {}",
        bm.v[0],
        if rel.abs() < 0.01 { "pass" } else { "MISS" }
    );
    eprintln!("belt: mesh against moving plane wall, rel diff {d:.1e}");
    assert!(rel.abs() < 0.01 && d <= 1e-9);
}

/// A rotating drum queried in its body frame equals the same drum with its vertices rotated,
/// and the wall velocity at a contact is w a x (p - c), tangent to the drum.
#[test]
fn rotating_drum_body_frame_query_equals_the_moved_mesh() {
    let (rad, nseg) = (0.3, 90);
    let mut tris = Vec::new();
    for k in 0..nseg {
        let a0 = 2.0 * std::f64::consts::PI * k as f64 / nseg as f64;
        let a1 = 2.0 * std::f64::consts::PI * (k + 1) as f64 / nseg as f64;
        let p = |a: f64, y: f64| V3::new(rad * a.cos(), y, 0.5 + rad * a.sin());
        tris.push([p(a0, 0.0), p(a1, 0.0), p(a1, 0.2)]);
        tris.push([p(a0, 0.0), p(a1, 0.2), p(a0, 0.2)]);
    }
    let axis = V3::y();
    let centre = V3::new(0.0, 0.0, 0.5);
    let omega = 2.5;
    let mut wall = MeshWall::new(
        "drum",
        mesh_of(tris),
        MeshMotion::Rotation {
            point: centre,
            axis,
            omega,
        },
        0.012,
    );
    let t = 0.37;
    wall.set_time(t);
    let moved = TriMesh::from_indexed(
        wall.world_vertices(),
        wall.mesh.triangles.clone(),
        DEFAULT_SMOOTH_ANGLE_DEG,
    );
    let mut rng = Rng::new(21);
    let mut scratch = ContactScratch::default();
    let mut out = Vec::new();
    let mut n_contacts = 0;
    for _ in 0..3000 {
        let a = rng.range(0.0, 2.0 * std::f64::consts::PI);
        let d = rad - 0.01 + rng.range(-0.002, 0.004);
        let x = centre + V3::new(d * a.cos(), rng.range(0.02, 0.18), d * a.sin());
        wall.contacts(&x, 0.01, &mut scratch, &mut out);
        let direct = contacts(&moved, &x, 0.01);
        assert_eq!(out.len(), direct.len(), "{x:?}");
        for (c, k) in out.iter().zip(&direct) {
            assert_eq!(c.element, k.element);
            assert!((c.overlap - k.overlap).abs() < 1e-12 && (c.n - k.n).norm() < 1e-12);
            assert!((c.point - k.point).norm() < 1e-12);
            let u = wall.surface_velocity(&c.point, &c.n);
            assert!((u - axis.cross(&(c.point - centre)) * omega).norm() < 1e-15);
            // a face of the polygonal drum is tangent to the circle through its points only
            // at its middle: the velocity's normal part is at most w r sin(half segment)
            assert!(
                u.dot(&c.n).abs()
                    <= omega * rad * (std::f64::consts::PI / nseg as f64).sin() + 1e-12
            );
            n_contacts += 1;
        }
    }
    assert!(n_contacts > 1000);
    eprintln!("drum: {n_contacts} contacts of the rotating drum equal the moved mesh's to 1e-12");
}

/// A 1 m plate of two triangles tilted at 45 degrees: its cells form a slab along the plate
/// (not its 83,000-cell box) and still list it for every sphere that touches it.
#[test]
fn tilted_plate_fills_a_slab_of_cells() {
    let s = 0.5f64.sqrt();
    let p = |x: f64, t: f64| V3::new(x, t * s, t * s);
    let mesh = mesh_of(vec![
        [p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)],
        [p(0.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
    ]);
    let grid = TriangleGrid::build(&mesh, 0.012);
    let mut rng = Rng::new(8);
    let mut touching = 0;
    for _ in 0..200_000 {
        let x = V3::new(
            rng.range(-0.02, 1.02),
            rng.range(-0.02, 0.73),
            rng.range(-0.02, 0.73),
        );
        let r = rng.range(0.001, 0.012);
        let cand = grid.candidates(&x);
        for t in 0..2u32 {
            let d2 = closest_point(&x, &mesh.corners(t), &mesh.normals[t as usize]).dist2;
            if d2 < r * r {
                touching += 1;
                assert!(
                    cand.contains(&t),
                    "{x:?} r {r} touches {t} but the cell misses it"
                );
            }
        }
    }
    eprintln!(
        "tilted plate: {} grid entries, {touching} touching spheres all listed",
        grid.entries()
    );
    assert!(touching > 1000);
    assert!(grid.entries() < 15_000, "{} entries", grid.entries());
}

/// The closed box [0,1]^3 with each face cut into n x n squares of two triangles.
fn fine_box(n: usize) -> TriMesh {
    let mut tris = Vec::new();
    let h = 1.0 / n as f64;
    for axis in 0..3 {
        for side in [0.0, 1.0] {
            for i in 0..n {
                for j in 0..n {
                    let p = |a: f64, b: f64| {
                        let mut q = [0.0; 3];
                        q[axis] = side;
                        q[(axis + 1) % 3] = a;
                        q[(axis + 2) % 3] = b;
                        V3::new(q[0], q[1], q[2])
                    };
                    let (a0, b0) = (i as f64 * h, j as f64 * h);
                    let (a, b, c, d) = (p(a0, b0), p(a0 + h, b0), p(a0 + h, b0 + h), p(a0, b0 + h));
                    if side == 0.0 {
                        tris.push([a, c, b]);
                        tris.push([a, d, c]);
                    } else {
                        tris.push([a, b, c]);
                        tris.push([a, c, d]);
                    }
                }
            }
        }
    }
    mesh_of(tris)
}

/// A closed drum of `k` facets around z (radius 1, z in [0, 1]), facets cut into 4 triangles
/// along z: one smooth patch that is not a plane.
fn faceted_drum(k: usize) -> TriMesh {
    let mut tris = Vec::new();
    let at = |i: usize, z: f64| {
        let a = 2.0 * std::f64::consts::PI * i as f64 / k as f64;
        V3::new(a.cos(), a.sin(), z)
    };
    for i in 0..k {
        for s in 0..2 {
            let (z0, z1) = (0.5 * s as f64, 0.5 * (s + 1) as f64);
            tris.push([at(i, z0), at(i + 1, z0), at(i + 1, z1)]);
            tris.push([at(i, z0), at(i + 1, z1), at(i, z1)]);
        }
    }
    mesh_of(tris)
}

/// The one-test-per-plane rejection of `mesh_contacts` (TriMesh::planes) drops only what each
/// triangle's own test drops: on a finely tessellated box (6 planes), a randomly tessellated
/// plate with mixed windings (1 plane) and a faceted drum (not a plane), 20,000 spheres each
/// (centres near the surface, many at a distance within 1e-9 r of touching) give the same
/// contacts, bit for bit, as the same mesh with a plane per triangle (the code before the
/// grouping).
#[test]
fn plane_groups_reject_exactly_what_triangles_reject() {
    let cases = [
        (fine_box(16), Some(6)),
        (random_plane(30, 1.0, 3), Some(1)),
        (faceted_drum(24), None),
    ];
    for (ci, (mesh, planes)) in cases.iter().enumerate() {
        if let Some(p) = planes {
            assert_eq!(mesh.planes.len(), *p, "mesh {ci}: planes");
        }
        let mut single = mesh.clone();
        let nt = mesh.triangles.len();
        single.plane = (0..nt as u32).collect();
        single.planes = (0..nt)
            .map(|t| {
                let n = mesh.normals[t];
                (n, n.dot(&mesh.corners(t as u32)[0]))
            })
            .collect();
        let mut rng = Rng::new(11 + ci as u64);
        let (mut touching, mut near_miss) = (0, 0);
        for q in 0..20000 {
            let r = rng.range(0.01, 0.08);
            // a point of the surface, pushed off it along the triangle's normal by about r
            let t = (rng.next_u64() % nt as u64) as u32;
            let c = mesh.corners(t);
            let (u, v) = (rng.uniform(), rng.uniform());
            let (u, v) = if u + v > 1.0 {
                (1.0 - u, 1.0 - v)
            } else {
                (u, v)
            };
            let on = c[0] + (c[1] - c[0]) * u + (c[2] - c[0]) * v;
            let off = if q % 2 == 0 {
                r * (1.0 + rng.range(-1e-9, 1e-9)) // at the edge of touching
            } else {
                r * rng.range(0.2, 1.5)
            };
            let side = if rng.uniform() < 0.5 { 1.0 } else { -1.0 };
            let x = on + mesh.normals[t as usize] * (side * off);
            let a = contacts(mesh, &x, r);
            let b = contacts(&single, &x, r);
            assert_eq!(a.len(), b.len(), "mesh {ci}, sphere {q}: contact count");
            for (ka, kb) in a.iter().zip(&b) {
                assert!(
                    ka.element == kb.element
                        && ka.feature == kb.feature
                        && ka.point == kb.point
                        && ka.n == kb.n
                        && ka.overlap.to_bits() == kb.overlap.to_bits(),
                    "mesh {ci}, sphere {q}: {ka:?} against {kb:?}"
                );
            }
            if a.is_empty() && off < r * 1.001 {
                near_miss += 1;
            }
            touching += (!a.is_empty()) as usize;
        }
        assert!(
            touching > 5000 && near_miss > 1000,
            "mesh {ci}: {touching} touching, {near_miss} near misses"
        );
        println!(
            "figure: mesh_walls/plane_groups_mesh{ci} = {} planes for {} triangles, 20000 spheres ({touching} touching, {near_miss} untouched within 1e-3 r of touching): contacts bit-identical to a plane per triangle; reference identical; tolerance 0; pass",
            mesh.planes.len(), nt
        );
    }
}
