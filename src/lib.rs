//! The `rollgen` command's library: the jobs behind the subcommands, shared with the tests.

pub mod args;
pub mod cli;
pub mod configuration;
pub mod cost;
pub mod fmu;
pub mod html;
pub mod linplot;
pub mod output;
pub mod scene;
pub mod simulate;
pub mod steady;
pub mod study;
pub mod verify;

use rollgen_derive::check::{self, Outcome, Status};
use std::collections::BTreeMap;
use std::path::Path;

pub use rollgen_derive::toml_files;

/// A derived model's standalone LaTeX document: its equations and its linear models.
pub fn latex_document(
    sys: &mut rollgen_derive::System,
    eqs: &rollgen_derive::Equations,
) -> Result<String, String> {
    let t = rollgen_derive::typeset::typeset(sys, eqs);
    let la = rollgen_derive::analyze(sys, eqs).map_err(|d| d.render())?;
    let linear = rollgen_derive::latex_doc::linear_sections(sys, &la);
    Ok(rollgen_derive::latex_doc::latex_document(&t, &linear))
}

/// Check every file in `specs/published/` against its derived model.
pub fn check_all(specs: &Path) -> Result<Vec<Outcome>, String> {
    #[derive(serde::Deserialize)]
    struct Head {
        model: toml::Spanned<String>,
    }
    let mut derived = BTreeMap::new();
    let mut out = Vec::new();
    for f in toml_files(&specs.join("published"))? {
        let (sources, id, head) =
            rollgen_derive::diag::parse_file::<Head>(&f, "published form").map_err(|d| d.render())?;
        let text = sources.get(id).text.clone();
        let model = head.model.get_ref().clone();
        if !simulate::format::is_plain_name(&model) {
            let d = rollgen_derive::diag::Diagnostic::at(
                id,
                head.model.span(),
                format!("`{model}` is not a model name"),
            )
            .help("the file stem of a spec in the specs folder: letters, digits, `_` and `-`");
            return Err(rollgen_derive::Diagnostics::new(sources, vec![d]).render());
        }
        if !derived.contains_key(&model) {
            let spec = specs.join(format!("{model}.toml"));
            if !spec.is_file() {
                // Named where the published form names it.
                let d = rollgen_derive::diag::Diagnostic::at(
                    id,
                    head.model.span(),
                    format!("there is no spec `{}` for the model `{model}`", spec.display()),
                )
                .label("the published form's model")
                .help(format!(
                    "the model is the file stem of a spec in {}",
                    specs.display()
                ));
                return Err(rollgen_derive::Diagnostics::new(sources, vec![d]).render());
            }
            let (mut sys, eqs) = rollgen_derive::derive_file(&spec).map_err(|d| d.render())?;
            let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
            derived.insert(model.clone(), (sys, eqs, la));
        }
        let (sys, eqs, la) = derived.get_mut(&model).expect("derived above");
        let outcomes = check::check_file(&f, &text, sys, eqs, la).map_err(|d| d.render())?;
        out.extend(outcomes);
    }
    Ok(out)
}

/// The findings of every scenario in `specs/scenarios/`: (scenario file, title, findings).
pub fn scenario_findings(specs: &Path) -> Result<Vec<(String, String, Vec<simulate::Finding>)>, String> {
    let mut out = Vec::new();
    let dir = specs.join("scenarios");
    if dir.is_dir() {
        for f in toml_files(&dir)? {
            let sc = simulate::load(&f)?;
            if !sc.finding.is_empty() {
                let name = f.file_name().unwrap().to_string_lossy().to_string();
                out.push((name, sc.scenario.title.clone(), sc.finding.clone()));
            }
        }
    }
    let dir = specs.join("studies");
    if dir.is_dir() {
        for f in toml_files(&dir)? {
            let st = study::load(&f)?;
            if !st.finding.is_empty() {
                let name = f.file_name().unwrap().to_string_lossy().to_string();
                out.push((name, st.study.title.clone(), st.finding.clone()));
            }
        }
    }
    Ok(out)
}

/// The simulation section of `docs/errata.md`.
pub fn findings_markdown(findings: &[(String, String, Vec<simulate::Finding>)]) -> String {
    let mut s = String::from("## Simulation studies\n\nFrom the `[[finding]]` entries of `model-specs/scenarios/*.toml` and `model-specs/studies/*.toml`; the numbers are asserted by `tests/simulation.rs`.\n\n");
    if findings.is_empty() {
        s += "(none)\n\n";
    }
    for (file, title, fs) in findings {
        s += &format!("### {title} (`{file}`)\n\n");
        for f in fs {
            s += &format!(
                "- **{}**. Source: {}\n  - rollgen: {}\n",
                f.status, f.source, f.rollgen
            );
            if !f.explanation.is_empty() {
                s += &format!("  - why: {}\n", f.explanation);
            }
        }
        s.push('\n');
    }
    s
}

/// `docs/errata.md`: every erratum and garbled item with its evidence.
pub fn errata_markdown(
    outcomes: &[Outcome],
    findings: &[(String, String, Vec<simulate::Finding>)],
) -> String {
    let mut s = String::from(
        "# Errata and garbled passages\n\nGenerated by `rollgen check --errata docs/errata.md` from `model-specs/published/` and the scenarios' findings; do not edit.\n\n",
    );
    s += &format!("{}\n\n", check::summary(outcomes));
    for (title, st) in [("Errata", Status::Erratum), ("Garbled", Status::Garbled)] {
        s += &format!("## {title}\n\n");
        let items: Vec<&Outcome> = outcomes.iter().filter(|o| o.status == st).collect();
        if items.is_empty() {
            s += "(none)\n\n";
        }
        for o in items {
            s += &format!(
                "### {} — {} ({}, `{}`)\n\n",
                o.id, o.location, o.model, o.quantity
            );
            if !o.ocr.is_empty() {
                s += &format!("OCR: `{}`\n\n", o.ocr);
            }
            s += &format!(
                "- published (as read): `{}`\n- derived: `{}`\n",
                o.published, o.derived
            );
            if let Some(c) = &o.corrected {
                s += &format!("- corrected: `{c}`\n");
            }
            if let Some(a) = o.reading_agrees {
                s += &format!(
                    "- our reading {} the derivation\n",
                    if a { "agrees with" } else { "differs from" }
                );
            }
            if !o.evidence.is_empty() {
                s += &format!("- evidence: {}\n", o.evidence);
            }
            if !o.note.is_empty() {
                s += &format!("- note: {}\n", o.note);
            }
            s.push('\n');
        }
    }
    s += &findings_markdown(findings);
    s
}

pub struct AnalyzeOptions {
    pub json: bool,
    pub params: Vec<(String, f64)>,
    pub sweep: Option<(String, f64, f64)>,
    pub points: usize,
    pub poles: Option<Vec<nalgebra::Complex<f64>>>,
    pub lqr: bool,
    pub q_diag: Option<Vec<f64>>,
    pub r_diag: Option<Vec<f64>>,
}

/// The refusal of linear models with no finite value at the parameter values: located at the
/// command line's `--params` when they were given, else at the spec's declaration of a
/// parameter the first bad entry uses.
pub fn non_finite_linear(
    sys: &rollgen_derive::system::System,
    spec: &Path,
    given: &[(String, f64)],
    problems: &[String],
) -> String {
    use rollgen_derive::diag::{Diagnostic, Diagnostics};
    let list = problems.join("\n  ");
    if !given.is_empty() {
        let num = |v: f64| {
            if v != 0.0 && !(1e-4..1e7).contains(&v.abs()) {
                format!("{v:e}")
            } else {
                format!("{v}")
            }
        };
        let g: Vec<String> = given.iter().map(|(k, v)| format!("{k}={}", num(*v))).collect();
        return format!(
            "--params {}: at these values (the others the spec's) the linear models of {} have no finite value:\n  {list}",
            g.join(","),
            spec.display()
        );
    }
    let msg = format!("at the spec's parameter values the linear models have no finite value:\n  {list}");
    let word = |t: &str, w: &str| {
        t.split(|c: char| !(c.is_alphanumeric() || c == '_'))
            .any(|x| x == w)
    };
    let first = problems.first().map(String::as_str).unwrap_or("");
    let at = sys
        .params
        .iter()
        .filter(|p| word(first, &p.name))
        .chain(&sys.params)
        .find_map(|p| p.at.clone());
    let d = match at {
        Some((f, span)) => Diagnostic::at(f, span, msg).label("a value it uses"),
        None => Diagnostic::global(format!("{}: {msg}", spec.display())),
    };
    Diagnostics::new(
        sys.sources.clone(),
        vec![d.help("change the parameter values, or give others with --params")],
    )
    .render()
}

/// `rollgen analyze`.
pub fn analyze(spec: &Path, o: &AnalyzeOptions) -> Result<String, String> {
    analyze_with_plots(spec, o, None)
}

/// `rollgen analyze --plots DIR`: as [`analyze`], and the figures of every linear model
/// (`linplot`: Bode plots, step responses, pole–zero maps, and the root locus over the sweep
/// when there is one) written into `DIR`.
pub fn analyze_with_plots(spec: &Path, o: &AnalyzeOptions, plots: Option<&Path>) -> Result<String, String> {
    analyze_with_pages(spec, o, plots, false)
}

/// [`analyze_with_plots`]; with `html`, also `DIR/index.html` (the models typeset, the
/// analysis, the plots) and its assets in the plots' folder.
pub fn analyze_with_pages(
    spec: &Path,
    o: &AnalyzeOptions,
    plots: Option<&Path>,
    html: bool,
) -> Result<String, String> {
    use rollgen_derive::{control, linear_report as lr};
    let (mut sys, eqs) = rollgen_derive::derive_file(spec).map_err(|d| d.render())?;
    let la = rollgen_derive::analyze(&mut sys, &eqs).map_err(|d| d.render())?;
    let b = control::bindings(&sys, &o.params).map_err(|e| format!("--params: {e}"))?;
    check_analyze_options(o)?;
    let problems = lr::numeric_problems(&sys, &la, &b);
    if !problems.is_empty() {
        return Err(non_finite_linear(&sys, spec, &o.params, &problems));
    }
    let mut text = lr::analyze_text(&mut sys, &la, &b);
    let mut json = lr::analyze_json(&mut sys, &la, &b);
    if la.analyses.is_empty() && (o.sweep.is_some() || o.poles.is_some() || o.lqr) {
        return Err(format!(
            "{} has no [linear.NAME] sections to sweep or design for",
            spec.display()
        ));
    }
    let mut sweeps = Vec::new();
    for (k, an) in la.analyses.iter().enumerate() {
        let name = &an.model;
        if let Some(range) = &o.sweep {
            let sw = sweep_model(&sys, spec, an, o, range)?;
            write_sweep(&mut text, name, range, o.points, &sw);
            json["models"][k]["sweep"] = sweep_json(&range.0, &sw);
            sweeps.push(sw);
        }
        let a = control::numeric(&sys.pool, &an.a, &b)?;
        let bm = control::numeric(&sys.pool, &an.b, &b)?;
        if let Some(poles) = &o.poles {
            if let Some(v) = place_poles(&mut text, name, &a, &bm, poles) {
                json["models"][k]["place"] = v;
            }
        }
        if o.lqr {
            if let Some(v) = lqr_design(&mut text, name, &a, &bm, o)? {
                json["models"][k]["lqr"] = v;
            }
        }
    }
    if let Some(dir) = plots {
        let mut out = output::OutDir::open(dir, false).map_err(|e| e.replacen("--out", "--plots", 1))?;
        let sw: Vec<Option<&rollgen_derive::control::Sweep>> = sweeps.iter().map(Some).collect();
        let files = linplot::write(&sys, &la, &mut out, "", &o.params, &sw)?;
        if html {
            let linear = rollgen_derive::latex_doc::linear_sections(&sys, &la);
            let root = out.root().to_path_buf();
            let figures = simulate::section::figure_links(&files, &root);
            let page = html::report::analyze_page(&sys.name, &linear, &text, &figures, &|s| {
                out.caption_of(s).map(str::to_string)
            });
            html::write_assets(&mut out)?;
            out.write("index.html", page.as_bytes())?;
        }
    }
    Ok(if o.json {
        serde_json::to_string_pretty(&json).unwrap() + "\n"
    } else {
        text
    })
}

/// The checks of `rollgen analyze`'s options that need no model: the sweep's number of
/// points and the signs of the LQR weights.
fn check_analyze_options(o: &AnalyzeOptions) -> Result<(), String> {
    let max = expr::limits::MAX_SWEEP_POINTS;
    if o.sweep.is_some() && !(2..=max).contains(&o.points) {
        return Err(format!(
            "--points {}: a sweep takes between 2 and {max} points (MAX_SWEEP_POINTS)",
            o.points
        ));
    }
    for (opt, v, zero_ok) in [("--q-diag", &o.q_diag, true), ("--r-diag", &o.r_diag, false)] {
        if let Some(v) = v {
            if v.iter().any(|x| if zero_ok { *x < 0.0 } else { *x <= 0.0 }) {
                return Err(format!(
                    "{opt}: the weights must be {}",
                    if zero_ok { "≥ 0" } else { "> 0" }
                ));
            }
        }
    }
    Ok(())
}

/// The stability sweep of one linear model over the parameter `p` = `lo..hi` (the other
/// parameters as given), within the cost deadline.
fn sweep_model(
    sys: &rollgen_derive::System,
    spec: &Path,
    an: &rollgen_derive::analysis::Analysis,
    o: &AnalyzeOptions,
    (p, lo, hi): &(String, f64, f64),
) -> Result<rollgen_derive::control::Sweep, String> {
    use rollgen_derive::control;
    let base = o.params.clone();
    control::bindings(sys, &[(p.clone(), *lo)])?; // the name is checked here
    let deadline = crate::cost::Deadline::start(format!("{}: error: this sweep", spec.display()));
    let calls = std::cell::Cell::new(0usize);
    let a_of = |x: f64| -> Result<nalgebra::DMatrix<f64>, String> {
        calls.set(calls.get() + 1);
        // The grid's points first, then the bisections (about 60 points each).
        deadline.check(calls.get() as f64 / o.points as f64)?;
        let mut ov = base.clone();
        ov.push((p.clone(), x));
        let bb = control::bindings(sys, &ov)?;
        control::numeric(&sys.pool, &an.a, &bb)
    };
    control::sweep(p, *lo, *hi, o.points, 1e-12, &a_of)
}

/// The text of a sweep: about ten of its points, its coalescences and its changes of
/// stability.
fn write_sweep(
    text: &mut String,
    name: &str,
    (p, lo, hi): &(String, f64, f64),
    points: usize,
    sw: &rollgen_derive::control::Sweep,
) {
    use rollgen_derive::linear_report as lr;
    use std::fmt::Write;
    let _ = writeln!(
        text,
        "\n== sweep of {name} over {p} = {lo}..{hi} ({} points)",
        points
    );
    let step = (sw.points.len() / 10).max(1);
    let _ = writeln!(text, "  {:>14}  {:>14}  stability", p, "max Re λ");
    for (i, (x, eig, st)) in sw.points.iter().enumerate() {
        if i % step == 0 || i + 1 == sw.points.len() {
            let m = eig.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
            let _ = writeln!(
                text,
                "  {:>14}  {:>14}  {}",
                lr::fmt_num(*x),
                lr::fmt_num(m),
                st.name()
            );
        }
    }
    if sw.crossings.is_empty() {
        let _ = writeln!(text, "  no change of stability in the range");
    }
    for c in &sw.coalescences {
        let _ = writeln!(
            text,
            "  {p} = {:.12}: two eigenvalues meet at {} and {}",
            c.value,
            lr::fmt_num(c.eigenvalue),
            if c.to_complex {
                "become a complex pair"
            } else {
                "split along the real axis"
            }
        );
    }
    for c in &sw.crossings {
        let ev: Vec<String> = c.eigenvalues.iter().map(lr::fmt_complex).collect();
        let _ = writeln!(
            text,
            "  critical {p} = {:.12}: {} -> {} (eigenvalues just past: {})",
            c.value,
            c.from.name(),
            c.to.name(),
            ev.join(", ")
        );
    }
}

/// The JSON of a sweep over the parameter `p`: every point, crossing and coalescence.
fn sweep_json(p: &str, sw: &rollgen_derive::control::Sweep) -> serde_json::Value {
    serde_json::json!({
        "parameter": p,
        "points": sw.points.iter().map(|(x, eig, st)| serde_json::json!({
            "value": x,
            "eigenvalues": eig.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
            "stability": st.name(),
        })).collect::<Vec<_>>(),
        "crossings": sw.crossings.iter().map(|c| serde_json::json!({
            "value": c.value, "from": c.from.name(), "to": c.to.name(),
        })).collect::<Vec<_>>(),
        "coalescences": sw.coalescences.iter().map(|c| serde_json::json!({
            "value": c.value, "eigenvalue": c.eigenvalue,
            "becomes": if c.to_complex { "complex pair" } else { "two real" },
        })).collect::<Vec<_>>(),
    })
}

/// Pole placement for one linear model: its text written; its JSON when the placement
/// succeeds.
fn place_poles(
    text: &mut String,
    name: &str,
    a: &nalgebra::DMatrix<f64>,
    bm: &nalgebra::DMatrix<f64>,
    poles: &[nalgebra::Complex<f64>],
) -> Option<serde_json::Value> {
    use rollgen_derive::{control, linear_report as lr};
    use std::fmt::Write;
    let _ = writeln!(text, "\n== pole placement for {name}");
    match control::place(a, bm, poles) {
        Ok(kk) => {
            let ks: Vec<String> = kk.iter().map(|x| lr::fmt_num(*x)).collect();
            let got = control::eigenvalues(&(a - bm * &kk));
            let gs: Vec<String> = got.iter().map(lr::fmt_complex).collect();
            let _ = writeln!(
                text,
                "  K = [{}]\n  eigenvalues of A − B K: {}",
                ks.join(", "),
                gs.join(", ")
            );
            Some(serde_json::json!({
                "K": kk.iter().copied().collect::<Vec<f64>>(),
                "poles": got.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
            }))
        }
        Err(e) => {
            let _ = writeln!(text, "  {e}");
            None
        }
    }
}

/// LQR for one linear model with the options' weights (identities when not given): its
/// text written; its JSON when the Riccati solver succeeds.
fn lqr_design(
    text: &mut String,
    name: &str,
    a: &nalgebra::DMatrix<f64>,
    bm: &nalgebra::DMatrix<f64>,
    o: &AnalyzeOptions,
) -> Result<Option<serde_json::Value>, String> {
    use rollgen_derive::{control, linear_report as lr};
    use std::fmt::Write;
    let n = a.nrows();
    let m = bm.ncols();
    let diag = |v: &Option<Vec<f64>>, len: usize, what: &str| -> Result<nalgebra::DMatrix<f64>, String> {
        match v {
            None => Ok(nalgebra::DMatrix::identity(len, len)),
            Some(d) if d.len() == len => Ok(nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_vec(
                d.clone(),
            ))),
            Some(d) => Err(format!("{what} has {} entries; `{name}` needs {len}", d.len())),
        }
    };
    let q = diag(&o.q_diag, n, "--q-diag")?;
    let r = diag(&o.r_diag, m, "--r-diag")?;
    let _ = writeln!(
        text,
        "\n== LQR for {name} (Q = diag{:?}, R = diag{:?})",
        q.diagonal().as_slice(),
        r.diagonal().as_slice()
    );
    match control::lqr(a, bm, &q, &r) {
        Ok(l) => {
            for i in 0..l.k.nrows() {
                let ks: Vec<String> = l.k.row(i).iter().map(|x| lr::fmt_num(*x)).collect();
                let _ = writeln!(text, "  K[{}] = [{}]", i + 1, ks.join(", "));
            }
            let ps: Vec<String> = l.poles.iter().map(lr::fmt_complex).collect();
            let _ = writeln!(
                text,
                "  closed-loop eigenvalues: {}\n  Riccati residual {:.3e}",
                ps.join(", "),
                l.residual
            );
            Ok(Some(serde_json::json!({
                "K": (0..l.k.nrows()).map(|i| l.k.row(i).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
                "residual": l.residual,
                "poles": l.poles.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>(),
            })))
        }
        Err(e) => {
            let _ = writeln!(text, "  {e}");
            Ok(None)
        }
    }
}

/// `rollgen eval`: M̄, N̄ and B̄ (and R when the model has one) at a point, by the `expr`
/// evaluator of the symbolic equations.
pub fn eval_model(
    spec: &Path,
    params: &[(String, f64)],
    state: &[(String, f64)],
    json: bool,
) -> Result<String, String> {
    let (mut sys, eqs) = rollgen_derive::derive_file(spec).map_err(|d| d.render())?;
    let mut b = rollgen_derive::control::bindings(&sys, params)?;
    // Everything not given is 0.
    let names = state_names(&sys);
    bind_state(&sys, &names, state, &mut b)?;
    let solved = solve_configuration(&mut sys, &eqs, &mut b, spec, state)?;
    let at = matrices_at(&sys, &eqs, &b)?;
    let motion = coordinate_motion(&mut sys, &eqs, &mut b, (&at.mbar, &at.nbar, &at.bbar, &at.rem))?;
    let q2: Vec<String> = eqs
        .independent
        .iter()
        .map(|c| sys.coord(*c).name.clone())
        .collect();
    let r = EvalReport {
        sys: &sys,
        eqs: &eqs,
        q2,
        at,
        motion,
        solved,
    };
    if json {
        return Ok(r.json());
    }
    Ok(r.text())
}

/// The state names: coordinates, independent rates, kinematic inputs and their rates,
/// generalized inputs.
fn state_names(sys: &rollgen_derive::System) -> Vec<String> {
    use rollgen_derive::system::Role;
    let mut names: Vec<String> = Vec::new();
    for c in &sys.coords {
        names.push(c.name.clone());
        if c.role == Role::Independent {
            names.push(sys.pool.to_text(c.qd));
        }
        if let Role::KinematicInput(u) = c.role {
            let s = sys.pool.as_sym(u).unwrap();
            names.push(sys.pool.symbol_name(s).to_string());
            if let Some(d) = sys.pool.existing_dt(s) {
                names.push(sys.pool.symbol_name(d).to_string());
            }
        }
    }
    names.extend(sys.inputs.iter().map(|i| i.name.clone()));
    names
}

/// Every state name bound to 0, then the given values; a name not among them is an error.
fn bind_state(
    sys: &rollgen_derive::System,
    names: &[String],
    state: &[(String, f64)],
    b: &mut expr::Bindings,
) -> Result<(), String> {
    for n in names {
        if let Some(s) = sys.pool.find_sym(n) {
            b.set(s, 0.0);
        }
    }
    for (k, v) in state {
        if !names.contains(k) {
            return Err(format!(
                "`{k}` is not a state name of `{}`; the names are {}",
                sys.name,
                names.join(", ")
            ));
        }
        b.set(sys.pool.find_sym(k).unwrap(), *v);
    }
    Ok(())
}

/// The dependent coordinates left out of the state solved for (the symbols solved), or the
/// refusal of a configuration that violates a constraint.
fn solve_configuration(
    sys: &mut rollgen_derive::System,
    eqs: &rollgen_derive::Equations,
    b: &mut expr::Bindings,
    spec: &Path,
    state: &[(String, f64)],
) -> Result<Vec<expr::SymId>, String> {
    use rollgen_derive::system::Role;
    // The point must lie on the configuration manifold: dependent coordinates left out are
    // solved for, and a configuration that violates a constraint is refused.
    let given: Vec<&str> = state.iter().map(|(k, _)| k.as_str()).collect();
    crate::configuration::solve(sys, eqs, b, &given).map_err(|v| {
        let dependent: Vec<&str> = sys
            .coords
            .iter()
            .filter(|c| {
                c.role == Role::Dependent
                    && sys.pool.as_sym(c.q).is_some_and(|q| {
                        eqs.configuration.iter().any(|(f, _)| sys.pool.contains_sym(*f, q))
                    })
            })
            .map(|c| c.name.as_str())
            .collect();
        format!(
            "{}: this configuration violates a configuration constraint: the {} is {:.6e}, not 0 (at most {:e}){}",
            spec.display(),
            v.what,
            v.value,
            crate::configuration::TOLERANCE,
            if dependent.is_empty() {
                String::new()
            } else {
                format!("; leave the dependent coordinates ({}) out of --state to have them solved", dependent.join(", "))
            }
        )
    })
}

/// M̄, N̄, B̄ and R evaluated at a point.
struct AtPoint {
    mbar: Vec<Vec<f64>>,
    nbar: Vec<f64>,
    bbar: Vec<Vec<f64>>,
    rem: Vec<f64>,
}

/// M̄, N̄, B̄ and R at the point `b`; a value that is not finite is an error.
fn matrices_at(
    sys: &rollgen_derive::System,
    eqs: &rollgen_derive::Equations,
    b: &expr::Bindings,
) -> Result<AtPoint, String> {
    let ev = |e: expr::ExprId| -> Result<f64, String> {
        let v = sys.pool.eval(e, b).map_err(|err| err.to_string())?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("`{}` is {v} at this point", sys.pool.to_text(e)))
        }
    };
    let n = eqs.independent.len();
    let mut mbar = vec![vec![0.0; n]; n];
    for (i, row) in mbar.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = ev(eqs.mass.get(i, j))?;
        }
    }
    let nbar: Vec<f64> = eqs.forcing.iter().map(|e| ev(*e)).collect::<Result<_, _>>()?;
    let mut bbar = vec![vec![0.0; eqs.input_names.len()]; n];
    for (i, row) in bbar.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = ev(eqs.input.get(i, j))?;
        }
    }
    let rem: Vec<f64> = eqs.remainder.iter().map(|e| ev(*e)).collect::<Result<_, _>>()?;
    Ok(AtPoint {
        mbar,
        nbar,
        bbar,
        rem,
    })
}

/// Everything `rollgen eval` reports about the point.
struct EvalReport<'a> {
    sys: &'a rollgen_derive::System,
    eqs: &'a rollgen_derive::Equations,
    /// The independent coordinates' names (M̄'s rows and columns).
    q2: Vec<String>,
    at: AtPoint,
    /// (name, q, q̇, q̈) of every coordinate.
    motion: Vec<(String, f64, f64, Option<f64>)>,
    /// The symbols solved from the configuration constraints.
    solved: Vec<expr::SymId>,
}

impl EvalReport<'_> {
    /// The report as pretty JSON.
    fn json(&self) -> String {
        let EvalReport {
            sys,
            eqs,
            q2,
            motion,
            solved,
            ..
        } = self;
        let AtPoint {
            mbar,
            nbar,
            bbar,
            rem,
        } = &self.at;
        let mut v = serde_json::json!({
            "model": sys.name,
            "independent": q2,
            "inputs": eqs.input_names,
            "Mbar": mbar,
            "Nbar": nbar,
            "Bbar": bbar,
        });
        if rem.iter().any(|x| *x != 0.0) {
            v["R"] = serde_json::json!(rem);
        }
        let obj = |k: usize| -> serde_json::Map<String, serde_json::Value> {
            motion
                .iter()
                .map(|m| {
                    (
                        m.0.clone(),
                        [
                            serde_json::json!(m.1),
                            serde_json::json!(m.2),
                            serde_json::json!(m.3),
                        ][k]
                            .clone(),
                    )
                })
                .collect()
        };
        v["q"] = obj(0).into();
        v["qd"] = obj(1).into();
        v["qdd"] = obj(2).into();
        v["solved"] = serde_json::json!(solved
            .iter()
            .map(|s| sys.pool.symbol_name(*s))
            .collect::<Vec<_>>());
        serde_json::to_string_pretty(&v).unwrap() + "\n"
    }

    /// The report as text: the matrices, then every coordinate's motion.
    fn text(&self) -> String {
        use std::fmt::Write;
        let EvalReport {
            sys,
            eqs,
            q2,
            motion,
            solved,
            ..
        } = self;
        let AtPoint {
            mbar,
            nbar,
            bbar,
            rem,
        } = &self.at;
        let mut out = String::new();
        let _ = writeln!(
            out,
            "{} at the given point (rows and columns: {})",
            sys.name,
            q2.join(", ")
        );
        // 17 characters hold any value (`-1.234567890e-308`): every number has a space before it.
        let fmt = |x: f64| format!(" {x:>17.9e}");
        let _ = writeln!(out, "Mbar =");
        for row in mbar {
            let _ = writeln!(out, "  [{} ]", row.iter().map(|x| fmt(*x)).collect::<String>());
        }
        let _ = writeln!(
            out,
            "Nbar = [{} ]",
            nbar.iter().map(|x| fmt(*x)).collect::<String>()
        );
        if eqs.input_names.is_empty() {
            let _ = writeln!(out, "Bbar: no inputs");
        } else {
            let _ = writeln!(out, "Bbar (columns: {}) =", eqs.input_names.join(", "));
            for row in bbar {
                let _ = writeln!(out, "  [{} ]", row.iter().map(|x| fmt(*x)).collect::<String>());
            }
        }
        if rem.iter().any(|x| *x != 0.0) {
            let _ = writeln!(out, "R = [{} ]", rem.iter().map(|x| fmt(*x)).collect::<String>());
        }
        let _ = writeln!(
            out,
            "every coordinate (q, q̇ = C(q) q̇₂ + d, q̈ from M̄ q̈₂ = B̄ u + R − N̄){}:",
            if solved.is_empty() {
                String::new()
            } else {
                let names: Vec<&str> = solved.iter().map(|s| sys.pool.symbol_name(*s)).collect();
                format!(
                    "; solved from the configuration constraints: {}",
                    names.join(", ")
                )
            }
        );
        for (name, q, qd, qdd) in motion {
            let qdd = qdd.map_or(format!(" {:>17}", "—"), fmt);
            let _ = writeln!(out, "  {name:<12} q ={} qd ={} qdd ={qdd}", fmt(*q), fmt(*qd));
        }
        if motion.iter().any(|m| m.3.is_none()) {
            let _ = writeln!(
                out,
                "  (M̄ is singular at this point: the accelerations are not defined)"
            );
        }
        out
    }
}

/// Every coordinate's value, rate and acceleration at the point: q̇ from the velocity map
/// (dependent coordinates included), q̈₂ = M̄⁻¹(B̄ u + R − N̄) and the dependent accelerations
/// as the time derivative of the velocity map.
fn coordinate_motion(
    sys: &mut rollgen_derive::System,
    eqs: &rollgen_derive::Equations,
    b: &mut expr::Bindings,
    (mbar, nbar, bbar, rem): (&[Vec<f64>], &[f64], &[Vec<f64>], &[f64]),
) -> Result<Vec<(String, f64, f64, Option<f64>)>, String> {
    let n = mbar.len();
    let u: Vec<f64> = eqs
        .input_names
        .iter()
        .map(|name| sys.pool.find_sym(name).and_then(|s| b.get(s)).unwrap_or(0.0))
        .collect();
    let rhs: Vec<f64> = (0..n)
        .map(|i| {
            let bu: f64 = bbar[i].iter().zip(&u).map(|(x, y)| x * y).sum();
            bu + rem.get(i).copied().unwrap_or(0.0) - nbar[i]
        })
        .collect();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| mbar[i][j]);
    // At a singular configuration (a disk lying flat) M̄ has no inverse: the accelerations
    // are undefined there (None), the rest is still shown.
    let qdd2 = m
        .lu()
        .solve(&nalgebra::DVector::from_vec(rhs))
        .filter(|a| a.iter().all(|x| x.is_finite()));
    let sym =
        |e: expr::ExprId, sys: &rollgen_derive::System| sys.pool.as_sym(e).expect("a coordinate symbol");
    // Rates of every coordinate, then the independent accelerations.
    let mut rates = Vec::new();
    for (k, c) in sys.coords.iter().enumerate() {
        let v = match eqs.velocity_map.get(k) {
            Some(e) => sys.pool.eval(*e, b).map_err(|e| e.to_string())?,
            None => b.get(sym(c.qd, sys)).unwrap_or(0.0),
        };
        rates.push(v);
    }
    for (k, c) in sys.coords.iter().enumerate() {
        b.set(sym(c.qd, sys), rates[k]);
    }
    // A prescribed rate is constant: its acceleration is 0 (where a dependent rate uses it).
    for c in &sys.coords {
        if let rollgen_derive::system::Role::Prescribed(_) = c.role {
            b.set(sym(c.qdd, sys), 0.0);
        }
    }
    if let Some(qdd2) = &qdd2 {
        for (j, c) in eqs.independent.iter().enumerate() {
            b.set(sym(sys.coord(*c).qdd, sys), qdd2[j]);
        }
    }
    let mut out = Vec::new();
    for k in 0..sys.coords.len() {
        let c = sys.coords[k].clone();
        let qdd = match (
            &qdd2,
            eqs.independent.iter().position(|i| i.index() == k),
            eqs.velocity_map.get(k),
        ) {
            (None, _, _) => None,
            (Some(a), Some(j), _) => Some(a[j]),
            (Some(_), None, Some(e)) => {
                let d = sys.pool.dt(*e);
                Some(sys.pool.eval(d, b).map_err(|e| format!("q̈ of {}: {e}", c.name))?)
            }
            (Some(_), None, None) => Some(0.0),
        };
        let q = b.get(sym(c.q, sys)).unwrap_or(0.0);
        out.push((c.name.clone(), q, rates[k], qdd));
    }
    Ok(out)
}
