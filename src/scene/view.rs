//! `rollgen view`: a page with the 3-D scene of a spec at its operating point (its frames'
//! axes drawn), or of a scenario's run, in `DIR/index.html` with the data script and the
//! bundled assets beside it.

use super::Scene;
use crate::html::{escape, Page};
use crate::output::OutDir;
use std::path::{Path, PathBuf};

/// The scene of the spec at `spec` at its operating point, as `rollgen view` draws it: a
/// steady point solved, dependent coordinates not given put on the configuration constraints.
/// Also the resolved spec (for its title and source).
pub fn spec_scene(spec: &Path) -> Result<(rollgen_derive::System, Scene), String> {
    let sys = rollgen_derive::resolve::load(spec).map_err(|d| d.render())?;
    let bind = rollgen_derive::control::bindings(&sys, &[])?;
    let mut notes = Vec::new();
    let (sys, q) = configuration(sys, &bind, &mut notes)?;
    let scene = super::scene_at(&sys, &bind, q, notes)?;
    Ok((sys, scene))
}

/// The spec at its operating point: `DIR/NAME.scene.js`, `DIR/index.html`, `DIR/assets/`.
pub fn view_spec(spec: &Path, out: &mut OutDir) -> Result<Vec<PathBuf>, String> {
    let (sys, scene) = spec_scene(spec)?;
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

/// The configuration drawn: the operating point (a steady one solved), the dependent
/// coordinates it does not give put on the configuration constraints as a simulation's start
/// is. A spec that does not derive is drawn as written, with a note saying why.
fn configuration(
    sys: rollgen_derive::System,
    bind: &expr::Bindings,
    notes: &mut Vec<String>,
) -> Result<(rollgen_derive::System, Vec<f64>), String> {
    let mut q = super::point_values(&sys, bind, notes)?;
    let written = sys.clone();
    let (mut sys, eqs) = match rollgen_derive::derive(sys) {
        Ok(d) => d,
        Err(d) => {
            let first = d.items.first().map(|i| i.message.clone()).unwrap_or_default();
            notes.push(format!("the spec does not derive ({first}): drawn as written"));
            return Ok((written, q));
        }
    };
    if sys.operating_point.is_some() {
        match rollgen_derive::linearize(&mut sys, &eqs) {
            Ok(la) => {
                for (name, e) in &la.linearization.point {
                    if let (Some(k), Ok(v)) = (
                        sys.coords.iter().position(|c| &c.name == name),
                        sys.pool.eval(*e, bind),
                    ) {
                        q[k] = v;
                    }
                }
            }
            Err(d) => {
                let first = d.items.first().map(|i| i.message.clone()).unwrap_or_default();
                notes.push(format!(
                    "the operating point is drawn as written: the linearisation failed ({first})"
                ));
            }
        }
    }
    let given: Vec<String> = match &sys.operating_point {
        Some(op) => op
            .values
            .iter()
            .map(|(c, _)| sys.coord(*c).name.clone())
            .collect(),
        None => vec![],
    };
    let given: Vec<&str> = given.iter().map(String::as_str).collect();
    let mut b = bind.clone();
    for (c, v) in sys.coords.iter().zip(&q) {
        b.set(sys.sym_of(c.q), *v);
    }
    if let Err(v) = crate::configuration::solve(&mut sys, &eqs, &mut b, &given) {
        notes.push(format!(
            "the configuration violates a constraint: the {} is {:.4e}, not 0",
            v.what, v.value
        ));
    }
    for (k, c) in sys.coords.iter().enumerate() {
        q[k] = b.get(sys.sym_of(c.q)).unwrap_or(q[k]);
    }
    Ok((sys, q))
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
