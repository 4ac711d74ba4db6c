//! Particle-wall contacts as a list, like the pair list: at each neighbour build, every
//! (particle, wall element) pair that may touch before the next build (the element within
//! r + skin of the centre: a particle moves less than skin/2 in between; every element of a
//! moving wall), each with its tangential spring and, with a rolling law that keeps history,
//! its rolling spring. A particle holds any number of wall contacts (a mesh gives one element
//! per triangle). Histories are carried across builds by key (particle, element): the build's
//! permutation names each particle's old index, and its old contacts are looked up by element.

use super::{ElementId, Wall, V3};
use rayon::prelude::*;

/// The candidate wall contacts of every particle with their springs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WallContacts {
    /// Contacts of particle i: `first[i]..first[i+1]`, in increasing element order.
    pub first: Vec<u32>,
    /// The wall element of each contact.
    pub element: Vec<ElementId>,
    /// Tangential springs, one per contact.
    pub shear: Vec<V3>,
    /// Rolling springs, one per contact (empty unless the rolling law keeps history).
    pub roll: Vec<V3>,
    pub roll_on: bool,
}

/// Particles per task of the parallel rebuild.
const CHUNK: usize = 2048;

impl WallContacts {
    pub fn new(roll_on: bool) -> WallContacts {
        WallContacts {
            roll_on,
            ..Default::default()
        }
    }

    /// Number of listed contacts.
    pub fn len(&self) -> usize {
        self.element.len()
    }

    pub fn is_empty(&self) -> bool {
        self.element.is_empty()
    }

    /// Contacts of particle i (a range into `element`, `shear`, `roll`).
    pub fn of(&self, i: usize) -> std::ops::Range<usize> {
        self.first[i] as usize..self.first[i + 1] as usize
    }

    /// Relists the candidates at positions `x` (those of the neighbour build) and carries each
    /// listed contact's springs by (particle, element): `order[k]` is new particle k's index in
    /// the current list (`None`: the same order). A contact no longer listed loses its history.
    pub fn rebuild(
        &mut self,
        order: Option<&[u32]>,
        x: &[V3],
        radius: &[f64],
        walls: &[Wall],
        skin: f64,
    ) {
        let n = x.len();
        if walls.is_empty() {
            *self = WallContacts {
                first: vec![0; n + 1],
                roll_on: self.roll_on,
                ..Default::default()
            };
            return;
        }
        let old = std::mem::take(self);
        let roll_on = old.roll_on;
        let have_old = old.first.len() >= 2;
        let per_chunk: Vec<(Vec<u32>, Vec<ElementId>, Vec<V3>, Vec<V3>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (lo, hi) = (c * CHUNK, ((c + 1) * CHUNK).min(n));
                let mut counts = Vec::with_capacity(hi - lo);
                let (mut el, mut sh, mut rl) = (Vec::new(), Vec::new(), Vec::new());
                let mut cand = Vec::new();
                for i in lo..hi {
                    cand.clear();
                    for (k, w) in walls.iter().enumerate() {
                        w.candidates(k as u32, &x[i], radius[i] + skin, &mut cand);
                    }
                    let o = order.map_or(i, |o| o[i] as usize);
                    let prev = if have_old && o + 1 < old.first.len() {
                        old.first[o] as usize..old.first[o + 1] as usize
                    } else {
                        0..0
                    };
                    for e in &cand {
                        let hit = prev.clone().find(|&k| old.element[k] == *e);
                        el.push(*e);
                        sh.push(hit.map_or(V3::zeros(), |k| old.shear[k]));
                        if roll_on {
                            rl.push(hit.map_or(V3::zeros(), |k| old.roll[k]));
                        }
                    }
                    counts.push(cand.len() as u32);
                }
                (counts, el, sh, rl)
            })
            .collect();
        let total: usize = per_chunk.iter().map(|c| c.1.len()).sum();
        let mut new = WallContacts {
            first: Vec::with_capacity(n + 1),
            element: Vec::with_capacity(total),
            shear: Vec::with_capacity(total),
            roll: Vec::with_capacity(if roll_on { total } else { 0 }),
            roll_on,
        };
        new.first.push(0);
        for (counts, el, sh, rl) in per_chunk {
            for c in counts {
                let last = *new.first.last().unwrap();
                new.first.push(last + c);
            }
            new.element.extend_from_slice(&el);
            new.shear.extend_from_slice(&sh);
            new.roll.extend_from_slice(&rl);
        }
        *self = new;
    }

    /// Reorders the lists with the particles: new particle k is old particle `order[k]`.
    pub fn permute(&mut self, order: &[u32]) {
        let mut new = WallContacts {
            first: vec![0],
            roll_on: self.roll_on,
            ..Default::default()
        };
        for &o in order {
            let r = self.of(o as usize);
            new.element.extend_from_slice(&self.element[r.clone()]);
            new.shear.extend_from_slice(&self.shear[r.clone()]);
            if self.roll_on {
                new.roll.extend_from_slice(&self.roll[r]);
            }
            new.first.push(new.element.len() as u32);
        }
        *self = new;
    }

    /// Checks the list against `n` particles and `walls` (restart files).
    pub fn check(&self, n: usize, walls: &[Wall]) -> anyhow::Result<()> {
        let m = self.element.len();
        let ok = self.first.len() == n + 1
            && self.first.first() == Some(&0)
            && self.first.windows(2).all(|w| w[0] <= w[1])
            && self.first.last().map(|&l| l as usize) == Some(m)
            && self.shear.len() == m
            && self.roll.len() == if self.roll_on { m } else { 0 }
            && self.element.iter().all(|e| (e.wall as usize) < walls.len());
        if !ok {
            anyhow::bail!(
                "wall contact list: {} offsets, {m} contacts, {} walls: inconsistent with {n} particles",
                self.first.len(),
                walls.len()
            );
        }
        Ok(())
    }
}
