//! Interrupts: SIGINT and SIGTERM ask a run to stop cleanly instead of killing it.
//!
//! The handler only stores the signal number (async-signal-safe); the run loops poll
//! [`requested`] between steps, finish the step, write what they must (restart, summary,
//! the partner's stop message in a coupled run) and exit non-zero. A second signal of the
//! same kind while the first is pending ends the process at once, so a stuck shutdown can
//! still be interrupted.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

static PENDING: OnceLock<Arc<AtomicUsize>> = OnceLock::new();

/// Installs the SIGINT and SIGTERM handlers (once; later calls do nothing).
pub fn install() -> anyhow::Result<()> {
    if PENDING.get().is_some() {
        return Ok(());
    }
    let pending = Arc::new(AtomicUsize::new(0));
    let armed = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // handlers run in registration order: the shutdown test sees `armed` as the previous
        // signal left it, so only a second signal ends the process (exit 128 + signal)
        signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&armed))?;
        signal_hook::flag::register(sig, Arc::clone(&armed))?;
        signal_hook::flag::register_usize(sig, Arc::clone(&pending), sig as usize)?;
    }
    let _ = PENDING.set(pending);
    Ok(())
}

/// The signal number asking the run to stop, if one arrived since [`install`].
pub fn requested() -> Option<i32> {
    let v = PENDING.get()?.load(Ordering::Relaxed);
    (v != 0).then_some(v as i32)
}

/// A signal's conventional name, for messages ("SIGINT").
pub fn name(sig: i32) -> &'static str {
    match sig {
        signal_hook::consts::SIGINT => "SIGINT",
        signal_hook::consts::SIGTERM => "SIGTERM",
        _ => "signal",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_signal_is_recorded_not_fatal() {
        install().unwrap();
        assert_eq!(requested(), None);
        signal_hook::low_level::raise(signal_hook::consts::SIGTERM).unwrap();
        assert_eq!(requested(), Some(signal_hook::consts::SIGTERM));
        assert_eq!(name(requested().unwrap()), "SIGTERM");
    }
}
