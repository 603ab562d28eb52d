//! Per-stage timings of a derivation, printed to stderr when `ROLLGEN_TRACE` is set (for
//! profiling; `rollgen derive --stats` reports the stages' sizes).

use crate::system::System;
use std::time::Instant;

pub struct Stages {
    on: bool,
    name: String,
    start: Instant,
    last: Instant,
}

impl Stages {
    pub fn new(sys: &System) -> Stages {
        let now = Instant::now();
        Stages {
            on: std::env::var_os("ROLLGEN_TRACE").is_some(),
            name: format!("{} ({:?})", sys.name, sys.form),
            start: now,
            last: now,
        }
    }

    pub fn done(&mut self, stage: &str, pool: &expr::Pool) {
        if self.on {
            let now = Instant::now();
            eprintln!(
                "trace: {}: {stage} {:.1} ms (total {:.1} ms, {} nodes, {} work units)",
                self.name,
                (now - self.last).as_secs_f64() * 1e3,
                (now - self.start).as_secs_f64() * 1e3,
                pool.len(),
                expr::budget::usage().0
            );
            self.last = now;
        }
    }
}
