//! Waiting on the other side without hanging: the link's time limits (couplingProperties
//! `linkStartTimeout`, `linkTimeout`, FOAMDEM_LINK_TIMEOUT), polling with naps instead of
//! blocking MPI calls (which spin a core and never give up), and the watchdog for what cannot
//! be polled (MPI_Init, the world handshake's collectives).
//!
//! May import: mpi, the coupling's OpenFOAM dictionary reader.

use super::*;

/// How long the DEM waits for OpenFOAM before it gives up and aborts the job.
///
/// `constant/couplingProperties` may set `linkStartTimeout` (s, default 300: MPI start-up,
/// the handshake, OpenFOAM reading its mesh and the first two exchanges) and `linkTimeout`
/// (s, default 60: every later wait, raised to 10 times the longest wait seen so far, so a
/// slow but steady run is never cut). The environment variable FOAMDEM_LINK_TIMEOUT (s)
/// replaces both (tests, quick diagnosis). OpenFOAM's function object reads the same entries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkTimeouts {
    /// Limit of the waits up to and including the second exchange.
    pub start: Duration,
    /// Floor of the limit of every later wait.
    pub exchange: Duration,
    /// Where the values came from, for the messages.
    pub source: &'static str,
}

impl Default for LinkTimeouts {
    fn default() -> Self {
        LinkTimeouts {
            start: Duration::from_secs(300),
            exchange: Duration::from_secs(60),
            source: "defaults linkStartTimeout 300 s, linkTimeout 60 s",
        }
    }
}

/// Ratio of a wait's limit to the longest wait seen (after the start).
const PACE_FACTOR: f64 = 10.0;

impl LinkTimeouts {
    /// The case's timeouts: FOAMDEM_LINK_TIMEOUT, else constant/couplingProperties, else
    /// the defaults.
    pub fn from_case(case_dir: &Path) -> Result<LinkTimeouts> {
        let path = case_dir.join("constant").join("couplingProperties");
        let env = std::env::var("FOAMDEM_LINK_TIMEOUT").ok();
        let text = std::fs::read_to_string(&path).ok();
        Self::parse(env.as_deref(), text.as_deref(), &path)
    }

    /// [`LinkTimeouts::from_case`] from the variable's value and the dictionary's text.
    pub(super) fn parse(
        env: Option<&str>,
        text: Option<&str>,
        path: &Path,
    ) -> Result<LinkTimeouts> {
        let seconds = |v: &str| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|s| *s > 0.0 && s.is_finite())
        };
        if let Some(v) = env {
            let d = Duration::from_secs_f64(seconds(v).ok_or_else(|| {
                anyhow!("FOAMDEM_LINK_TIMEOUT={v}: expected a positive number of seconds")
            })?);
            return Ok(LinkTimeouts {
                start: d,
                exchange: d,
                source: "FOAMDEM_LINK_TIMEOUT",
            });
        }
        let mut t = LinkTimeouts::default();
        let Some(text) = text else {
            return Ok(t);
        };
        for (key, slot) in [
            ("linkStartTimeout", &mut t.start),
            ("linkTimeout", &mut t.exchange),
        ] {
            if let Some(v) = crate::coupling::smoothing::dict_entry(text, key) {
                let s = seconds(&v).ok_or_else(|| {
                    anyhow!(
                        "{}: {key} {v}: expected a positive number of seconds",
                        path.display()
                    )
                })?;
                *slot = Duration::from_secs_f64(s);
                t.source = "constant/couplingProperties linkStartTimeout, linkTimeout";
            }
        }
        Ok(t)
    }
}

/// The limit of each wait: the start limit for the first exchanges, then the larger of the
/// floor and PACE_FACTOR times the longest wait seen.
#[derive(Debug, Clone)]
pub(super) struct Pace {
    pub(super) timeouts: LinkTimeouts,
    pub(super) exchanges: u64,
    longest: Duration,
}

impl Pace {
    pub(super) fn new(timeouts: LinkTimeouts) -> Self {
        Pace {
            timeouts,
            exchanges: 0,
            longest: Duration::ZERO,
        }
    }

    pub(super) fn limit(&self) -> Duration {
        if self.exchanges < 2 {
            self.timeouts.start
        } else {
            self.timeouts
                .exchange
                .max(self.longest.mul_f64(PACE_FACTOR))
        }
    }

    pub(super) fn waited(&mut self, d: Duration) {
        if self.exchanges >= 2 {
            self.longest = self.longest.max(d);
        }
    }
}

/// Waits for a nonblocking request without spinning a core (MPI_Test, then naps growing
/// from 50 us to 2 ms: at most ~2 ms latency added to a wait already longer than ~40 ms).
/// Past `limit` it prints `what` (given the time waited) and aborts the whole job: a partner
/// frozen or deadlocked would otherwise hold this process forever, and the request's buffer
/// must not be freed while MPI may still write it.
pub(super) fn poll(
    req: &mut ffi::MPI_Request,
    limit: Duration,
    what: &dyn Fn(Duration) -> String,
) -> ffi::MPI_Status {
    let t0 = Instant::now();
    let mut nap = Duration::from_micros(50);
    loop {
        let mut flag = 0;
        let mut st = std::mem::MaybeUninit::<ffi::MPI_Status>::zeroed();
        unsafe { ffi::MPI_Test(req, &mut flag, st.as_mut_ptr()) };
        if flag != 0 {
            return unsafe { st.assume_init() };
        }
        let waited = t0.elapsed();
        if waited > limit {
            eprintln!(
                "\nfoamdem: error (DEM side, pid {}): {}; aborting the job",
                std::process::id(),
                what(waited)
            );
            unsafe { ffi::MPI_Abort(ffi::RSMPI_COMM_WORLD, 4) };
            std::process::exit(4);
        }
        std::thread::sleep(nap);
        if waited > Duration::from_millis(10) {
            nap = (nap * 2).min(Duration::from_millis(2));
        }
    }
}

/// Elements MPI received, from a completed receive's status.
pub(super) fn count(st: &ffi::MPI_Status, datatype: ffi::MPI_Datatype) -> usize {
    let mut n = 0;
    unsafe { ffi::MPI_Get_count(st, datatype, &mut n) };
    n.max(0) as usize
}

/// Receives f64 values from `rank` of `comm` with `tag`, waiting politely (see [`poll`]).
pub(super) fn recv_f64(
    comm: &InterCommunicator,
    rank: usize,
    tag: i32,
    buf: &mut [f64],
    limit: Duration,
    what: &dyn Fn(Duration) -> String,
) -> usize {
    let mut req = unsafe { ffi::RSMPI_REQUEST_NULL };
    unsafe {
        ffi::MPI_Irecv(
            buf.as_mut_ptr() as *mut std::ffi::c_void,
            buf.len() as i32,
            ffi::RSMPI_DOUBLE,
            rank as i32,
            tag,
            comm.as_raw(),
            &mut req,
        )
    };
    let st = poll(&mut req, limit, what);
    count(&st, unsafe { ffi::RSMPI_DOUBLE })
}

/// Sends raw values to `rank` of `comm` with `tag`, waiting politely (see [`poll`]).
pub(super) fn send_raw<T>(
    comm: &InterCommunicator,
    rank: usize,
    tag: i32,
    buf: &[T],
    datatype: ffi::MPI_Datatype,
    limit: Duration,
    what: &dyn Fn(Duration) -> String,
) {
    let mut req = unsafe { ffi::RSMPI_REQUEST_NULL };
    unsafe {
        ffi::MPI_Isend(
            buf.as_ptr() as *const std::ffi::c_void,
            buf.len() as i32,
            datatype,
            rank as i32,
            tag,
            comm.as_raw(),
            &mut req,
        )
    };
    poll(&mut req, limit, what);
}

/// What a wait for OpenFOAM was for, with the limit and where it was set.
pub(super) fn waiting_for(msg: &str, waited: Duration, limit: Duration, source: &str) -> String {
    format!(
        "no answer from the OpenFOAM side for {:.1} s while waiting for {msg} (limit {:.1} s, \
         from {source}); OpenFOAM is stopped, frozen or deadlocked",
        waited.as_secs_f64(),
        limit.as_secs_f64()
    )
}

/// Ends the process unless dropped within `timeout`: for the MPI calls that cannot be
/// polled (MPI_Init, the world handshake's collectives), which block forever when the other
/// application never starts MPI. Exiting without MPI_Finalize makes mpirun end the job.
pub struct Watchdog(Arc<AtomicBool>);

impl Watchdog {
    /// Starts the watchdog; on expiry it prints `what` and the time waited, and exits 3.
    pub fn start(timeout: Duration, source: &'static str, what: String) -> Watchdog {
        let done = Arc::new(AtomicBool::new(false));
        let flag = done.clone();
        std::thread::spawn(move || {
            let t0 = Instant::now();
            while t0.elapsed() < timeout {
                if flag.load(Ordering::Acquire) {
                    return;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            eprintln!(
                "\nfoamdem: error (DEM side, pid {}): {what}: still waiting after {:.1} s (limit \
                 from {source}); ending the job",
                std::process::id(),
                t0.elapsed().as_secs_f64()
            );
            std::process::exit(3);
        });
        Watchdog(done)
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.0.store(true, Ordering::Release);
    }
}

/// The message of a watchdog around MPI_Init: the other application has not started MPI.
pub fn mpi_init_watch(timeouts: &LinkTimeouts) -> Watchdog {
    Watchdog::start(
        timeouts.start,
        timeouts.source,
        "MPI_Init has not returned: the other application of this mpirun (OpenFOAM, \
         demPimpleFoam) never started MPI (is it an MPI program? did it fail before MPI_Init?)"
            .into(),
    )
}
