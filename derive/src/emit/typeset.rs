//! The derived equations typeset: a model's T, V, A(q), C(q), M̄, N̄ (collected by velocity
//! products), B̄, R, its linear models' A, B, C, D, determinants and transfer functions, as
//! LaTeX formulas grouped in sections ([`Typeset`]). Two consumers read it: the HTML report
//! (each formula typeset by KaTeX) and [`latex_document`], a standalone document a TeX engine
//! builds (long sums broken into lines at their top-level `+` and `−`).

use super::report::{collected, velocity_symbols};
use crate::equations::Equations;
use crate::system::System;
use expr::latex::{symbol_latex, LatexOptions};
use expr::{ExprId, Matrix};

/// One typeset formula: `lhs = rhs`, with a plain-text note (what the row is).
#[derive(Clone, Debug, PartialEq)]
pub struct Formula {
    pub note: String,
    pub lhs: String,
    pub rhs: String,
}

/// A titled group of formulas.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Section {
    pub title: String,
    /// Text under the title; `$…$` in it is inline LaTeX (the only markup).
    pub intro: String,
    pub formulas: Vec<Formula>,
    /// Short formulas best read as a table (parameters, temporaries): the HTML sets them in
    /// rows, formula beside note.
    pub compact: bool,
}

/// A model's typeset equations.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Typeset {
    pub name: String,
    pub title: String,
    pub source: String,
    pub sections: Vec<Section>,
}

impl Typeset {
    /// How many formulas there are in all.
    pub fn count(&self) -> usize {
        self.sections.iter().map(|s| s.formulas.len()).sum()
    }
}

/// Largest entry (in characters of LaTeX) a matrix is printed whole with; beyond it its
/// entries are listed one by one.
const MATRIX_ENTRY_CHARS: usize = 48;
/// Most columns a matrix is printed whole with.
const MATRIX_MAX_COLS: usize = 8;

fn tex(sys: &System, e: ExprId) -> String {
    sys.pool.to_latex(e, &LatexOptions { short_trig: true })
}

/// `name` in LaTeX, through the spec's symbol names (`beta_a` → `\beta_{a}`).
pub fn name_tex(name: &str) -> String {
    symbol_latex(name)
}

pub(crate) fn f(note: impl Into<String>, lhs: impl Into<String>, rhs: String) -> Formula {
    Formula {
        note: note.into(),
        lhs: lhs.into(),
        rhs,
    }
}

/// `m` as a `bmatrix` when it is small enough to read whole, else `None`.
pub fn matrix_tex(sys: &System, m: &Matrix) -> Option<String> {
    if m.cols > MATRIX_MAX_COLS || m.rows == 0 || m.cols == 0 {
        return None;
    }
    let mut rows = Vec::with_capacity(m.rows);
    for i in 0..m.rows {
        let mut cells = Vec::with_capacity(m.cols);
        for j in 0..m.cols {
            let t = tex(sys, m.get(i, j));
            if t.len() > MATRIX_ENTRY_CHARS {
                return None;
            }
            cells.push(t);
        }
        rows.push(cells.join(" & "));
    }
    Some(format!(
        "\\begin{{bmatrix}} {} \\end{{bmatrix}}",
        rows.join(" \\\\ ")
    ))
}

/// Widest symbolic matrix entry shown (in characters); a wider one is named with its size
/// and the files that have it (a linear model's value is in its matrices at the parameter
/// values).
pub const MAX_SHOWN_ENTRY_CHARS: usize = 600;

/// An entry's LaTeX, or a note of its size when it is wider than [`MAX_SHOWN_ENTRY_CHARS`].
fn shown(sys: &System, e: ExprId) -> String {
    let t = tex(sys, e);
    let w = width(&t);
    if w <= MAX_SHOWN_ENTRY_CHARS {
        return t;
    }
    format!(
        "\\text{{(an expression {w} characters wide: in the text reports {0}.txt and {0}.linear.txt)}}",
        super::latex_doc::text_tex(&sys.name)
    )
}

/// A matrix `sym` whole, or its nonzero entries `sym_{row, col}` one by one.
pub(crate) fn matrix_formulas(
    sys: &System,
    sym: &str,
    m: &Matrix,
    rows: &[String],
    cols: &[String],
    note: &str,
) -> Vec<Formula> {
    if let Some(whole) = matrix_tex(sys, m) {
        return vec![f(note, sym, whole)];
    }
    let mut out = Vec::new();
    for i in 0..m.rows {
        for j in 0..m.cols {
            let e = m.get(i, j);
            if !sys.pool.is_zero(e) {
                let lhs = format!("{sym}_{{{}, {}}}", rows[i], cols[j]);
                out.push(f(note, lhs, shown(sys, e)));
            }
        }
    }
    out
}

/// A model derived in the canonical form, typeset; a DAG-form model gets its header and its
/// straight-line program after CSE ([`dag_sections`]).
pub fn typeset(sys: &mut System, eqs: &Equations) -> Typeset {
    let mut t = Typeset {
        name: sys.name.clone(),
        title: sys.title.clone(),
        source: sys.source.clone(),
        sections: vec![parameters(sys, eqs)],
    };
    if sys.form == crate::form::Form::Dag {
        t.sections.extend(dag_sections(sys, eqs));
        return t;
    }
    t.sections.push(energies(sys, eqs));
    t.sections.push(constraints(sys, eqs));
    t.sections.push(reduced(sys, eqs));
    t
}

fn coord_tex(sys: &System, ids: &[crate::system::CoordId]) -> Vec<String> {
    ids.iter().map(|c| name_tex(&sys.coord(*c).name)).collect()
}

/// The parameters with their values and units, and the coordinates.
fn parameters(sys: &System, eqs: &Equations) -> Section {
    let mut s = Section {
        title: "Coordinates and parameters".into(),
        intro: String::new(),
        formulas: vec![],
        compact: true,
    };
    let all = coord_tex(sys, &eqs.coords).join(", ");
    let ind = coord_tex(sys, &eqs.independent).join(", ");
    s.formulas.push(f("coordinates", "q", format!("({all})")));
    s.formulas
        .push(f("independent coordinates", "q_2", format!("({ind})")));
    if !eqs.input_names.is_empty() {
        let u: Vec<String> = eqs.input_names.iter().map(|n| name_tex(n)).collect();
        s.formulas.push(f("inputs", "u", format!("({})", u.join(", "))));
    }
    for p in &sys.params {
        let unit = if p.unit.is_empty() {
            String::new()
        } else {
            format!("\\ \\mathrm{{{}}}", unit_tex(&p.unit))
        };
        s.formulas.push(f(
            p.description.clone(),
            name_tex(&p.name),
            format!("{}{unit}", number_tex(p.value)),
        ));
    }
    s
}

/// A number as LaTeX: `1.5\times 10^{-3}` rather than `1.5e-3`.
pub fn number_tex(v: f64) -> String {
    let s = format!("{v}");
    match s.split_once('e') {
        Some((m, e)) => format!("{m}\\times 10^{{{e}}}"),
        None if v.abs() >= 1e6 || (v != 0.0 && v.abs() < 1e-4) => {
            let s = format!("{v:e}");
            let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
            format!("{m}\\times 10^{{{e}}}")
        }
        None => s,
    }
}

/// A unit (`kg m^2`, `N m s/rad`) for `\mathrm{}`: spaces as thin spaces.
fn unit_tex(u: &str) -> String {
    u.split_whitespace()
        .map(|w| w.replace('%', "\\%"))
        .collect::<Vec<_>>()
        .join("\\,")
}

fn energies(sys: &System, eqs: &Equations) -> Section {
    Section {
        title: "Energies".into(),
        intro: String::new(),
        formulas: vec![
            f("kinetic energy", "T", tex(sys, eqs.kinetic)),
            f("potential energy", "V", tex(sys, eqs.potential)),
            f("total energy", "T + V", tex(sys, eqs.energy)),
        ],
        compact: false,
    }
}

fn constraints(sys: &System, eqs: &Equations) -> Section {
    let all = coord_tex(sys, &eqs.coords);
    let rows: Vec<String> = (1..=eqs.constraint_matrix.rows).map(|r| r.to_string()).collect();
    let mut s = Section {
        title: "Constraints and velocities".into(),
        intro: r"The constraints $A(q)\,\dot q = 0$, a row for each velocity component of a rolling contact, and the velocities $\dot q = C(q)\,\dot q_2 + d$ that satisfy them.".into(),
        formulas: vec![],
        compact: false,
    };
    if eqs.constraint_matrix.rows > 0 {
        let note = eqs.constraint_origins.join("; ");
        s.formulas.extend(matrix_formulas(
            sys,
            "A",
            &eqs.constraint_matrix,
            &rows,
            &all,
            &note,
        ));
    }
    let (names, qd): (Vec<String>, Vec<ExprId>) = eqs
        .coords
        .iter()
        .zip(&eqs.velocity_map)
        .map(|(c, e)| (sys.coord(*c).name.clone(), *e))
        .unzip();
    for (n, e) in names.iter().zip(qd) {
        s.formulas.push(f("velocity map", dot_tex(n), tex(sys, e)));
    }
    s
}

/// A coordinate's rate: the dot on the head of its name, the subscript after it
/// (`beta_a` → `\dot{\beta}_{a}`).
pub fn dot_tex(name: &str) -> String {
    let t = name_tex(name);
    match t.find("_{") {
        Some(k) => format!("\\dot{{{}}}{}", &t[..k], &t[k..]),
        None => format!("\\dot{{{t}}}"),
    }
}

fn reduced(sys: &mut System, eqs: &Equations) -> Section {
    let ind = coord_tex(sys, &eqs.independent);
    let mut s = Section {
        title: "Reduced equations".into(),
        intro: r"$\bar M(q)\,\ddot q_2 + \bar N(q, \dot q_2) = \bar B u + R$, with $\bar M = C^T M C$ (its upper triangle) and $\bar N$ collected by the velocity products.".into(),
        formulas: vec![],
        compact: false,
    };
    let n = ind.len();
    for i in 0..n {
        for j in i..n {
            let m = eqs.mass.get(i, j);
            if !sys.pool.is_zero(m) {
                s.formulas.push(f(
                    "mass matrix",
                    format!("\\bar{{M}}_{{{}, {}}}", ind[i], ind[j]),
                    tex(sys, m),
                ));
            }
        }
    }
    let vars = velocity_symbols(sys);
    for (i, name) in ind.iter().enumerate() {
        let terms = collected(&mut sys.pool, eqs.forcing[i], &vars);
        s.formulas.push(f(
            "forcing, collected by velocity products",
            format!("\\bar{{N}}_{{{name}}}"),
            collected_tex(sys, &terms),
        ));
    }
    let inputs: Vec<String> = eqs.input_names.iter().map(|u| name_tex(u)).collect();
    s.formulas.extend(matrix_formulas(
        sys,
        "\\bar{B}",
        &eqs.input,
        &ind,
        &inputs,
        "input matrix",
    ));
    for (i, name) in ind.iter().enumerate() {
        if !sys.pool.is_zero(eqs.remainder[i]) {
            s.formulas.push(f(
                "remainder",
                format!("R_{{{name}}}"),
                tex(sys, eqs.remainder[i]),
            ));
        }
    }
    s
}

/// `Σ (coefficient) · monomial`, the coefficient in parentheses when it is a sum.
fn collected_tex(sys: &System, terms: &[(ExprId, ExprId)]) -> String {
    if terms.is_empty() {
        return "0".into();
    }
    let mut out = String::new();
    for (k, (m, c)) in terms.iter().enumerate() {
        let ct = tex(sys, *c);
        let sum = split_terms(&ct).len() > 1;
        let one = sys.pool.is_one(*m);
        let body = match (sum, one) {
            (_, true) => ct,
            (true, false) => format!("({ct})\\, {}", tex(sys, *m)),
            (false, false) => format!("{ct}\\, {}", tex(sys, *m)),
        };
        if k > 0 {
            match body.strip_prefix('-') {
                Some(rest) => out += &format!(" - {rest}"),
                None => out += &format!(" + {body}"),
            }
        } else {
            out += &body;
        }
    }
    out
}

/// A DAG-form model: its constraint rows by origin and the reduced equations as the
/// straight-line program after CSE (temporaries `t_k`, then the outputs).
fn dag_sections(sys: &mut System, eqs: &Equations) -> Vec<Section> {
    let ind = coord_tex(sys, &eqs.independent);
    let (labels, outs) = dag_outputs(sys, eqs, &ind);
    let cse = sys.pool.cse(&outs);
    let mut program = Section {
        title: "Reduced equations after CSE".into(),
        intro: format!(
            r"$\bar M(q)\,\ddot q_2 + \bar N(q, \dot q_2) = \bar B u + R$ and $\dot q = C(q)\,\dot q_2 + d$, never expanded (the DAG form): {} temporaries $t_k$, then the outputs.",
            cse.temps.len()
        ),
        formulas: vec![],
        compact: true,
    };
    if cse.temps.len() > super::report::MAX_LISTED_TEMPORARIES {
        program.intro += " Too many temporaries to list; the generated code has every line.";
        return vec![program];
    }
    let (temps, exprs) = sys
        .pool
        .cse_listing_latex(&cse, &LatexOptions { short_trig: true });
    for (k, t) in temps.into_iter().enumerate() {
        program
            .formulas
            .push(f("temporary", format!("t_{{{}}}", k + 1), t));
    }
    for (l, e) in labels.into_iter().zip(exprs) {
        program.formulas.push(f("output", l, e));
    }
    vec![program]
}

fn dag_outputs(sys: &System, eqs: &Equations, ind: &[String]) -> (Vec<String>, Vec<ExprId>) {
    let mut labels = Vec::new();
    let mut outs = Vec::new();
    let n = ind.len();
    for i in 0..n {
        for j in i..n {
            labels.push(format!("\\bar{{M}}_{{{}, {}}}", ind[i], ind[j]));
            outs.push(eqs.mass.get(i, j));
        }
    }
    for (i, name) in ind.iter().enumerate() {
        labels.push(format!("\\bar{{N}}_{{{name}}}"));
        outs.push(eqs.forcing[i]);
    }
    for (i, name) in ind.iter().enumerate() {
        for (j, u) in eqs.input_names.iter().enumerate() {
            if !sys.pool.is_zero(eqs.input.get(i, j)) {
                labels.push(format!("\\bar{{B}}_{{{name}, {}}}", name_tex(u)));
                outs.push(eqs.input.get(i, j));
            }
        }
    }
    for (c, e) in eqs.coords.iter().zip(&eqs.velocity_map) {
        labels.push(dot_tex(&sys.coord(*c).name));
        outs.push(*e);
    }
    (labels, outs)
}

/// The summands of a LaTeX sum at its top level (outside braces and environments), each with
/// its sign (`-` kept, `+` dropped after the first).
pub fn split_terms(tex: &str) -> Vec<String> {
    let b = tex.as_bytes();
    let (mut depth, mut env, mut start) = (0i32, 0i32, 0usize);
    let mut terms = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'{' => depth += 1,
            b'}' => depth -= 1,
            b'\\' if tex[i..].starts_with("\\begin{") || tex[i..].starts_with("\\left") => env += 1,
            b'\\' if tex[i..].starts_with("\\end{") || tex[i..].starts_with("\\right") => env -= 1,
            b' ' if depth == 0
                && env == 0
                && i > start
                && (tex[i..].starts_with(" + ") || tex[i..].starts_with(" - ")) =>
            {
                terms.push(tex[start..i].to_string());
                start = if b[i + 1] == b'+' { i + 3 } else { i + 1 };
                i += 2;
            }
            _ => {}
        }
        i += 1;
    }
    terms.push(tex[start..].to_string());
    terms
        .into_iter()
        .map(|t| t.replace("- ", "-").trim().to_string())
        .filter(|t| !t.is_empty())
        .collect()
}

/// How wide a piece of LaTeX sets, roughly, in characters: a command counts as one, braces,
/// `^`, `_` and spaces as none.
pub fn width(tex: &str) -> usize {
    let mut w = 0;
    let mut chars = tex.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' => {
                while chars.peek().is_some_and(|c| c.is_ascii_alphabetic()) {
                    chars.next();
                }
                w += 1;
            }
            '{' | '}' | '^' | '_' | ' ' => {}
            _ => w += 1,
        }
    }
    w
}

/// A sum's terms packed into lines of about `max` characters: the first line starts with
/// the first term, the rest with their own sign.
pub fn break_lines(terms: &[String], max: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for (k, t) in terms.iter().enumerate() {
        let piece = match (k, t.strip_prefix('-')) {
            (0, _) => t.clone(),
            (_, Some(rest)) => format!("- {rest}"),
            (_, None) => format!("+ {t}"),
        };
        if !cur.is_empty() && width(&cur) + width(&piece) > max {
            lines.push(std::mem::take(&mut cur));
        }
        if !cur.is_empty() {
            cur.push(' ');
        }
        cur += &piece;
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_split_at_their_top_level_only() {
        let t =
            split_terms(r"a + \frac{b + c}{d} - e \left(f + g\right) + \begin{bmatrix} 1 & -2 \end{bmatrix}");
        assert_eq!(
            t,
            vec![
                "a",
                r"\frac{b + c}{d}",
                r"-e \left(f + g\right)",
                r"\begin{bmatrix} 1 & -2 \end{bmatrix}"
            ]
        );
        assert_eq!(split_terms("-x"), vec!["-x"]);
    }

    #[test]
    fn lines_keep_every_term_and_sign() {
        let terms: Vec<String> = (0..40)
            .map(|k| {
                if k % 3 == 0 {
                    format!("-x_{{{k}}}")
                } else {
                    format!("y_{{{k}}}")
                }
            })
            .collect();
        let lines = break_lines(&terms, 20);
        assert!(lines.len() > 5);
        let joined = lines.join(" ");
        assert_eq!(split_terms(&joined), terms);
        assert!(lines.iter().all(|l| width(l) <= 24), "{lines:?}");
    }

    #[test]
    fn numbers_in_scientific_notation_use_times_ten() {
        assert_eq!(number_tex(8.05), "8.05");
        assert_eq!(number_tex(1.5e-7), r"1.5\times 10^{-7}");
        assert_eq!(number_tex(2.0e9), r"2\times 10^{9}");
    }
}
