//! The engine's work budget: a limit on the size of every intermediate and on the total work of
//! one job, so that hostile input (`sin(1000000*b)`, `(b + 1)^1000` squared, a 200-deep nest of
//! sines) stops within moments with an error instead of exhausting the machine.
//!
//! A job opens a budget with [`run`]; inside it, the engine charges its work ([`charge`]) and
//! checks sizes before it builds them ([`check_terms`]). When a limit would be exceeded the
//! computation is abandoned at once by unwinding with an [`Exhausted`] payload, which [`run`]
//! catches and returns as an error; the default panic message is suppressed for it. Unwinding
//! is the engine's one exception mechanism: it stops deep recursions and long loops alike
//! without threading a `Result` through every constructor, and it can never be mistaken for a
//! result. Charges are made before a node is pushed into the arena, so a pool stays consistent
//! when a budget unwinds through it.
//!
//! Outside [`run`] nothing is limited (the engine's own tests, trusted callers); nested runs use
//! the tighter of their limits and the outer run's remaining work.

use crate::limits;
use std::cell::{Cell, RefCell};
use std::fmt;

/// The limits of one job.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most terms in one intermediate sum.
    pub max_terms: usize,
    /// Most nodes in an arena.
    pub max_nodes: usize,
    /// Most units of work.
    pub max_work: u64,
    /// Largest exact coefficient, in bits.
    pub max_coeff_bits: u64,
}

impl Limits {
    /// The limits of a job (see [`crate::limits`]).
    pub const JOB: Limits = Limits {
        max_terms: limits::MAX_TERMS,
        max_nodes: limits::MAX_NODES,
        max_work: limits::MAX_WORK,
        max_coeff_bits: limits::MAX_COEFF_BITS,
    };
    /// The limits of one model's linear analysis.
    pub const ANALYSIS: Limits = Limits {
        max_work: limits::MAX_ANALYSIS_WORK,
        ..Limits::JOB
    };
    /// The limits of one expression as written in a spec.
    pub const SPEC_EXPRESSION: Limits = Limits {
        max_terms: limits::MAX_SPEC_TERMS,
        max_nodes: limits::MAX_NODES,
        max_work: limits::MAX_SPEC_WORK,
        max_coeff_bits: limits::MAX_SPEC_COEFF_BITS,
    };
}

/// Why a budget stopped a computation.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Exhausted {
    /// What would have exceeded which limit, for people.
    pub what: String,
}

impl fmt::Display for Exhausted {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.what)
    }
}

impl std::error::Error for Exhausted {}

thread_local! {
    static ACTIVE: Cell<bool> = const { Cell::new(false) };
    static WORK: Cell<u64> = const { Cell::new(0) };
    static LIMITS: Cell<Limits> = const { Cell::new(Limits::JOB) };
    static PEAK_TERMS: Cell<usize> = const { Cell::new(0) };
    static PEAK_NODES: Cell<usize> = const { Cell::new(0) };
    static MESSAGE: RefCell<Option<Exhausted>> = const { RefCell::new(None) };
}

/// Run `f` under `limits`; a computation that would exceed them is abandoned and returned as
/// `Err`. Whatever `f` built is in an unknown but consistent state afterwards; callers drop it
/// or report the error at a place they know (a spec expression, a stage).
pub fn run<T>(limits: Limits, f: impl FnOnce() -> T) -> Result<T, Exhausted> {
    install_hook();
    let outer = (
        ACTIVE.with(Cell::get),
        WORK.with(Cell::get),
        LIMITS.with(Cell::get),
    );
    let lim = if outer.0 {
        let left = outer.2.max_work.saturating_sub(outer.1);
        Limits {
            max_terms: limits.max_terms.min(outer.2.max_terms),
            max_nodes: limits.max_nodes.min(outer.2.max_nodes),
            max_work: limits.max_work.min(left),
            max_coeff_bits: limits.max_coeff_bits.min(outer.2.max_coeff_bits),
        }
    } else {
        limits
    };
    let peaks = (PEAK_TERMS.with(Cell::get), PEAK_NODES.with(Cell::get));
    ACTIVE.with(|a| a.set(true));
    WORK.with(|w| w.set(0));
    LIMITS.with(|l| l.set(lim));
    PEAK_TERMS.with(|p| p.set(0));
    PEAK_NODES.with(|p| p.set(0));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    let used = WORK.with(Cell::get);
    if std::env::var_os("ROLLGEN_BUDGET_REPORT").is_some() {
        eprintln!(
            "budget: {used} units of {}, largest intermediate {} terms, {} nodes",
            lim.max_work,
            PEAK_TERMS.with(Cell::get),
            PEAK_NODES.with(Cell::get)
        );
    }
    // An outer run sees the largest of its own and the inner run's.
    PEAK_TERMS.with(|p| p.set(p.get().max(peaks.0)));
    PEAK_NODES.with(|p| p.set(p.get().max(peaks.1)));
    ACTIVE.with(|a| a.set(outer.0));
    // Work is charged before it is done: a run stopped by a charge over its limit did at most
    // its limit's worth, and only that is carried to the outer run (a fallback after an inner
    // run's exhaustion must not find the outer budget spent by work that never happened).
    let done = if r.is_err() { used.min(lim.max_work) } else { used };
    WORK.with(|w| w.set(outer.1.saturating_add(done)));
    LIMITS.with(|l| l.set(outer.2));
    match r {
        Ok(v) => Ok(v),
        Err(payload) => match payload.downcast::<Exhausted>() {
            Ok(e) => Err(*e),
            Err(other) => std::panic::resume_unwind(other),
        },
    }
}

/// Is a budget open on this thread?
pub fn active() -> bool {
    ACTIVE.with(Cell::get)
}

/// The work charged so far in the innermost open budget, and the largest intermediate sum
/// checked (for calibrating the limits; see `rollgen derive --stats`).
pub fn usage() -> (u64, usize) {
    (WORK.with(Cell::get), PEAK_TERMS.with(Cell::get))
}

/// The term limit in force (the job's when no budget is open).
pub fn max_terms() -> usize {
    if ACTIVE.with(Cell::get) {
        LIMITS.with(|l| l.get().max_terms)
    } else {
        limits::MAX_TERMS
    }
}

/// Stop the computation: `what` would exceed a limit.
#[cold]
pub fn exhausted(what: String) -> ! {
    std::panic::panic_any(Exhausted { what })
}

/// Charge `units` of work.
#[inline]
pub fn charge(units: u64) {
    if !ACTIVE.with(Cell::get) {
        return;
    }
    let w = WORK.with(|w| {
        let v = w.get().saturating_add(units);
        w.set(v);
        v
    });
    let max = LIMITS.with(|l| l.get().max_work);
    if w > max {
        exhausted(format!(
            "the computation would exceed its work budget of {max} units"
        ));
    }
}

/// Check that an intermediate of `n` terms may be built; `what` describes it for the error.
#[inline]
pub fn check_terms(n: usize, what: impl FnOnce() -> String) {
    if !ACTIVE.with(Cell::get) {
        return;
    }
    PEAK_TERMS.with(|p| p.set(p.get().max(n)));
    let max = LIMITS.with(|l| l.get().max_terms);
    if n > max {
        exhausted(format!("{} would exceed {} terms", what(), max));
    }
}

/// Check the arena size before a node is added.
#[inline]
pub fn check_nodes(n: usize) {
    if !ACTIVE.with(Cell::get) {
        return;
    }
    PEAK_NODES.with(|p| p.set(p.get().max(n)));
    let max = LIMITS.with(|l| l.get().max_nodes);
    if n >= max {
        exhausted(format!("the expressions would exceed {max} nodes"));
    }
}

/// Check the size of an exact coefficient.
#[inline]
pub fn check_bits(bits: u64) {
    if !ACTIVE.with(Cell::get) {
        return;
    }
    let max = LIMITS.with(|l| l.get().max_coeff_bits);
    if bits > max {
        exhausted(format!("a coefficient of {bits} bits would exceed {max} bits"));
    }
}

/// The panic hook stays silent for an [`Exhausted`] unwind and defers to the previous hook for
/// everything else.
fn install_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if info.payload().downcast_ref::<Exhausted>().is_none() {
                prev(info);
            }
        }));
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_is_limited_outside_a_run() {
        charge(u64::MAX);
        check_terms(usize::MAX, || unreachable!());
        assert!(!active());
    }

    #[test]
    fn a_run_stops_at_its_limit_and_restores_the_outer_state() {
        let lim = Limits {
            max_work: 100,
            ..Limits::JOB
        };
        let r = run(lim, || {
            for _ in 0..1000 {
                charge(1);
            }
        });
        assert!(r.unwrap_err().what.contains("work budget of 100"));
        assert!(!active());
        let r = run(lim, || check_terms(10, || "x".into()));
        assert!(r.is_ok());
        let r = run(Limits { max_terms: 5, ..lim }, || {
            check_terms(10, || "squaring x".into())
        });
        assert_eq!(r.unwrap_err().what, "squaring x would exceed 5 terms");
    }

    #[test]
    fn a_nested_run_takes_the_tighter_limits() {
        let outer = Limits {
            max_work: 50,
            ..Limits::JOB
        };
        let r = run(outer, || {
            charge(40);
            // The inner run may only use what the outer one has left.
            let inner = run(Limits::JOB, || charge(20));
            assert!(inner.is_err());
            // The inner run's work counts against the outer one.
            charge(5);
        });
        assert!(r.is_err());
    }

    #[test]
    fn other_panics_pass_through() {
        let r = std::panic::catch_unwind(|| run(Limits::JOB, || panic!("a bug")));
        assert!(r.is_err());
    }
}
