//! `rollgen view`: a page with the 3-D scene of a spec at its operating point (its frames'
//! axes drawn), or of a scenario's run, in `DIR/index.html` with the data script and the
//! bundled assets beside it.

use super::Scene;
use crate::html::{escape, Page};
use crate::output::OutDir;
use std::path::{Path, PathBuf};

/// The spec at its operating point: `DIR/NAME.scene.js`, `DIR/index.html`, `DIR/assets/`.
pub fn view_spec(spec: &Path, out: &mut OutDir) -> Result<Vec<PathBuf>, String> {
    let mut sys = rollgen_derive::resolve::load(spec).map_err(|d| d.render())?;
    if sys
        .operating_point
        .as_ref()
        .is_some_and(|o| o.steady.is_some() && !o.solved)
    {
        // A steady operating point is solved from the equations: derive them for it.
        let (mut derived, eqs) = rollgen_derive::derive(sys).map_err(|d| d.render())?;
        rollgen_derive::linearize(&mut derived, &eqs).map_err(|d| d.render())?;
        sys = derived;
    }
    let bind = rollgen_derive::control::bindings(&sys, &[])?;
    let scene = super::scene_at_point(&sys, &bind)?;
    let intro = format!(
        "{} ({}). The model at its operating point{}: every frame's axes (x red, y green, z blue) with its name, every body as its disk, sphere or inertia ellipsoid, the ground z = 0 of O and the rolling contacts (red).",
        sys.title,
        sys.source,
        match sys.operating_point.as_ref().map(|o| o.description.as_str()) {
            Some(d) if !d.is_empty() => format!(" ({d})"),
            _ => String::new(),
        }
    );
    write_page(
        out,
        &sys.name,
        &format!("{} at its operating point", sys.name),
        &intro,
        &scene,
    )
}

/// A scenario's run, animated: the scenario is run as `rollgen simulate` runs it.
pub fn view_scenario(path: &Path, out: &mut OutDir) -> Result<Vec<PathBuf>, String> {
    let (sc, run) = crate::simulate::run(path, &mut |_| {})?;
    let scene = crate::simulate::scene(path, &run)?;
    let name = sc.scenario.name.get_ref().clone();
    let intro = format!(
        "{} ({}). Model `{}`, integrated to t = {:.3} s; the scene shows {} of its {} samples.",
        sc.scenario.title,
        sc.scenario.source,
        run.model_name,
        run.t_end,
        scene.t.len(),
        run.t.len()
    );
    write_page(out, &name, &format!("{name}: the run in 3-D"), &intro, &scene)
}

/// Write the data script, the page and the assets.
fn write_page(
    out: &mut OutDir,
    id: &str,
    heading: &str,
    intro: &str,
    scene: &Scene,
) -> Result<Vec<PathBuf>, String> {
    let rel = format!("{id}.scene.js");
    let data = super::write_scene(out, &rel, id, scene)?;
    let mut p = Page::new(heading, 0);
    p.heading(1, heading);
    p.paragraph(intro);
    p.scene(
        id,
        &rel,
        &format!("{heading}: drag to turn the view, the wheel to zoom; play, pause and scrub below."),
    );
    if !scene.notes.is_empty() {
        let items: Vec<String> = scene
            .notes
            .iter()
            .map(|n| format!("<li>{}</li>", escape(n)))
            .collect();
        p.html(&format!("<ul class=\"note\">{}</ul>", items.join("")));
    }
    crate::html::write_assets(out)?;
    let page = out.write("index.html", p.finish().as_bytes())?;
    Ok(vec![page, data])
}
