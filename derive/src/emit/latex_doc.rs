//! The linear models typeset ([`linear_sections`]) and the standalone LaTeX document of a
//! model ([`latex_document`]): `article` with `amsmath` only (both in every TeX
//! distribution's base), every formula an `align*` whose long sums are broken into lines.

use super::typeset::{
    break_lines, dot_tex, f, matrix_formulas, name_tex, split_terms, width, Formula, Section, Typeset,
};
use crate::analysis::Analysis;
use crate::linear::LinearModel;
use crate::system::System;
use expr::latex::LatexOptions;
use expr::ExprId;

fn tex(sys: &System, e: ExprId) -> String {
    sys.pool.to_latex(e, &LatexOptions { short_trig: true })
}

/// A polynomial in `s` from its coefficients of `s⁰, s¹, …`.
fn poly_tex(sys: &System, coeffs: &[ExprId]) -> String {
    let mut terms = Vec::new();
    for (k, &c) in coeffs.iter().enumerate().rev() {
        if sys.pool.is_zero(c) {
            continue;
        }
        let ct = tex(sys, c);
        let power = match k {
            0 => String::new(),
            1 => "s".into(),
            _ => format!("s^{{{k}}}"),
        };
        let sum = split_terms(&ct).len() > 1;
        terms.push(match (k, sys.pool.is_one(c), sum) {
            (0, _, _) => ct,
            (_, true, _) => power,
            (_, false, true) => format!("({ct})\\, {power}"),
            (_, false, false) => format!("{ct}\\, {power}"),
        });
    }
    if terms.is_empty() {
        return "0".into();
    }
    let mut out = terms[0].clone();
    for t in &terms[1..] {
        match t.strip_prefix('-') {
            Some(r) => out += &format!(" - {r}"),
            None => out += &format!(" + {t}"),
        }
    }
    out
}

/// A transfer function as one fraction when it fits a line, else `n(s)/d(s)` with the
/// numerator and denominator polynomials given after it, each broken into lines.
fn transfer_formulas(sys: &System, t: &crate::analysis_parts::Transfer) -> Vec<Formula> {
    let (y, u) = (name_tex(&t.output), name_tex(&t.input));
    let note = format!("transfer function {} → {}", t.input, t.output);
    let lhs = format!("H_{{{y}, {u}}}(s)");
    let (num, den) = (poly_tex(sys, &t.num), poly_tex(sys, &t.den));
    if num.len() + den.len() < 160 {
        return vec![f(note, lhs, format!("\\frac{{{num}}}{{{den}}}"))];
    }
    let (n, d) = (format!("n_{{{y}, {u}}}(s)"), format!("d_{{{y}, {u}}}(s)"));
    vec![
        f(note.clone(), lhs, format!("\\frac{{{n}}}{{{d}}}")),
        f(format!("{note}: numerator"), n, num),
        f(format!("{note}: denominator"), d, den),
    ]
}

/// One linear model's section: its state, A, B, E (when not I), C, D, the characteristic
/// polynomial, the controllability and observability determinants and the transfer
/// functions, as the analysis found them.
pub fn linear_section(sys: &System, m: &LinearModel, an: &Analysis) -> Section {
    let x: Vec<String> = m.state_vars.iter().map(|v| state_tex(sys, v)).collect();
    let mut s = Section {
        title: format!("Linear model `{}`", m.name),
        compact: false,
        intro: format!(
            r"{}$\dot x = A x + B u$, $y = C x + D u$ about the operating point.",
            heading_of(m)
        ),
        formulas: vec![f(
            "state (deviations from the operating point)",
            "x",
            format!("({})", x.join(", ")),
        )],
    };
    let u: Vec<String> = m.inputs.iter().map(|n| name_tex(n)).collect();
    let y: Vec<String> = m.outputs.iter().map(|n| name_tex(n)).collect();
    s.formulas
        .extend(matrix_formulas(sys, "A", &an.a, &x, &x, "state matrix"));
    s.formulas
        .extend(matrix_formulas(sys, "B", &an.b, &x, &u, "input matrix"));
    s.formulas
        .extend(matrix_formulas(sys, "C", &an.c, &y, &x, "output matrix"));
    s.formulas
        .extend(matrix_formulas(sys, "D", &an.d, &y, &u, "feedthrough"));
    s.formulas.extend(at_values(sys, an));
    s.formulas.push(f(
        "characteristic polynomial",
        "\\det(sI - A)",
        poly_tex(sys, &an.charpoly),
    ));
    if let Some(d) = an.ctrb_det {
        s.formulas
            .push(f("controllability", "\\det \\mathcal{C}", tex(sys, d)));
    }
    if let Some(d) = an.obsv_det {
        s.formulas
            .push(f("observability", "\\det \\mathcal{O}", tex(sys, d)));
    }
    for t in &an.transfer {
        s.formulas.extend(transfer_formulas(sys, t));
    }
    if let Some(v) = &an.at_values {
        s.intro += &format!(" Taken at the parameter values ({v}).");
    }
    s
}

/// A linear state's name: a coordinate, or the dot on it for its rate.
fn state_tex(sys: &System, v: &crate::system::StateVar) -> String {
    match v {
        crate::system::StateVar::Position(c) => name_tex(&sys.coord(*c).name),
        crate::system::StateVar::Rate(c) => dot_tex(&sys.coord(*c).name),
    }
}

/// A number to six significant digits, for the matrices at the parameter values.
fn value_tex(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.5e}");
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    let e: i32 = e.parse().unwrap_or(0);
    if (-3..5).contains(&e) {
        let digits = (5 - e).max(0) as usize;
        let t = format!("{v:.digits$}");
        let t = if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        };
        return t;
    }
    let m = m.trim_end_matches('0').trim_end_matches('.');
    format!("{m}\\times 10^{{{e}}}")
}

/// A model's matrices at the spec's parameter values, as `bmatrix`es of numbers.
fn at_values(sys: &System, an: &Analysis) -> Vec<Formula> {
    let Ok(b) = crate::control::bindings(sys, &[]) else {
        return vec![];
    };
    let mut out = Vec::new();
    for (sym, m) in [("A", &an.a), ("B", &an.b), ("C", &an.c), ("D", &an.d)] {
        let Ok(v) = crate::control::numeric(&sys.pool, m, &b) else {
            continue;
        };
        if v.ncols() == 0 || v.nrows() == 0 || v.ncols() > 12 {
            continue;
        }
        let rows: Vec<String> = (0..v.nrows())
            .map(|i| {
                (0..v.ncols())
                    .map(|j| value_tex(v[(i, j)]))
                    .collect::<Vec<_>>()
                    .join(" & ")
            })
            .collect();
        out.push(f(
            "at the spec's parameter values",
            format!("{sym}\\big|_{{p}}"),
            format!("\\begin{{bmatrix}} {} \\end{{bmatrix}}", rows.join(" \\\\ ")),
        ));
    }
    out
}

/// "TITLE (SOURCE). " of a linear model, as much of it as the spec gives.
fn heading_of(m: &LinearModel) -> String {
    match (m.title.is_empty(), m.source.is_empty()) {
        (true, true) => String::new(),
        (false, true) => format!("{}. ", plain(&m.title)),
        (true, false) => format!("({}). ", plain(&m.source)),
        (false, false) => format!("{} ({}). ", plain(&m.title), plain(&m.source)),
    }
}

/// Every linear model of an analysis, typeset.
pub fn linear_sections(sys: &System, la: &crate::LinearAnalysis) -> Vec<Section> {
    la.linearization
        .models
        .iter()
        .zip(&la.analyses)
        .map(|(m, an)| linear_section(sys, m, an))
        .collect()
}

/// Text with `$…$` inline math for LaTeX: the text outside the math escaped
/// ([`text_tex`]), the math as it is.
pub fn prose_tex(s: &str) -> String {
    prose_parts(s)
        .into_iter()
        .map(|(math, p)| if math { format!("${p}$") } else { text_tex(&p) })
        .collect()
}

/// Text split at its unescaped `$`: `(is math, piece)`; `\$` is a dollar sign in the text.
pub fn prose_parts(s: &str) -> Vec<(bool, String)> {
    let mut parts = vec![(false, String::new())];
    let mut chars = s.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'$') => {
                chars.next();
                parts.last_mut().unwrap().1.push('$');
            }
            '$' => {
                let math = !parts.last().unwrap().0;
                parts.push((math, String::new()));
            }
            c => parts.last_mut().unwrap().1.push(c),
        }
    }
    parts.retain(|p| !p.1.is_empty());
    parts
}

/// User text (a spec's title) for a prose field: its dollar signs escaped.
pub fn plain(s: &str) -> String {
    s.replace('$', "\\$")
}

/// Text for LaTeX outside math: its special characters escaped.
pub fn text_tex(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '#' | '$' | '%' | '&' | '_' | '{' | '}' => {
                o.push('\\');
                o.push(c);
            }
            '\\' => o.push_str("\\textbackslash{}"),
            '^' => o.push_str("\\textasciicircum{}"),
            '~' => o.push_str("\\textasciitilde{}"),
            '`' => o.push('\''),
            c if c.is_ascii() => o.push(c),
            c => o.push_str(&unicode_tex(c)),
        }
    }
    o
}

/// The few non-ASCII characters rollgen's notes use, for `pdflatex` (no Unicode engine
/// needed); anything else becomes `?`.
fn unicode_tex(c: char) -> String {
    let greek = [
        ('α', "alpha"),
        ('β', "beta"),
        ('γ', "gamma"),
        ('θ', "theta"),
        ('φ', "phi"),
        ('ψ', "psi"),
        ('δ', "delta"),
        ('λ', "lambda"),
        ('μ', "mu"),
        ('ω', "omega"),
        ('Ω', "Omega"),
    ];
    if let Some((_, g)) = greek.iter().find(|(g, _)| *g == c) {
        return format!("$\\{g}$");
    }
    match c {
        '—' => "---".into(),
        '–' => "--".into(),
        '−' => "$-$".into(),
        '→' => "$\\to$".into(),
        '×' => "$\\times$".into(),
        '·' => "$\\cdot$".into(),
        '≈' => "$\\approx$".into(),
        '°' => "$^\\circ$".into(),
        '²' => "$^2$".into(),
        '₂' => "$_2$".into(),
        'ᵀ' => "$^T$".into(),
        '̇' => String::new(),
        '̈' => String::new(),
        '̄' => String::new(),
        '‘' | '’' => "'".into(),
        '“' | '”' => "\"".into(),
        _ => "?".into(),
    }
}

/// Target width of a broken line, in characters of typeset math (article, 17 cm text, `\small`).
const LINE_CHARS: usize = 78;

/// Widest unbreakable piece (a fraction, a parenthesised product) a formula may hold, in
/// characters: TeX cannot set a box wider than about 5.7 m (16384 pt), which a piece of
/// some 3,000 characters reaches.
pub const MAX_ATOM_CHARS: usize = 1500;

/// One formula as an `align*`: `lhs &= first line \\ &\quad next line …`; a formula with a
/// piece too wide for any page is replaced by a note saying where to read it.
fn align(fm: &Formula, name: &str) -> String {
    let terms = split_terms(&fm.rhs);
    if let Some(w) = terms
        .iter()
        .map(|t| width(t))
        .max()
        .filter(|w| *w > MAX_ATOM_CHARS)
    {
        return format!(
            "\\begin{{align*}}\n{} &= \\text{{(an unbreakable piece of {w} characters: too wide to set; see \\texttt{{{}.txt}})}}\n\\end{{align*}}\n",
            fm.lhs,
            text_tex(name)
        );
    }
    let lines = break_lines(&terms, LINE_CHARS);
    let mut s = format!(
        "\\begin{{align*}}\n{} &= {}",
        fm.lhs,
        lines.first().map_or("0", String::as_str)
    );
    for l in lines.iter().skip(1) {
        s += &format!(" \\\\\n &\\quad {l}");
    }
    wrap_source(&(s + "\n\\end{align*}\n"))
}

/// Longest source line written (TeX reads a line into a buffer of 200,000 characters).
const SOURCE_LINE: usize = 100;

/// `s` with its long lines broken at spaces (a space and a line break are the same to TeX
/// in math mode).
fn wrap_source(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + s.len() / SOURCE_LINE);
    for line in s.split_inclusive('\n') {
        let mut col = 0;
        for (k, word) in line.split(' ').enumerate() {
            if k > 0 {
                if col + word.len() > SOURCE_LINE {
                    out.push('\n');
                    col = 0;
                } else {
                    out.push(' ');
                    col += 1;
                }
            }
            out += word;
            col += word.len();
        }
    }
    out
}

/// A model's typeset equations (and linear models) as a standalone LaTeX document.
pub fn latex_document(t: &Typeset, linear: &[Section]) -> String {
    let mut d = String::from(PREAMBLE);
    d += &format!(
        "\\title{{{}}}\n\\author{{derived by rollgen from the spec \\texttt{{{}}}}}\n\\date{{{}}}\n",
        text_tex(&t.title),
        text_tex(&t.name),
        text_tex(&t.source)
    );
    d += "\\begin{document}\n\\maketitle\n\\small\n";
    for s in t.sections.iter().chain(linear) {
        d += &format!("\n\\section*{{{}}}\n", text_tex(&s.title));
        if !s.intro.is_empty() {
            d += &format!("{}\n\n", prose_tex(&s.intro));
        }
        for fm in &s.formulas {
            d += &align(fm, &t.name);
        }
    }
    d + "\n\\end{document}\n"
}

/// The preamble of [`latex_document`]: only `amsmath`, from the base of every distribution.
pub const PREAMBLE: &str = "% Generated by rollgen (`rollgen derive SPEC --format latex`); do not edit.
% Build with: pdflatex FILE.tex (needs only LaTeX's base and amsmath).
\\documentclass[a4paper]{article}
\\usepackage{amsmath}
\\allowdisplaybreaks
\\setlength{\\textwidth}{17cm}
\\setlength{\\oddsidemargin}{-0.46cm}
\\setlength{\\textheight}{24cm}
\\setlength{\\topmargin}{-1.5cm}
\\setlength{\\parindent}{0pt}
\\setcounter{MaxMatrixCols}{20}
";
