//! The case's identity stored in a restart file and compared on resume: what the state of a
//! run depends on, printed exactly, and the rule for which fields may change (see the
//! module doc of `io::restart`).

use super::*;

fn v3(v: &V3) -> String {
    format!("[{:?}, {:?}, {:?}]", v[0], v[1], v[2])
}

/// The case's identity: what the state of a run depends on, as (field, value) pairs with
/// values printed exactly (shortest round-trip form of every number). Field names follow the
/// input where they can (`dt`, `walls[2]`, `insertion[0]`); `material_pairs.a/b` are the
/// pair constants of materials a and b after mixing and `pair_overrides`.
pub fn identity(sim: &Simulation) -> Vec<(String, String)> {
    let mut id: Vec<(String, String)> = Vec::new();
    let mut put = |k: String, v: String| id.push((k, v));
    let mats = &sim.materials;
    let mat = |m: u16| {
        mats.names
            .get(m as usize)
            .cloned()
            .unwrap_or_else(|| format!("#{m}"))
    };
    put("dt".into(), format!("{:?}", sim.dt));
    put("gravity".into(), v3(&sim.gravity));
    put("domain.min".into(), v3(&sim.domain.min));
    put("domain.max".into(), v3(&sim.domain.max));
    put(
        "domain.periodic".into(),
        format!("{:?}", sim.domain.periodic),
    );
    put("neighbours.skin".into(), format!("{:?} m", sim.nbr.skin));
    put("contact".into(), format!("{:?}", sim.contact));
    put("rolling".into(), format!("{:?}", sim.rolling));
    put("materials".into(), mats.names.join(", "));
    for (i, a) in mats.names.iter().enumerate() {
        put(
            format!("materials.{a}.density"),
            format!("{:?}", mats.density[i]),
        );
        if let Some(h) = mats.hardness[i] {
            put(format!("materials.{a}.hardness"), format!("{h:?}"));
        }
        for (j, b) in mats.names.iter().enumerate().skip(i) {
            put(
                format!("material_pairs.{a}/{b}"),
                format!("{:?}", mats.pair(i, j)),
            );
            if mats.wear(i, j).any() {
                put(
                    format!("material_pairs.{a}/{b}.wear"),
                    format!("{:?}", mats.wear(i, j)),
                );
            }
        }
    }
    put(
        "templates".into(),
        sim.templates
            .iter()
            .map(|t| t.name.as_str())
            .collect::<Vec<_>>()
            .join(", "),
    );
    for t in &sim.templates {
        put(
            format!("templates.{}", t.name),
            format!(
                "material {}, density {:?}, size {:?}{}",
                mat(t.material),
                t.density,
                t.size,
                // only when set, so files of cases without coarse graining keep their identity
                if t.coarse_grain != 1.0 {
                    format!(", coarse_grain {:?}", t.coarse_grain)
                } else {
                    String::new()
                }
            ),
        );
    }
    put(
        "walls".into(),
        sim.walls
            .iter()
            .map(|w| format!("{} `{}`", w.shape.name(), w.name))
            .collect::<Vec<_>>()
            .join(", "),
    );
    for (k, w) in sim.walls.iter().enumerate() {
        put(
            format!("walls[{k}]"),
            format!(
                "material {}, velocity {}, angular velocity {}",
                mat(w.material),
                v3(&w.velocity),
                v3(&w.omega)
            ),
        );
        // a translating wall's geometry is part of the state (it has moved); a fixed one's
        // belongs to the case; a mesh's pose is a function of time (its state), its triangles
        // and motion belong to the case
        if let Some(m) = w.mesh() {
            put(
                format!("walls[{k}].geometry"),
                format!(
                    "mesh of {} triangles in {:?}, motion {:?}",
                    m.wall.mesh.triangles.len(),
                    m.wall.mesh.bounds(),
                    m.wall.motion
                ),
            );
        } else if w.velocity == V3::zeros() {
            put(
                format!("walls[{k}].geometry"),
                format!("{:?}", w.shape.get().state()),
            );
        }
    }
    put(
        "insertion".into(),
        format!("{} commands", sim.inserters.len()),
    );
    for (k, ins) in sim.inserters.iter().enumerate() {
        put(format!("insertion[{k}]"), format!("{:?}", ins.spec));
    }
    id
}

/// Whether `key` is covered by an entry of `restart.accept_changes`: the entry itself, or a
/// prefix of it followed by `.` or `[`.
fn covered(key: &str, accept: &[String]) -> bool {
    accept.iter().any(|a| {
        key == a
            || (key.starts_with(a.as_str())
                && matches!(key.as_bytes().get(a.len()), Some(b'.') | Some(b'[')))
    })
}

/// The fields where a restart file's identity (`file`) and the case's (`case`) differ, as
/// lines "field: restart file X, case Y": those refused, and those `accept` covers.
pub fn differences(
    file: &[(String, String)],
    case: &[(String, String)],
    accept: &[String],
) -> (Vec<String>, Vec<String>) {
    let (mut refused, mut accepted) = (Vec::new(), Vec::new());
    let find = |id: &[(String, String)], k: &str| {
        id.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone())
    };
    let mut keys: Vec<&String> = file.iter().map(|(k, _)| k).collect();
    keys.extend(
        case.iter()
            .map(|(k, _)| k)
            .filter(|k| find(file, k).is_none()),
    );
    for k in keys {
        let (a, b) = (find(file, k), find(case, k));
        if a == b {
            continue;
        }
        let show = |v: Option<String>| v.unwrap_or_else(|| "(absent)".into());
        let line = format!("{k}: restart file {}, case {}", show(a), show(b));
        if covered(k, accept) && !STRUCTURAL.contains(&k.as_str()) {
            accepted.push(line);
        } else {
            refused.push(line);
        }
    }
    (refused, accepted)
}
