//! A run's section of a report, in markdown (the reproduce report and `simulate`'s own page
//! share it): what was run, its controllers and events, its figures and its 3-D scene.

use super::closed_loop::Run;
use super::format::ScenarioFile;
use crate::output::OutDir;
use std::path::{Path, PathBuf};

/// Write the run's 3-D scene as `PREFIX{name}.scene.js` (its caption registered); `None`,
/// with the reason, when the run has none.
pub fn write_scene(
    path: &Path,
    sc: &ScenarioFile,
    run: &Run,
    out: &mut OutDir,
    prefix: &str,
) -> Result<PathBuf, String> {
    let scene = super::scene(path, run)?;
    let name = sc.scenario.name.get_ref();
    let rel = format!("{prefix}{name}.scene.js");
    let file = crate::scene::write_scene(out, &rel, name, &scene)?;
    let what = match &sc.scenario.linear {
        Some(l) => format!(" (run on its linear model `{}`)", l.get_ref()),
        None => String::new(),
    };
    out.caption(
        &format!("{prefix}{name}"),
        format!(
            "3-D view of {} over the run of scenario {}{what}: {} ({}); drag to turn, wheel to zoom, play or scrub the time.",
            run.model_name,
            name,
            sc.scenario.title,
            sc.scenario.source
        ),
    );
    Ok(file)
}

/// The markdown of one run: a heading, what was run, the controllers and events, the
/// figures among `files` (relative to `root`) and, when `scene` is given, its 3-D view.
pub fn markdown(
    sc: &ScenarioFile,
    run: &Run,
    files: &[PathBuf],
    root: &Path,
    scene: Option<&Path>,
) -> String {
    let mut md = format!(
        "### {}\n\n{} ({}). Model `{}`{}, integrated to t = {:.3} s in {} steps.\n\n",
        sc.scenario.name.get_ref(),
        sc.scenario.title,
        sc.scenario.source,
        run.model_name,
        match &sc.scenario.linear {
            Some(l) => format!(" (its linear model `[linear.{}]`)", l.get_ref()),
            None => String::new(),
        },
        run.t_end,
        run.steps
    );
    for g in &run.gains {
        md += &format!("- control: `{g}`\n");
    }
    for (n, t) in &run.events {
        md += &format!("- event: {n} at t = {t:.6} s\n");
    }
    md += "\n";
    if let Some(s) = scene {
        let rel = s.strip_prefix(root).unwrap_or(s);
        md += &format!(
            "<!-- rollgen-scene {} {} -->\n\n",
            sc.scenario.name.get_ref(),
            rel.display()
        );
    }
    md + &figure_links(files, root)
}

/// Markdown images of the PNG files among `files`, each by its path relative to `root`.
pub fn figure_links(files: &[PathBuf], root: &Path) -> String {
    let mut md = String::new();
    for p in files.iter().filter(|p| p.extension().is_some_and(|e| e == "png")) {
        let rel = p.strip_prefix(root).unwrap_or(p);
        md += &format!("![{}]({})\n\n", rel.display(), rel.display());
    }
    md
}
