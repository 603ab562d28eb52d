//! `rollgen fmu SPEC --out DIR [--scenario FILE]`: the FMU's files, zipped into `DIR/NAME.fmu`.

use super::{token, xml, zip, Core, Manifest, MANIFEST};
use crate::output::OutDir;
use crate::simulate::format;
use std::path::{Path, PathBuf};

/// What an export wrote.
pub struct Exported {
    pub path: PathBuf,
    pub model: String,
    pub variables: usize,
    pub states: usize,
    pub parameters: usize,
    pub bytes: usize,
    pub token: String,
}

/// The platform folder of `binaries/` this build's library is for, in FMI 3.0 and in 2.0.
pub const PLATFORM: &str = "x86_64-linux";
pub const PLATFORM_2: &str = "linux64";

/// The text the runtime library carries, by which an export knows it for this rollgen's.
pub const LIBRARY_MARK: &str = concat!("rollgen-fmu-runtime ", env!("CARGO_PKG_VERSION"), "\0");

/// Where the runtime library is: `ROLLGEN_FMU_LIBRARY`, else beside this executable.
pub fn library() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("ROLLGEN_FMU_LIBRARY") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this executable: {e}"))?;
    let dir = exe.parent().unwrap_or(Path::new("."));
    // A test binary runs from target/*/deps; the library is one folder up.
    let here = dir.join("librollgen_fmu.so");
    if !here.exists() && dir.ends_with("deps") {
        if let Some(up) = dir.parent() {
            return Ok(up.join("librollgen_fmu.so"));
        }
    }
    Ok(here)
}

/// Export `spec` (with `scenario`'s controller when given) as an FMU into `out`; `version`
/// is 3 (FMI 3.0) or 2 (FMI 2.0): the library carries both interfaces.
pub fn export(
    spec: &Path,
    scenario: Option<&Path>,
    out: &mut OutDir,
    lib: &Path,
    version: u8,
) -> Result<Exported, String> {
    if version != 2 && version != 3 {
        return Err(format!(
            "--fmi-version {version}: rollgen writes FMI 3.0 (3) and 2.0 (2)"
        ));
    }
    let lib_bytes = read_library(lib)?;
    let (mut sys, eqs) = rollgen_derive::derive_file(spec).map_err(|d| d.render())?;
    // The spec and every file it extends, under resources/spec/, as they lie relative to
    // each other.
    let sources = spec_sources(&sys)?;
    let base = common_dir(sources.iter().map(|(p, _)| p.as_path()));
    let rel = |p: &Path| format!("spec/{}", p.strip_prefix(&base).unwrap_or(p).display());
    let spec_rel = rel(&std::fs::canonicalize(spec).map_err(|e| format!("{}: {e}", spec.display()))?);
    let scenario_text = scenario_text(spec, scenario, &mut sys, &eqs, &spec_rel)?;
    let core = load_core(spec, scenario, &sys.name, scenario_text.clone())?;
    let mut files: Vec<(String, Vec<u8>)> = sources
        .iter()
        .map(|(p, t)| (rel(p), t.clone().into_bytes()))
        .collect();
    files.push(("scenario.toml".into(), scenario_text.into_bytes()));
    files.sort();
    let manifest = Manifest {
        spec: spec_rel,
        scenario: "scenario.toml".into(),
        files: files.iter().map(|(n, _)| n.clone()).collect(),
    };
    let tok = token(&files);
    let id = identifier(&sys.name);
    let entries = entries(&core, &id, &tok, version, lib_bytes, &manifest, files)?;
    let bytes = zip::write(&entries)?;
    crate::output::within_cap(bytes.len() as u64, "the FMU")?;
    let path = out.write(&format!("{}.fmu", sys.name), &bytes)?;
    Ok(Exported {
        path,
        model: sys.name.clone(),
        variables: core.vars.len(),
        states: core.n_states(),
        parameters: core.param_names.len(),
        bytes: bytes.len(),
        token: tok,
    })
}

/// The spec and every file it extends, by canonical path, with their text.
fn spec_sources(sys: &rollgen_derive::System) -> Result<Vec<(PathBuf, String)>, String> {
    sys.sources
        .files
        .iter()
        .map(|f| {
            Ok((
                std::fs::canonicalize(&f.path).map_err(|e| format!("{}: {e}", f.path.display()))?,
                f.text.clone(),
            ))
        })
        .collect::<Result<_, String>>()
}

/// The FMU's model: the scenario's text (as the FMU carries it) loaded on the spec.
fn load_core(
    spec: &Path,
    scenario: Option<&Path>,
    name: &str,
    scenario_text: String,
) -> Result<Core, String> {
    let scen_path = spec.with_file_name(format!("{}.fmu-scenario.toml", name));
    let mut l = format::load_text(scenario.unwrap_or(&scen_path), scenario_text).map_err(|d| d.render())?;
    l.spec_override = Some(spec.to_path_buf());
    Core::from_loaded(l)
}

/// The FMU archive's entries: the model description, the library, the manifest and the
/// packaged `files`.
fn entries(
    core: &Core,
    id: &str,
    tok: &str,
    version: u8,
    lib_bytes: Vec<u8>,
    manifest: &Manifest,
    files: Vec<(String, Vec<u8>)>,
) -> Result<Vec<zip::Entry>, String> {
    let mut entries = vec![
        zip::Entry {
            path: "modelDescription.xml".into(),
            bytes: if version == 3 {
                xml::model_description(core, id, tok)
            } else {
                xml::model_description_2(core, id, tok)
            }
            .into_bytes(),
            mode: 0o644,
        },
        zip::Entry {
            path: format!(
                "binaries/{}/{id}.so",
                if version == 3 { PLATFORM } else { PLATFORM_2 }
            ),
            bytes: lib_bytes,
            mode: 0o755,
        },
        zip::Entry {
            path: format!("resources/{MANIFEST}"),
            bytes: toml::to_string(manifest).map_err(|e| e.to_string())?.into_bytes(),
            mode: 0o644,
        },
    ];
    for (n, b) in files {
        entries.push(zip::Entry {
            path: format!("resources/{n}"),
            bytes: b,
            mode: 0o644,
        });
    }
    Ok(entries)
}

/// The runtime library's bytes, refused unless it carries this rollgen's mark.
fn read_library(lib: &Path) -> Result<Vec<u8>, String> {
    let lib_bytes = std::fs::read(lib).map_err(|e| {
        format!(
            "the FMU runtime library {}: {e}\n  help: build it once with `cargo build --release -p rollgen-fmu` (it is written beside target/release/rollgen), or set ROLLGEN_FMU_LIBRARY",
            lib.display()
        )
    })?;
    let mark = LIBRARY_MARK.as_bytes();
    if !lib_bytes.starts_with(b"\x7fELF") || !lib_bytes.windows(mark.len()).any(|w| w == mark) {
        return Err(format!(
            "{}: not the FMU runtime library of this rollgen ({}); rebuild it with `cargo build --release -p rollgen-fmu`",
            lib.display(),
            LIBRARY_MARK.trim_end_matches('\0')
        ));
    }
    Ok(lib_bytes)
}

/// The scenario's text: the user's (which must run `spec`), or the FMU's own.
fn scenario_text(
    spec: &Path,
    scenario: Option<&Path>,
    sys: &mut rollgen_derive::system::System,
    eqs: &rollgen_derive::Equations,
    spec_rel: &str,
) -> Result<String, String> {
    Ok(match scenario {
        Some(path) => {
            let l = format::load(path).map_err(|d| d.render())?;
            let named = std::fs::canonicalize(l.spec_path()).ok();
            if named != std::fs::canonicalize(spec).ok() {
                return Err(format!(
                    "{}: the scenario runs `{}`, not {}",
                    path.display(),
                    l.spec_path().display(),
                    spec.display()
                ));
            }
            l.sources.get(l.file).text.clone()
        }
        None => {
            let la = rollgen_derive::analyze(sys, eqs).map_err(|d| d.render())?;
            own_scenario(sys, &la, spec_rel)?
        }
    })
}

/// The scenario of an FMU without a controller: the model from its operating point (the
/// coordinates and rates the spec's `[operating_point]` gives), its inputs the importer's.
fn own_scenario(
    sys: &rollgen_derive::system::System,
    la: &rollgen_derive::LinearAnalysis,
    spec_rel: &str,
) -> Result<String, String> {
    let bind = rollgen_derive::control::bindings(sys, &[])?;
    let independent = sys.independent();
    let states: Vec<String> = sys
        .coord_ids()
        .flat_map(|c| {
            let n = sys.coord(c).name.clone();
            let rate = independent.contains(&c).then(|| format!("{n}d"));
            std::iter::once(n).chain(rate)
        })
        .collect();
    let mut t = format!(
        "# The scenario of the FMU of `{name}`, written by `rollgen fmu`: the model from its\n\
         # operating point, no controller; the inputs are the importer's.\n\
         [scenario]\nname = \"{id}\"\nspec = \"{spec_rel}\"\nduration = 10.0\nsamples = 1001\n\n[initial]\n",
        name = sys.name,
        id = identifier(&sys.name),
    );
    for (k, v) in &la.linearization.point {
        if !states.contains(k) || sys.inputs.iter().any(|i| i.name == *k) {
            continue;
        }
        let x = sys
            .pool
            .eval(*v, &bind)
            .map_err(|e| format!("the operating point's `{k}`: {e}"))?;
        if x != 0.0 {
            t.push_str(&format!("{k} = {x:?}\n"));
        }
    }
    t.push_str("\n[integrator]\nrtol = 1e-10\natol = 1e-12\n");
    Ok(t)
}

/// The deepest folder holding every path.
fn common_dir<'a>(paths: impl Iterator<Item = &'a Path>) -> PathBuf {
    let mut base: Option<PathBuf> = None;
    for p in paths {
        let dir = p.parent().unwrap_or(Path::new("/")).to_path_buf();
        base = Some(match base {
            None => dir,
            Some(b) => {
                let mut c = PathBuf::new();
                for (x, y) in b.components().zip(dir.components()) {
                    if x != y {
                        break;
                    }
                    c.push(x.as_os_str());
                }
                c
            }
        });
    }
    base.unwrap_or_default()
}

/// A C identifier from a model name (the FMU's `modelIdentifier`, its library's name).
pub fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}
