//! `modelDescription.xml` (FMI 3.0) of a [`Core`]: its variables, units, model structure and
//! default experiment, written deterministically (the same model gives the same bytes).

use super::{Core, Role, Variable};
use rollgen_derive::units;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The model description of `core`, whose library is `binaries/*/ID.so`.
pub fn model_description(core: &Core, id: &str, token: &str) -> String {
    let units = unit_definitions(&core.vars);
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="3.0" modelName="{}" instantiationToken="{}" description="{}" generationTool="rollgen {}" variableNamingConvention="flat">"#,
        esc(core.name()),
        esc(token),
        esc(core.title()),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <ModelExchange modelIdentifier="{id}" needsCompletedIntegratorStep="false" canGetAndSetFMUState="false" canSerializeFMUState="false"/>"#
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="false" canSerializeFMUState="false" hasEventMode="false"/>"#
    );
    units_and_experiment(&mut x, &units, core.experiment());
    let _ = writeln!(x, "  <ModelVariables>");
    for v in &core.vars {
        let _ = writeln!(x, "    {}", variable(v, &core.vars, &units));
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let outputs = |v: &&Variable| matches!(v.role, Role::Applied(_) | Role::Output(_));
    for v in core.vars.iter().filter(outputs) {
        let _ = writeln!(x, r#"    <Output valueReference="{}"/>"#, v.vr);
    }
    for v in &core.vars {
        if let Role::Derivative(_) = v.role {
            let _ = writeln!(x, r#"    <ContinuousStateDerivative valueReference="{}"/>"#, v.vr);
        }
    }
    for v in &core.vars {
        if matches!(v.role, Role::Derivative(_) | Role::Applied(_) | Role::Output(_)) {
            let _ = writeln!(x, r#"    <InitialUnknown valueReference="{}"/>"#, v.vr);
        }
    }
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// `<UnitDefinitions>` (when any) and `<DefaultExperiment>`, the same in both versions.
fn units_and_experiment(
    x: &mut String,
    units: &BTreeMap<String, String>,
    (duration, samples, rtol): (f64, usize, f64),
) {
    if !units.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for (name, base) in units {
            let _ = writeln!(x, r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#, esc(name));
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let step = duration / (samples.max(2) - 1) as f64;
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" tolerance="{}" stepSize="{}"/>"#,
        num(duration),
        num(rtol),
        num(step)
    );
}

/// A variable's causality, variability and initial (none: the default), both versions.
fn kind(role: Role) -> (&'static str, &'static str, Option<&'static str>) {
    match role {
        Role::Time => ("independent", "continuous", None),
        Role::Parameter(_) => ("parameter", "tunable", Some("exact")),
        Role::State(_) => ("local", "continuous", Some("exact")),
        Role::Derivative(_) => ("local", "continuous", None),
        Role::Input(_) => ("input", "continuous", None),
        Role::Applied(_) | Role::Output(_) => ("output", "continuous", None),
    }
}

/// One `<Float64 …/>`.
fn variable(v: &Variable, all: &[Variable], units: &BTreeMap<String, String>) -> String {
    let (causality, variability, initial) = kind(v.role);
    let mut s = format!(
        r#"<Float64 name="{}" valueReference="{}" causality="{causality}" variability="{variability}""#,
        esc(&v.name),
        v.vr
    );
    if let Some(i) = initial {
        let _ = write!(s, r#" initial="{i}""#);
    }
    if !v.description.is_empty() {
        let _ = write!(s, r#" description="{}""#, esc(&v.description));
    }
    if units.contains_key(&v.unit) {
        let _ = write!(s, r#" unit="{}""#, esc(&v.unit));
    }
    if let Some(x) = v.start {
        let _ = write!(s, r#" start="{}""#, num(x));
    }
    if let Role::Derivative(i) = v.role {
        if let Some(state) = all.iter().find(|w| w.role == Role::State(i)) {
            let _ = write!(s, r#" derivative="{}""#, state.vr);
        }
    }
    s.push_str("/>");
    s
}

/// The units the variables name that parse with whole exponents: name → the `BaseUnit`'s
/// attributes.
fn unit_definitions(vars: &[Variable]) -> BTreeMap<String, String> {
    const BASE: [&str; 7] = ["kg", "m", "s", "A", "K", "mol", "cd"];
    let mut out = BTreeMap::new();
    for v in vars {
        if v.unit.is_empty() || out.contains_key(&v.unit) {
            continue;
        }
        let Ok(Some(u)) = units::parse(&v.unit) else {
            continue;
        };
        if u.dim.0.iter().any(|e| e.fract() != 0.0) {
            continue;
        }
        let mut a = String::new();
        for (k, e) in BASE.iter().zip(u.dim.0) {
            if e != 0.0 {
                let _ = write!(a, r#" {k}="{}""#, e as i64);
            }
        }
        let words: Vec<&str> = v.unit.split(|c: char| !c.is_alphanumeric()).collect();
        if words.first() == Some(&"rad") {
            a.push_str(r#" rad="1""#);
        }
        if u.scale != 1.0 {
            let _ = write!(a, r#" factor="{}""#, num(u.scale));
        }
        out.insert(v.unit.clone(), a);
    }
    out
}

/// A number as XML's `xs:double` reads it back exactly (Rust's shortest round-trip form).
fn num(x: f64) -> String {
    format!("{x:?}")
}

/// Text escaped for an XML attribute.
fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\n' => o.push_str("&#10;"),
            c if (c as u32) < 0x20 && c != '\t' => {}
            c => o.push(c),
        }
    }
    o
}

/// `modelDescription.xml` in FMI 2.0: the same variables and value references, as
/// `ScalarVariable`s; the model structure by 1-based index (the variables are listed in
/// value-reference order, so the index is the value reference + 1).
pub fn model_description_2(core: &Core, id: &str, token: &str) -> String {
    let units = unit_definitions(&core.vars);
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="rollgen {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        esc(core.name()),
        esc(token),
        esc(core.title()),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <ModelExchange modelIdentifier="{id}" completedIntegratorStepNotNeeded="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>"#
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUstate="false" canSerializeFMUstate="false"/>"#
    );
    units_and_experiment(&mut x, &units, core.experiment());
    let _ = writeln!(x, "  <ModelVariables>");
    for v in &core.vars {
        let _ = writeln!(x, "    {}", scalar_variable(v, &core.vars, &units));
    }
    let _ = writeln!(x, "  </ModelVariables>");
    let _ = writeln!(x, "  <ModelStructure>");
    let list = |x: &mut String, tag: &str, pick: &dyn Fn(&Variable) -> bool| {
        let picked: Vec<&Variable> = core.vars.iter().filter(|v| pick(v)).collect();
        if picked.is_empty() {
            return;
        }
        let _ = writeln!(x, "    <{tag}>");
        for v in picked {
            let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, v.vr + 1);
        }
        let _ = writeln!(x, "    </{tag}>");
    };
    let output = |v: &Variable| matches!(v.role, Role::Applied(_) | Role::Output(_));
    let derivative = |v: &Variable| matches!(v.role, Role::Derivative(_));
    list(&mut x, "Outputs", &output);
    list(&mut x, "Derivatives", &derivative);
    list(&mut x, "InitialUnknowns", &|v| output(v) || derivative(v));
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

/// One `<ScalarVariable …><Real …/></ScalarVariable>`.
fn scalar_variable(v: &Variable, all: &[Variable], units: &BTreeMap<String, String>) -> String {
    let (causality, variability, initial) = kind(v.role);
    let mut s = format!(
        r#"<ScalarVariable name="{}" valueReference="{}" causality="{causality}" variability="{variability}""#,
        esc(&v.name),
        v.vr
    );
    if let Some(i) = initial {
        let _ = write!(s, r#" initial="{i}""#);
    }
    if !v.description.is_empty() {
        let _ = write!(s, r#" description="{}""#, esc(&v.description));
    }
    s.push_str("><Real");
    if units.contains_key(&v.unit) {
        let _ = write!(s, r#" unit="{}""#, esc(&v.unit));
    }
    if let Some(x) = v.start {
        let _ = write!(s, r#" start="{}""#, num(x));
    }
    if let Role::Derivative(i) = v.role {
        if let Some(state) = all.iter().find(|w| w.role == Role::State(i)) {
            let _ = write!(s, r#" derivative="{}""#, state.vr + 1);
        }
    }
    s.push_str("/></ScalarVariable>");
    s
}
