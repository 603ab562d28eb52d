//! Derive every spec in `model-specs/` and write one Rust module per model into `OUT_DIR`
//! (`NAME.rs`), plus `models.rs` declaring them. A spec that does not derive fails the build
//! with the same diagnostic `rollgen derive` prints.

use std::fmt::Write;
use std::path::{Path, PathBuf};

fn main() {
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    let root = manifest.parent().unwrap().to_path_buf();
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    // Diagnostics name files relative to the workspace root, as the CLI does.
    std::env::set_current_dir(&root).unwrap();
    let specs_dir = Path::new("model-specs");
    println!("cargo:rerun-if-changed={}", root.join("model-specs").display());
    println!(
        "cargo:rerun-if-changed={}",
        root.join("model-specs/published").display()
    );
    let specs: Vec<PathBuf> = rollgen_derive::toml_files(specs_dir).unwrap_or_else(|e| fail(&e));
    let mut models = String::new();
    let mut sources = String::new();
    let mut registry = String::new();
    for spec in &specs {
        println!("cargo:rerun-if-changed={}", root.join(spec).display());
        let label = spec.display().to_string();
        let code = match rollgen_derive::codegen::generate_file(spec, &label) {
            Ok(c) => c,
            Err(msg) => fail(&msg),
        };
        let name = spec.file_stem().unwrap().to_string_lossy().to_string();
        std::fs::write(out.join(format!("{name}.rs")), &code).unwrap();
        let title = code
            .lines()
            .nth(1)
            .unwrap_or("")
            .trim_start_matches("// ")
            .replace('"', "'");
        let _ = writeln!(
            models,
            "#[doc = \"{title}\"]\npub mod {name} {{\n    include!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\"));\n}}"
        );
        let _ = writeln!(
            sources,
            "    (\"{name}\", include_str!(concat!(env!(\"OUT_DIR\"), \"/{name}.rs\"))),"
        );
        let _ = writeln!(
            registry,
            "    &::runtime::Erased::<{name}::Model>(::core::marker::PhantomData),"
        );
    }
    let _ = writeln!(
        models,
        "/// Every generated module's source, by model name (for review and tests).\npub const SOURCES: &[(&str, &str)] = &[\n{sources}];"
    );
    let _ = writeln!(
        models,
        "/// Every generated model, for choosing one by name at run time.\npub static MODELS: &[&dyn ::runtime::DynModel] = &[\n{registry}];"
    );
    std::fs::write(out.join("models.rs"), models).unwrap();
    // Spec files also reach other specs through `extends`; they are all in model-specs/.
    for f in std::fs::read_dir(specs_dir).unwrap().flatten() {
        println!("cargo:rerun-if-changed={}", root.join(f.path()).display());
    }
}

fn fail(msg: &str) -> ! {
    eprintln!("{msg}");
    std::process::exit(1)
}
