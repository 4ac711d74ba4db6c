//! Insertion across periodic boundaries (issue 11): `pack` and `lattice` continue through a
//! periodic face (no empty layer there, no overlap by minimum image); at walls the centres
//! stay one radius inside.

mod dem_support;
use dem_support::*;
use foamdem::dem::sim::Simulation;

const L: f64 = 0.02; // period along x and y: 40 radii
const H: f64 = 0.01; // between the floor and the lid
const R: f64 = 0.0005;

/// A box periodic in x and y, floor and lid walls, the region the whole box.
fn periodic_box(insertion: &str) -> Simulation {
    let json = two_material_case(
        (1e9, 0.3, 0.3, 0.5, 2500.0),
        (1e9, 0.3, 0.3, 0.5),
        &format!(
            r#""walls": [{{ "type": "plane", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "w" }},
                        {{ "type": "plane", "point": [0, 0, {H}], "normal": [0, 0, -1], "material": "w" }}],
               "contact": {{ "model": "hertzMindlin" }}, "dt": 1e-6, "end_time": 1.0, "gravity": [0, 0, 0],
               "insertion": [{insertion}]"#
        ),
    )
    .replace(
        r#""domain": { "min": [-1, -1, -1], "max": [1, 1, 1] }"#,
        &format!(
            r#""domain": {{ "min": [0, 0, -0.001], "max": [{L}, {L}, {}], "periodic": [true, true, false] }}"#,
            H + 0.001
        ),
    )
    .replace("\"radius\": 0.001", &format!("\"radius\": {R}"));
    sim_from(&json)
}

fn region() -> String {
    format!(r#"{{ "type": "box", "min": [0, 0, 0], "max": [{L}, {L}, {H}] }}"#)
}

/// The deepest overlap of any pair by minimum image (brute force) [m].
fn deepest_overlap(sim: &Simulation) -> f64 {
    let p = &sim.particles;
    let mut worst = f64::NEG_INFINITY;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = sim.domain.delta(&p.x[i], &p.x[j]).norm();
            worst = worst.max(p.radius[i] + p.radius[j] - d);
        }
    }
    worst
}

#[test]
fn a_pack_continues_through_periodic_faces_with_a_uniform_density() {
    // random sequential packing of volume fraction 0.25 (about 1,900 spheres): the centres'
    // profile along each periodic axis in 40 bins one radius wide. Counting statistics: under
    // a uniform density the Pearson chi-square of the 40 counts follows chi2(39); a random
    // sequential packing fluctuates less than that (excluded volume), so its 99.9% quantile,
    // 72.05, is a conservative bound. Before, no centre lay within one radius of the periodic
    // faces: the two end bins empty (chi-square above 90 from them alone).
    let sim = periodic_box(&format!(
        r#"{{ "type": "pack", "template": "t", "volume_fraction": 0.25, "region": {} }}"#,
        region()
    ));
    let p = &sim.particles;
    let n = p.len();
    assert!(n > 1800, "{n} particles");
    let bins = 40;
    for k in 0..2 {
        let mut count = vec![0usize; bins];
        for x in &p.x {
            count[((x[k] / L * bins as f64) as usize).min(bins - 1)] += 1;
        }
        let e = n as f64 / bins as f64;
        let chi2: f64 = count.iter().map(|&c| (c as f64 - e).powi(2) / e).sum();
        eprintln!(
            "figure: periodicPack/chi2_axis{k} = {chi2:.1}; reference 72.05 (chi2(39) 99.9% quantile); tolerance below; {}",
            if chi2 < 72.05 { "pass" } else { "MISS" }
        );
        eprintln!(
            "  end bins {} and {}, expected {e:.1} +- {:.1}",
            count[0],
            count[bins - 1],
            e.sqrt()
        );
        assert!(chi2 < 72.05, "axis {k}: counts {count:?}");
    }
    // no overlap, also across the periodic faces (minimum image)
    let worst = deepest_overlap(&sim);
    assert!(worst <= 0.0, "deepest overlap {worst:e} m");
    // at the walls the centres stay one radius inside
    let zmin = p.x.iter().map(|x| x[2]).fold(f64::INFINITY, f64::min);
    let zmax = p.x.iter().map(|x| x[2]).fold(f64::NEG_INFINITY, f64::max);
    assert!(zmin >= R && zmax <= H - R, "z in [{zmin}, {zmax}]");
}

#[test]
fn a_lattice_continues_through_periodic_faces_at_its_own_spacing() {
    // spacing 2.1 r = 1.05 mm does not divide the period 20 mm (19.05 sites): along the
    // periodic axes the lattice takes 19 sites at L / 19 = 1.0526 mm, so the gap across the
    // periodic face equals the gap inside (before: 1.05 mm inside, 1.10 mm across, a thinner
    // layer at the seam); along z (walls) the spacing stays 1.05 mm
    let sim = periodic_box(&format!(
        r#"{{ "type": "lattice", "template": "t", "spacing": 0.00105, "region": {} }}"#,
        region()
    ));
    let p = &sim.particles;
    for k in 0..2 {
        let mut xs: Vec<f64> = p.x.iter().map(|x| x[k]).collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        assert_eq!(xs.len(), 19, "axis {k}: sites {xs:?}");
        let mut gaps: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.push(xs[0] + L - xs[xs.len() - 1]);
        let s = L / 19.0;
        for g in &gaps {
            assert!(
                (g - s).abs() < 1e-12,
                "axis {k}: gaps {gaps:?}, expected {s}"
            );
        }
    }
    let mut zs: Vec<f64> = p.x.iter().map(|x| x[2]).collect();
    zs.sort_by(f64::total_cmp);
    zs.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    assert_eq!(zs.len(), 9);
    assert!((zs[1] - zs[0] - 0.00105).abs() < 1e-12);
    assert_eq!(p.len(), 19 * 19 * 9);
    let worst = deepest_overlap(&sim);
    assert!(worst <= 0.0, "deepest overlap {worst:e} m");
}

#[test]
fn a_pack_beside_particles_near_a_periodic_face_sees_their_images() {
    // a lattice layer hugging x = 0 (centres at 0.5 mm), then a pack in the whole box: none of
    // the pack's spheres may overlap the layer's images across x = L (before: the overlap grid
    // did not know the images, and the pack kept one radius from every face anyway)
    let layer = format!(
        r#"{{ "type": "lattice", "template": "t", "spacing": 0.001, "region": {{ "type": "box", "min": [0, 0, 0], "max": [0.001, {L}, {H}] }} }}"#
    );
    let pack = format!(
        r#"{{ "type": "pack", "template": "t", "volume_fraction": 0.2, "region": {} }}"#,
        region()
    );
    let sim = periodic_box(&format!("{layer}, {pack}"));
    let p = &sim.particles;
    let near_seam = p.x.iter().filter(|x| x[0] > L - R).count();
    eprintln!(
        "{} particles, {near_seam} of the pack within a radius of x = L",
        p.len()
    );
    assert!(
        near_seam > 0,
        "the pack reaches through the seam beside the layer"
    );
    // the layer's spheres touch (spacing = diameter): overlaps of round-off, 1e-18 m, only
    let worst = deepest_overlap(&sim);
    assert!(worst <= 1e-15, "deepest overlap {worst:e} m");
}
