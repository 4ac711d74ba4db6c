//! A particle's contacts with one triangle-mesh wall in the force pass: the contact set of
//! `walls::mesh::contact`, each contact's tangential and rolling springs kept on its slot of
//! the particle's wall-contact list (handed on across a smooth edge), the forces, and the
//! hits recorded for wear and loads.

use super::*;

/// One thread's buffers for the mesh contacts, and the contacts it met (`MeshHit`s).
pub(super) struct MeshScratch {
    contact: ContactScratch,
    out: Vec<MeshContact>,
    tris: Vec<u32>,
    /// Slot of each contact in `out` (index into the wall's run of slots).
    slot: Vec<usize>,
    /// Springs carried into each contact before its force (first step: none).
    carried: Vec<bool>,
    pub(super) hits: Vec<MeshHit>,
    record: bool,
}

impl MeshScratch {
    pub(super) fn new(record: bool) -> MeshScratch {
        MeshScratch {
            contact: ContactScratch::default(),
            out: Vec::new(),
            tris: Vec::new(),
            slot: Vec::new(),
            carried: Vec::new(),
            hits: Vec::new(),
            record,
        }
    }
}

/// The contacts of particle i with one mesh wall (index `w`), over its slots (the candidate
/// triangles `elements`, ascending, with their springs): the contact set of the mesh
/// (`mesh_contacts`: one per smooth surface), each contact's force on its element's slot. A
/// contact whose slot has no spring continues the spring of a slot of the same smooth patch
/// that had one and is no longer in contact (the contact point crossed a smooth edge); slots
/// not in contact lose their springs. The forces are applied in ascending triangle order, each
/// added to the particle's force `acc.0` and torque `acc.1` and taken from the wall's load
/// `acc.2` as a plane wall's are (a mesh whose faces are ordered as a list of planes gives
/// the planes' bits).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
pub(super) fn mesh_slots<C: ContactLaw, R: RollingLaw>(
    law: &C,
    roll: &R,
    mats: &MaterialTable,
    dt: f64,
    w: u32,
    wall: &Wall,
    mesh: &MeshShape,
    kin: &Kinematics,
    i: usize,
    elements: &[ElementId],
    shears: &mut [V3],
    rolls: &mut [V3],
    ms: &mut MeshScratch,
    acc: (&mut V3, &mut V3, &mut V3),
) {
    let (f, t, load) = acc;
    let mw = &mesh.wall;
    let (x, r) = (kin.x[i], kin.radius[i]);
    ms.tris.clear();
    ms.tris.extend(elements.iter().map(|e| e.element));
    let xb = mw.pose.to_body(&x);
    mesh_contacts(
        &mw.mesh,
        &ms.tris,
        &xb,
        r,
        &mw.rule,
        &mut ms.contact,
        &mut ms.out,
    );
    let zero = |v: &[V3]| v.iter().all(|s| *s == V3::zeros());
    if ms.out.is_empty() && zero(shears) && zero(rolls) {
        return; // nothing touches and nothing had touched: no springs to end
    }
    ms.out.sort_unstable_by_key(|c| c.element);
    let had = |k: usize, sh: &[V3], rl: &[V3]| {
        sh[k] != V3::zeros() || (!rl.is_empty() && rl[k] != V3::zeros())
    };
    // the slots in contact now (the element is among the candidates: every triangle sharing
    // a contact's feature is within r of the centre)
    ms.slot.clear();
    ms.carried.clear();
    for c in &ms.out {
        ms.slot
            .push(ms.tris.binary_search(&c.element).unwrap_or(usize::MAX));
    }
    for q in 0..ms.out.len() {
        let k = ms.slot[q];
        if k == usize::MAX {
            ms.carried.push(false);
            continue;
        }
        if had(k, shears, rolls) {
            ms.carried.push(true);
            continue;
        }
        // a new contact on this slot: the spring of a slot of the same patch that had one
        // and is not in contact now (lowest such slot)
        let patch = ms.out[q].patch;
        let donor = (0..elements.len()).find(|&d| {
            d != k
                && mw.mesh.patch[ms.tris[d] as usize] == patch
                && had(d, shears, rolls)
                && !ms.slot.contains(&d)
        });
        match donor {
            Some(d) => {
                shears[k] = std::mem::take(&mut shears[d]);
                if !rolls.is_empty() {
                    rolls[k] = std::mem::take(&mut rolls[d]);
                }
                ms.carried.push(true);
            }
            None => ms.carried.push(false),
        }
    }
    // the slots not in contact: apart, their springs end (written only if set)
    for k in 0..elements.len() {
        if !ms.slot.contains(&k) {
            if shears[k] != V3::zeros() {
                shears[k] = V3::zeros();
            }
            if !rolls.is_empty() && rolls[k] != V3::zeros() {
                rolls[k] = V3::zeros();
            }
        }
    }
    let moves = mw.motion.moves_geometry();
    for q in 0..ms.out.len() {
        let k = ms.slot[q];
        if k == usize::MAX {
            continue;
        }
        let c = &ms.out[q];
        let n = if moves {
            mw.pose.dir_to_world(&c.n)
        } else {
            c.n
        };
        // as a plane wall: the contact point one (radius - overlap) from the centre
        let arm = r - c.overlap;
        let cp = x - n * arm;
        let v_rel = kin.v[i] - kin.w[i].cross(&n) * arm - mw.surface_velocity(&cp, &n);
        let input = ContactInput {
            n,
            overlap: c.overlap,
            r_eff: r,
            m_eff: kin.mass[i],
            v_rel,
            w_rel: kin.w[i] - mesh.omega_at(&cp),
        };
        let pm = mats.pair(kin.material[i] as usize, wall.material as usize);
        rotate_into_plane(&mut shears[k], &n);
        let mut scratch = V3::zeros();
        let rl = if R::HISTORY && !rolls.is_empty() {
            &mut rolls[k]
        } else {
            &mut scratch
        };
        let pf = pair_force(law, roll, pm, &input, arm, 0.0, &mut shears[k], rl, dt);
        *f += pf.f;
        *t += pf.t_i;
        *load -= pf.f;
        if ms.record {
            let f_n = n * pf.f.dot(&n);
            ms.hits.push(MeshHit {
                wall: w,
                triangle: c.element,
                n,
                f_n: -f_n,
                f_t: f_n - pf.f,
                v_rel,
                mass: kin.mass[i],
                material: kin.material[i] as u32,
                first: !ms.carried[q],
            });
        }
    }
}
