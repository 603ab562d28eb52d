//! The steady motions `rollgen reproduce` reports: the bicycle's upright branch over speed
//! with its critical speeds beside Meijaard et al. 2007's, its hands-free turns over the steer
//! angle, and the rolling disk's family over spin with its fold beside the closed form.

use super::branch::{self, Branch, EventKind, Outputs};
use crate::output::OutDir;
use std::path::Path;

/// One traced family: spec, held values, start guess, the continued variable and its range.
struct Case {
    spec: &'static str,
    title: &'static str,
    fix: &'static [(&'static str, f64)],
    guess: &'static [(&'static str, f64)],
    var: &'static str,
    from: f64,
    to: f64,
}

const CASES: [Case; 3] = [
    Case {
        spec: "bicycle_whipple",
        title: "The benchmark bicycle running straight, no torques, over the rear wheel's rate θ̇_R = −v / r_R (v = 0.15 … 10 m/s)",
        fix: &[("T_phi", 0.0), ("T_delta", 0.0)],
        guess: &[],
        var: "thetaRd",
        from: -0.5,
        to: -10.0 / 0.3,
    },
    Case {
        spec: "bicycle_whipple",
        title: "The bicycle's hands-free steady turns (no torques) over the steer angle δ = 1e-4 … 0.3 rad",
        fix: &[("delta", 1e-4), ("T_phi", 0.0), ("T_delta", 0.0)],
        guess: &[("phi", 3e-4), ("thetaRd", -20.0)],
        var: "delta",
        from: 1e-4,
        to: 0.3,
    },
    Case {
        spec: "disk_ground",
        title: "The rolling disk leaning at β = 1.2 rad, over the spin γ̇ from 15 rad/s down (through the fold where the slow and fast precessions meet)",
        fix: &[("beta", 1.2)],
        guess: &[],
        var: "gammad",
        from: 15.0,
        to: 2.0,
    },
];

/// Meijaard et al. 2007's critical speeds of the benchmark bicycle, m/s.
const PUBLISHED: [(EventKind, &str, f64); 3] = [
    (
        EventKind::Coalescence,
        "v_d (real pair → weave pair)",
        0.684283078892,
    ),
    (EventKind::Hopf, "weave speed", 4.29238253634),
    (EventKind::RealZero, "capsize speed", 6.02426201539),
];

/// The report's section, its files under `steady/` in `dir`.
pub fn section(specs: &Path, dir: &mut OutDir, root: &Path) -> Result<String, String> {
    let mut md = String::from(
        "## Steady motions\n\nFamilies of steady motions traced by `rollgen steady --continue` (pseudo-arclength continuation), with their stability and events located on their own conditions (model-specs/README.md, Steady motions). Each branch is in `steady/MODEL_VAR_branch.csv`.\n\n",
    );
    for c in &CASES {
        let (mut sys, eqs) =
            rollgen_derive::derive_file(&specs.join(format!("{}.toml", c.spec))).map_err(|d| d.render())?;
        let own = |v: &[(&str, f64)]| v.iter().map(|(n, x)| (n.to_string(), *x)).collect::<Vec<_>>();
        let b = branch::trace(&mut sys, &eqs, &own(c.fix), &own(c.guess), c.var, c.from, c.to)
            .map_err(|e| format!("{}: {e}", c.spec))?;
        let stem = format!("steady/{}_{}_branch", sys.name, c.var);
        dir.write(&format!("{stem}.csv"), b.csv().as_bytes())?;
        let files = b.figure(dir, &stem, &sys.name)?;
        md += &format!(
            "### {}: {}\n\n{} points; events:\n\n",
            sys.name,
            c.title,
            b.points.len()
        );
        md += &events_table(&b, c);
        for p in files.iter().filter(|p| p.extension().is_some_and(|e| e == "png")) {
            let rel = p.strip_prefix(root).unwrap_or(p);
            md += &format!("![{}]({})\n\n", rel.display(), rel.display());
        }
    }
    Ok(md)
}

fn events_table(b: &Branch, c: &Case) -> String {
    if b.events.is_empty() {
        return "none (no change of stability, fold or coalescence on the branch).\n\n".into();
    }
    let mut md = String::from("| event | at | published / closed form | difference |\n|---|---|---|---|\n");
    for e in &b.events {
        let (at, reference) = if c.var == "thetaRd" {
            let v = -e.point.lambda * 0.3;
            let p = PUBLISHED.iter().find(|p| p.0 == e.kind).map(|p| (p.1, p.2));
            (
                format!("v = {v:.12} m/s"),
                p.map(|(what, x)| (format!("{x} m/s ({what}, Meijaard et al. 2007)"), v - x)),
            )
        } else if c.spec == "disk_ground" && e.kind == EventKind::Fold {
            let (m, r, ix, g, beta) = (1.25f64, 0.17f64, 0.009031f64, 9.81f64, 1.2f64);
            let fold = (4.0 * (ix + m * r * r) * m * g * r * beta.cos().powi(2) / beta.sin()).sqrt()
                / (2.0 * ix + m * r * r);
            (
                format!("γ̇ = {:.12} rad/s", e.point.lambda),
                Some((
                    format!("{fold:.12} (the discriminant's zero)"),
                    e.point.lambda - fold,
                )),
            )
        } else {
            (format!("{} = {:.12}", c.var, e.point.lambda), None)
        };
        let (r, d) = reference.map_or(("-".to_string(), "-".to_string()), |(r, d)| {
            (r, format!("{d:.1e}"))
        });
        md += &format!("| {} | {at} | {r} | {d} |\n", e.kind.name());
    }
    md + "\n"
}
