//! The generated code against the symbolic equations (the `expr` evaluator), one snapshot of
//! the generated source per model, and the build's output against a fresh generation.

use crate::common::*;
use expr::Bindings;
use rollgen_derive::linear::{generalized_force, input_symbols};

fn rel_close(a: f64, b: f64, tol: f64, scale: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(scale)
}

/// State, inputs and input rates of a generated model at the bindings of a random state.
fn vectors(
    sys: &rollgen_derive::System,
    m: &dyn runtime::DynModel,
    b: &Bindings,
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let get = |name: &str| {
        let s = sys.pool.find_sym(name).unwrap_or_else(|| panic!("{name}"));
        b.get(s).unwrap_or(0.0)
    };
    let x: Vec<f64> = m.state_names().iter().map(|n| get(n)).collect();
    let u: Vec<f64> = m.input_names().iter().map(|n| get(n)).collect();
    let ud: Vec<f64> = m
        .input_names()
        .iter()
        .map(|n| {
            sys.pool
                .find_sym(&format!("{n}d"))
                .and_then(|s| b.get(s))
                .unwrap_or(0.0)
        })
        .collect();
    (x, u, ud)
}

#[test]
fn generated_code_agrees_with_the_symbolic_equations_at_1000_random_states() {
    let mut models = 0;
    for path in specs() {
        let (mut sys, eqs) = derive(&path);
        let m = generated::model(&sys.name).unwrap_or_else(|| panic!("no generated module for {}", sys.name));
        models += 1;
        let us = input_symbols(&mut sys, &eqs);
        let force = generalized_force(&mut sys, &eqs, &us);
        // The terms of each forcing entry: two evaluation orders of one sum differ by
        // rounding relative to Σ|terms| (the sum's condition), not to the sum itself.
        let force_terms: Vec<Vec<(expr::ExprId, f64)>> = force
            .iter()
            .map(|f| {
                sys.pool
                    .terms_of(*f)
                    .into_iter()
                    .map(|(t, c)| (t, c.to_f64()))
                    .collect()
            })
            .collect();
        for p in &sys.params {
            assert!(
                m.param_names().position(&p.name).is_some(),
                "{}: {}",
                sys.name,
                p.name
            );
        }
        let mut params = vec![0.0; m.param_names().len()];
        m.default_params(&mut params).unwrap();
        let n = m.n_independent();
        let nc = m.n_coords();
        let mut rng = Lcg(0x5eed ^ sys.name.len() as u64);
        for k in 0..1000 {
            let mut b = random_state(&sys, &mut rng);
            // Input rates too.
            for &u in &us {
                if let Some(ud) = sys.pool.as_sym(u).and_then(|s| sys.pool.existing_dt(s)) {
                    b.set(ud, rng.range(-1.0, 1.0));
                }
            }
            let (x, u, ud) = vectors(&sys, m, &b);
            // The parameters as bound (random_state also draws prescribed rates like γ̇_a).
            for (i, name) in m.param_names().iter().enumerate() {
                params[i] = b.get(sys.pool.find_sym(name).unwrap()).unwrap();
            }
            let what = format!("{} state {k}", sys.name);
            // A model in the DAG form is evaluated unexpanded: two evaluation orders differ by
            // rounding relative to the magnitude of its terms (its condition), not to its value.
            let dag = sys.form == rollgen_derive::form::Form::Dag;
            let mag = |e: expr::ExprId| {
                if dag {
                    rollgen_derive::form::magnitude(&sys.pool, e, &b)
                } else {
                    0.0
                }
            };
            let mut mm = vec![0.0; n * n];
            m.mass_matrix(&params, &x, &mut mm).unwrap();
            let msym = eval_matrix(&sys, &eqs.mass, &b);
            let scale = msym.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..n {
                for j in 0..n {
                    assert!(
                        rel_close(
                            mm[i * n + j],
                            msym[i][j],
                            1e-12,
                            (1e-12 * scale).max(mag(eqs.mass.get(i, j)))
                        ),
                        "{what}: M̄[{i},{j}] {} vs {}",
                        mm[i * n + j],
                        msym[i][j]
                    );
                }
            }
            let mut f = vec![0.0; n];
            m.forcing(&params, &x, &u, &ud, &mut f).unwrap();
            let fsym: Vec<f64> = force.iter().map(|e| eval(&sys, *e, &b)).collect();
            for i in 0..n {
                let abs_sum: f64 = if dag {
                    mag(force[i])
                } else {
                    force_terms[i]
                        .iter()
                        .map(|(t, c)| (c * eval(&sys, *t, &b)).abs())
                        .sum()
                };
                assert!(
                    (f[i] - fsym[i]).abs() <= 1e-12 * abs_sum.max(1e-300),
                    "{what}: F[{i}] {} vs {} (Σ|terms| {abs_sum})",
                    f[i],
                    fsym[i]
                );
            }
            let mut v = vec![0.0; nc];
            m.velocities(&params, &x, &u, &mut v).unwrap();
            for (i, e) in eqs.velocity_map.iter().enumerate() {
                let s = eval(&sys, *e, &b);
                assert!(
                    rel_close(v[i], s, 1e-12, 1e-12f64.max(mag(*e))),
                    "{what}: q̇[{i}] {} vs {s}",
                    v[i]
                );
            }
            let en = m.energy(&params, &x, &u).unwrap();
            let es = eval(&sys, eqs.energy, &b);
            assert!(
                rel_close(en, es, 1e-12, 1e-12f64.max(mag(eqs.energy))),
                "{what}: energy {en} vs {es}"
            );
            // The right-hand side: q̇ as above, ν̇ solving the evaluated M̄, F (nalgebra LU).
            let mut dx = vec![0.0; x.len()];
            m.rhs(&params, &x, &u, &ud, &mut dx).unwrap();
            let mn = nalgebra::DMatrix::from_fn(n, n, |i, j| msym[i][j]);
            let acc = mn.lu().solve(&nalgebra::DVector::from_vec(fsym.clone())).unwrap();
            let ascale = acc.amax();
            for i in 0..n {
                assert!(
                    rel_close(dx[nc + i], acc[i], 1e-9, 1e-12 * ascale.max(1.0)),
                    "{what}: ν̇[{i}] {} vs {}",
                    dx[nc + i],
                    acc[i]
                );
            }
            // With the parameters bound (their terms computed once, the slices not copied)
            // the right-hand side is the same to the bit.
            let bound = m.bind_rhs(&params).unwrap();
            let mut dxb = vec![0.0; x.len()];
            bound(&x, &u, &ud, &mut dxb).unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&dx), bits(&dxb), "{what}: the bound right-hand side");
        }
    }
    assert_eq!(
        models,
        generated::MODELS.len(),
        "every generated module comes from a spec"
    );
}

#[test]
fn generated_linear_matrices_agree_with_the_symbolic_ones() {
    for path in specs() {
        let (mut sys, eqs) = derive(&path);
        let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
        let m = generated::model(&sys.name).unwrap();
        assert_eq!(
            (0..).take_while(|k| m.linear_model(*k).is_some()).count(),
            la.analyses.len(),
            "{}",
            sys.name
        );
        let mut params = vec![0.0; m.param_names().len()];
        m.default_params(&mut params).unwrap();
        let b = rollgen_derive::control::bindings(&sys, &[]).unwrap();
        for an in &la.analyses {
            let (k, ni, no) = (an.a.rows, an.b.cols, an.c.rows);
            let (mut a, mut bb, mut c, mut d) = (
                vec![0.0; k * k],
                vec![0.0; k * ni],
                vec![0.0; no * k],
                vec![0.0; no * ni],
            );
            assert!(m
                .linear(&params, &an.model, &mut a, &mut bb, &mut c, &mut d)
                .unwrap());
            for (sym, gen) in [(&an.a, &a), (&an.b, &bb), (&an.c, &c), (&an.d, &d)] {
                let s = eval_matrix(&sys, sym, &b);
                for i in 0..sym.rows {
                    for j in 0..sym.cols {
                        assert!(
                            rel_close(gen[i * sym.cols + j], s[i][j], 1e-12, 1e-300),
                            "{}/{}",
                            sys.name,
                            an.model
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn every_generated_module_matches_its_snapshot_and_the_build_output() {
    for path in specs() {
        let rel = path.strip_prefix(root()).unwrap();
        let label = rel.display().to_string();
        let code = rollgen_derive::codegen::generate_file(&path, &label).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        let built = generated::SOURCES.iter().find(|(n, _)| *n == name).unwrap().1;
        assert_eq!(
            code, built,
            "{name}: the build's module differs from a fresh generation"
        );
        assert!(code.starts_with(&format!("// Generated by rollgen from {label}; do not edit")));
        // The module's fingerprint is the spec's, computed afresh.
        let (mut sys, eqs) = derive(&path);
        let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
        let fp = rollgen_derive::codegen::fingerprint(&mut sys, &eqs, &la.linearization, &la.analyses);
        let line = format!("pub const FINGERPRINT: &str = \"{fp}\";");
        assert!(code.contains(&line), "{name}: no `{line}`");
        assert_eq!(generated::model(&sys.name).unwrap().fingerprint(), fp);
        // The snapshot shows the code; the fingerprint hashes the generator's own source too,
        // so it changes with every edit of the generator and is left out of the review.
        let code = code.replace(&line, "pub const FINGERPRINT: &str = \"[fingerprint]\";");
        insta::with_settings!({ snapshot_suffix => name.clone(), prepend_module_to_snapshot => false }, {
            insta::assert_snapshot!("codegen", code);
        });
    }
}

#[test]
fn bad_inputs_to_generated_models_are_errors_not_panics() {
    let m = generated::model("gyrover_ground").unwrap();
    let mut params = vec![0.0; m.param_names().len()];
    m.default_params(&mut params).unwrap();
    let x = vec![0.0; m.state_names().len()];
    let mut dx = vec![0.0; x.len()];
    let u = vec![0.0; m.input_names().len()];
    // Wrong lengths.
    let e = m.rhs(&params, &x[1..], &u, &u, &mut dx).unwrap_err();
    assert!(
        matches!(e, runtime::ModelError::Length { what: "state", .. }),
        "{e}"
    );
    let bound = m.bind_rhs(&params).unwrap();
    for (what, e) in [
        ("state", bound(&x[1..], &u, &u, &mut dx)),
        ("inputs", bound(&x, &u[1..], &u, &mut dx)),
        ("input rates", bound(&x, &u, &u[1..], &mut dx)),
        ("state derivative", bound(&x, &u, &u, &mut dx[1..])),
    ] {
        assert!(
            matches!(e, Err(runtime::ModelError::Length { what: w, .. }) if w == what),
            "{what}: {e:?}"
        );
    }
    assert!(m.bind_rhs(&params[1..]).is_err(), "a short parameter slice");
    // β = 0 (lying flat): M̄ is singular; the error names it.
    let e = m.rhs(&params, &x, &u, &u, &mut dx).unwrap_err();
    assert!(matches!(e, runtime::ModelError::Singular { .. }), "{e}");
    // A NaN in the state.
    let mut xn = x.clone();
    xn[3] = 1.2;
    xn[8] = f64::NAN;
    let e = m.rhs(&params, &xn, &u, &u, &mut dx).unwrap_err();
    assert_eq!(e, runtime::ModelError::NonFinite, "{e}");
}

#[test]
fn a_broken_spec_fails_code_generation_with_the_cli_diagnostic() {
    // generated/build.rs prints exactly this and exits non-zero. (Tests run in the package
    // root, as the build script does after changing to the workspace root.)
    let path = std::path::Path::new("tests/fail-specs/unknown_symbol.toml");
    let err =
        rollgen_derive::codegen::generate_file(path, "tests/fail-specs/unknown_symbol.toml").unwrap_err();
    let cli = rollgen_derive::derive_file(path)
        .map(|_| ())
        .unwrap_err()
        .render();
    assert_eq!(err, cli);
    assert!(
        err.starts_with("tests/fail-specs/unknown_symbol.toml:28:28: error: unknown symbol `bta`"),
        "{err}"
    );
}

/// The generated `operating_point` and `linear_NAME` index constants against the
/// linearisation they come from: the point's every value evaluated by the `expr` evaluator at
/// the spec's parameters (and at other values: Ω₀ = 7), the positions by name.
#[test]
fn generated_operating_points_and_linear_indices_match_the_linearisation() {
    use generated::gyrover_system1 as g;
    let (mut sys, eqs) =
        rollgen_derive::derive_file(&root().join("model-specs/gyrover_system1.toml")).unwrap();
    let la = rollgen_derive::analyze(&mut sys, &eqs).unwrap();
    for omega in [g::Params::default().Omega0, 7.0] {
        let p = g::Params {
            Omega0: omega,
            ..Default::default()
        };
        let b = rollgen_derive::control::bindings(&sys, &[("Omega0".to_string(), omega)]).unwrap();
        let (x, u) = g::operating_point(&p);
        let mut seen = 0;
        for (name, v) in &la.linearization.point {
            let want = sys.pool.eval(*v, &b).unwrap();
            let got = match (
                g::STATE_NAMES.iter().position(|s| s == name),
                g::INPUT_NAMES.iter().position(|s| s == name),
            ) {
                (Some(i), _) => x[i],
                (None, Some(j)) => u[j],
                (None, None) => continue,
            };
            assert!(
                (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                "{name}: {got} vs {want}"
            );
            seen += 1;
        }
        assert_eq!(
            seen,
            g::N_STATE + g::N_INPUTS,
            "every state and input has its point value"
        );
        assert_eq!(x[g::state::gammad], omega);
    }
    for (lm, (states, inputs, in_state, in_inputs)) in la.linearization.models.iter().zip([
        (
            &g::linear_roll::STATE_NAMES[..],
            &g::linear_roll::INPUT_NAMES[..],
            &g::linear_roll::IN_STATE[..],
            &g::linear_roll::IN_INPUTS[..],
        ),
        (
            &g::linear_drive::STATE_NAMES[..],
            &g::linear_drive::INPUT_NAMES[..],
            &g::linear_drive::IN_STATE[..],
            &g::linear_drive::IN_INPUTS[..],
        ),
    ]) {
        assert_eq!(lm.state, states);
        assert_eq!(lm.inputs, inputs);
        for (n, &i) in states.iter().zip(in_state) {
            assert_eq!(g::STATE_NAMES[i], *n);
        }
        for (n, &j) in inputs.iter().zip(in_inputs) {
            assert_eq!(g::INPUT_NAMES[j], *n);
        }
    }
    assert_eq!(g::linear_roll::state::alphad, 2);
    assert_eq!(
        g::linear_drive::IN_STATE[g::linear_drive::state::gammad],
        g::state::gammad
    );
}
