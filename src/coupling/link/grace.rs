//! Saying at once what a stop signal will do, and warning when mpirun will not wait for it.
//!
//! A coupled run stops cleanly only at an exchange (both sides then hold the state of one
//! time): a SIGINT or SIGTERM makes the DEM finish the interval it is in, write its restart
//! and tell OpenFOAM. mpirun, given a SIGINT or SIGTERM itself, forwards SIGTERM to every
//! process and kills them `odls_base_sigkill_timeout` seconds later (Open MPI's default 1 s;
//! mpirun exports a value set with `--mca` to its processes as
//! OMPI_MCA_odls_base_sigkill_timeout). An interval that takes longer than that grace is cut
//! by the kill: no restart, no summary. That cannot be prevented from inside the job, so it
//! is said, early and at the signal:
//! - once, when an interval first takes longer than the grace: how to stop the run cleanly
//!   (signal the DEM itself, or launch mpirun with a longer grace);
//! - at the signal (a watcher thread, since the run is inside the interval): which signal,
//!   the time of the exchange it stops at and the interval's wall time, and whether mpirun's
//!   grace is shorter.
//!
//! May import: the signals module.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// What the watcher reports: the next exchange's time and the last interval's wall time,
/// as f64 bits (written by the run loop, read by the watcher).
#[derive(Debug, Default)]
pub struct StopNotice {
    next_time: AtomicU64,
    interval_wall: AtomicU64,
    warned: std::sync::atomic::AtomicBool,
    grace: Option<f64>,
}

/// mpirun's grace [s] between the SIGTERM it forwards and its SIGKILL, when this process runs
/// under mpirun (OMPI_COMM_WORLD_SIZE set); from the variable `var` (the MCA parameter as
/// mpirun exports it), else Open MPI's default 1 s.
pub fn mpirun_grace(under_mpirun: bool, var: Option<&str>) -> Option<f64> {
    if !under_mpirun {
        return None;
    }
    Some(
        var.and_then(|v| v.trim().parse::<f64>().ok())
            .filter(|g| g.is_finite() && *g >= 0.0)
            .unwrap_or(1.0),
    )
}

impl StopNotice {
    /// Starts the watcher thread (it prints once, at the first signal, then ends).
    pub fn start() -> Arc<StopNotice> {
        let grace = mpirun_grace(
            std::env::var_os("OMPI_COMM_WORLD_SIZE").is_some(),
            std::env::var("OMPI_MCA_odls_base_sigkill_timeout")
                .ok()
                .as_deref(),
        );
        let notice = Arc::new(StopNotice {
            grace,
            ..Default::default()
        });
        let n = Arc::clone(&notice);
        std::thread::spawn(move || loop {
            if let Some(sig) = crate::signals::requested() {
                eprintln!("{}", n.at_signal(sig, std::process::id()));
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        });
        notice
    }

    /// The run loop, before it advances: the exchange the run now heads for [s] (a signal
    /// from now on, in the advance or in the next wait for OpenFOAM, stops it there).
    pub fn heading_for(&self, next_time: f64) {
        self.next_time.store(next_time.to_bits(), Ordering::Relaxed);
    }

    /// The run loop, after an interval: its wall time [s]; prints the one-time warning when
    /// the interval outlasts mpirun's grace.
    pub fn interval(&self, wall: f64) {
        self.interval_wall.store(wall.to_bits(), Ordering::Relaxed);
        if let Some(g) = self.grace {
            if wall > g && !self.warned.swap(true, Ordering::Relaxed) {
                eprintln!("{}", Self::slow_interval(wall, g, std::process::id()));
            }
        }
    }

    /// The one-time warning of an interval longer than mpirun's grace.
    pub fn slow_interval(wall: f64, grace: f64, pid: u32) -> String {
        format!(
            "\ncoupled: note: an exchange interval takes {wall:.2} s of wall time, longer than \
             the {grace} s mpirun waits after forwarding a SIGINT or SIGTERM given to it before \
             it kills the job (odls_base_sigkill_timeout): Ctrl-C to mpirun would end the run \
             without its stop restart. To stop cleanly, signal the DEM itself (kill -INT {pid}), \
             or launch with `mpirun --mca odls_base_sigkill_timeout {}` (seconds, above the \
             interval's wall time)",
            (4.0 * wall).ceil().max(10.0)
        )
    }

    /// The message at a signal.
    fn at_signal(&self, sig: i32, pid: u32) -> String {
        let t = f64::from_bits(self.next_time.load(Ordering::Relaxed));
        let w = f64::from_bits(self.interval_wall.load(Ordering::Relaxed));
        let mut m = format!(
            "\ncoupled: got {} (DEM pid {pid}): stopping at the next exchange, t = {t:.6e} s \
             (an interval took {w:.2} s of wall time), where the DEM writes its restart and \
             tells OpenFOAM",
            crate::signals::name(sig)
        );
        if let Some(g) = self.grace.filter(|g| w > *g) {
            m += &format!(
                "; if the signal came through mpirun, it kills the job {g} s after forwarding \
                 it (odls_base_sigkill_timeout), before that exchange: the newest restart is \
                 then the last one written"
            );
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grace_is_the_mca_value_else_one_second_under_mpirun_only() {
        assert_eq!(mpirun_grace(false, Some("30")), None);
        assert_eq!(mpirun_grace(true, None), Some(1.0));
        assert_eq!(mpirun_grace(true, Some("30")), Some(30.0));
        assert_eq!(mpirun_grace(true, Some("soon")), Some(1.0));
    }

    #[test]
    fn the_signal_message_names_the_exchange_and_the_grace_when_it_is_short() {
        let n = StopNotice {
            grace: Some(1.0),
            ..Default::default()
        };
        n.warned.store(true, Ordering::Relaxed);
        n.heading_for(2.5e-3);
        n.interval(0.2);
        let quick = n.at_signal(15, 7);
        assert!(quick.contains("got SIGTERM (DEM pid 7)") && quick.contains("t = 2.500000e-3 s"));
        assert!(!quick.contains("odls_base_sigkill_timeout"), "{quick}");
        n.interval(3.0);
        let slow = n.at_signal(2, 7);
        assert!(
            slow.contains("got SIGINT") && slow.contains("kills the job 1 s"),
            "{slow}"
        );
        let w = StopNotice::slow_interval(3.0, 1.0, 7);
        assert!(
            w.contains("kill -INT 7") && w.contains("--mca odls_base_sigkill_timeout 12"),
            "{w}"
        );
    }
}
