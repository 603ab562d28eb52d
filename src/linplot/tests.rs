//! The figures' numbers against independent paths: the Bode data against the exact transfer
//! functions evaluated at jω, the step responses against −CA⁻¹B + D, CB and closed forms, the
//! pole–zero map's poles against the roots of the exact characteristic polynomial; a
//! mass–spring–damper's resonance peak; singular, non-finite and empty models.

use super::*;
use crate::output::OutDir;
use nalgebra::{Complex, DMatrix};
use rollgen_derive::control;

fn derived(name: &str) -> (System, LinearAnalysis) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("model-specs/{name}.toml"));
    let (mut sys, eqs) = rollgen_derive::derive_file(&path)
        .map_err(|d| d.render())
        .unwrap();
    let la = rollgen_derive::analyze(&mut sys, &eqs)
        .map_err(|d| d.render())
        .unwrap();
    (sys, la)
}

fn model(sys: &System, la: &LinearAnalysis, k: usize) -> Model {
    let b = control::bindings(sys, &[]).unwrap();
    let lm = &la.linearization.models[k];
    Model::of(sys, &la.analyses[k], &b, [&lm.inputs, &lm.outputs]).unwrap()
}

/// Σ cₖ sᵏ (low order first) at a complex s.
fn peval(c: &[f64], s: Complex<f64>) -> Complex<f64> {
    c.iter().rev().fold(Complex::new(0.0, 0.0), |acc, x| acc * s + x)
}

/// A mass–spring–damper m ẍ + c ẋ + k x = u, y = x.
fn msd(m: f64, c: f64, k: f64) -> Model {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k / m, -c / m]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0 / m]);
    let cm = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let d = DMatrix::zeros(1, 1);
    Model::new([a, b, cm, d], vec!["u".into()], vec!["x".into()]).unwrap()
}

#[test]
fn linplot_bode_equals_the_exact_transfer_functions_at_j_omega() {
    let mut checked = 0;
    for spec in ["gyrover_system1", "twip"] {
        let (sys, la) = derived(spec);
        let bind = control::bindings(&sys, &[]).unwrap();
        for (k, an) in la.analyses.iter().enumerate() {
            let m = model(&sys, &la, k);
            for t in &an.transfer {
                let num = control::numeric_poly(&sys.pool, &t.num, &bind).unwrap();
                let den = control::numeric_poly(&sys.pool, &t.den, &bind).unwrap();
                let o = m.outputs.iter().position(|x| *x == t.output).unwrap();
                let i = m.inputs.iter().position(|x| *x == t.input).unwrap();
                let exact = |w: f64| peval(&num, Complex::new(0.0, w)) / peval(&den, Complex::new(0.0, w));
                for w in [0.05, 0.7, 3.0, 17.0, 120.0] {
                    let h = freq_response(&m, w).unwrap()[(o, i)];
                    let e = exact(w);
                    assert!(
                        (h - e).norm() <= 1e-9 * e.norm(),
                        "{spec} {}: H({w}i) {h} vs {e}",
                        an.model
                    );
                    checked += 1;
                }
                // The plotted magnitudes themselves, at every 50th frequency of the grid.
                for (w, db, _) in bode::bode_data(&m, o, i).iter().step_by(50) {
                    let e = 20.0 * exact(*w).norm().log10();
                    assert!(
                        (db - e).abs() <= 1e-7 * e.abs().max(1.0),
                        "{spec}: {db} dB vs {e} dB at {w}"
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 40, "only {checked} values compared");
}

#[test]
fn linplot_step_final_value_is_the_dc_gain_and_its_start_is_d_plus_cb_t() {
    let (sys, la) = derived("gyrover_system1");
    let k = la
        .linearization
        .models
        .iter()
        .position(|m| m.name == "drive")
        .unwrap();
    let m = model(&sys, &la, k);
    assert_eq!(control::classify(&m.a), control::Stability::Stable);
    let slow = m.poles.iter().map(|z| -z.re).fold(f64::INFINITY, f64::min);
    let n = 20000;
    let st = step_response(&m, 0, 40.0 / slow / n as f64, n);
    let g = dc_gain(&m).unwrap()[(0, 0)];
    // The exact transfer function at s = 0: a third path to the same number.
    let t = &la.analyses[k].transfer[0];
    let bind = control::bindings(&sys, &[]).unwrap();
    let h0 = control::numeric_poly(&sys.pool, &t.num, &bind).unwrap()[0]
        / control::numeric_poly(&sys.pool, &t.den, &bind).unwrap()[0];
    assert!((g - h0).abs() <= 1e-9 * h0.abs(), "−CA⁻¹B + D = {g}, H(0) = {h0}");
    let last = *st.y[0].last().unwrap();
    assert!(
        (last - g).abs() <= 1e-8 * g.abs(),
        "y(40 τ) = {last}, DC gain {g}"
    );
    for spec in ["gyrover_system1", "twip"] {
        let (sys, la) = derived(spec);
        for k in 0..la.analyses.len() {
            starts_as_d_plus_cb_t(&model(&sys, &la, k));
        }
    }
}

/// y(h) = D + CB h + CAB h²/2 + O(h³) for every input and output.
fn starts_as_d_plus_cb_t(m: &Model) {
    let h = 1e-4 / m.poles.iter().map(|z| z.norm()).fold(1.0, f64::max);
    let (cb, cab, ca2b) = (&m.c * &m.b, &m.c * &m.a * &m.b, &m.c * &m.a * &m.a * &m.b);
    assert!(
        cb.iter().any(|x| x.abs() > 0.0),
        "CB = 0: the test would not test the slope"
    );
    for i in 0..m.inputs.len() {
        let st = step_response(m, i, h, 1);
        for o in 0..m.outputs.len() {
            assert_eq!(st.y[o][0], m.d[(o, i)]);
            let want = m.d[(o, i)] + cb[(o, i)] * h + cab[(o, i)] * h * h / 2.0;
            let tol = ca2b[(o, i)].abs() * h.powi(3) + 1e-13 * want.abs().max(cb[(o, i)].abs() * h);
            assert!(
                (st.y[o][1] - want).abs() <= tol,
                "y(h) = {} vs {want}",
                st.y[o][1]
            );
        }
    }
}

#[test]
fn linplot_bode_grid_does_not_step_over_a_sharp_resonance() {
    // gyrover_system1's drive: a pair at −0.043 ± 17.7i (ζ ≈ 0.0025), a pole at −0.037.
    let (sys, la) = derived("gyrover_system1");
    let k = la
        .linearization
        .models
        .iter()
        .position(|m| m.name == "drive")
        .unwrap();
    let m = model(&sys, &la, k);
    let wd = m.poles.iter().map(|z| z.im).fold(0.0, f64::max);
    let fine = (0..=200_000).map(|j| wd * (0.98 + 0.04 * j as f64 / 200_000.0));
    let peak = fine
        .map(|w| freq_response(&m, w).unwrap()[(0, 0)].norm())
        .fold(0.0, f64::max);
    let peak_db = 20.0 * peak.log10();
    let top = bode::bode_data(&m, 0, 0)
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        (top - peak_db).abs() <= 0.05,
        "grid peak {top} dB, true {peak_db} dB"
    );
}

#[test]
fn linplot_mass_spring_damper_resonance_step_and_poles() {
    let (mm, c, k) = (2.0, 0.02, 50.0);
    let m = msd(mm, c, k);
    let wn = (k / mm).sqrt();
    let z = c / (2.0 * (k * mm).sqrt());
    let wr = wn * (1.0 - 2.0 * z * z).sqrt();
    let peak = 1.0 / (k * 2.0 * z * (1.0 - z * z).sqrt());
    let at = freq_response(&m, wr).unwrap()[(0, 0)].norm();
    assert!(
        (at - peak).abs() <= 1e-10 * peak,
        "|H(jω_r)| = {at}, closed form {peak}"
    );
    let top = bode::bode_data(&m, 0, 0)
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let peak_db = 20.0 * peak.log10();
    assert!(
        top <= peak_db + 1e-9 && top >= peak_db - 0.01,
        "grid peak {top} dB, true {peak_db} dB"
    );
    // Step: (1/k)(1 − e^{−ζω_n t}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t)).
    let wd = wn * (1.0 - z * z).sqrt();
    let st = step_response(&m, 0, 0.01, 3000);
    for j in [1, 37, 250, 1000, 3000] {
        let t = st.t[j];
        let e =
            (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())) / k;
        assert!((st.y[0][j] - e).abs() <= 1e-12, "y({t}) = {} vs {e}", st.y[0][j]);
    }
    assert!((dc_gain(&m).unwrap()[(0, 0)] - 1.0 / k).abs() <= 1e-15);
    let mk = pzmap::marks(&m);
    for p in &mk.poles {
        assert!(
            (p.0 + z * wn).abs() <= 1e-12 && (p.1.abs() - wd).abs() <= 1e-12,
            "pole {p:?}"
        );
    }
    assert!(mk.zeros.is_empty(), "1/(ms² + cs + k) has no finite zeros");
}

#[test]
fn linplot_phase_is_unwrapped_past_minus_180_degrees() {
    // 1/(s + 1)³: the phase runs from 0 to −270°, continuously.
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.0, -1.0]);
    let b = DMatrix::from_row_slice(3, 1, &[0.0, 0.0, 1.0]);
    let c = DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]);
    let m = Model::new(
        [a, b, c, DMatrix::zeros(1, 1)],
        vec!["u".into()],
        vec!["y".into()],
    )
    .unwrap();
    let pts = bode::bode_data(&m, 0, 0);
    assert!(
        pts[0].2.abs() < 2.0 && (pts[pts.len() - 1].2 + 270.0).abs() < 2.0,
        "{:?}",
        (pts[0], pts.last())
    );
    assert!(pts.windows(2).all(|w| (w[1].2 - w[0].2).abs() < 10.0));
    for p in &pts {
        let want = -3.0 * p.0.atan().to_degrees();
        assert!((p.2 - want).abs() <= 1e-9, "phase {} vs {want} at {}", p.2, p.0);
    }
}

#[test]
fn linplot_pzmap_poles_are_the_roots_of_the_exact_characteristic_polynomial() {
    let mut checked = 0;
    for spec in ["gyrover_system1", "twip", "sphere_robot"] {
        let (sys, la) = derived(spec);
        let bind = control::bindings(&sys, &[]).unwrap();
        for (k, an) in la.analyses.iter().enumerate() {
            let poles = pzmap::marks(&model(&sys, &la, k)).poles;
            let roots = control::poly_roots(&control::numeric_poly(&sys.pool, &an.charpoly, &bind).unwrap());
            assert_eq!(poles.len(), roots.len(), "{spec} {}", an.model);
            let scale = roots.iter().map(|r| r.norm()).fold(1.0, f64::max);
            for r in &roots {
                let near = poles
                    .iter()
                    .map(|p| (Complex::new(p.0, p.1) - r).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    near <= 1e-7 * scale,
                    "{spec} {}: root {r} is {near} from every pole",
                    an.model
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 15, "{checked}");
}

#[test]
fn linplot_singular_non_finite_and_empty_models_do_not_panic() {
    // A double integrator: A singular, no DC gain.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let c = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let m = Model::new(
        [a.clone(), b.clone(), c.clone(), DMatrix::zeros(1, 1)],
        vec!["u".into()],
        vec!["y".into()],
    );
    let m = m.unwrap();
    assert!(dc_gain(&m).is_none());
    let st = step_response(&m, 0, 0.1, 10);
    assert!(
        (st.y[0][10] - 0.5).abs() < 1e-12,
        "t²/2 at t = 1: {}",
        st.y[0][10]
    );
    assert!(!bode::bode_data(&m, 0, 0).is_empty());
    let mut bad = a.clone();
    bad[(0, 0)] = f64::NAN;
    assert!(Model::new(
        [bad, b.clone(), c.clone(), DMatrix::zeros(1, 1)],
        vec!["u".into()],
        vec!["y".into()]
    )
    .is_err());
    assert!(Model::new(
        [a, b, c, DMatrix::zeros(2, 1)],
        vec!["u".into()],
        vec!["y".into()]
    )
    .is_err());
    // A spec's model with a pole at 0 (the sphere's rolling speed) has no DC gain either.
    let (sys, la) = derived("sphere_robot");
    let k = la
        .linearization
        .models
        .iter()
        .position(|m| m.name == "longitudinal")
        .unwrap();
    assert!(dc_gain(&model(&sys, &la, k)).is_none());
}

fn temp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rollgen-linplot-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn linplot_writes_captioned_deterministic_figures() {
    assert!(crate::simulate::outputs::font(), "the tests need DejaVu Sans");
    let (sys, la) = derived("gyrover_system1");
    let (d1, d2) = (temp("a"), temp("b"));
    let mut o1 = OutDir::open(&d1, false).unwrap();
    let files = write(&sys, &la, &mut o1, "linear/", &[], &[]).unwrap();
    // Two models, one pair each: Bode, step, pole–zero map, as SVG and PNG.
    assert_eq!(files.len(), 12, "{files:?}");
    for f in &files {
        let rel = f.strip_prefix(&d1).unwrap().with_extension("");
        let cap = o1
            .caption_of(rel.to_str().unwrap())
            .unwrap_or_else(|| panic!("no caption for {rel:?}"));
        assert!(
            cap.contains("gyrover_system1's linear model") && cap.contains("parameter values"),
            "{cap}"
        );
    }
    let step = o1
        .caption_of("linear/gyrover_system1_roll_step_u_beta_a_alphad")
        .unwrap();
    assert!(
        step.contains("UNSTABLE") && step.contains("shown until t ="),
        "{step}"
    );
    assert!(step.contains("E u̇ term neglected as the spec states"), "{step}");
    let drive = o1
        .caption_of("linear/gyrover_system1_drive_step_u1_gammad")
        .unwrap();
    assert!(
        drive.contains("asymptotically stable") && !drive.contains("E u̇"),
        "{drive}"
    );
    let mut o2 = OutDir::open(&d2, false).unwrap();
    write(&sys, &la, &mut o2, "linear/", &[], &[]).unwrap();
    for f in &files {
        let g = d2.join(f.strip_prefix(&d1).unwrap());
        assert!(
            std::fs::read(f).unwrap() == std::fs::read(&g).unwrap(),
            "{f:?} differs between runs"
        );
    }
    // A model without inputs (the rolling disk): its pole–zero map only, and its locus.
    let (sys, la) = derived("disk_ground");
    let a_of = |x: f64| {
        let b = control::bindings(&sys, &[("Omega0".into(), x)])?;
        control::numeric(&sys.pool, &la.analyses[0].a, &b)
    };
    let sw = control::sweep("Omega0", 0.0, 10.0, 41, 1e-12, &a_of).unwrap();
    let files = write(&sys, &la, &mut o2, "", &[], &[Some(&sw)]).unwrap();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into())
        .collect();
    assert_eq!(
        names,
        [
            "disk_ground_lean_pzmap.svg",
            "disk_ground_lean_pzmap.png",
            "disk_ground_lean_locus.svg",
            "disk_ground_lean_locus.png"
        ]
    );
    assert!(o2
        .caption_of("disk_ground_lean_locus")
        .unwrap()
        .contains("Ω_0 = 4.38582"));
    drop((o1, o2));
    let _ = (std::fs::remove_dir_all(&d1), std::fs::remove_dir_all(&d2));
}

#[test]
fn linplot_numeric_zeros_of_a_dag_model_agree_with_the_exact_ones() {
    // The path a DAG-form model takes (no exact transfer functions), on models that have them.
    let mut checked = 0;
    for spec in ["gyrover_system1", "twip"] {
        let (sys, la) = derived(spec);
        for (k, an) in la.analyses.iter().enumerate() {
            let exact = model(&sys, &la, k);
            let mats = [&exact.a, &exact.b, &exact.c, &exact.d].map(|m| m.clone());
            let numeric = Model::new(mats, exact.inputs.clone(), exact.outputs.clone()).unwrap();
            for t in an.transfer.iter().filter(|t| t.cancelled == 0) {
                let o = exact.outputs.iter().position(|x| *x == t.output).unwrap();
                let i = exact.inputs.iter().position(|x| *x == t.input).unwrap();
                let (ze, zn) = (&exact.zeros[o][i], &numeric.zeros[o][i]);
                assert_eq!(ze.len(), zn.len(), "{spec} {}: {ze:?} vs {zn:?}", an.model);
                for z in ze {
                    let near = zn.iter().map(|w| (w - z).norm()).fold(f64::INFINITY, f64::min);
                    assert!(
                        near <= 1e-6 * z.norm().max(1.0),
                        "{spec} {}: zero {z} vs {zn:?}",
                        an.model
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked >= 6, "{checked}");
}

/// Is the pixel at (x, y) of an RGB image `w` wide (mostly) palette colour `k`?
fn is_colour(rgb: &[u8], w: u32, (x, y): (i32, i32), k: usize) -> bool {
    let i = 3 * (y as usize * w as usize + x as usize);
    let c = draw::colour(k);
    let d = (rgb[i] as i32 - c.0 as i32).abs()
        + (rgb[i + 1] as i32 - c.1 as i32).abs()
        + (rgb[i + 2] as i32 - c.2 as i32).abs();
    d < 90
}

/// The pixels of palette colours `ks` outside every rectangle of `rects` (widened by the
/// two-pixel stroke's extra pixel).
fn coloured_outside(rgb: &[u8], size: (u32, u32), rects: &[draw::PixelRect], ks: &[usize]) -> usize {
    let mut n = 0;
    for y in 0..size.1 as i32 {
        for x in 0..size.0 as i32 {
            let near = rects
                .iter()
                .any(|r| x >= r.0 .0 - 1 && x <= r.0 .1 + 1 && y >= r.1 .0 - 1 && y <= r.1 .1 + 1);
            if !near && ks.iter().any(|k| is_colour(rgb, size.0, (x, y), *k)) {
                n += 1;
            }
        }
    }
    n
}

#[test]
fn linplot_lines_stay_inside_their_plotting_areas_without_gaps() {
    use plotters::prelude::*;
    assert!(crate::simulate::outputs::font(), "the tests need DejaVu Sans");
    // A sharp resonance (ζ = 5e-5): the magnitude spikes up and back down at ω = 10.
    let m = msd(1.0, 0.001, 100.0);
    let pts = bode::bode_data(&m, 0, 0);
    let size = (900, 680);
    let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
    let area = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
    let rects = bode::draw(area, "u → x", &pts, true).unwrap();
    assert_eq!(rects.len(), 2);
    assert_eq!(coloured_outside(&rgb, size, &rects, &[0, 1]), 0);
    // No gap: every column of each panel holds some of its line.
    for (k, ((x0, x1), (y0, y1))) in rects.iter().enumerate() {
        assert!(x1 - x0 > 500 && y1 - y0 > 150, "{rects:?}");
        let gaps: Vec<i32> = (x0 + 1..*x1)
            .filter(|x| !(*y0..=*y1).any(|y| is_colour(&rgb, size.0, (*x, y), k)))
            .collect();
        assert!(gaps.is_empty(), "panel {k}: columns without the line: {gaps:?}");
    }
    // A lightly damped step response drawn as its envelope (a zigzag of sharp reversals:
    // plotters' wide stroke drew thousands of pixels outside here), with its final value;
    // an unstable model's (poles ±2), cut at the blow-up.
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 4.0, 0.0]);
    let (b, c) = (
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
    );
    let unstable = Model::new(
        [a, b, c, DMatrix::zeros(1, 1)],
        vec!["u".into()],
        vec!["x".into()],
    )
    .unwrap();
    for (m, sigma, fin) in [
        (msd(1.0, 0.01, 100.0), None, Some(0.01)),
        (unstable, Some(2.0), None),
    ] {
        let (t, steps, _) = step::horizon(&m);
        let mut st = step_response(&m, 0, t / steps as f64, steps);
        if let Some(s) = sigma {
            assert!(step::cut(&mut st, s).is_some());
        }
        let pts: Vec<(f64, f64)> = st.t.iter().copied().zip(st.y[0].iter().copied()).collect();
        let size = (900, 500);
        let mut rgb = vec![0u8; (size.0 * size.1 * 3) as usize];
        let area = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        let rect = step::draw(area, "x after a step of u", "δx", &pts, fin, true).unwrap();
        assert_eq!(coloured_outside(&rgb, size, &[rect], &[0, 1]), 0, "{sigma:?}");
        let ((x0, x1), (y0, y1)) = rect;
        let inside = (x0..=x1)
            .flat_map(|x| (y0..=y1).map(move |y| (x, y)))
            .filter(|p| is_colour(&rgb, size.0, *p, 0))
            .count();
        assert!(inside > 500, "{inside} pixels of the line");
    }
}
