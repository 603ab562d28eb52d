//! Text and JSON for `rollgen linearize` and `rollgen analyze`: the symbolic matrices entry
//! by entry (labelled by state and input names), their values at the spec's parameters, and
//! the analyses.

use crate::analysis::Analysis;
use crate::control::{self, Stability};
use crate::linear::{LinearModel, Linearization};
use crate::system::{InputRate, System};
use expr::{Bindings, Matrix};
use nalgebra::{Complex, DMatrix};
use serde_json::{json, Value};
use std::fmt::Write;

fn label(names: &[String], i: usize) -> String {
    names.get(i).cloned().unwrap_or_else(|| format!("{}", i + 1))
}

/// Nonzero entries, one per line: `A[betad, beta] = …`.
fn entries(sys: &System, out: &mut String, name: &str, m: &Matrix, rows: &[String], cols: &[String]) {
    let mut any = false;
    for i in 0..m.rows {
        for j in 0..m.cols {
            let e = m.get(i, j);
            if !sys.pool.is_zero(e) {
                any = true;
                let _ = writeln!(
                    out,
                    "  {name}[{}, {}] = {}",
                    label(rows, i),
                    label(cols, j),
                    sys.pool.to_text(e)
                );
            }
        }
    }
    if !any {
        let _ = writeln!(out, "  {name} = 0");
    }
}

pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

pub fn fmt_complex(z: &Complex<f64>) -> String {
    if z.im == 0.0 {
        fmt_num(z.re)
    } else if z.im > 0.0 {
        format!("{} + {}i", fmt_num(z.re), fmt_num(z.im))
    } else {
        format!("{} - {}i", fmt_num(z.re), fmt_num(-z.im))
    }
}

fn numeric_block(out: &mut String, name: &str, m: &DMatrix<f64>) {
    if m.ncols() == 0 || m.nrows() == 0 {
        let _ = writeln!(out, "  {name}: empty ({}×{})", m.nrows(), m.ncols());
        return;
    }
    let _ = writeln!(out, "  {name} =");
    for i in 0..m.nrows() {
        let row: Vec<String> = (0..m.ncols())
            .map(|j| format!("{:>14}", fmt_num(m[(i, j)])))
            .collect();
        let _ = writeln!(out, "    [{} ]", row.join(""));
    }
}

fn state_labels(m: &LinearModel) -> Vec<String> {
    m.state.iter().map(|s| format!("δ{s}")).collect()
}

/// `rollgen linearize` as text.
pub fn linearize_text(sys: &mut System, lin: &Linearization, b: &Bindings) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "linear models of {} ({})", sys.name, sys.title);
    if !lin.description.is_empty() {
        let _ = writeln!(out, "operating point: {}", lin.description);
    }
    let nonzero: Vec<String> = lin
        .point
        .iter()
        .filter(|(_, v)| !sys.pool.is_zero(*v))
        .map(|(k, v)| format!("{k} = {}", sys.pool.to_text(*v)))
        .collect();
    let _ = writeln!(out, "  {} (everything else 0)", nonzero.join(", "));
    for (c, r) in &lin.residuals {
        let _ = writeln!(
            out,
            "  approximation stated in the spec: the `{c}` equation is unbalanced there, residual {}",
            sys.pool.to_text(*r)
        );
    }
    if lin.models.is_empty() {
        let _ = writeln!(out, "(no [linear.NAME] sections)");
    }
    for m in &lin.models {
        let xs = state_labels(m);
        let _ = writeln!(out, "\n== {}: {}", m.name, m.title);
        if !m.source.is_empty() {
            let _ = writeln!(out, "source: {}", m.source);
        }
        let _ = writeln!(
            out,
            "x = [{}], u = [{}], y = [{}]\nẋ = A x + B u + E u̇,  y = C x + D u",
            xs.join(", "),
            m.inputs.join(", "),
            m.outputs.join(", ")
        );
        let dx: Vec<String> = xs.iter().map(|x| format!("d/dt {x}")).collect();
        entries(sys, &mut out, "A", &m.a, &dx, &xs);
        entries(sys, &mut out, "B", &m.b, &dx, &m.inputs);
        let ud: Vec<String> = m.inputs.iter().map(|u| format!("d/dt {u}")).collect();
        entries(sys, &mut out, "E", &m.e, &dx, &ud);
        if m.has_input_rate(&sys.pool) {
            let _ = writeln!(
                out,
                "  {}",
                match m.input_rate {
                    InputRate::Neglect =>
                        "E u̇ is neglected in the analyses (input_rate = \"neglect\" in the spec)",
                    InputRate::Keep =>
                        "the analyses use the realisation with state x − E u: (A, B + A E, C, D + C E)",
                }
            );
        }
        entries(sys, &mut out, "C", &m.c, &m.outputs, &xs);
        entries(sys, &mut out, "D", &m.d, &m.outputs, &m.inputs);
        let _ = writeln!(out, "at the spec's parameter values:");
        for (name, mat) in [("A", &m.a), ("B", &m.b), ("E", &m.e), ("C", &m.c), ("D", &m.d)] {
            match control::numeric(&sys.pool, mat, b) {
                Ok(v) => numeric_block(&mut out, name, &v),
                Err(e) => {
                    let _ = writeln!(out, "  {name}: cannot evaluate: {e}");
                }
            }
        }
    }
    out
}

fn sym_matrix(sys: &System, m: &Matrix) -> Value {
    Value::Array(
        (0..m.rows)
            .map(|i| {
                Value::Array(
                    (0..m.cols)
                        .map(|j| json!(sys.pool.to_text(m.get(i, j))))
                        .collect(),
                )
            })
            .collect(),
    )
}

fn num_matrix(m: &DMatrix<f64>) -> Value {
    Value::Array(
        (0..m.nrows())
            .map(|i| Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect()))
            .collect(),
    )
}

fn complex_json(v: &[Complex<f64>]) -> Value {
    Value::Array(v.iter().map(|z| json!([z.re, z.im])).collect())
}

/// `rollgen linearize --json`.
pub fn linearize_json(sys: &System, lin: &Linearization, b: &Bindings) -> Value {
    let models: Vec<Value> = lin
        .models
        .iter()
        .map(|m| {
            let mut o = json!({
                "name": m.name, "title": m.title, "source": m.source,
                "state": m.state, "inputs": m.inputs, "outputs": m.outputs,
                "input_rate": match m.input_rate { InputRate::Keep => "keep", InputRate::Neglect => "neglect" },
                "A": sym_matrix(sys, &m.a), "B": sym_matrix(sys, &m.b), "E": sym_matrix(sys, &m.e),
                "C": sym_matrix(sys, &m.c), "D": sym_matrix(sys, &m.d),
            });
            let mut num = serde_json::Map::new();
            for (name, mat) in [("A", &m.a), ("B", &m.b), ("E", &m.e), ("C", &m.c), ("D", &m.d)] {
                if let Ok(v) = control::numeric(&sys.pool, mat, b) {
                    num.insert(name.to_string(), num_matrix(&v));
                }
            }
            o["numeric"] = Value::Object(num);
            o
        })
        .collect();
    json!({
        "model": sys.name,
        "operating_point": lin.point.iter().map(|(k, v)| json!([k, sys.pool.to_text(*v)])).collect::<Vec<_>>(),
        "residuals": lin.residuals.iter().map(|(k, v)| json!([k, sys.pool.to_text(*v)])).collect::<Vec<_>>(),
        "models": models,
    })
}

fn poly_text(sys: &System, c: &[expr::ExprId], var: &str) -> String {
    let mut parts = Vec::new();
    for k in (0..c.len()).rev() {
        if sys.pool.is_zero(c[k]) {
            continue;
        }
        let v = match k {
            0 => String::new(),
            1 => var.to_string(),
            _ => format!("{var}^{k}"),
        };
        let coef = sys.pool.to_text(c[k]);
        parts.push(match (k, coef.as_str()) {
            (0, _) => format!("({coef})"),
            (_, "1") => v,
            _ => format!("({coef})*{v}"),
        });
    }
    if parts.is_empty() {
        "0".into()
    } else {
        parts.join(" + ")
    }
}

/// Numeric facts of one analysis at the given parameter values.
pub struct NumericAnalysis {
    pub eigenvalues: Vec<Complex<f64>>,
    pub stability: Stability,
    pub ctrb_det: Option<f64>,
    pub obsv_det: Option<f64>,
    /// (output, input, zeros, any right-half-plane zero).
    pub zeros: Vec<(String, String, Vec<Complex<f64>>, bool)>,
}

pub fn numeric_analysis(sys: &System, an: &Analysis, b: &Bindings) -> Result<NumericAnalysis, String> {
    let a = control::numeric(&sys.pool, &an.a, b)?;
    let eig = control::eigenvalues(&a);
    let stability = control::classify(&a);
    let ev = |e: Option<expr::ExprId>, what: &str| -> Result<Option<f64>, String> {
        let v = e
            .map(|x| sys.pool.eval(x, b).map_err(|err| err.to_string()))
            .transpose()?;
        match v {
            Some(v) if !v.is_finite() => {
                Err(format!("{}: {what} is {v} at these parameter values", an.model))
            }
            v => Ok(v),
        }
    };
    if let Some(z) = eig.iter().find(|z| !(z.re.is_finite() && z.im.is_finite())) {
        return Err(format!(
            "{}: an eigenvalue of A is {z} at these parameter values",
            an.model
        ));
    }
    let mut zeros = Vec::new();
    for t in &an.transfer {
        let c = control::numeric_poly(&sys.pool, &t.num, b)?;
        if c.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "{}: the numerator of H[{}, {}] is not finite at these parameter values",
                an.model, t.output, t.input
            ));
        }
        let z = if c.iter().all(|x| *x == 0.0) {
            vec![]
        } else {
            control::poly_roots(&c)
        };
        let scale = a.abs().max().max(1.0);
        let rhp = z.iter().any(|x| x.re > 1e-9 * scale);
        zeros.push((t.output.clone(), t.input.clone(), z, rhp));
    }
    Ok(NumericAnalysis {
        eigenvalues: eig,
        stability,
        ctrb_det: ev(an.ctrb_det, "det Ctrb")?,
        obsv_det: ev(an.obsv_det, "det Obsv")?,
        zeros,
    })
}

/// Everything the reports evaluate at the parameter values that has no finite value: the
/// entries of A, B, E, C, D, the analyses (determinants, zeros, eigenvalues) and the closed
/// forms. Empty when every number printed is finite; the command line fails otherwise.
pub fn numeric_problems(sys: &System, la: &crate::LinearAnalysis, b: &Bindings) -> Vec<String> {
    let mut out = Vec::new();
    for m in &la.linearization.models {
        for (name, mat) in [("A", &m.a), ("B", &m.b), ("E", &m.e), ("C", &m.c), ("D", &m.d)] {
            if let Err(e) = control::numeric(&sys.pool, mat, b) {
                out.push(format!("{}: {name}: {e}", m.name));
            }
        }
    }
    for an in &la.analyses {
        if let Err(e) = numeric_analysis(sys, an, b) {
            out.push(e);
        }
    }
    for rel in &la.relations {
        for s in &rel.solutions {
            if !inputs_in(sys, *s).is_empty() {
                continue; // shown symbolically in its inputs
            }
            match sys.pool.eval(*s, b) {
                Ok(v) if v.is_finite() => {}
                Ok(v) => out.push(format!(
                    "relation {}: {} = {v} at these parameter values",
                    rel.name, rel.unknown
                )),
                Err(e) => out.push(format!("relation {}: {e}", rel.name)),
            }
        }
    }
    out.dedup();
    out
}

/// The inputs an expression depends on (a relation solved in terms of an input, such as the
/// slope a torque `C` climbs, has no value at the parameters alone: it is shown symbolically).
fn inputs_in(sys: &System, e: expr::ExprId) -> Vec<String> {
    let syms = sys.pool.symbols(e);
    sys.inputs
        .iter()
        .filter(|i| syms.contains(&i.sym))
        .map(|i| i.name.clone())
        .collect()
}

/// `rollgen analyze` as text.
pub fn analyze_text(sys: &mut System, la: &crate::LinearAnalysis, b: &Bindings) -> String {
    let (lin, analyses, steady) = (&la.linearization, &la.analyses[..], &la.steady[..]);
    let mut out = String::new();
    let _ = writeln!(out, "analysis of {} ({})", sys.name, sys.title);
    for (m, an) in lin.models.iter().zip(analyses) {
        model_text(sys, m, an, b, &mut out);
    }
    for st in steady {
        steady_text(sys, st, &mut out);
    }
    for rel in &la.relations {
        relation_text(sys, rel, b, &mut out);
    }
    out
}

/// One linear model's section of `rollgen analyze`.
fn model_text(sys: &System, m: &LinearModel, an: &Analysis, b: &Bindings, out: &mut String) {
    let xs = state_labels(m);
    let s = sys.pool.symbol_name(an.s).to_string();
    let _ = writeln!(out, "\n== {}: {}", m.name, m.title);
    let _ = writeln!(
        out,
        "x = [{}], u = [{}], y = [{}]",
        xs.join(", "),
        m.inputs.join(", "),
        m.outputs.join(", ")
    );
    if m.has_input_rate(&sys.pool) && m.input_rate == InputRate::Keep {
        let _ = writeln!(
            out,
            "realisation with state x − E u (the u̇ term kept): B' = B + A E, D' = D + C E"
        );
    }
    if let Some(note) = &an.at_values {
        let _ = writeln!(out, "note: {note}");
        numeric_only_text(sys, an, b, out);
        return;
    }
    let _ = writeln!(
        out,
        "characteristic polynomial det({s}I − A) = {}",
        poly_text(sys, &an.charpoly, &s)
    );
    ctrb_obsv_text(sys, an, &xs, out);
    for t in &an.transfer {
        transfer_text(sys, t, &s, out);
    }
    if let Some(cl) = &an.closed_loop {
        let ks: Vec<String> = an
            .gains
            .iter()
            .map(|g| sys.pool.symbol_name(*g).to_string())
            .collect();
        let _ = writeln!(out, "closed loop u = −K x, K = [{}]:", ks.join(", "));
        let _ = writeln!(out, "  det({s}I − A + B K) = {}", poly_text(sys, cl, &s));
    }
    let _ = writeln!(out, "at the spec's parameter values:");
    numeric_text(sys, an, b, out);
}

/// The controllability and observability matrices, determinants and ranks as text (`xs`:
/// the state labels).
fn ctrb_obsv_text(sys: &System, an: &Analysis, xs: &[String], out: &mut String) {
    let n = an.a.rows;
    let kcols: Vec<String> = (0..an.ctrb.cols).map(|j| format!("{}", j + 1)).collect();
    if an.b.cols == 0 {
        let _ = writeln!(out, "no inputs: nothing to control");
    } else {
        let _ = writeln!(out, "controllability matrix [B AB … A^{}B]:", n - 1);
        entries(sys, out, "Ctrb", &an.ctrb, xs, &kcols);
        if let Some(d) = an.ctrb_det {
            let _ = writeln!(out, "  det = {}", sys.pool.to_text(d));
        }
        let _ = writeln!(
            out,
            "  generic rank {} of {n}{}",
            an.ctrb_rank,
            if an.ctrb_rank == n {
                ": controllable"
            } else {
                ": NOT controllable"
            }
        );
    }
    if an.c.rows > 0 {
        let krows: Vec<String> = (0..an.obsv.rows).map(|j| format!("{}", j + 1)).collect();
        let _ = writeln!(out, "observability matrix [C; CA; …; CA^{}]:", n - 1);
        entries(sys, out, "Obsv", &an.obsv, &krows, xs);
        if let Some(d) = an.obsv_det {
            let _ = writeln!(out, "  det = {}", sys.pool.to_text(d));
        }
        let _ = writeln!(
            out,
            "  generic rank {} of {n}{}",
            an.obsv_rank,
            if an.obsv_rank == n {
                ": observable"
            } else {
                ": NOT observable"
            }
        );
    }
}

/// One transfer function (in the Laplace variable named `s`) as text.
fn transfer_text(sys: &System, t: &crate::analysis::Transfer, s: &str, out: &mut String) {
    let _ = writeln!(out, "transfer function {} / {}:", t.output, t.input);
    let _ = writeln!(out, "  numerator   {}", poly_text(sys, &t.num, s));
    let _ = writeln!(out, "  denominator {}", poly_text(sys, &t.den, s));
    if t.cancelled > 0 {
        let _ = writeln!(
            out,
            "  ({} pole(s) cancelled by zeros: not controllable or not observable)",
            t.cancelled
        );
    }
    match &t.zeros {
        Some(z) if z.is_empty() => {
            let _ = writeln!(out, "  no finite zeros");
        }
        Some(z) => {
            let zs: Vec<String> = z.iter().map(|x| sys.pool.to_text(*x)).collect();
            let _ = writeln!(out, "  zeros: {}", zs.join(", "));
        }
        None => {
            let _ = writeln!(
                out,
                "  zeros: numerator of degree {} (numeric values below)",
                t.num.len() - 1
            );
        }
    }
}

/// The numeric analysis at the spec's parameter values as text.
fn numeric_text(sys: &System, an: &Analysis, b: &Bindings, out: &mut String) {
    match numeric_analysis(sys, an, b) {
        Ok(na) => {
            let ev: Vec<String> = na.eigenvalues.iter().map(fmt_complex).collect();
            let _ = writeln!(out, "  eigenvalues: {}", ev.join(", "));
            let _ = writeln!(out, "  {}", na.stability.name());
            if let Some(d) = na.ctrb_det {
                let _ = writeln!(out, "  det Ctrb = {}", fmt_num(d));
            }
            if let Some(d) = na.obsv_det {
                let _ = writeln!(out, "  det Obsv = {}", fmt_num(d));
            }
            for (o, i, z, rhp) in &na.zeros {
                let zs: Vec<String> = z.iter().map(fmt_complex).collect();
                let _ = writeln!(
                    out,
                    "  zeros of {o} / {i}: [{}]{}",
                    zs.join(", "),
                    if *rhp {
                        "  RIGHT-HALF-PLANE ZERO: non-minimum phase"
                    } else {
                        ""
                    }
                );
            }
        }
        Err(e) => {
            let _ = writeln!(out, "  cannot evaluate: {e}");
        }
    }
}

/// One `[steady.NAME]` section of `rollgen analyze`.
fn steady_text(sys: &System, st: &crate::steady::SteadyRelation, out: &mut String) {
    let _ = writeln!(out, "\n== steady {} ({})", st.name, st.source);
    let _ = writeln!(
        out,
        "the `{}` equation with every acceleration and the listed rates zero, solved for {}{}:",
        st.equation,
        st.unknown,
        if st.order == 1 {
            ", terms above the first degree dropped"
        } else {
            ""
        }
    );
    for (k, c) in st.coefficients.iter().enumerate() {
        let _ = writeln!(out, "  [{}^{k}] {}", st.unknown, sys.pool.to_text(*c));
    }
    for s in &st.solutions {
        let _ = writeln!(out, "  {} = {}", st.unknown, sys.pool.to_text(*s));
    }
}

/// One `[relation.NAME]` section of `rollgen analyze`.
fn relation_text(sys: &System, rel: &crate::forces::Relation, b: &Bindings, out: &mut String) {
    let _ = writeln!(out, "\n== relation {} ({})", rel.name, rel.source);
    if !rel.description.is_empty() {
        let _ = writeln!(out, "{}", rel.description);
    }
    let _ = writeln!(
        out,
        "the expression with the accelerations from the equations of motion, = 0, solved for {}:",
        rel.unknown
    );
    for s in &rel.solutions {
        let inputs = inputs_in(sys, *s);
        let value = if !inputs.is_empty() {
            format!(
                "  (a function of the input{} {})",
                if inputs.len() > 1 { "s" } else { "" },
                inputs.join(", ")
            )
        } else {
            match sys.pool.eval(*s, b) {
                Ok(v) => format!("  (= {v:.6e} at the spec's values)"),
                Err(e) => format!("  (cannot evaluate: {e})"),
            }
        };
        let _ = writeln!(out, "  {} = {}{value}", rel.unknown, sys.pool.to_text(*s));
    }
}

/// `rollgen analyze --json`.
pub fn analyze_json(sys: &mut System, la: &crate::LinearAnalysis, b: &Bindings) -> Value {
    let (lin, analyses, steady) = (&la.linearization, &la.analyses[..], &la.steady[..]);
    let mut models = Vec::new();
    for (m, an) in lin.models.iter().zip(analyses) {
        models.push(model_json(sys, m, an, b));
    }
    let steady: Vec<Value> = steady
        .iter()
        .map(|s| {
            json!({
                "name": s.name, "equation": s.equation, "unknown": s.unknown,
                "coefficients": s.coefficients.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>(),
                "solutions": s.solutions.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>(),
            })
        })
        .collect();
    let relations: Vec<Value> = la
        .relations
        .iter()
        .map(|r| {
            json!({
                "name": r.name, "unknown": r.unknown,
                "solutions": r.solutions.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>(),
                "values": r.solutions.iter().map(|c| if inputs_in(sys, *c).is_empty() { sys.pool.eval(*c, b).ok() } else { None }).collect::<Vec<_>>(),
                "inputs": r.solutions.iter().map(|c| inputs_in(sys, *c)).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({ "model": sys.name, "models": models, "steady": steady, "relations": relations })
}

/// One linear model's entry of `rollgen analyze --json`.
fn model_json(sys: &System, m: &LinearModel, an: &Analysis, b: &Bindings) -> Value {
    let tf: Vec<Value> = an
        .transfer
        .iter()
        .map(|t| {
            let h = sys.pool.to_text(t.h);
            json!({
                "output": t.output, "input": t.input, "H": h,
                "num": t.num.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>(),
                "den": t.den.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>(),
                "zeros": t.zeros.as_ref().map(|z| z.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>()),
            })
        })
        .collect();
    let mut o = json!({
        "name": m.name,
        "state": m.state,
        "charpoly": an.charpoly.iter().map(|c| sys.pool.to_text(*c)).collect::<Vec<_>>(),
        "ctrb": sym_matrix(sys, &an.ctrb),
        "ctrb_det": an.ctrb_det.map(|d| sys.pool.to_text(d)),
        "ctrb_rank": an.ctrb_rank,
        "obsv": sym_matrix(sys, &an.obsv),
        "obsv_det": an.obsv_det.map(|d| sys.pool.to_text(d)),
        "obsv_rank": an.obsv_rank,
        "transfer": tf,
        "gains": an.gains.iter().map(|g| sys.pool.symbol_name(*g).to_string()).collect::<Vec<_>>(),
        "closed_loop": an.closed_loop.as_ref().map(|c| c.iter().map(|x| sys.pool.to_text(*x)).collect::<Vec<_>>()),
        "at_values": an.at_values,
    });
    if an.at_values.is_some() {
        // No exact analysis: the symbolic fields are absent (null), not empty or zero.
        for k in [
            "charpoly",
            "ctrb",
            "ctrb_det",
            "ctrb_rank",
            "obsv",
            "obsv_det",
            "obsv_rank",
        ] {
            o[k] = Value::Null;
        }
        o["numeric"] = numeric_only_json(sys, an, b);
    } else {
        o["numeric"] = match numeric_analysis(sys, an, b) {
            Ok(na) => json!({
            "eigenvalues": complex_json(&na.eigenvalues),
            "stability": na.stability.name(),
            "ctrb_det": na.ctrb_det,
            "obsv_det": na.obsv_det,
            "zeros": na.zeros.iter().map(|(o, i, z, rhp)| json!({"output": o, "input": i, "zeros": complex_json(z), "rhp": rhp})).collect::<Vec<_>>(),
            }),
            Err(e) => json!({ "error": e }),
        };
    }
    o
}

/// The numeric analyses of a model without exact ones (the DAG form): eigenvalues,
/// stability, the characteristic polynomial's coefficients, controllability and observability
/// by rank (singular values relative to the largest). One value, rendered by the text and the
/// JSON alike, so the two cannot disagree.
pub struct NumericOnly {
    pub eigenvalues: Vec<Complex<f64>>,
    pub stability: Stability,
    /// Coefficients s^0 … s^n of det(sI − A), from the eigenvalues.
    pub charpoly: Vec<f64>,
    /// Rank of [B AB …] and its smallest/largest singular value; `None` without inputs.
    pub ctrb: Option<(usize, f64)>,
    /// Rank of [C; CA; …] and its smallest/largest singular value; `None` without outputs.
    pub obsv: Option<(usize, f64)>,
    /// The state dimension.
    pub n: usize,
}

/// Compute [`NumericOnly`] at the bindings.
pub fn numeric_only(sys: &System, an: &Analysis, b: &Bindings) -> Result<NumericOnly, String> {
    let num = |m: &expr::Matrix| control::numeric(&sys.pool, m, b);
    let (a, bm, c) = (num(&an.a)?, num(&an.b)?, num(&an.c)?);
    let n = a.nrows();
    let eigenvalues = control::eigenvalues(&a);
    let charpoly = control::poly_from_roots(&eigenvalues)?;
    let ctrb = (bm.ncols() > 0).then(|| sv_rank(&krylov(&a, &bm)));
    let obsv = (c.nrows() > 0).then(|| sv_rank(&krylov(&a.transpose(), &c.transpose())));
    Ok(NumericOnly {
        stability: control::classify(&a),
        eigenvalues,
        charpoly,
        ctrb,
        obsv,
        n,
    })
}

/// [b, ab, …, a^(n−1) b] for the n×n matrix a.
fn krylov(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    let mut blocks = vec![b.clone()];
    for k in 1..a.nrows() {
        blocks.push(a * &blocks[k - 1]);
    }
    let cols: Vec<_> = blocks
        .iter()
        .flat_map(|m| m.column_iter().map(|c| c.into_owned()))
        .collect();
    nalgebra::DMatrix::from_columns(&cols)
}

/// Numeric rank (singular values above 1e-10 of the largest) and smallest/largest ratio.
fn sv_rank(m: &nalgebra::DMatrix<f64>) -> (usize, f64) {
    if m.ncols() == 0 || m.nrows() == 0 {
        return (0, 0.0);
    }
    let sv = m.clone().svd(false, false).singular_values;
    let top = sv.max();
    let r = sv.iter().filter(|x| **x > 1e-10 * top).count();
    (r, if top > 0.0 { sv.min() / top } else { 0.0 })
}

fn numeric_only_text(sys: &System, an: &Analysis, b: &Bindings, out: &mut String) {
    let _ = writeln!(out, "at the spec's parameter values:");
    let no = match numeric_only(sys, an, b) {
        Ok(no) => no,
        Err(e) => {
            let _ = writeln!(out, "  cannot evaluate: {e}");
            return;
        }
    };
    let n = no.n;
    let ev: Vec<String> = no.eigenvalues.iter().map(fmt_complex).collect();
    let _ = writeln!(out, "  eigenvalues: {}", ev.join(", "));
    let _ = writeln!(out, "  {}", no.stability.name());
    let cps: Vec<String> = no.charpoly.iter().map(|x| fmt_num(*x)).collect();
    let _ = writeln!(
        out,
        "  characteristic polynomial coefficients (s^0 … s^{n}): [{}]",
        cps.join(", ")
    );
    if let Some((r, cond)) = no.ctrb {
        let _ = writeln!(
            out,
            "  controllable: rank Ctrb = {r} of {n}{} (smallest/largest singular value {})",
            if r == n { "" } else { ", NOT controllable" },
            fmt_num(cond)
        );
    }
    if let Some((r, cond)) = no.obsv {
        let _ = writeln!(
            out,
            "  observable: rank Obsv = {r} of {n}{} (smallest/largest singular value {})",
            if r == n { "" } else { ", NOT observable" },
            fmt_num(cond)
        );
    }
}

/// The JSON of [`NumericOnly`] (or the reason it cannot be evaluated).
fn numeric_only_json(sys: &System, an: &Analysis, b: &Bindings) -> Value {
    match numeric_only(sys, an, b) {
        Ok(no) => json!({
            "eigenvalues": complex_json(&no.eigenvalues),
            "stability": no.stability.name(),
            "charpoly": no.charpoly,
            "ctrb_rank": no.ctrb.map(|x| x.0),
            "ctrb_sv_ratio": no.ctrb.map(|x| x.1),
            "obsv_rank": no.obsv.map(|x| x.0),
            "obsv_sv_ratio": no.obsv.map(|x| x.1),
            "controllable": no.ctrb.map(|x| x.0 == no.n),
            "observable": no.obsv.map(|x| x.0 == no.n),
        }),
        Err(e) => json!({ "error": e }),
    }
}
