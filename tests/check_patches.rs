//! `check` compares the patch names of a case's 0/ field files with the mesh's boundary
//! (issue 11; src/coupling/case_check/patches.rs): a mesh patch without an entry in a field
//! file (OpenFOAM refuses it at start-up) is an error naming the field file, the patch and the
//! mesh's patch list; a key naming no patch is a warning. Every shipped case with a mesh
//! (blockMesh of a copy) passes with no error; a patch renamed in the mesh fails `foamdem
//! check` naming 0/p and 0/U.

mod ofside;
use foamdem::coupling::case_check::patches::check_fields;
use ofside::*;

/// A copy of cases/`name` (0, constant, system, DEM as present) meshed by blockMesh; the
/// Allrun-made `system/meshParams` of the cube cases written with L = 4 mm, N = 4.
fn meshed(name: &str) -> Case {
    let src = root().join("cases").join(name);
    let case = copy_case("settling", &format!("patches-{name}"));
    sh_ok(
        &case,
        &format!(
            "rm -rf 0 constant system DEM && for d in 0 constant system DEM; do \
             [ -d '{0}/'$d ] && cp -r '{0}/'$d .; done; rm -rf constant/polyMesh; \
             grep -q meshParams system/blockMeshDict && [ ! -f system/meshParams ] && \
             printf 'L 0.004;\\nN 4;\\n' > system/meshParams; blockMesh > log.blockMesh 2>&1",
            src.display()
        ),
    );
    case
}

#[test]
fn every_shipped_case_field_files_match_its_mesh() {
    let _g = setup();
    let mut names: Vec<String> = std::fs::read_dir(root().join("cases"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("0").is_dir() && e.path().join("system/blockMeshDict").is_file())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    let mut errors = Vec::new();
    for n in &names {
        let case = meshed(n);
        match check_fields(&case) {
            Ok(lines) => {
                println!("{n}: {}", lines.join(" | "));
                if !lines[0].contains("match the mesh's") {
                    errors.push(format!("{n}: not compared: {lines:?}"));
                }
            }
            Err(e) => errors.push(format!("{n}: {e:#}")),
        }
    }
    println!(
        "figure: check_patches/shipped_cases_with_a_patch_error = {} of {}; reference 0 (OpenFOAM runs them); tolerance 0; {}",
        errors.len(),
        names.len(),
        if errors.is_empty() { "pass" } else { "MISS" }
    );
    assert!(names.len() >= 10, "{names:?}");
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn a_patch_renamed_in_the_mesh_fails_check_naming_the_field_files_and_a_typo_warns() {
    let _g = setup();
    let case = meshed("settling");
    let b = case.join("constant/polyMesh/boundary");
    let text = std::fs::read_to_string(&b).unwrap();
    std::fs::write(&b, text.replacen("    walls\n", "    sides\n", 1)).unwrap();
    let c = sh(&case, "timeout -k 5 30 \"$FOAMDEM\" check . 2>&1");
    assert!(
        !c.ok,
        "check passed a mesh patch missing from 0/:\n{}",
        c.log
    );
    for n in [
        "0/p",
        "0/U",
        "`sides`",
        "constant/polyMesh/boundary",
        "sides (wall)",
        "Cannot find patchField entry for sides",
    ] {
        assert!(c.log.contains(n), "no `{n}` in:\n{}", c.log);
    }
    // back to `walls`, and a key in 0/p that names no patch: a warning, check passes
    std::fs::write(&b, text).unwrap();
    let p = case.join("0/p");
    let t = std::fs::read_to_string(&p).unwrap();
    std::fs::write(
        &p,
        t.replace(
            "    walls {",
            "    wals { type zeroGradient; }\n    walls {",
        ),
    )
    .unwrap();
    let c = sh(&case, "timeout -k 5 30 \"$FOAMDEM\" check . 2>&1");
    assert!(c.ok, "{}", c.log);
    assert!(
        c.log.contains("warning") && c.log.contains("`wals` names no patch"),
        "{}",
        c.log
    );
}
