//! rollgen from your own crate: a build-script API that derives your model specs and writes
//! one Rust module per spec into `OUT_DIR`, exactly as rollgen's own `generated` crate does.
//!
//! In your crate's `Cargo.toml`:
//!
//! ```toml
//! [dependencies]
//! runtime = { path = "…/rollgen/runtime" }          # the Model trait, math, integrators
//!
//! [build-dependencies]
//! rollgen-build = { path = "…/rollgen/build" }
//! ```
//!
//! In its `build.rs`:
//!
//! ```no_run
//! fn main() -> Result<(), rollgen_build::Error> {
//!     rollgen_build::compile(["specs/bike.toml"])?;
//!     Ok(())
//! }
//! ```
//!
//! and in its source, one module per spec, named by the spec's file stem:
//!
//! ```ignore
//! mod bike {
//!     include!(concat!(env!("OUT_DIR"), "/rollgen/bike.rs"));
//! }
//! ```
//!
//! `cargo build` regenerates a module when its spec, or a spec it `extends`, changes (the
//! build script prints `rerun-if-changed` for every file it read). A spec with an error fails
//! the build with the diagnostic `rollgen derive` prints: file, line, column and the source
//! excerpt.
//!
//! Why a build script and not a procedural macro: the generated code is a file you can open
//! (`OUT_DIR/rollgen/NAME.rs`) and review, Cargo reruns the derivation only when a spec changes
//! (a macro would rerun it on every build of the crate, and cannot tell Cargo which files it
//! read), and the diagnostics keep their source excerpts, which a macro's `compile_error!`
//! flattens into one line.

use std::fmt;
use std::path::{Path, PathBuf};

/// A spec that does not derive, or an output that cannot be written; its `Display` and `Debug`
/// are the rendered diagnostics, so `build.rs` returning it shows them as `rollgen` does.
pub struct Error(String);

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl fmt::Debug for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // `fn main() -> Result<(), Error>` prints the Debug form: make it the diagnostic.
        write!(f, "\n{}", self.0)
    }
}

impl std::error::Error for Error {}

/// Derive every spec (paths relative to the crate's manifest directory) and write
/// `OUT_DIR/rollgen/STEM.rs` for each; returns the files written.
pub fn compile<P: AsRef<Path>>(specs: impl IntoIterator<Item = P>) -> Result<Vec<PathBuf>, Error> {
    let out = std::env::var_os("OUT_DIR")
        .map(PathBuf::from)
        .ok_or_else(|| Error("rollgen_build::compile runs in a build script (OUT_DIR is not set)".into()))?;
    compile_into(specs, &out.join("rollgen"))
}

/// As [`compile`], into a folder of your choice (for tools and tests).
pub fn compile_into<P: AsRef<Path>>(
    specs: impl IntoIterator<Item = P>,
    dir: &Path,
) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error(format!("cannot create {}: {e}", dir.display())))?;
    let mut written = Vec::new();
    let mut errors = String::new();
    for spec in specs {
        let spec = spec.as_ref();
        println!("cargo:rerun-if-changed={}", spec.display());
        let label = spec.display().to_string();
        match generate(spec, &label) {
            Ok((code, read)) => {
                for f in read {
                    println!("cargo:rerun-if-changed={}", f.display());
                }
                let stem = spec
                    .file_stem()
                    .map(|s| s.to_string_lossy().to_string())
                    .ok_or_else(|| Error(format!("{label}: no file name")))?;
                let path = dir.join(format!("{stem}.rs"));
                std::fs::write(&path, code)
                    .map_err(|e| Error(format!("cannot write {}: {e}", path.display())))?;
                written.push(path);
            }
            Err(e) => errors += &e,
        }
    }
    if errors.is_empty() {
        Ok(written)
    } else {
        Err(Error(errors))
    }
}

/// The module of one spec and the files its derivation read (the spec and what it extends).
fn generate(spec: &Path, label: &str) -> Result<(String, Vec<PathBuf>), String> {
    let sys = rollgen_derive::resolve::load(spec).map_err(|d| d.render())?;
    let read: Vec<PathBuf> = sys.sources.files.iter().map(|f| f.path.clone()).collect();
    let (mut sys, eqs) = rollgen_derive::derive(sys).map_err(|d| d.render())?;
    let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
    let code =
        rollgen_derive::codegen::generate(&mut sys, &eqs, &la.linearization, &la.analyses, label)?;
    Ok((code, read))
}
