//! `rollgen steady`: the command's output of a steady motion; the solver is
//! `rollgen_derive::motion` (an `[operating_point]` with `kind = "steady"` uses it when a spec
//! is read).

pub mod branch;
pub mod report;

pub use rollgen_derive::motion::{solve, Kind, Steady, Var, TOLERANCE, ZERO};

/// The report of a steady motion.
pub fn text(model: &str, st: &Steady) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{model}: a steady motion (Newton, {} iterations, residual {:.3e})",
        st.iterations, st.residual
    );
    let list = |pick: &dyn Fn(&(String, f64, Kind, bool)) -> bool| {
        st.values
            .iter()
            .filter(|v| pick(v))
            .map(|(n, x, _, _)| format!("{n} = {x:.12}"))
            .collect::<Vec<_>>()
    };
    let solved = list(&|v| v.3);
    let fixed = list(&|v| !v.3 && v.2 != Kind::Parameter);
    let _ = writeln!(o, "  solved: {}", solved.join(", "));
    let _ = writeln!(
        o,
        "  fixed:  {}",
        if fixed.is_empty() {
            "-".to_string()
        } else {
            fixed.join(", ")
        }
    );
    let _ = writeln!(
        o,
        "  cyclic: {} (any values; constant rates)",
        st.cyclic.join(", ")
    );
    let _ = writeln!(o, "  equations: {}", st.equations.join("; "));
    if !st.identically.is_empty() {
        let _ = writeln!(
            o,
            "  satisfied by every steady motion: {}",
            st.identically.join("; ")
        );
    }
    if !st.forces.is_empty() {
        let f: Vec<String> = st.forces.iter().map(|(n, x)| format!("{n} = {x:.12}")).collect();
        let _ = writeln!(o, "  constraint forces: {}", f.join(", "));
    }
    let _ = writeln!(o, "linearisation about it, state ({}):", st.state.join(", "));
    for l in &st.eigenvalues {
        let _ = writeln!(o, "  λ = {:+.9e} {:+.9e}i", l.re, l.im);
    }
    let _ = writeln!(
        o,
        "  {} ({} zero eigenvalue{}: directions along the family of steady motions)",
        if st.stable {
            "stable: no eigenvalue in the right half-plane"
        } else {
            "unstable: an eigenvalue in the right half-plane"
        },
        st.zeros,
        if st.zeros == 1 { "" } else { "s" }
    );
    o
}

/// `{"values": {NAME: VALUE}, "residual", "eigenvalues": [[re, im]], "stable", …}`.
pub fn json(model: &str, st: &Steady) -> String {
    let values: serde_json::Map<String, serde_json::Value> = st
        .values
        .iter()
        .map(|(n, x, _, _)| (n.clone(), serde_json::json!(x)))
        .collect();
    let solved: Vec<&str> = st.values.iter().filter(|v| v.3).map(|v| v.0.as_str()).collect();
    serde_json::json!({
        "model": model,
        "values": values,
        "solved": solved,
        "residual": st.residual,
        "iterations": st.iterations,
        "eigenvalues": st.eigenvalues.iter().map(|l| [l.re, l.im]).collect::<Vec<_>>(),
        "stable": st.stable,
        "zero_eigenvalues": st.zeros,
        "state": st.state,
        "equations": st.equations,
        "satisfied_by_every_steady_motion": st.identically,
        "cyclic": st.cyclic,
        "forces": st.forces.iter().map(|(n, x)| (n.clone(), serde_json::json!(x))).collect::<serde_json::Map<_, _>>(),
    })
    .to_string()
}
