//! The LaTeX printer, in the thesis's notation: `\frac{1}{2} m R^{2} \dot{\alpha}^{2}`.
//!
//! Terms and factors come in the same structural order as the text printer's. Factors are
//! juxtaposed (`m g R`, with `\cdot` only before a digit), negative exponents make a
//! `\frac{}{}`, exponent `1/2` a `\sqrt{}` and `1/n` a `\sqrt[n]{}`. Symbol names map through
//! [`symbol_latex`]; time derivatives of a coordinate get `\dot{}` / `\ddot{}` on the
//! coordinate's name, whatever the derivative symbol happens to be called.

use crate::num::Q;
use crate::pool::order::Order;
use crate::pool::{ExprId, Func, Node, Pool, SymId, SymKind};
use crate::print::Fraction;

/// Choices of notation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LatexOptions {
    /// Print `sin(β)` as `S_{\beta}` and `cos(β)` as `C_{\beta}` when the argument is a single
    /// symbol.
    pub short_trig: bool,
}

impl Pool {
    /// `e` as a LaTeX math-mode string.
    ///
    /// ```
    /// use expr::{LatexOptions, Pool};
    /// let mut pool = Pool::new();
    /// pool.coord("beta").unwrap();
    /// let e = pool.parse("m*g*l*cos(beta) + 1/2*m*betad^2").unwrap();
    /// let opts = LatexOptions { short_trig: true };
    /// assert_eq!(pool.to_latex(e, &opts), r"g l m C_{\beta} + \frac{1}{2} \dot{\beta}^{2} m");
    /// ```
    pub fn to_latex(&self, e: ExprId, opts: &LatexOptions) -> String {
        let ord = Order::new(self);
        let mut p = Latex {
            pool: self,
            ord: &ord,
            opts,
        };
        p.expr(e)
    }

    /// The LaTeX of one symbol, as [`Pool::to_latex`] prints it (`\dot{\beta}` for a rate).
    pub fn symbol_tex(&self, s: SymId, opts: &LatexOptions) -> String {
        let ord = Order::new(self);
        Latex {
            pool: self,
            ord: &ord,
            opts,
        }
        .sym(s)
    }
}

const GREEK: [&str; 30] = [
    "alpha",
    "beta",
    "gamma",
    "delta",
    "epsilon",
    "varepsilon",
    "zeta",
    "eta",
    "theta",
    "vartheta",
    "iota",
    "kappa",
    "lambda",
    "mu",
    "nu",
    "xi",
    "pi",
    "varpi",
    "rho",
    "varrho",
    "sigma",
    "varsigma",
    "tau",
    "upsilon",
    "phi",
    "varphi",
    "chi",
    "psi",
    "omega",
    "digamma",
];

const GREEK_UPPER: [&str; 11] = [
    "Gamma", "Delta", "Theta", "Lambda", "Xi", "Pi", "Sigma", "Upsilon", "Phi", "Psi", "Omega",
];

/// Capital Greek letters that look like Latin ones have no LaTeX command.
const GREEK_LATIN: [(&str, &str); 13] = [
    ("Alpha", "A"),
    ("Beta", "B"),
    ("Epsilon", "E"),
    ("Zeta", "Z"),
    ("Eta", "H"),
    ("Iota", "I"),
    ("Kappa", "K"),
    ("Mu", "M"),
    ("Nu", "N"),
    ("Omicron", "O"),
    ("Rho", "P"),
    ("Tau", "T"),
    ("Chi", "X"),
];

fn greek(s: &str) -> Option<String> {
    if GREEK.contains(&s) || GREEK_UPPER.contains(&s) {
        return Some(format!("\\{s}"));
    }
    if s == "omicron" {
        return Some("o".to_string());
    }
    GREEK_LATIN
        .iter()
        .find(|(g, _)| *g == s)
        .map(|(_, l)| l.to_string())
}

/// LaTeX for literal text: special characters escaped.
fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '#' | '$' | '%' | '&' | '_' | '{' | '}' => {
                out.push('\\');
                out.push(c);
            }
            '\\' => out.push_str("\\backslash{}"),
            '^' => out.push_str("\\hat{}"),
            '~' => out.push_str("\\sim{}"),
            ' ' => out.push_str("\\ "),
            _ => out.push(c),
        }
    }
    out
}

/// A name's head and its subscript (`"_{a,1}"` or empty), in LaTeX.
fn name_parts(name: &str) -> (String, String) {
    let identifier = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    let mut parts = name.split('_');
    let head = parts.next().unwrap_or("");
    if !identifier || head.is_empty() {
        return (format!("\\mathit{{{}}}", escape(name)), String::new());
    }
    // Trailing digits of the head are a subscript: `l1` is l₁.
    let letters = head.trim_end_matches(|c: char| c.is_ascii_digit());
    let (letters, digits) = if letters.is_empty() {
        (head, "")
    } else {
        (letters, &head[letters.len()..])
    };
    let mut subs: Vec<String> = Vec::new();
    let head = match (greek(letters), camel_split(letters)) {
        (Some(g), _) => g,
        (None, _) if letters.chars().count() == 1 => letters.to_string(),
        (None, Some((h, rest))) => {
            subs.push(rest.to_string());
            greek(h).unwrap_or_else(|| h.to_string())
        }
        (None, None) => format!("\\mathit{{{letters}}}"),
    };
    if !digits.is_empty() {
        subs.push(digits.to_string());
    }
    subs.extend(
        parts
            .filter(|p| !p.is_empty())
            .map(|p| greek(p).unwrap_or_else(|| p.to_string())),
    );
    let sub = if subs.is_empty() {
        String::new()
    } else {
        format!("_{{{}}}", subs.join(","))
    };
    (head, sub)
}

/// A name written as a letter or a Greek letter's name followed by a capital that starts its
/// subscript, the way mechanics writes per-body quantities: `mB` → (`m`, `B`), `thetaR` →
/// (`theta`, `R`), `IRxx` → (`I`, `Rxx`). `None` for anything else (`mass`, `Rw`).
fn camel_split(letters: &str) -> Option<(&str, &str)> {
    let k = letters
        .char_indices()
        .skip(1)
        .find(|(_, c)| c.is_ascii_uppercase())?
        .0;
    let (h, rest) = letters.split_at(k);
    let head_ok = h.len() == 1 || (greek(h).is_some() && h.chars().all(|c| c.is_ascii_lowercase()));
    head_ok.then_some((h, rest))
}

/// LaTeX for a symbol name: Greek names become letters (`beta` → `\beta`, `Omega` →
/// `\Omega`), what follows `_` a subscript (`I_xw` → `I_{xw}`, `beta_a` → `\beta_{a}`), as do
/// trailing digits (`l1` → `l_{1}`), as does a capital after a letter or a Greek name (`mB` →
/// `m_{B}`, `thetaR` → `\theta_{R}`); other multi-letter names are set in `\mathit{}`.
pub fn symbol_latex(name: &str) -> String {
    let (head, sub) = name_parts(name);
    head + &sub
}

struct Latex<'a, 'p> {
    pool: &'p Pool,
    ord: &'a Order<'p>,
    opts: &'a LatexOptions,
}

impl Latex<'_, '_> {
    fn expr(&mut self, e: ExprId) -> String {
        match self.pool.node(e) {
            Node::Num(q) => num(q),
            Node::Sym(s) => self.sym(*s),
            Node::Pi => "\\pi".to_string(),
            Node::Add { constant, .. } => {
                let mut out = String::new();
                for (i, (t, c)) in self.ord.terms(e).iter().enumerate() {
                    out.push_str(match (i, c.is_negative()) {
                        (0, false) => "",
                        (0, true) => "-",
                        (_, false) => " + ",
                        (_, true) => " - ",
                    });
                    let f = self.ord.factors(*t);
                    out.push_str(&self.product(&Fraction::new(c, &f)));
                }
                if !constant.is_zero() {
                    out.push_str(if constant.is_negative() { " - " } else { " + " });
                    out.push_str(&num(&constant.abs()));
                }
                out
            }
            Node::Mul { coeff, .. } => {
                let f = Fraction::new(coeff, &self.ord.factors(e));
                let sign = if f.negative { "-" } else { "" };
                format!("{sign}{}", self.product(&f))
            }
            Node::Func(f, a) => self.func(*f, *a, None),
            Node::Atan2(y, x) => {
                format!(
                    "\\operatorname{{atan2}}\\left({}, {}\\right)",
                    self.expr(*y),
                    self.expr(*x)
                )
            }
        }
    }

    fn sym(&self, s: SymId) -> String {
        if let Some(l) = self.pool.latex_override(s) {
            return l.to_string();
        }
        let sym = self.pool.symbol(s);
        let SymKind::Time { base, order } = sym.kind else {
            return symbol_latex(&sym.name);
        };
        if order == 0 {
            return symbol_latex(&sym.name);
        }
        let (head, sub) = name_parts(self.pool.symbol_name(base));
        match order {
            1 => format!("\\dot{{{head}}}{sub}"),
            2 => format!("\\ddot{{{head}}}{sub}"),
            3 => format!("\\dddot{{{head}}}{sub}"),
            4 => format!("\\ddddot{{{head}}}{sub}"),
            n => format!("{head}{sub}^{{({n})}}"),
        }
    }

    /// A product without its sign.
    fn product(&mut self, f: &Fraction) -> String {
        if f.down.is_empty() {
            let mut parts = Vec::new();
            if !f.den_coeff.is_one() {
                parts.push(format!("\\frac{{{}}}{{{}}}", f.num_coeff, f.den_coeff));
            } else if !f.num_coeff.is_one() || f.up.is_empty() {
                parts.push(f.num_coeff.to_string());
            }
            for (b, k) in &f.up {
                parts.push(self.factor(*b, k));
            }
            return juxtapose(&parts);
        }
        let top = self.side(&f.num_coeff, &f.up);
        let bottom = self.side(&f.den_coeff, &f.down);
        format!("\\frac{{{top}}}{{{bottom}}}")
    }

    /// One side of a `\frac`: a lone factor to the first power needs no parentheses there.
    fn side(&mut self, coeff: &Q, factors: &[(ExprId, Q)]) -> String {
        match factors {
            [] => coeff.to_string(),
            [(b, k)] if coeff.is_one() && k.is_one() => self.expr(*b),
            _ => {
                let mut parts = Vec::new();
                if !coeff.is_one() {
                    parts.push(coeff.to_string());
                }
                for (b, k) in factors {
                    parts.push(self.factor(*b, k));
                }
                juxtapose(&parts)
            }
        }
    }

    /// `b^k` for a positive exponent.
    fn factor(&mut self, b: ExprId, k: &Q) -> String {
        if *k == Q::frac(1, 2) {
            return format!("\\sqrt{{{}}}", self.expr(b));
        }
        if !k.is_integer() && k.recip().is_integer() {
            return format!("\\sqrt[{}]{{{}}}", k.denom(), self.expr(b));
        }
        if k.is_one() {
            return self.base(b);
        }
        let ks = if k.is_integer() {
            k.to_string()
        } else {
            format!("{}/{}", k.numer(), k.denom())
        };
        if let Node::Func(f @ (Func::Sin | Func::Cos | Func::Tan), a) = self.pool.node(b) {
            return self.func(*f, *a, Some(&ks));
        }
        format!("{}^{{{ks}}}", self.base(b))
    }

    /// `e` as a power base (or a factor), parenthesised unless it is an atom.
    fn base(&mut self, e: ExprId) -> String {
        let parens = match self.pool.node(e) {
            Node::Sym(_) | Node::Pi | Node::Atan2(..) => false,
            Node::Func(f, _) => *f == Func::Exp,
            Node::Num(q) => q.is_negative() || !q.is_integer(),
            Node::Add { .. } | Node::Mul { .. } => true,
        };
        let s = self.expr(e);
        if parens {
            format!("\\left({s}\\right)")
        } else {
            s
        }
    }

    /// A function call, raised to `power` when given (`\sin^{2}(x)`).
    fn func(&mut self, f: Func, a: ExprId, power: Option<&str>) -> String {
        let pw = power.map(|p| format!("^{{{p}}}")).unwrap_or_default();
        if self.opts.short_trig && matches!(f, Func::Sin | Func::Cos) {
            if let Some(s) = self.pool.as_sym(a) {
                let letter = if f == Func::Sin { 'S' } else { 'C' };
                return format!("{letter}_{{{}}}{pw}", self.sym(s));
            }
        }
        let arg = self.expr(a);
        let atom = match self.pool.node(a) {
            Node::Sym(_) | Node::Pi => true,
            Node::Num(q) => q.is_integer() && !q.is_negative(),
            _ => false,
        };
        let arg = if atom {
            format!("({arg})")
        } else {
            format!("\\left({arg}\\right)")
        };
        match f {
            Func::Sin => format!("\\sin{pw}{arg}"),
            Func::Cos => format!("\\cos{pw}{arg}"),
            Func::Tan => format!("\\tan{pw}{arg}"),
            Func::Ln => format!("\\ln{pw}{arg}"),
            Func::Sign => format!("\\operatorname{{sign}}{pw}{arg}"),
            Func::Abs => format!("\\left|{}\\right|{pw}", self.expr(a)),
            Func::Exp => format!("e^{{{}}}{pw}", self.expr(a)),
        }
    }
}

fn num(q: &Q) -> String {
    if q.is_integer() {
        return q.to_string();
    }
    let sign = if q.is_negative() { "-" } else { "" };
    format!("{sign}\\frac{{{}}}{{{}}}", q.numer().magnitude(), q.denom())
}

/// Factors side by side; `\cdot` where a digit would run into the previous factor.
fn juxtapose(parts: &[String]) -> String {
    let mut out = String::new();
    for (i, p) in parts.iter().enumerate() {
        if i > 0 {
            out.push_str(if p.starts_with(|c: char| c.is_ascii_digit()) {
                " \\cdot "
            } else {
                " "
            });
        }
        out.push_str(p);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn latex(pool: &mut Pool, src: &str, short_trig: bool) -> String {
        let e = pool.parse(src).unwrap_or_else(|err| panic!("{src:?}: {err}"));
        pool.to_latex(e, &LatexOptions { short_trig })
    }

    #[test]
    fn symbol_names() {
        let cases = [
            ("alpha", "\\alpha"),
            ("beta_a", "\\beta_{a}"),
            ("I_xw", "I_{xw}"),
            ("l1", "l_{1}"),
            ("theta12", "\\theta_{12}"),
            ("alpha2_w", "\\alpha_{2,w}"),
            ("x_1_2", "x_{1,2}"),
            ("theta_alpha", "\\theta_{\\alpha}"),
            ("m", "m"),
            ("R", "R"),
            ("Omega", "\\Omega"),
            ("Gamma_w", "\\Gamma_{w}"),
            ("Mu", "M"),
            ("omicron", "o"),
            ("lambda", "\\lambda"),
            ("mass", "\\mathit{mass}"),
            ("thetaB", "\\theta_{B}"),
            ("IRxx", "I_{Rxx}"),
            ("mB", "m_{B}"),
            ("IBxz", "I_{Bxz}"),
            ("Rw_2", "\\mathit{Rw}_{2}"),
            ("a__b", "a_{b}"),
            ("x_", "x"),
            ("_x", "\\mathit{\\_x}"),
            ("a#b", "\\mathit{a\\#b}"),
            ("betad", "\\mathit{betad}"),
        ];
        for (name, want) in cases {
            assert_eq!(symbol_latex(name), want, "{name}");
        }
        for g in GREEK.iter().chain(GREEK_UPPER.iter()) {
            assert_eq!(symbol_latex(g), format!("\\{g}"));
        }
    }

    #[test]
    fn time_derivatives_by_kind() {
        let mut pool = Pool::new();
        let (q, qd, qdd) = pool.coord("alpha").unwrap();
        let o = LatexOptions::default();
        assert_eq!(pool.to_latex(q, &o), "\\alpha");
        assert_eq!(pool.to_latex(qd, &o), "\\dot{\\alpha}");
        assert_eq!(pool.to_latex(qdd, &o), "\\ddot{\\alpha}");
        let q3 = pool.dt(qdd);
        assert_eq!(pool.to_latex(q3, &o), "\\dddot{\\alpha}");
        let (_, bd, _) = pool.coord("beta_a").unwrap();
        assert_eq!(pool.to_latex(bd, &o), "\\dot{\\beta}_{a}");
        // The derivative of `gamma` is named `gammad_dt` because a constant `gammad` exists;
        // its LaTeX comes from its kind, not its name.
        let mut pool = Pool::new();
        let gammad = pool.sym("gammad");
        let (_, gd, _) = pool.coord("gamma").unwrap();
        assert_eq!(pool.symbol_name(pool.as_sym(gd).unwrap()), "gammad_dt");
        assert_eq!(pool.to_latex(gd, &o), "\\dot{\\gamma}");
        assert_eq!(pool.to_latex(gammad, &o), "\\mathit{gammad}");
    }

    #[test]
    fn short_trig_notation() {
        let mut pool = Pool::new();
        pool.coord("beta").unwrap();
        assert_eq!(
            latex(&mut pool, "sin(beta)*cos(beta)", true),
            "S_{\\beta} C_{\\beta}"
        );
        assert_eq!(
            latex(&mut pool, "sin(beta)*cos(beta)", false),
            "\\sin(\\beta) \\cos(\\beta)"
        );
        assert_eq!(latex(&mut pool, "cos(beta)^2", true), "C_{\\beta}^{2}");
        assert_eq!(latex(&mut pool, "cos(beta)^2", false), "\\cos^{2}(\\beta)");
        assert_eq!(latex(&mut pool, "sin(betad)", true), "S_{\\dot{\\beta}}");
        assert_eq!(
            latex(&mut pool, "sin(beta + x)", true),
            "\\sin\\left(\\beta + x\\right)"
        );
        assert_eq!(
            latex(&mut pool, "cos(2*beta)", true),
            "\\cos\\left(2 \\beta\\right)"
        );
        assert_eq!(latex(&mut pool, "tan(beta)", true), "\\tan(\\beta)");
    }

    #[test]
    fn products_and_fractions() {
        let mut pool = Pool::new();
        let cases = [
            ("m*g*R", "g m R"),
            ("1/2*m*v^2", "\\frac{1}{2} m v^{2}"),
            ("3*m/(2*R)", "\\frac{3 m}{2 R}"),
            ("1/x", "\\frac{1}{x}"),
            ("-a/(b*c)", "-\\frac{a}{b c}"),
            ("x^(-2)", "\\frac{1}{x^{2}}"),
            ("sqrt(g/l)", "\\sqrt{\\frac{g}{l}}"),
            ("1/sqrt(x)", "\\frac{1}{\\sqrt{x}}"),
            ("x^(1/3)", "\\sqrt[3]{x}"),
            ("x^(3/2)", "x^{3/2}"),
            ("2*pi", "2 \\pi"),
            ("pi/2", "\\frac{1}{2} \\pi"),
            ("(a + b)/x", "\\frac{a + b}{x}"),
            (
                "(a + b)^2/(x*(c + d))",
                "\\frac{\\left(a + b\\right)^{2}}{x \\left(c + d\\right)}",
            ),
            ("3*2^(3/2)", "3 \\cdot 2^{3/2}"),
            ("3*sqrt(2)", "3 \\sqrt{2}"),
            ("-1/2", "-\\frac{1}{2}"),
            ("7", "7"),
            ("(a + b)^2", "\\left(a + b\\right)^{2}"),
            ("x*(a + b)", "x \\left(a + b\\right)"),
            ("(-2)^(1/3)", "\\sqrt[3]{-2}"),
            ("(-2)^(2/3)", "\\left(-2\\right)^{2/3}"),
            ("5*y/(4*(a+b))", "\\frac{5 y}{4 \\left(a + b\\right)}"),
        ];
        for (src, want) in cases {
            assert_eq!(latex(&mut pool, src, false), want, "{src}");
        }
    }

    #[test]
    fn sums_and_functions() {
        let mut pool = Pool::new();
        let cases = [
            ("x - y", "x - y"),
            ("-x + 1/2", "-x + \\frac{1}{2}"),
            ("x^2 - 2*x - 1", "x^{2} - 2 x - 1"),
            ("exp(-x)", "e^{-x}"),
            ("exp(x)^2", "\\left(e^{x}\\right)^{2}"),
            ("abs(x)", "\\left|x\\right|"),
            ("sign(x)", "\\operatorname{sign}(x)"),
            ("ln(x + 1)", "\\ln\\left(x + 1\\right)"),
            ("atan2(y, x)", "\\operatorname{atan2}\\left(y, x\\right)"),
            ("m*R^2 + I_x*cos(beta)^2", "I_{x} \\cos^{2}(\\beta) + m R^{2}"),
        ];
        for (src, want) in cases {
            assert_eq!(latex(&mut pool, src, false), want, "{src}");
        }
    }

    #[test]
    fn energy_in_thesis_notation() {
        let mut pool = Pool::new();
        pool.coord("alpha").unwrap();
        pool.coord("beta").unwrap();
        let src = "1/2*(I_xw + m_w*R^2)*alphad^2 + m_w*g*R*cos(beta)";
        let want =
            "\\frac{1}{2} \\dot{\\alpha}^{2} \\left(m_{w} R^{2} + I_{xw}\\right) + g m_{w} R C_{\\beta}";
        assert_eq!(latex(&mut pool, src, true), want);
    }
}
