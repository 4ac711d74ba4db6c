//! Periodic DEM axes against the fluid mesh's cyclic patches, and a coupled periodic
//! unresolved run (issue 11), on cases/periodicSettling: 300 beads thrown sideways in a box
//! periodic in x and y (cyclic pairs left/right, front/back), walls in z.
//! - `check` passes the case and refuses, naming both files and the axis: a periodic DEM axis
//!   whose mesh faces are walls, a cyclic pair on an axis the DEM does not treat as periodic,
//!   and a DEM period other than the mesh's extent; the coupled run refuses the second too.
//! - The coupled run (1 + 1 ranks, 200 exchanges, under `timeout`) keeps every particle and
//!   its voidage integral sum_c (1 - alpha_c) V_c equals the beads' volume N 4/3 pi r^3 to
//!   1e-10 (the divided model moves the part of a bead beyond a periodic face to the other end).

mod ofside;
use ofside::*;

fn meshed(tag: &str) -> Case {
    let case = copy_case("periodicSettling", tag);
    sh_ok(&case, "blockMesh > log.blockMesh 2>&1");
    case
}

fn edit(path: &std::path::Path, from: &str, to: &str) {
    let t = std::fs::read_to_string(path).unwrap();
    assert!(t.contains(from), "no `{from}` in {}", path.display());
    std::fs::write(path, t.replacen(from, to, 1)).unwrap();
}

#[test]
fn check_compares_the_periodic_axes_with_the_cyclic_patches() {
    let _g = setup();
    let case = meshed("axes");
    let c = sh(&case, "timeout -k 5 30 \"$FOAMDEM\" check . 2>&1");
    assert!(c.ok, "{}", c.log);
    for n in [
        "periodic along x on both sides",
        "periodic along y on both sides",
    ] {
        assert!(c.log.contains(n), "no `{n}` in:\n{}", c.log);
    }
    let json = case.join("DEM/dem.json");
    let boundary = case.join("constant/polyMesh/boundary");
    let original = std::fs::read_to_string(&json).unwrap();
    let original_b = std::fs::read_to_string(&boundary).unwrap();
    let field_p = case.join("0/p");
    let original_p = std::fs::read_to_string(&field_p).unwrap();
    let mut refused = 0;
    let cases: [(&str, &dyn Fn(), &[&str]); 3] = [
        (
            "a cyclic pair in x, the DEM walled there",
            &|| {
                edit(
                    &json,
                    "\"periodic\": [true, true, false]",
                    "\"periodic\": [false, true, false]",
                )
            },
            &[
                "constant/polyMesh/boundary",
                "DEM/dem.json",
                "normal to x",
                "`domain.periodic` is false along x",
            ],
        ),
        (
            "the DEM periodic in y, the mesh's y faces walls",
            &|| {
                // front and back made walls (type, and the cyclic entries dropped)
                let t = std::fs::read_to_string(&boundary).unwrap();
                let (mut cur, mut out) = (String::new(), String::new());
                for l in t.lines() {
                    let w = l.trim();
                    if !w.is_empty() && !w.contains([' ', ';', '{', '}', '(', ')']) {
                        cur = w.to_string();
                    }
                    if cur == "front" || cur == "back" {
                        if w.starts_with("type") {
                            out += "        type            wall;\n";
                            continue;
                        }
                        if ["neighbourPatch", "inGroups", "matchTolerance", "transform"]
                            .iter()
                            .any(|k| w.starts_with(k))
                        {
                            continue;
                        }
                    }
                    out += l;
                    out.push('\n');
                }
                std::fs::write(&boundary, out).unwrap();
                // 0/p gave them their entry by the cyclic group
                edit(&field_p, "cyclic { type cyclic; }", "\"(left|right)\" { type cyclic; }\n    \"(front|back)\" { type zeroGradient; }");
            },
            &[
                "DEM/dem.json",
                "`domain.periodic` is true along y",
                "no cyclic patch pair",
                "front (wall)",
            ],
        ),
        (
            "a DEM period longer than the mesh",
            &|| {
                edit(
                    &json,
                    "\"max\": [0.004, 0.004, 0.008]",
                    "\"max\": [0.0041, 0.004, 0.008]",
                )
            },
            &[
                "DEM/dem.json",
                "periodic along x over",
                "wrap at different places",
                "`domain.max[0]` 4e-3",
            ],
        ),
    ];
    for (what, mutate, names) in cases {
        std::fs::write(&json, &original).unwrap();
        std::fs::write(&boundary, &original_b).unwrap();
        std::fs::write(&field_p, &original_p).unwrap();
        mutate();
        let c = sh(&case, "timeout -k 5 30 \"$FOAMDEM\" check . 2>&1");
        assert!(!c.ok, "{what}: check passed:\n{}", c.log);
        for n in names {
            assert!(c.log.contains(n), "{what}: no `{n}` in:\n{}", c.log);
        }
        refused += 1;
    }
    println!(
        "figure: check_periodic/mismatches_refused = {refused} of 3; reference 3 (issue 11); tolerance 0; pass"
    );
}

#[test]
fn a_coupled_periodic_run_keeps_its_particles_and_the_voidage_integral() {
    let _g = setup();
    let case = meshed("run");
    let r = sh(
        &case,
        "timeout -k 5 120 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \"$FOAMDEM\" run . \
         > log.coupled 2>&1; rc=$?; tail -n 30 log.coupled; exit $rc",
    );
    println!("coupled periodic run: {:.1} s", r.elapsed.as_secs_f64());
    assert!(r.ok, "the coupled periodic run failed:\n{}", r.log);
    std::fs::copy(
        root().join("cases/periodicSettling/postFigures"),
        case.join("postFigures"),
    )
    .unwrap();
    let p = sh(&case, "python3 postFigures");
    println!("{}", p.log.trim());
    println!(
        "figure: check_periodic/coupled_run_seconds = {:.1} s; reference 60 s (the suite's budget); tolerance at most; {}",
        r.elapsed.as_secs_f64(),
        if r.elapsed.as_secs_f64() <= 60.0 { "pass" } else { "MISS" }
    );
    assert!(p.ok, "{}", p.log);

    // the run refuses a cyclic pair on an axis the DEM walls, naming both files and the axis
    edit(
        &case.join("DEM/dem.json"),
        "\"periodic\": [true, true, false]",
        "\"periodic\": [false, true, false]",
    );
    let r = sh(
        &case,
        "rm -rf post VTK 0.* && timeout -k 5 60 mpirun --oversubscribe -np 1 demPimpleFoam : -np 1 \
         \"$FOAMDEM\" run . > log.coupled 2>&1; rc=$?; cat log.coupled; exit $rc",
    );
    assert!(!r.ok, "the run accepted a DEM walled along x:\n{}", r.log);
    for n in [
        "constant/polyMesh/boundary",
        "DEM/dem.json",
        "`domain.periodic` is false along x",
    ] {
        assert!(r.log.contains(n), "no `{n}` in:\n{}", r.log);
    }
}
