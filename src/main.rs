//! `rollgen`: derive, check and simulate the equations of motion of rolling robots.
//!
//! The command line lives in the library (`rollgen::cli`), so that the tests run exactly what
//! this binary runs. The work runs on a thread with a large stack: expressions written in a
//! spec may nest 256 levels deep, and the engine's passes recurse over that depth.

use std::io::IsTerminal;
use std::process::ExitCode;

/// Stack of the working thread.
const STACK_BYTES: usize = 512 << 20;

fn main() -> ExitCode {
    let worker = std::thread::Builder::new()
        .name("rollgen".into())
        .stack_size(STACK_BYTES)
        .spawn(|| {
            // The streams are locked per write, never for the whole run: the progress bar draws
            // to standard error from rayon's worker threads, and a lock held here for the run
            // would block them forever (a study in a terminal hung that way).
            let (mut out, mut err) = (std::io::stdout(), std::io::stderr());
            let progress = err.is_terminal();
            let mut io = rollgen::cli::Io {
                out: &mut out,
                err: &mut err,
                progress,
            };
            rollgen::cli::main(std::env::args_os(), &mut io)
        });
    match worker.map(|h| h.join()) {
        Ok(Ok(code)) => ExitCode::from(code.clamp(0, 255) as u8),
        _ => ExitCode::from(101),
    }
}
