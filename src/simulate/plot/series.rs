//! A plotted series as an expression of a run's columns (`beta - pi/2`, `deg(phi)`,
//! `X + 0.5*Y`): column names, numbers, `+ - * / ^`, parentheses, `pi`, and the functions
//! `deg`, `rad`, `abs`, `sin`, `cos`, `sqrt`. Parsed once when the scenario is read (errors at
//! the byte range of the string they are about), its names checked against the run's columns
//! when it is prepared, evaluated per sample (a value that is not finite is a point left out).

use std::ops::Range;

/// The functions a series may call.
pub const FUNCTIONS: [&str; 6] = ["deg", "rad", "abs", "sin", "cos", "sqrt"];

/// The longest series expression (bytes) and its deepest nesting.
pub const MAX_LEN: usize = 1000;
const MAX_DEPTH: usize = 64;

#[derive(Debug, Clone, PartialEq)]
enum Node {
    Num(f64),
    Pi,
    Col(String, Range<usize>),
    Neg(Box<Node>),
    Bin(char, Box<Node>, Box<Node>),
    Call(&'static str, Box<Node>),
}

/// A parsed series expression.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesExpr {
    root: Node,
}

/// What is wrong with an expression, and where (a byte range of its text).
#[derive(Debug, Clone, PartialEq)]
pub struct ExprError {
    pub span: Range<usize>,
    pub message: String,
    pub label: &'static str,
}

fn err<T>(span: Range<usize>, message: impl Into<String>, label: &'static str) -> Result<T, ExprError> {
    Err(ExprError {
        span,
        message: message.into(),
        label,
    })
}

struct Parser<'a> {
    s: &'a str,
    i: usize,
    depth: usize,
}

impl Parser<'_> {
    fn skip(&mut self) {
        while self.s[self.i..].starts_with([' ', '\t']) {
            self.i += 1;
        }
    }
    fn peek(&mut self) -> Option<char> {
        self.skip();
        self.s[self.i..].chars().next()
    }
    fn deeper(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return err(
                self.i..self.i + 1,
                format!("nested more than {MAX_DEPTH} deep"),
                "too deep",
            );
        }
        Ok(())
    }
    fn expr(&mut self) -> Result<Node, ExprError> {
        self.deeper()?;
        let mut a = self.term()?;
        while let Some(op @ ('+' | '-')) = self.peek() {
            self.i += 1;
            a = Node::Bin(op, Box::new(a), Box::new(self.term()?));
        }
        self.depth -= 1;
        Ok(a)
    }
    fn term(&mut self) -> Result<Node, ExprError> {
        let mut a = self.unary()?;
        while let Some(op @ ('*' | '/')) = self.peek() {
            self.i += 1;
            a = Node::Bin(op, Box::new(a), Box::new(self.unary()?));
        }
        Ok(a)
    }
    fn unary(&mut self) -> Result<Node, ExprError> {
        self.deeper()?;
        let n = match self.peek() {
            Some('-') => {
                self.i += 1;
                Node::Neg(Box::new(self.unary()?))
            }
            Some('+') => {
                self.i += 1;
                self.unary()?
            }
            _ => {
                let a = self.atom()?;
                if self.peek() == Some('^') {
                    self.i += 1;
                    Node::Bin('^', Box::new(a), Box::new(self.unary()?))
                } else {
                    a
                }
            }
        };
        self.depth -= 1;
        Ok(n)
    }
    fn atom(&mut self) -> Result<Node, ExprError> {
        let start = self.i;
        match self.peek() {
            None => err(
                self.i..self.i,
                "the expression ends where a value is expected",
                "a value is missing",
            ),
            Some('(') => {
                self.i += 1;
                let e = self.expr()?;
                self.close(start)?;
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == '.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == '_' => self.name(),
            Some(c) => {
                let at = self.i;
                err(
                    at..at + c.len_utf8(),
                    format!("`{c}` is not part of a series expression"),
                    "unexpected",
                )
            }
        }
    }
    fn close(&mut self, open: usize) -> Result<(), ExprError> {
        if self.peek() == Some(')') {
            self.i += 1;
            return Ok(());
        }
        self.skip();
        err(open..open + 1, "this parenthesis is not closed", "opened here")
    }
    fn number(&mut self) -> Result<Node, ExprError> {
        let start = self.i;
        let b = self.s.as_bytes();
        let digits = |p: &mut Self| {
            while p.i < b.len() && (b[p.i].is_ascii_digit() || b[p.i] == b'.') {
                p.i += 1;
            }
        };
        digits(self);
        if self.i < b.len() && (b[self.i] == b'e' || b[self.i] == b'E') {
            let save = self.i;
            self.i += 1;
            if self.i < b.len() && (b[self.i] == b'+' || b[self.i] == b'-') {
                self.i += 1;
            }
            if self.i < b.len() && b[self.i].is_ascii_digit() {
                digits(self);
            } else {
                self.i = save;
            }
        }
        let text = &self.s[start..self.i];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Node::Num(v)),
            _ => err(
                start..self.i,
                format!("`{text}` is not a finite number"),
                "not a number",
            ),
        }
    }
    fn name(&mut self) -> Result<Node, ExprError> {
        let start = self.i;
        let b = self.s.as_bytes();
        while self.i < b.len() && (b[self.i].is_ascii_alphanumeric() || b[self.i] == b'_') {
            self.i += 1;
        }
        let name = &self.s[start..self.i];
        if self.peek() != Some('(') {
            return Ok(if name == "pi" {
                Node::Pi
            } else {
                Node::Col(name.to_string(), start..self.i)
            });
        }
        let Some(f) = FUNCTIONS.iter().find(|f| **f == name) else {
            return err(
                start..start + name.len(),
                format!(
                    "`{name}` is not a function of series expressions; they are {}",
                    FUNCTIONS.join(", ")
                ),
                "unknown function",
            );
        };
        let open = self.i;
        self.i += 1;
        let e = self.expr()?;
        self.close(open)?;
        Ok(Node::Call(f, Box::new(e)))
    }
}

/// Parse a series expression.
pub fn parse(s: &str) -> Result<SeriesExpr, ExprError> {
    if s.len() > MAX_LEN {
        return err(
            0..s.len(),
            format!("a series expression of more than {MAX_LEN} bytes"),
            "too long",
        );
    }
    let mut p = Parser { s, i: 0, depth: 0 };
    let root = p.expr()?;
    if let Some(c) = p.peek() {
        let at = p.i;
        let what = if c == ')' {
            "this parenthesis closes nothing".to_string()
        } else {
            format!("`{c}` cannot follow a complete expression")
        };
        return err(at..at + c.len_utf8(), what, "unexpected");
    }
    Ok(SeriesExpr { root })
}

fn walk<'a>(n: &'a Node, out: &mut Vec<(&'a str, Range<usize>)>) {
    match n {
        Node::Col(c, r) => out.push((c, r.clone())),
        Node::Neg(a) | Node::Call(_, a) => walk(a, out),
        Node::Bin(_, a, b) => {
            walk(a, out);
            walk(b, out);
        }
        Node::Num(_) | Node::Pi => {}
    }
}

fn eval(n: &Node, col: &dyn Fn(&str) -> f64) -> f64 {
    match n {
        Node::Num(v) => *v,
        Node::Pi => std::f64::consts::PI,
        Node::Col(c, _) => col(c),
        Node::Neg(a) => -eval(a, col),
        Node::Bin(op, a, b) => {
            let (x, y) = (eval(a, col), eval(b, col));
            match op {
                '+' => x + y,
                '-' => x - y,
                '*' => x * y,
                '/' => x / y,
                _ => x.powf(y),
            }
        }
        Node::Call(f, a) => {
            let x = eval(a, col);
            match *f {
                "deg" => x.to_degrees(),
                "rad" => x.to_radians(),
                "abs" => x.abs(),
                "sin" => x.sin(),
                "cos" => x.cos(),
                _ => x.sqrt(),
            }
        }
    }
}

/// Is the node a number (no column in it)?
fn constant(n: &Node) -> bool {
    let mut v = Vec::new();
    walk(n, &mut v);
    v.is_empty()
}

/// An angle's unit in degrees (`rad` → `deg`, `rad/s` → `deg/s`), others as they are.
pub fn to_degrees_unit(u: &str) -> String {
    u.strip_prefix("rad")
        .map_or_else(|| u.to_string(), |r| format!("deg{r}"))
}

fn unit(n: &Node, unit_of: &dyn Fn(&str) -> String) -> String {
    match n {
        Node::Num(_) | Node::Pi => String::new(),
        Node::Col(c, _) => unit_of(c),
        Node::Neg(a) => unit(a, unit_of),
        Node::Bin(op, a, b) => {
            let (ua, ub) = (unit(a, unit_of), unit(b, unit_of));
            match op {
                // A number added to a quantity is in the quantity's unit (`beta - pi/2`).
                '+' | '-' if constant(a) => ub,
                '+' | '-' => ua,
                _ if constant(b) && *op != '^' || ub.is_empty() && *op != '^' => ua,
                '*' if constant(a) || ua.is_empty() => ub,
                '*' => format!("{ua} {ub}"),
                '/' if constant(a) || ua.is_empty() => format!("1/({ub})"),
                '/' => format!("{ua}/({ub})"),
                _ if ua.is_empty() => String::new(),
                _ => format!("({ua})^{}", display(b, &|c| c.to_string())),
            }
        }
        Node::Call("deg", a) => to_degrees_unit(&unit(a, unit_of)),
        Node::Call("rad", a) => {
            let u = unit(a, unit_of);
            u.strip_prefix("deg").map_or(u.clone(), |r| format!("rad{r}"))
        }
        Node::Call("abs", a) => unit(a, unit_of),
        Node::Call(_, _) => String::new(),
    }
}

fn prec(n: &Node) -> u8 {
    match n {
        Node::Bin('+' | '-', ..) => 1,
        Node::Bin('*' | '/', ..) | Node::Neg(_) => 2,
        Node::Bin(..) => 3,
        _ => 4,
    }
}

fn display(n: &Node, name: &dyn Fn(&str) -> String) -> String {
    let wrap = |c: &Node, min: u8| {
        let s = display(c, name);
        if prec(c) < min {
            format!("({s})")
        } else {
            s
        }
    };
    match n {
        Node::Num(v) => format!("{v}"),
        Node::Pi => "π".into(),
        Node::Col(c, _) => name(c),
        Node::Neg(a) => format!("−{}", wrap(a, 3)),
        Node::Bin(op, a, b) => {
            let p = prec(n);
            let (sa, sb) = (wrap(a, p), wrap(b, p + 1));
            match op {
                '+' => format!("{sa} + {sb}"),
                '-' => format!("{sa} − {sb}"),
                '*' => format!("{sa}·{sb}"),
                '/' => format!("{sa}/{sb}"),
                _ => format!("{}^{}", wrap(a, 4), wrap(b, 4)),
            }
        }
        // The unit says the conversion: `deg(phi)` is φ in degrees.
        Node::Call("deg" | "rad", a) => display(a, name),
        Node::Call("abs", a) => format!("|{}|", display(a, name)),
        Node::Call(f, a) => format!("{f}({})", display(a, name)),
    }
}

impl SeriesExpr {
    /// The column names it reads, with their byte ranges in the text, in order.
    pub fn names(&self) -> Vec<(&str, Range<usize>)> {
        let mut v = Vec::new();
        walk(&self.root, &mut v);
        v
    }
    /// The value at one sample, `col` giving each column's value there.
    pub fn eval(&self, col: &dyn Fn(&str) -> f64) -> f64 {
        eval(&self.root, col)
    }
    /// Its unit, from the columns' units (`""` where none is known).
    pub fn unit(&self, unit_of: &dyn Fn(&str) -> String) -> String {
        unit(&self.root, unit_of)
    }
    /// As a legend shows it, every column as `name` shows it (`β − π/2`).
    pub fn display(&self, name: &dyn Fn(&str) -> String) -> String {
        display(&self.root, name)
    }
    /// Is it `deg(…)` or `rad(…)` at the top (already in the unit asked for)?
    pub fn converts(&self) -> bool {
        matches!(self.root, Node::Call("deg" | "rad", _))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(s: &str) -> f64 {
        let cols = |c: &str| match c {
            "beta" => 2.0,
            "X" => 1.0,
            "Y" => 4.0,
            _ => f64::NAN,
        };
        parse(s).unwrap().eval(&cols)
    }

    #[test]
    fn expressions_evaluate() {
        assert_eq!(value("beta"), 2.0);
        assert_eq!(value("beta - pi/2"), 2.0 - std::f64::consts::FRAC_PI_2);
        assert_eq!(value("X + 0.5*Y"), 3.0);
        assert_eq!(value("-X^2"), -1.0);
        assert_eq!(value("2^3^2"), 512.0);
        assert_eq!(value("(X + Y) * 2 / 5"), 2.0);
        assert_eq!(value("deg(pi)"), 180.0);
        assert_eq!(value("rad(180)"), std::f64::consts::PI);
        assert_eq!(value("abs(-Y) + sqrt(Y) + cos(0) + sin(0)"), 7.0);
        assert_eq!(value("1.5e1 - 2E-1"), 14.8);
        assert!(value("sqrt(-1)").is_nan() && value("nosuch").is_nan());
        assert!(value("X/0").is_infinite());
    }

    #[test]
    fn errors_are_located() {
        let e = |s: &str| parse(s).unwrap_err();
        assert_eq!(e("beta +").span, 6..6);
        assert_eq!(e("beta + * 2").span, 7..8);
        assert_eq!(e("foo(beta)").span, 0..3);
        assert!(e("foo(beta)").message.contains("deg, rad, abs"));
        assert_eq!(e("(beta + 1").span, 0..1);
        assert_eq!(e("beta)").span, 4..5);
        assert_eq!(e("beta 2").span, 5..6);
        assert_eq!(e("beta # 2").span, 5..6);
        assert_eq!(e("1e999").span, 0..5);
        assert_eq!(e("").span, 0..0);
        let deep = "(".repeat(200) + "1" + &")".repeat(200);
        assert!(e(&deep).message.contains("nested"));
        assert!(e(&"1+".repeat(600)).message.contains("more than 1000"));
    }

    #[test]
    fn names_units_and_legends() {
        let x = parse("deg(beta) - 90 + X*Y").unwrap();
        let names: Vec<_> = x.names().into_iter().map(|(n, r)| (n.to_string(), r)).collect();
        assert_eq!(
            names,
            [("beta".into(), 4..8), ("X".into(), 17..18), ("Y".into(), 19..20)]
        );
        let u = |c: &str| match c {
            "beta" => "rad".to_string(),
            "betad" => "rad/s".to_string(),
            _ => "m".to_string(),
        };
        let unit = |s: &str| parse(s).unwrap().unit(&u);
        assert_eq!(unit("beta - pi/2"), "rad");
        assert_eq!(unit("deg(beta)"), "deg");
        assert_eq!(unit("deg(betad)"), "deg/s");
        assert_eq!(unit("X + 0.5*Y"), "m");
        assert_eq!(unit("2*X"), "m");
        assert_eq!(unit("X*Y"), "m m");
        assert_eq!(unit("sin(beta)"), "");
        let name = |c: &str| crate::simulate::plot::text::display(c, &|_| true);
        assert_eq!(parse("beta - pi/2").unwrap().display(&name), "β − π/2");
        assert_eq!(parse("deg(phi)").unwrap().display(&name), "φ");
        assert_eq!(parse("(X + 0.5*Y)*2").unwrap().display(&name), "(X + 0.5·Y)·2");
        assert_eq!(parse("-(X - Y)").unwrap().display(&name), "−(X − Y)");
        assert_eq!(parse("abs(betad)").unwrap().display(&name), "|dβ/dt|");
    }
}
