//! The threads of a force evaluation as one team: every thread of the pool runs the same
//! sequence of phases (body and walls, each slab colour, the Verlet kicks), each doing its fixed
//! share of the work items, with a spinning barrier between phases.
//!
//! Why not one rayon parallel loop per phase: a phase lasts a few hundred microseconds, and a
//! rayon worker that finds no work for a few tens of microseconds goes to sleep; waking it
//! costs tens of microseconds more on a virtual machine (measured on the 20,480-sphere bed, 2
//! threads: about 60 us lost at the end of every phase, 2.5 s of 17 s of contacts). A thread of
//! the team waits at the barrier by spinning (then yielding, so an oversubscribed machine still
//! makes progress) and never sleeps between the phases of one evaluation. Fixed shares rather
//! than work stealing keep each thread on the same particles (in its core's cache).
//!
//! Also here: the instruction set the threads' work runs in (`kernel_isa`: AVX2 + FMA where
//! the CPU has both, else the baseline; `FOAMDEM_ISA=generic` forces the baseline).

use std::sync::atomic::{AtomicBool, AtomicU8, AtomicUsize, Ordering};

/// A reusable barrier for the `n` threads of a team: spins, then yields, never sleeps.
pub struct SpinBarrier {
    n: usize,
    arrived: AtomicUsize,
    generation: AtomicUsize,
    poisoned: AtomicBool,
}

/// Spins (about 30 us here) before a wait starts yielding the core: longer than a phase's usual
/// imbalance, short enough that threads sharing one core (a bound process) hand it over soon.
const SPINS_BEFORE_YIELD: u32 = 1 << 9;

impl SpinBarrier {
    pub fn new(n: usize) -> SpinBarrier {
        SpinBarrier {
            n: n.max(1),
            arrived: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            poisoned: AtomicBool::new(false),
        }
    }

    /// Waits until all `n` threads have arrived. Everything a thread wrote before its wait is
    /// visible to every thread after theirs (the last arrival acquires all arrivals and
    /// releases the new generation). Panics if another thread of the team panicked.
    pub fn wait(&self) {
        let gen = self.generation.load(Ordering::Acquire);
        if self.arrived.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.arrived.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::AcqRel);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == gen {
            if self.poisoned.load(Ordering::Relaxed) {
                panic!("another thread of the force evaluation panicked");
            }
            if spins < SPINS_BEFORE_YIELD {
                std::hint::spin_loop();
                spins += 1;
            } else {
                std::thread::yield_now();
            }
        }
    }

    /// A guard to hold while a thread works between barriers: if the thread panics, the guard
    /// poisons the barrier so the others stop waiting for it (instead of spinning forever).
    pub fn guard(&self) -> PoisonOnPanic<'_> {
        PoisonOnPanic(self)
    }
}

pub struct PoisonOnPanic<'a>(&'a SpinBarrier);

impl Drop for PoisonOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.poisoned.store(true, Ordering::Relaxed);
        }
    }
}

/// The instruction set the team's per-thread work runs in (`forces::Team::run`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// The target's baseline (x86-64: SSE2).
    Generic,
    /// AVX2 and FMA: VEX three-operand instructions (about 10 % fewer instructions in the
    /// contact loop). No result changes: Rust contracts no a * b + c into an FMA by itself.
    Avx2Fma,
}

/// The ISA of the team's work, chosen once per process at its first force evaluation: AVX2 +
/// FMA where the CPU has both, unless the environment sets `FOAMDEM_ISA=generic` (for A/B
/// runs) or `force_kernel_isa` chose first.
pub fn kernel_isa() -> Isa {
    match KERNEL_ISA.load(Ordering::Relaxed) {
        1 => Isa::Generic,
        2 => Isa::Avx2Fma,
        _ => {
            let isa = if std::env::var("FOAMDEM_ISA").is_ok_and(|v| v == "generic") {
                Isa::Generic
            } else {
                detected_isa()
            };
            force_kernel_isa(isa);
            isa
        }
    }
}

/// Sets the ISA of every later force evaluation (the test comparing the two paths' bits);
/// an ISA the CPU lacks falls back to `Generic`. Returns the ISA set.
pub fn force_kernel_isa(isa: Isa) -> Isa {
    let isa = if isa == Isa::Avx2Fma && detected_isa() != Isa::Avx2Fma {
        Isa::Generic
    } else {
        isa
    };
    let code = match isa {
        Isa::Generic => 1,
        Isa::Avx2Fma => 2,
    };
    KERNEL_ISA.store(code, Ordering::Relaxed);
    isa
}

/// 0: not chosen yet; 1: generic; 2: AVX2 + FMA.
static KERNEL_ISA: AtomicU8 = AtomicU8::new(0);

/// What the CPU offers, without the environment's override.
pub fn detected_isa() -> Isa {
    #[cfg(target_arch = "x86_64")]
    if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
        return Isa::Avx2Fma;
    }
    Isa::Generic
}

/// Thread `me` of `nt`'s share of units 0..m whose cumulative work is `prefix` (prefix[0] = 0,
/// prefix[m] = total, non-decreasing): contiguous ranges, cut where the cumulative work crosses
/// k/nt of the total. Contiguous and the same every step, so that a thread works on the same
/// particles in every step of an evaluation and from one evaluation to the next (they stay in
/// its core's cache); which thread does a unit never changes the result.
pub fn share(me: usize, nt: usize, prefix: &[u64]) -> std::ops::Range<usize> {
    let m = prefix.len().saturating_sub(1);
    let total = prefix.last().copied().unwrap_or(0);
    let cut = |k: usize| -> usize {
        if k == 0 {
            return 0;
        }
        if k >= nt {
            return m;
        }
        let target = (total as u128 * k as u128).div_ceil(nt as u128) as u64;
        // the first unit boundary at or past the target
        prefix.partition_point(|&w| w < target).min(m)
    };
    cut(me)..cut(me + 1)
}

/// `share` for m units of equal work.
pub fn share_equal(me: usize, nt: usize, m: usize) -> std::ops::Range<usize> {
    (me * m / nt)..((me + 1) * m / nt)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU64;

    /// Every thread sees every write of the phase before: each phase sums what all threads
    /// wrote in the last one; and the shares of a phase cover every unit exactly once.
    #[test]
    fn phases_see_all_writes_and_shares_are_exclusive() {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        let barrier = SpinBarrier::new(3);
        let slots: Vec<AtomicU64> = (0..3).map(|_| AtomicU64::new(0)).collect();
        let phases = 200usize;
        let claimed: Vec<AtomicUsize> = (0..phases * 50).map(|_| AtomicUsize::new(0)).collect();
        // uneven work per unit, different every phase
        let prefix: Vec<Vec<u64>> = (0..phases)
            .map(|ph| {
                let mut p = vec![0u64];
                for k in 0..50u64 {
                    p.push(p[k as usize] + (k * 7 + ph as u64) % 13);
                }
                p
            })
            .collect();
        let bad = AtomicUsize::new(0);
        pool.install(|| {
            rayon::broadcast(|ctx| {
                let _g = barrier.guard();
                let me = ctx.index();
                for ph in 0..phases {
                    slots[me].store((ph as u64 + 1) * (me as u64 + 1), Ordering::Relaxed);
                    for k in share(me, 3, &prefix[ph]) {
                        claimed[ph * 50 + k].fetch_add(1, Ordering::Relaxed);
                    }
                    barrier.wait();
                    let sum: u64 = slots.iter().map(|s| s.load(Ordering::Relaxed)).sum();
                    if sum != (ph as u64 + 1) * 6 {
                        bad.fetch_add(1, Ordering::Relaxed);
                    }
                    barrier.wait();
                }
            })
        });
        assert_eq!(bad.load(Ordering::Relaxed), 0);
        assert!(claimed.iter().all(|c| c.load(Ordering::Relaxed) == 1));
    }

    /// The weighted shares: contiguous, covering, and no share more than one unit's work above
    /// an equal split.
    #[test]
    fn weighted_shares_cover_and_balance() {
        let w: Vec<u64> = (0..31)
            .map(|k| {
                if k == 0 || k == 30 {
                    0
                } else {
                    3000 + (k * 37 % 500)
                }
            })
            .collect();
        let mut prefix = vec![0u64];
        for x in &w {
            prefix.push(prefix.last().unwrap() + x);
        }
        let total = *prefix.last().unwrap();
        for nt in 1..=5 {
            let mut next = 0;
            for me in 0..nt {
                let r = share(me, nt, &prefix);
                assert_eq!(r.start, next);
                next = r.end;
                let load = prefix[r.end] - prefix[r.start];
                assert!(
                    load <= total / nt as u64 + 3500,
                    "nt {nt} thread {me}: {load} of {total}"
                );
            }
            assert_eq!(next, 31);
        }
        assert_eq!(share(0, 2, &[0]), 0..0);
        assert_eq!(share_equal(1, 2, 5), 2..5);
    }
}
