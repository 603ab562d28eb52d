//! The report page of `reproduce` (`OUT/index.html`): the same content as `report.md`, with
//! its figures captioned, its tables sortable, the published-versus-derived checks with both
//! forms typeset, and every model's equations and linear models typeset by KaTeX.

use super::page::{escape, slug, Page};
use rollgen_derive::check::{Outcome, Status};
use rollgen_derive::latex_doc::prose_parts;
use rollgen_derive::typeset::{Formula, Section, Typeset};

/// A model's typeset equations and linear models.
pub struct ModelTex {
    pub typeset: Typeset,
    pub linear: Vec<Section>,
}

/// Text with `$…$` inline math as HTML, the math counted among the page's formulas.
pub fn prose(page: &mut Page, s: &str) -> String {
    let mut out = String::new();
    for (math, p) in prose_parts(s) {
        if math {
            out += &page.inline_math(&p);
        } else {
            out += &escape(&p);
        }
    }
    out
}

fn formula(page: &mut Page, f: &Formula) {
    if !f.note.is_empty() {
        page.html(&format!("<p class=\"eq-label\">{}</p>", escape(&f.note)));
    }
    page.equation(&format!("{} = {}", f.lhs, f.rhs));
}

/// Short formulas as table rows: the formula, and its note where the notes differ.
fn compact(page: &mut Page, s: &Section) {
    let notes = s.formulas.windows(2).any(|w| w[0].note != w[1].note);
    let mut h = String::from("<div class=\"table-wrap\"><table class=\"formulas\"><tbody>\n");
    for f in &s.formulas {
        let m = page.inline_math(&format!("{} = {}", f.lhs, f.rhs));
        h += &format!("<tr><td>{m}</td>");
        if notes {
            h += &format!("<td class=\"note\">{}</td>", escape(&f.note));
        }
        h += "</tr>\n";
    }
    page.html(&(h + "</tbody></table></div>"));
}

fn section(page: &mut Page, s: &Section, level: u8) {
    page.heading(level, &s.title);
    if !s.intro.is_empty() {
        let p = prose(page, &s.intro);
        page.html(&format!("<p>{p}</p>"));
    }
    if s.compact {
        return compact(page, s);
    }
    let mut last_note = String::new();
    for f in &s.formulas {
        // A run of formulas with one note (the entries of M̄) is labelled once.
        if f.note == last_note {
            page.equation(&format!("{} = {}", f.lhs, f.rhs));
        } else {
            formula(page, f);
            last_note = f.note.clone();
        }
    }
}

/// One model's equations, in a `<details>` block (open for the first model), with an anchor
/// `eq-NAME`.
pub fn model_equations(page: &mut Page, m: &ModelTex, open: bool) {
    let t = &m.typeset;
    page.html(&format!(
        "<details class=\"model-equations\" id=\"eq-{}\"{}><summary>{} — {} ({} formulas)</summary>",
        slug(&t.name),
        if open { " open" } else { "" },
        escape(&t.name),
        escape(&t.title),
        t.count() + m.linear.iter().map(|s| s.formulas.len()).sum::<usize>()
    ));
    if !t.source.is_empty() {
        page.html(&format!("<p class=\"note\">Source: {}</p>", escape(&t.source)));
    }
    for s in t.sections.iter().chain(&m.linear) {
        section(page, s, 4);
    }
    page.html("</details>");
}

/// A published form or a derived one, typeset when it parses as an expression, else shown
/// as code.
fn form_html(page: &mut Page, text: &str) -> String {
    let mut pool = expr::Pool::new();
    match expr::budget::run(expr::budget::Limits::ANALYSIS, || pool.parse(text).ok()) {
        Ok(Some(e)) if text.len() < 4000 => {
            let tex = pool.to_latex(e, &expr::LatexOptions { short_trig: false });
            page.inline_math(&tex)
        }
        _ => format!("<code>{}</code>", escape(text)),
    }
}

/// The errata and garbled passages: each item's published and derived forms, typeset.
pub fn errata(page: &mut Page, outcomes: &[Outcome]) {
    let rows: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| o.status != Status::Match || o.failure.is_some())
        .collect();
    page.heading(3, "Errata and garbled passages, typeset");
    page.html(&format!(
        "<p>{} of {} published items differ from the derivation as printed; each is explained in <a href=\"errata.md\">errata.md</a>.</p>",
        rows.len(),
        outcomes.len()
    ));
    let mut h = String::from("<div class=\"table-wrap\"><table class=\"sortable\"><thead><tr><th>model</th><th>item</th><th>status</th><th>published</th><th>derived</th><th>corrected reading</th></tr></thead><tbody>\n");
    for o in rows {
        let status = match (o.status, &o.failure) {
            (_, Some(_)) => "FAILED",
            (Status::Erratum, None) => "erratum",
            (Status::Garbled, None) => "garbled",
            (Status::Match, None) => "match",
        };
        let published = form_html(page, &o.published);
        let derived = form_html(page, &o.derived);
        let corrected = o
            .corrected
            .as_deref()
            .map_or(String::from("—"), |c| form_html(page, c));
        h += &format!(
            "<tr><td>{}</td><td title=\"{}\">{}<br><span class=\"note\">{}</span></td><td>{status}</td><td>{published}</td><td>{derived}</td><td>{corrected}</td></tr>\n",
            escape(&o.model),
            escape(&o.at),
            escape(&o.id),
            escape(&o.quantity)
        );
    }
    h += "</tbody></table></div>";
    page.html(&h);
}

/// The whole report page: `md` (report.md, whose "Derived equations" section is replaced by
/// the typeset equations), the errata typeset, and every model's equations.
pub fn report_page(
    md: &str,
    models: &[ModelTex],
    outcomes: &[Outcome],
    caption: &dyn Fn(&str) -> Option<String>,
) -> String {
    let mut page = Page::new("rollgen reproduce: report", 0);
    let head = md.split_once("\n## Derived equations").map_or(md, |(h, _)| h);
    let body = super::markdown(head, caption);
    for src in super::markdown::scene_scripts(head) {
        page.scene_script(&src);
    }
    // The table of contents goes under the title.
    match body.split_once("</h1>\n") {
        Some((title, rest)) => page.html(&format!("{title}</h1>\n{}\n{rest}", contents(head))),
        None => page.html(&(contents(head) + &body)),
    }
    page.heading(2, "Errata, typeset");
    errata(&mut page, outcomes);
    page.heading(2, "Derived equations");
    page.html("<p>Every model's equations as derived, typeset; the same as LaTeX documents in <code>NAME.tex</code> (<code>pdflatex NAME.tex</code> builds them), and as text in <code>NAME.txt</code>.</p>");
    let mut index = String::from("<ul class=\"toc\">");
    for m in models {
        index += &format!(
            "<li><a href=\"#eq-{}\">{}</a></li>",
            slug(&m.typeset.name),
            escape(&m.typeset.name)
        );
    }
    page.html(&(index + "</ul>"));
    for (k, m) in models.iter().enumerate() {
        model_equations(&mut page, m, k == 0);
    }
    page.finish()
}

/// A list of links to the `## ` sections of `md`.
fn contents(md: &str) -> String {
    let mut s = String::from("<nav><ul class=\"toc\">");
    for l in md.lines() {
        if let Some(t) = l.strip_prefix("## ") {
            s += &format!("<li><a href=\"#{}\">{}</a></li>", slug(t), escape(t));
        }
    }
    s + "<li><a href=\"#errata-typeset\">Errata, typeset</a></li><li><a href=\"#derived-equations\">Derived equations</a></li></ul></nav>"
}

/// A page of markdown (a run's or a study's section) with its figures' captions and scenes,
/// its assets at `assets/` beside it.
pub fn markdown_page(title: &str, md: &str, caption: &dyn Fn(&str) -> Option<String>) -> String {
    let mut page = Page::new(title, 0);
    for src in super::markdown::scene_scripts(md) {
        page.scene_script(&src);
    }
    page.html(&super::markdown(md, caption));
    page.finish()
}

/// The page of `rollgen analyze --html`: the linear models typeset, the analysis at the
/// parameter values as text, and the linear-systems plots.
pub fn analyze_page(
    name: &str,
    linear: &[Section],
    text: &str,
    figures_md: &str,
    caption: &dyn Fn(&str) -> Option<String>,
) -> String {
    let mut page = Page::new(&format!("{name}: linear models"), 0);
    page.heading(1, &format!("{name}: linear models"));
    for s in linear {
        section(&mut page, s, 2);
    }
    page.heading(2, "Analysis at the parameter values");
    page.html(&format!("<pre><code>{}</code></pre>", escape(text)));
    page.heading(2, "Linear-systems plots");
    page.html(&super::markdown(figures_md, caption));
    page.finish()
}
