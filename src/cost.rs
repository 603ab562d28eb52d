//! The wall-time cap: a run that would take longer than
//! [`expr::limits::MAX_WALL_SECONDS`] on this machine is stopped early, with its estimate and
//! the flag that allows it (`--allow-long`), instead of running for minutes or hours. The
//! estimate extrapolates the work done so far (the simulated time reached, the sweep points or
//! study cases done) once a few seconds have passed, so a run that fits is never stopped and
//! one that does not is stopped within [`GRACE_SECONDS`]. The check only reads the clock: it
//! changes no number of a run that completes.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Seconds of work before the extrapolation is trusted.
pub const GRACE_SECONDS: f64 = 3.0;

static ALLOW_LONG: AtomicBool = AtomicBool::new(false);

/// `--allow-long`: runs may take longer than the cap.
pub fn allow_long(on: bool) {
    ALLOW_LONG.store(on, Ordering::Relaxed);
}

/// A clock started when a run starts.
pub struct Deadline {
    start: Instant,
    what: String,
}

impl Deadline {
    /// Start the clock of `what` (its description in an error: "`FILE:LINE:COL`: this run").
    pub fn start(what: impl Into<String>) -> Deadline {
        Deadline {
            start: Instant::now(),
            what: what.into(),
        }
    }

    /// `Err` when, with `fraction` (0 … 1) of the work done, the whole would take longer than
    /// the cap.
    pub fn check(&self, fraction: f64) -> Result<(), String> {
        if ALLOW_LONG.load(Ordering::Relaxed) {
            return Ok(());
        }
        let cap = expr::limits::MAX_WALL_SECONDS;
        let el = self.start.elapsed().as_secs_f64();
        if el < GRACE_SECONDS {
            return Ok(());
        }
        let estimate = if fraction > 0.0 {
            el / fraction
        } else {
            f64::INFINITY
        };
        if estimate <= cap && el <= cap {
            return Ok(());
        }
        Err(format!(
            "{} would take {} on this machine ({:.1} s for {:.1} % of it), more than the limit of {cap} s (MAX_WALL_SECONDS)\n  help: a smaller run (a shorter duration, fewer points or cases), or pass --allow-long to run it anyway",
            self.what,
            if estimate.is_finite() { format!("about {estimate:.0} s") } else { "longer than that".to_string() },
            el,
            100.0 * fraction
        ))
    }
}
