//! The force evaluation: body forces, external providers, wall contacts and pair contacts of
//! every particle, by the threads of the pool as one team (`team.rs`), the Verlet kicks and
//! drift of `integration.rs` riding along at the end so that the particles are visited once.
//!
//! Pair forces are added to both members in a slab-coloured loop (slabs of cells; those of one
//! colour share no particle), in an order fixed by the slabs, so results are bit-identical for
//! any number of threads.
//!
//! Each thread's work is one named function (`Team::run`, its steps `body_and_walls`, `slab`,
//! `verlet`), compiled twice: for the target's baseline and inside an AVX2 + FMA function
//! (`Team::run_avx2`), chosen once per process where the CPU has both (`team::kernel_isa`).
//! The AVX2 copy is VEX-encoded scalar code (three-operand instructions, fewer register
//! moves: about 13-16 % fewer instructions in the forces); it does not vectorise across pairs
//! and, as Rust never contracts a * b + c into an FMA by itself, it gives the generic copy's
//! bits (tests/dem_system.rs, `avx2_and_generic_kernels_give_identical_states`).
//!
//! May import: the rest of `dem` (contact laws, walls, neighbours, particles, integration).

use crate::dem::contact::{pair_force, rotate_into_plane, ContactInput, ContactLaw, RollingLaw};
use crate::dem::integration::{verlet_one, Drag, ImplicitDrag, CHUNK};
use crate::dem::materials::MaterialTable;
use crate::dem::materials::PairMaterial;
use crate::dem::neighbours::{Domain, NeighbourList};
use crate::dem::particles::{Particles, Prop, V3};
use crate::dem::team::{share, share_equal, Isa, SpinBarrier};
use crate::dem::walls::mesh::contact::{mesh_contacts, ContactScratch, MeshContact};
use crate::dem::walls::mesh::hits::MeshHit;
use crate::dem::walls::{ElementId, MeshShape, Shape, Wall, WallContacts};
use std::sync::Mutex;

/// The particle state a contact needs, borrowed apart from the force arrays.
pub struct Kinematics<'a> {
    pub x: &'a [V3],
    pub v: &'a [V3],
    pub w: &'a [V3],
    pub radius: &'a [f64],
    pub mass: &'a [f64],
    pub material: &'a [u16],
}

/// Geometry and kinematics of the contact between particles i and j, if they touch; also the
/// lever arms from each centre to the contact point.
#[inline(always)]
pub fn pair_geometry(
    p: &Kinematics,
    dom: &Domain,
    i: usize,
    j: usize,
) -> Option<(ContactInput, f64, f64)> {
    assert!(
        i < p.len() && j < p.len(),
        "pair_geometry: pair ({i}, {j}) of {} particles",
        p.len()
    );
    // Safety: both indices checked against every array's length just above.
    unsafe { pair_geometry_unchecked(p, dom, i, j) }
}

/// [`pair_geometry`] without the bounds checks, for the pairs of a checked neighbour list (the
/// contact loop's 12 index checks per contact were about 8% of its instructions).
/// Safety: i, j < `p.len()` (every array of `p` is at least that long: `Kinematics::len`).
#[inline(always)]
unsafe fn pair_geometry_unchecked(
    p: &Kinematics,
    dom: &Domain,
    i: usize,
    j: usize,
) -> Option<(ContactInput, f64, f64)> {
    // Safety (every `get_unchecked` below): i, j < p.len(), the caller's promise.
    let at = |a: &[f64], k: usize| unsafe { *a.get_unchecked(k) };
    let av = |a: &[V3], k: usize| unsafe { *a.get_unchecked(k) };
    // separation and overlap
    let d = dom.delta(&av(p.x, i), &av(p.x, j));
    let (ri, rj) = (at(p.radius, i), at(p.radius, j));
    let rs = ri + rj;
    let dist2 = d.norm_squared();
    if dist2 >= rs * rs {
        return None;
    }
    let dist = dist2.sqrt();
    let (mi, mj) = (at(p.mass, i), at(p.mass, j));
    let ms = mi + mj;
    // one division for 1/dist, 1/rs and 1/(mi + mj)
    let q = 1.0 / (dist * rs * ms);
    let n = d * (rs * ms * q);
    let overlap = rs - dist;
    // contact point splits the overlap in proportion to the radii: arm = r (1 - overlap/rs)
    let inv_rs = dist * ms * q;
    let arm_i = ri * dist * inv_rs;
    let arm_j = rj * dist * inv_rs;
    // relative translational velocity at the contact point
    let (wi, wj) = (av(p.w, i), av(p.w, j));
    let v_rel = av(p.v, i) - av(p.v, j) - (wi * arm_i + wj * arm_j).cross(&n);
    Some((
        ContactInput {
            n,
            overlap,
            r_eff: ri * rj * inv_rs,
            m_eff: mi * mj * (dist * rs * q),
            v_rel,
            w_rel: wi - wj,
        },
        arm_i,
        arm_j,
    ))
}

impl Kinematics<'_> {
    /// The particle count all arrays hold (the shortest array's length).
    pub fn len(&self) -> usize {
        self.x
            .len()
            .min(self.v.len())
            .min(self.w.len())
            .min(self.radius.len())
            .min(self.mass.len())
            .min(self.material.len())
    }

    /// No particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What the force evaluation reads besides the particles and the pair list.
pub(crate) struct ForceEnv<'a> {
    pub gravity: V3,
    /// The external providers' force column.
    pub external: Option<Prop<V3>>,
    /// The external providers' torque column, if any.
    pub external_torque: Option<Prop<V3>>,
    pub walls: &'a [Wall],
    pub mats: &'a MaterialTable,
    pub dom: &'a Domain,
    pub dt: f64,
    /// Implicit drag columns, for the kicks.
    pub drag: Option<ImplicitDrag>,
}

/// What the team does once the forces are complete.
#[derive(Clone, Copy)]
pub(crate) enum After {
    Nothing,
    /// The closing half kick of the step.
    HalfKick,
    /// The closing half kick, then the next step's opening half kick and drift, with the skin
    /// check against the last build (`lim2` = (skin/2)^2).
    KickDrift {
        lim2: f64,
    },
}

/// Wall-clock times of the steps of `all_forces`, and the skin check's answer.
pub(crate) struct ForceTimes {
    pub body_walls: std::time::Duration,
    pub contacts: std::time::Duration,
    pub integration: std::time::Duration,
    pub moved: bool,
    /// Force of the particles on each wall.
    pub wall_load: Vec<V3>,
    /// One per particle-mesh contact (empty without mesh walls).
    pub mesh_hits: Vec<MeshHit>,
}

/// All forces and torques, by the threads of the pool as one team (`team.rs`), in named steps
/// separated by barriers:
/// 1. body and walls, one writer per particle: f = m g (+ the external force) + the contacts
///    with the wall elements it may touch (its entries of the wall contact list), t = their torques (chunks of particles shared out); each
///    thread sums the opposite of the wall contact forces per wall (the wall loads);
/// 2. every listed pair, slab by slab, its springs updated and its force added to both members
///    at once (Newton's third law). Slabs of one colour are shared out: each writes only its
///    own particles and those of the next slab, which no other slab of that colour touches;
///    a barrier closes each colour. The order of the additions to any particle is fixed by the
///    slabs, not by the threads, so any number of threads gives the same bits;
/// 3. what `after` asks: the Verlet kicks and drift, chunks of particles shared out.
pub(crate) fn all_forces<C: ContactLaw, R: RollingLaw>(
    nbr: &mut NeighbourList,
    wc: &mut WallContacts,
    p: &mut Particles,
    env: &ForceEnv,
    law: &C,
    roll: &R,
    after: After,
) -> ForceTimes {
    let n = p.len();
    let mats = env.mats;
    // step 1's work: chunks of particles with their wall contacts' springs
    let nw = env.walls.len();
    let has_mesh = env.walls.iter().any(|w| w.mesh().is_some());
    let n_chunks = n.div_ceil(CHUNK);
    let have_wc = wc.first.len() == n + 1;
    let roll_walls = R::HISTORY && wc.roll_on;
    // (first particle, its first wall contact, wall springs, wall rolling springs) of each chunk
    let mut chunks: Vec<Chunk> = Vec::with_capacity(n_chunks);
    {
        let mut sh_rest = &mut wc.shear[..];
        let mut rl_rest = &mut wc.roll[..];
        for c in 0..n_chunks {
            let (lo, hi) = if have_wc {
                (
                    wc.first[c * CHUNK] as usize,
                    wc.first[((c + 1) * CHUNK).min(n)] as usize,
                )
            } else {
                (0, 0)
            };
            let (sh, r1) = std::mem::take(&mut sh_rest).split_at_mut(hi - lo);
            sh_rest = r1;
            let rl: &mut [V3] = if roll_walls {
                let (rl, r2) = std::mem::take(&mut rl_rest).split_at_mut(hi - lo);
                rl_rest = r2;
                rl
            } else {
                &mut []
            };
            chunks.push(Mutex::new((c * CHUNK, lo, sh, rl)));
        }
    }
    let (wfirst, welement) = (&wc.first, &wc.element);
    // step 2's work: the per-pair arrays cut into one slice per slab, the slabs by colour
    let have_list = nbr.slab_start.last().copied() == Some(n as u32);
    let first = &nbr.first;
    let pairs = &nbr.pairs;
    let x0 = &nbr.x0;
    let slabs = &nbr.slab_start;
    let n_slabs = if have_list { slabs.len() - 1 } else { 0 };
    let mut by_colour: [Vec<usize>; 3] = Default::default();
    for s in 0..n_slabs {
        by_colour[nbr.slab_colour(s)].push(s);
    }
    let mut jobs: Vec<Job> = Vec::with_capacity(n_slabs);
    {
        let mut sh_rest = &mut nbr.shear[..];
        let mut roll_rest = &mut nbr.roll[..];
        for s in 0..n_slabs {
            let np = (first[slabs[s + 1] as usize] - first[slabs[s] as usize]) as usize;
            let (sh, r1) = std::mem::take(&mut sh_rest).split_at_mut(np);
            sh_rest = r1;
            let rl: &mut [V3] = if R::HISTORY {
                let (rl, r4) = std::mem::take(&mut roll_rest).split_at_mut(np);
                roll_rest = r4;
                rl
            } else {
                &mut []
            };
            jobs.push(Mutex::new((sh, rl)));
        }
    }
    // the external force and drag columns (read), the drag impulse (written by step 3)
    let mut no_impulse: Vec<V3> = Vec::new();
    let (impulse, ext, ext_t, drag): (&mut [V3], Option<&[V3]>, Option<&[V3]>, Drag) =
        match env.drag {
            Some(d) => {
                // the kick factors' column (set by the advance's opening kick_drift)
                let fac = crate::dem::integration::kick_factors_column(p);
                let (j, view) = p.props.split_mut(d.impulse);
                let e = env.external.map(|id| view.get(id));
                let et = env.external_torque.map(|id| view.get(id));
                (j, e, et, Some(d.cols(&view, fac)))
            }
            None => (
                &mut no_impulse[..],
                env.external.map(|id| p.props.get(id)),
                env.external_torque.map(|id| p.props.get(id)),
                None,
            ),
        };
    let impulses = Shared::new(impulse);
    let ft = ForceTorque(p.f.as_mut_ptr(), p.t.as_mut_ptr(), n);
    // positions and velocities: read by steps 1 and 2, written by step 3
    let (xs, vs, ws) = (
        Shared::new(&mut p.x),
        Shared::new(&mut p.v),
        Shared::new(&mut p.w),
    );
    // all particles of one material (most cases): their pair constants fetched once, not
    // per contact (the scan is one compare per particle; the lookup about 10 instructions)
    let single_pm = match p.material.first() {
        Some(&m0) if p.material.iter().all(|&m| m == m0) => {
            Some(mats.pair(m0 as usize, m0 as usize))
        }
        _ => None,
    };
    let (kicks, drift, lim2) = match after {
        After::Nothing => (0, false, 0.0),
        After::HalfKick => (1, false, 0.0),
        After::KickDrift { lim2 } => (2, true, lim2),
    };
    // each colour's slabs shared out by their pair counts
    let work_2: [Vec<u64>; 3] = std::array::from_fn(|c| {
        let mut prefix = vec![0u64];
        for &s in &by_colour[c] {
            let pairs_s = first[slabs[s + 1] as usize] - first[slabs[s] as usize];
            prefix.push(prefix.last().unwrap() + pairs_s as u64 + 1);
        }
        prefix
    });
    let team = Team {
        env,
        law,
        roll,
        ext,
        ext_t,
        ft,
        xs,
        vs,
        ws,
        radius: &p.radius,
        mass: &p.mass,
        material: &p.material,
        inv_mass: &p.inv_mass,
        inv_inertia: &p.inv_inertia,
        drag,
        impulses,
        x0,
        single_pm,
        first,
        pairs,
        slabs,
        chunks: &chunks,
        jobs: &jobs,
        by_colour: &by_colour,
        work_2: &work_2,
        wfirst,
        welement,
        n,
        have_wc,
        has_mesh,
        kicks,
        drift,
        lim2,
        barrier: SpinBarrier::new(rayon::current_num_threads()),
        t0: std::time::Instant::now(),
    };
    let isa = crate::dem::team::kernel_isa();
    let per_thread = rayon::broadcast(|ctx| {
        let (me, nt) = (ctx.index(), ctx.num_threads());
        match isa {
            #[cfg(target_arch = "x86_64")]
            // Safety: `kernel_isa` answers Avx2Fma only where the CPU has AVX2 and FMA.
            Isa::Avx2Fma => unsafe { team.run_avx2(me, nt) },
            _ => team.run(me, nt),
        }
    });
    let t3 = team.t0.elapsed();
    let (t1, t2) = (per_thread[0].0, per_thread[0].1);
    let mut wall_load = vec![V3::zeros(); nw];
    for r in &per_thread {
        for (s, f) in wall_load.iter_mut().zip(&r.3) {
            *s += f;
        }
    }
    let mesh_hits = if has_mesh {
        per_thread
            .iter()
            .flat_map(|r| r.4.iter().copied())
            .collect()
    } else {
        Vec::new()
    };
    ForceTimes {
        body_walls: t1,
        contacts: t2 - t1,
        integration: t3 - t2,
        moved: per_thread.iter().any(|r| r.2),
        wall_load,
        mesh_hits,
    }
}

/// (first particle, its first wall contact, wall springs, wall rolling springs) of a chunk.
type Chunk<'s> = Mutex<(usize, usize, &'s mut [V3], &'s mut [V3])>;
/// The springs and rolling springs of a slab's pairs.
type Job<'s> = Mutex<(&'s mut [V3], &'s mut [V3])>;
/// What a thread of the team hands back: the end times of steps 1 and 2, whether a particle
/// left its skin, its wall loads, its mesh hits.
type PerThread = (
    std::time::Duration,
    std::time::Duration,
    bool,
    Vec<V3>,
    Vec<MeshHit>,
);

/// Everything the team's threads share in one force evaluation, with each step of
/// `all_forces` as a named method. Why methods and not closures: the per-thread work
/// (`run`) is compiled twice, generic and inside an AVX2 + FMA function (`run_avx2`), and only
/// named `#[inline(always)]` functions are sure to be inlined into the latter (a closure
/// called from both copies stayed an out-of-line, generic-ISA function: checked in the
/// disassembly in session 2026-12-20 morning).
struct Team<'a, 's, C, R> {
    env: &'a ForceEnv<'a>,
    law: &'a C,
    roll: &'a R,
    ext: Option<&'a [V3]>,
    ext_t: Option<&'a [V3]>,
    ft: ForceTorque,
    xs: Shared<'a, V3>,
    vs: Shared<'a, V3>,
    ws: Shared<'a, V3>,
    radius: &'a [f64],
    mass: &'a [f64],
    material: &'a [u16],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    drag: Drag<'a>,
    impulses: Shared<'a, V3>,
    x0: &'a [V3],
    single_pm: Option<&'a PairMaterial>,
    first: &'a [u32],
    pairs: &'a [[u32; 2]],
    slabs: &'a [u32],
    chunks: &'a [Chunk<'s>],
    jobs: &'a [Job<'s>],
    by_colour: &'a [Vec<usize>; 3],
    work_2: &'a [Vec<u64>; 3],
    wfirst: &'a [u32],
    welement: &'a [ElementId],
    n: usize,
    have_wc: bool,
    has_mesh: bool,
    /// Half kicks after the forces (0, 1 or 2) and whether the drift follows.
    kicks: u32,
    drift: bool,
    /// (skin/2)^2 for the skin check after the drift.
    lim2: f64,
    barrier: SpinBarrier,
    t0: std::time::Instant,
}

impl<C: ContactLaw, R: RollingLaw> Team<'_, '_, C, R> {
    /// Thread `me` of `nt`'s work, compiled for AVX2 and FMA (three-operand vector
    /// instructions; Rust contracts no a * b + c into an FMA by itself, so the results are the
    /// bits of `run`). Safety: the CPU must have AVX2 and FMA (`kernel_isa`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn run_avx2(&self, me: usize, nt: usize) -> PerThread {
        self.run(me, nt)
    }

    /// Thread `me` of `nt`'s work: step 1 on its chunks, a barrier, step 2 colour by colour on
    /// its slabs with a barrier after each colour, step 3 on its chunks.
    #[inline(always)]
    fn run(&self, me: usize, nt: usize) -> PerThread {
        let n = self.n;
        let _poison = self.barrier.guard();
        // Safety: nothing writes x, v, w until step 3, after the barriers of steps 1 and 2.
        let kin = unsafe {
            Kinematics {
                x: self.xs.all(),
                v: self.vs.all(),
                w: self.ws.all(),
                radius: self.radius,
                mass: self.mass,
                material: self.material,
            }
        };
        let mut load = vec![V3::zeros(); self.env.walls.len()];
        let mut ms = MeshScratch::new(self.has_mesh);
        let n_chunks = n.div_ceil(CHUNK);
        for c in share_equal(me, nt, n_chunks) {
            let mut chunk = self.chunks[c].lock().unwrap_or_else(|e| e.into_inner());
            let (start, base, sh, rl) = &mut *chunk;
            let end = (*start + CHUNK).min(n);
            if !self.have_wc {
                for i in *start..end {
                    self.body_and_walls(&kin, i, &[], &mut [], &mut [], &mut load, &mut ms);
                }
                continue;
            }
            // the chunk's offsets and elements cut once; most particles touch no wall, and
            // skip the per-particle slicing (a scene's bulk: 5% of the chute's instructions)
            let offsets = &self.wfirst[*start..=end];
            let elements = &self.welement[*base..*base + sh.len()];
            for (k, i) in (*start..end).enumerate() {
                let (a, b) = (offsets[k] as usize - *base, offsets[k + 1] as usize - *base);
                if a == b {
                    self.body_and_walls(&kin, i, &[], &mut [], &mut [], &mut load, &mut ms);
                    continue;
                }
                let rl_i: &mut [V3] = if rl.is_empty() {
                    &mut []
                } else {
                    &mut rl[a..b]
                };
                self.body_and_walls(
                    &kin,
                    i,
                    &elements[a..b],
                    &mut sh[a..b],
                    rl_i,
                    &mut load,
                    &mut ms,
                );
            }
        }
        self.barrier.wait();
        let t1 = self.t0.elapsed();
        for colour in 0..3 {
            if self.by_colour[colour].is_empty() {
                continue; // the third colour exists only for an odd number of wrapping slabs
            }
            for k in share(me, nt, &self.work_2[colour]) {
                let s = self.by_colour[colour][k];
                let mut job = self.jobs[s].lock().unwrap_or_else(|e| e.into_inner());
                let (sh, rl) = &mut *job;
                self.slab(&kin, s, sh, rl);
            }
            self.barrier.wait();
        }
        let t2 = self.t0.elapsed();
        let mut moved = false;
        for c in share_equal(me, nt, if self.kicks > 0 { n_chunks } else { 0 }) {
            moved |= self.verlet(c * CHUNK, ((c + 1) * CHUNK).min(n));
        }
        (t1, t2, moved, load, ms.hits)
    }

    /// 1. body and walls of particle i (its wall contacts' elements `elements` and springs
    ///    `shears`, `rolls`; `load`: this thread's sum of the forces on each wall)
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn body_and_walls(
        &self,
        kin: &Kinematics,
        i: usize,
        elements: &[ElementId],
        shears: &mut [V3],
        rolls: &mut [V3],
        load: &mut [V3],
        ms: &mut MeshScratch,
    ) {
        let (env, law, roll, mats, dt) =
            (self.env, self.law, self.roll, self.env.mats, self.env.dt);
        let mut f = env.gravity * kin.mass[i];
        if let Some(e) = self.ext {
            f += e[i];
        }
        let mut t = V3::zeros();
        if let Some(e) = self.ext_t {
            t += e[i];
        }
        let mut k = 0;
        while k < elements.len() {
            let el = elements[k];
            let wall = &env.walls[el.wall as usize];
            if let Shape::Mesh(mesh) = &wall.shape {
                // the slots of one mesh wall are consecutive (elements ascending): together
                let mut end = k + 1;
                while end < elements.len() && elements[end].wall == el.wall {
                    end += 1;
                }
                let rl: &mut [V3] = if R::HISTORY && !rolls.is_empty() {
                    &mut rolls[k..end]
                } else {
                    &mut []
                };
                mesh_slots(
                    law,
                    roll,
                    mats,
                    dt,
                    el.wall,
                    wall,
                    mesh,
                    kin,
                    i,
                    &elements[k..end],
                    &mut shears[k..end],
                    rl,
                    ms,
                    (&mut f, &mut t, &mut load[el.wall as usize]),
                );
                k = end;
                continue;
            }
            match wall_geometry(
                wall,
                el.element,
                &kin.x[i],
                &kin.v[i],
                &kin.w[i],
                kin.radius[i],
                kin.mass[i],
            ) {
                None => {
                    shears[k] = V3::zeros();
                    if R::HISTORY && !rolls.is_empty() {
                        rolls[k] = V3::zeros();
                    }
                }
                Some((c, arm)) => {
                    let pm = mats.pair(kin.material[i] as usize, wall.material as usize);
                    rotate_into_plane(&mut shears[k], &c.n);
                    let mut scratch = V3::zeros();
                    let rl = if R::HISTORY && !rolls.is_empty() {
                        &mut rolls[k]
                    } else {
                        &mut scratch
                    };
                    let pf = pair_force(law, roll, pm, &c, arm, 0.0, &mut shears[k], rl, dt);
                    f += pf.f;
                    t += pf.t_i;
                    load[el.wall as usize] -= pf.f;
                }
            }
            k += 1;
        }
        self.ft.set(i, f, t);
    }

    /// 2. the pairs of slab s (their springs `sh`, `rl`)
    #[inline(always)]
    fn slab(&self, kin: &Kinematics, s: usize, sh: &mut [V3], rl: &mut [V3]) {
        let (law, roll, mats, dom, dt) = (
            self.law,
            self.roll,
            self.env.mats,
            self.env.dom,
            self.env.dt,
        );
        let (first, pairs, slabs, ft) = (self.first, self.pairs, self.slabs, self.ft);
        let (a, b) = (slabs[s] as usize, slabs[s + 1] as usize);
        let base = first[a] as usize;
        // the list was checked at its build (`check_slabs`: every j < n, the slabs within n)
        // and every array of `kin` holds the n particles: the unchecked geometry is in bounds
        let np = kin.len();
        assert!(b <= np, "slab {s} ends at {b} of {np} particles");
        let mut scratch = V3::zeros();
        for i in a..b {
            let mut fi = V3::zeros();
            let mut ti = V3::zeros();
            let (k0, k1) = (first[i] as usize, first[i + 1] as usize);
            let sh_i = &mut sh[k0 - base..k1 - base];
            let rl_i: &mut [V3] = if R::HISTORY {
                &mut rl[k0 - base..k1 - base]
            } else {
                &mut []
            };
            for (q, pr) in pairs[k0..k1].iter().enumerate() {
                let j = pr[1] as usize;
                assert!(j < np);
                // Safety: i < b <= np (asserted above), j < np (just asserted; one compare)
                match unsafe { pair_geometry_unchecked(kin, dom, i, j) } {
                    None => {
                        // apart: the contact and its history end (written only if set)
                        if sh_i[q] != V3::zeros() {
                            sh_i[q] = V3::zeros();
                        }
                        if R::HISTORY && rl_i[q] != V3::zeros() {
                            rl_i[q] = V3::zeros();
                        }
                    }
                    Some((c, arm_i, arm_j)) => {
                        let pm = match self.single_pm {
                            Some(pm) => pm,
                            None => mats.pair(kin.material[i] as usize, kin.material[j] as usize),
                        };
                        // rotate the shear spring into the current tangent plane
                        let shear = &mut sh_i[q];
                        rotate_into_plane(shear, &c.n);
                        let r = if R::HISTORY {
                            &mut rl_i[q]
                        } else {
                            &mut scratch
                        };
                        let pf = pair_force(law, roll, pm, &c, arm_i, arm_j, shear, r, dt);
                        fi += pf.f;
                        ti += pf.t_i;
                        ft.add(j, -pf.f, pf.t_j);
                    }
                }
            }
            ft.add(i, fi, ti);
        }
    }

    /// 3. the kicks and drift of particles lo..hi (after every force is complete); whether one
    ///    of them moved more than half the skin since the last build
    #[inline(always)]
    fn verlet(&self, lo: usize, hi: usize) -> bool {
        let (kicks, drift, lim2, drag) = (self.kicks, self.drift, self.lim2, self.drag);
        let (x0, inv_mass, inv_inertia) = (self.x0, self.inv_mass, self.inv_inertia);
        let have_x0 = x0.len() == self.n;
        let zero = V3::zeros();
        // Safety: steps 1 and 2 (the only readers of x, v, w and writers of f, t) are closed by
        // a barrier, and the chunk lo..hi is claimed by this thread alone.
        let (x, v, w) = unsafe {
            (
                self.xs.chunk_mut(lo, hi),
                self.vs.chunk_mut(lo, hi),
                self.ws.chunk_mut(lo, hi),
            )
        };
        let (f, t) = unsafe { self.ft.all() };
        // Safety: as x, v, w: the chunk is this thread's alone in step 3.
        let imp = if drag.is_some() {
            unsafe { self.impulses.chunk_mut(lo, hi) }
        } else {
            &mut []
        };
        let h = 0.5 * self.env.dt;
        let mut far = drift && !have_x0;
        // the particle loop, written once, instantiated with and without drag impulses (so
        // that the loop without drag carries no impulse bookkeeping)
        macro_rules! particles {
            (|$k:ident| $impulse:expr) => {
                for $k in 0..hi - lo {
                    let i = lo + $k;
                    let r0 = if have_x0 { &x0[i] } else { &zero };
                    let d2 = verlet_one(
                        &mut x[$k],
                        &mut v[$k],
                        &mut w[$k],
                        &f[i],
                        &t[i],
                        inv_mass[i],
                        inv_inertia[i],
                        h,
                        drag,
                        i,
                        $impulse,
                        kicks,
                        drift,
                        r0,
                    );
                    // a non-finite position fails the comparison too: the build's guards see it
                    far |= drift && have_x0 && !(d2 <= lim2);
                }
            };
        }
        if drag.is_some() {
            particles!(|k| imp.get_mut(k));
        } else {
            particles!(|k| None);
        }
        far
    }
}

/// An array the team's steps share: read by every thread in one step, written chunk by chunk
/// in a later one (a barrier between). Holds the exclusive borrow for the whole evaluation.
struct Shared<'a, T>(*mut T, usize, std::marker::PhantomData<&'a mut [T]>);
// Safety: see `all` and `chunk_mut`.
unsafe impl<T: Send> Send for Shared<'_, T> {}
unsafe impl<T: Send + Sync> Sync for Shared<'_, T> {}

impl<'a, T> Shared<'a, T> {
    fn new(v: &'a mut [T]) -> Self {
        Shared(v.as_mut_ptr(), v.len(), std::marker::PhantomData)
    }

    /// The whole array. Safety: no thread writes it while the slice is in use.
    unsafe fn all(&self) -> &[T] {
        unsafe { std::slice::from_raw_parts(self.0, self.1) }
    }

    /// Elements lo..hi. Safety: no other thread reads or writes them while the slice is in use.
    #[allow(clippy::mut_from_ref)]
    unsafe fn chunk_mut(&self, lo: usize, hi: usize) -> &mut [T] {
        assert!(lo <= hi && hi <= self.1);
        unsafe { std::slice::from_raw_parts_mut(self.0.add(lo), hi - lo) }
    }
}

/// The force and torque arrays shared by the slabs of one colour in the contact loop.
#[derive(Clone, Copy)]
struct ForceTorque(*mut V3, *mut V3, usize);
// Safety: see `add`.
unsafe impl Send for ForceTorque {}
unsafe impl Sync for ForceTorque {}

impl ForceTorque {
    /// Sets particle i's force and torque (step 1 of `all_forces`).
    #[inline(always)]
    fn set(&self, i: usize, f: V3, t: V3) {
        assert!(i < self.2);
        // Safety: i is in bounds (checked); each particle belongs to one chunk, each chunk is
        // claimed by one thread, and the barrier after step 1 orders it before step 2's adds.
        unsafe {
            *self.0.add(i) = f;
            *self.1.add(i) = t;
        }
    }

    /// Both arrays whole. Safety: no thread writes them while the slices are in use.
    unsafe fn all(&self) -> (&[V3], &[V3]) {
        unsafe {
            (
                std::slice::from_raw_parts(self.0, self.2),
                std::slice::from_raw_parts(self.1, self.2),
            )
        }
    }

    #[inline(always)]
    fn add(&self, i: usize, f: V3, t: V3) {
        assert!(i < self.2);
        // Safety: i is in bounds (checked). Slab s writes only particles of slabs s and s + 1
        // (or 0 after the last, when wrapping): `NeighbourList::check_slabs` verified this at
        // the build, and slabs of one colour never share such a particle, so no element is
        // written by two threads, and nothing else reads the arrays during the loop.
        unsafe {
            *self.0.add(i) += f;
            *self.1.add(i) += t;
        }
    }
}

/// Contact of one particle with one wall (the wall is body j: infinite radius and mass).
#[inline(always)]
pub fn wall_geometry(
    wall: &Wall,
    element: u32,
    x: &V3,
    v: &V3,
    w: &V3,
    r: f64,
    m: f64,
) -> Option<(ContactInput, f64)> {
    let wc = wall.element_contact(element, x, r)?;
    let arm = r - wc.overlap;
    let cp = x - wc.n * arm;
    let v_rel = v - w.cross(&wc.n) * arm - wall.surface_velocity(&cp);
    Some((
        ContactInput {
            n: wc.n,
            overlap: wc.overlap,
            r_eff: r,
            m_eff: m,
            v_rel,
            w_rel: w - wall.omega,
        },
        arm,
    ))
}

mod mesh;
use mesh::{mesh_slots, MeshScratch};
