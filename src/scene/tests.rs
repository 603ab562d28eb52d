//! The scene's poses against independent paths: the derivation's own kinematics evaluated
//! directly, a run's position columns, the rim's lowest point found by its parametrisation;
//! and the error paths (no bodies, undefined frames, non-finite states).

use super::poses::{self, Pose};
use super::*;
use rollgen_derive::form::Form;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn spec(name: &str) -> System {
    rollgen_derive::resolve::load(&root().join("model-specs").join(format!("{name}.toml"))).unwrap()
}

/// A deterministic sequence in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn assert_rotation(r: &poses::Mat3, what: &str) {
    let rtr = poses::mul(&poses::transpose(r), r);
    for (i, row) in rtr.iter().enumerate() {
        for (j, x) in row.iter().enumerate() {
            let want = if i == j { 1.0 } else { 0.0 };
            assert!((x - want).abs() < 1e-12, "{what}: RᵀR[{i}][{j}] = {x}");
        }
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1])
        - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    assert!((det - 1.0).abs() < 1e-12, "{what}: det = {det}");
}

#[test]
fn poses_equal_the_derived_kinematics_at_random_states() {
    for name in [
        "disk_ground",
        "gyrover_incline",
        "sphere_two_body",
        "twip_planar",
        "bicycle_whipple",
    ] {
        let mut sys = spec(name);
        if name == "bicycle_whipple" {
            sys.form = Form::Dag;
        }
        let bind = rollgen_derive::control::bindings(&sys, &[]).unwrap();
        let kin = rollgen_derive::kinematics::kinematics(&mut sys);
        let mut rng = Lcg(7);
        for _ in 0..20 {
            let mut b = bind.clone();
            for c in &sys.coords {
                b.set(sys.sym_of(c.q), 3.0 * rng.next());
            }
            let ps = poses::frame_poses(&sys, &b).unwrap();
            for (f, p) in ps.iter().enumerate() {
                let what = format!("{name}, frame {}", sys.frames[f].name);
                assert_rotation(&p.rotation, &what);
                for i in 0..3 {
                    let o = sys.pool.eval(kin.origin[f][i], &b).unwrap();
                    assert!(
                        (o - p.origin[i]).abs() < 1e-12,
                        "{what}: origin {i}: {o} vs {}",
                        p.origin[i]
                    );
                    for j in 0..3 {
                        let r = sys.pool.eval(kin.rotation[f].get(i, j), &b).unwrap();
                        assert!((r - p.rotation[i][j]).abs() < 1e-12, "{what}: R[{i}][{j}]");
                    }
                }
            }
            // Mass centres: the pose's frame applied to the body's centre.
            for (k, body) in sys.bodies.iter().enumerate() {
                let c: Vec<f64> = body
                    .center
                    .iter()
                    .map(|e| sys.pool.eval(*e, &b).unwrap())
                    .collect();
                let got = ps[body.frame.index()].point([c[0], c[1], c[2]]);
                for i in 0..3 {
                    let want = sys.pool.eval(kin.body_position[k][i], &b).unwrap();
                    assert!((got[i] - want).abs() < 1e-12, "{name}, body {}: {i}", body.name);
                }
            }
        }
    }
}

/// The rim's lowest point by its parametrisation c + R (cos θ u + sin θ v), u, v spanning
/// the disk's plane: its height is c_z − R √(u_z² + v_z²).
fn rim_bottom(p: &[Pose], centre: usize, axle: usize, r: f64) -> f64 {
    let a = p[axle].axis(2);
    // Any unit vector not along the axle, made orthogonal to it, and its cross product.
    let e = if a[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let u = poses::sub(e, poses::scale(a, poses::dot(e, a)));
    let u = poses::scale(u, 1.0 / poses::norm(u));
    let v = [
        a[1] * u[2] - a[2] * u[1],
        a[2] * u[0] - a[0] * u[2],
        a[0] * u[1] - a[1] * u[0],
    ];
    p[centre].origin[2] - r * (u[2] * u[2] + v[2] * v[2]).sqrt()
}

fn run(scenario: &str) -> (System, Run, Scene) {
    let path = root()
        .join("model-specs/scenarios")
        .join(format!("{scenario}.toml"));
    let (sc, run) = crate::simulate::run(&path, &mut |_| {}).unwrap();
    let scene = crate::simulate::scene(&path, &run).unwrap();
    let sys =
        rollgen_derive::resolve::load(&path.parent().unwrap().join(sc.scenario.spec.get_ref())).unwrap();
    (sys, run, scene)
}

#[test]
fn every_rolling_wheel_stands_on_the_ground_in_every_frame_of_its_run() {
    // Level ground (two wheels, the front one's height a constraint kept at velocity level)
    // and inclines (gravity tilted in O; the ground is still z = 0 of O).
    for scenario in ["bicycle_5ms", "disk_roll_down", "incline_state_feedback"] {
        let (sys, run, scene) = run(scenario);
        assert!(
            scene.t.len() <= MAX_SCENE_FRAMES && scene.t.len() > 100,
            "{scenario}: {}",
            scene.t.len()
        );
        assert_eq!(scene.t.first(), run.t.first());
        assert_eq!(scene.t.last(), run.t.last());
        assert!(!scene.contacts.is_empty(), "{scenario}: no contacts");
        for (k, c) in scene.contacts.iter().enumerate() {
            let axle = c.axle.expect("a disk");
            let centre = sys.bodies[c.body].frame.index();
            for (i, p) in scene.poses.iter().enumerate() {
                let z = rim_bottom(p, centre, axle, c.radius);
                assert!(
                    z.abs() < 1e-8,
                    "{scenario}: t = {}: the rim of {} is {z} off the ground",
                    scene.t[i],
                    sys.bodies[c.body].name
                );
                let drawn = scene.traces[k].points[i].unwrap();
                assert!(
                    drawn[2].abs() < 1e-8,
                    "{scenario}: the drawn contact is at z = {}",
                    drawn[2]
                );
                assert!((poses::norm(poses::sub(drawn, p[centre].origin)) - c.radius).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn the_incline_is_gravitys_tilt_and_level_ground_is_level() {
    let (_, _, level) = run("bicycle_5ms");
    assert_eq!((level.incline, level.up), (0.0, [0.0, 0.0, 1.0]));
    // Both inclines state their slope through gravity, (0, −g sin φ, −g cos φ): the spec's
    // 20° (Gyrover), the scenario's 10° (the disk).
    for (scenario, phi) in [
        ("disk_roll_down", 0.17453292519943295),
        ("incline_state_feedback", 0.3490658504),
    ] {
        let (_, _, slope) = run(scenario);
        assert!(
            (slope.incline - phi).abs() < 1e-9,
            "{scenario}: {}",
            slope.incline
        );
        assert!((poses::norm(slope.up) - 1.0).abs() < 1e-15);
        assert!((slope.up[1] - phi.sin()).abs() < 1e-9, "{:?}", slope.up);
    }
}

#[test]
fn frame_origins_follow_the_runs_position_columns() {
    let (sys, run, scene) = run("disk_roll_down");
    let b = sys.frame_by_name("B").unwrap().index();
    let (x, y) = (run.column("X").unwrap(), run.column("Y").unwrap());
    let idx = sample_indices(run.t.len(), max_samples(&sys));
    assert_eq!(idx.len(), scene.t.len());
    for (k, &i) in idx.iter().enumerate() {
        assert_eq!(scene.t[k], run.t[i]);
        let o = scene.poses[k][b].origin;
        assert!(
            (o[0] - x[i]).abs() < 1e-12 && (o[1] - y[i]).abs() < 1e-12,
            "t = {}",
            run.t[i]
        );
    }
    // The disk's centre is R sin β above the ground: β from the run, directly.
    let beta = run.column("beta").unwrap();
    let r = sys.param("R").unwrap().value;
    for (k, &i) in idx.iter().enumerate() {
        assert!((scene.poses[k][b].origin[2] - r * beta[i].sin()).abs() < 1e-12);
    }
}

#[test]
fn sample_indices_are_even_and_keep_both_ends() {
    assert_eq!(sample_indices(5, 600), vec![0, 1, 2, 3, 4]);
    let s = sample_indices(5001, 600);
    assert_eq!((s.len(), s[0], s[599]), (600, 0, 5000));
    assert!(s.windows(2).all(|w| w[1] > w[0] && w[1] - w[0] <= 9));
    assert_eq!(sample_indices(0, 600), Vec::<usize>::new());
}

const NO_BODIES: &str = r#"
[model]
name = "frames_only"
title = "two frames"
source = "test"
[parameters]
L = { value = 0.5, unit = "m" }
[coordinates]
all = ["a"]
independent = ["a"]
[frames.A]
parent = "O"
rotation = [{ z = "a" }]
origin = ["L", "0", "L*sqrt(a)"]
"#;

#[test]
fn a_spec_without_bodies_draws_its_frames_with_a_note() {
    let sys = rollgen_derive::resolve::load_str("frames_only.toml", NO_BODIES).unwrap();
    let bind = rollgen_derive::control::bindings(&sys, &[]).unwrap();
    let s = scene_at_point(&sys, &bind).unwrap();
    assert!(
        s.notes.iter().any(|n| n.contains("has no bodies")),
        "{:?}",
        s.notes
    );
    assert_eq!(s.frames.len(), 2);
    assert_eq!(s.poses[0][1].origin, [0.5, 0.0, 0.0]);
    assert!(data::to_json(&s).contains("\"bodies\":[]"));
}

fn fake_run(t: Vec<f64>, a: Vec<f64>) -> Run {
    Run {
        model: None,
        plant: "frames_only".into(),
        model_name: "frames_only".into(),
        note: None,
        names: vec!["a".into()],
        units: vec!["rad".into()],
        rows: a.iter().map(|v| vec![*v]).collect(),
        t_end: *t.last().unwrap_or(&0.0),
        t,
        events: vec![],
        gains: vec![],
        steps: 0,
        evaluations: 0,
        drift: None,
    }
}

#[test]
fn undefined_and_non_finite_states_are_left_out_or_refused_never_a_panic() {
    let sys = rollgen_derive::resolve::load_str("frames_only.toml", NO_BODIES).unwrap();
    let bind = rollgen_derive::control::bindings(&sys, &[]).unwrap();
    // sqrt(a) is undefined for a < 0 (NaN), and a NaN state is not drawn.
    let r = fake_run(vec![0.0, 1.0, 2.0, 3.0], vec![1.0, -1.0, f64::NAN, 4.0]);
    let s = scene_for_run(&sys, &bind, &r).unwrap();
    assert_eq!(s.t, vec![0.0, 3.0]);
    assert!(
        s.notes
            .iter()
            .any(|n| n.contains("1 samples with a non-finite coordinate")),
        "{:?}",
        s.notes
    );
    assert!(
        s.notes
            .iter()
            .any(|n| n.contains("frame `A`") && n.contains("not finite")),
        "{:?}",
        s.notes
    );
    // Nothing drawable: an error naming why.
    let e = scene_for_run(&sys, &bind, &fake_run(vec![0.0, 1.0], vec![-1.0, -2.0])).unwrap_err();
    assert!(
        e.contains("no state could be drawn") && e.contains("frame `A`"),
        "{e}"
    );
    let e = scene_for_run(&sys, &bind, &fake_run(vec![0.0], vec![f64::NAN])).unwrap_err();
    assert!(e.contains("no sample with finite coordinates"), "{e}");
    let e = scene_for_run(&sys, &bind, &fake_run(vec![], vec![])).unwrap_err();
    assert!(e.contains("no samples"), "{e}");
}

#[test]
fn a_flat_disk_and_a_wheel_below_the_ground_are_said() {
    // The disk's centre put 0.1 m lower than R sin β: at the operating point its rim is
    // 0.1 m into the ground.
    let text = std::fs::read_to_string(root().join("model-specs/disk_ground.toml"))
        .unwrap()
        .replace(
            "origin = [\"X\", \"Y\", \"R*sin(beta)\"]",
            "origin = [\"X\", \"Y\", \"R*sin(beta) - 1/10\"]",
        );
    let sys = rollgen_derive::resolve::load_str("sunk.toml", &text).unwrap();
    let bind = rollgen_derive::control::bindings(&sys, &[]).unwrap();
    let s = scene_at_point(&sys, &bind).unwrap();
    assert!(
        s.notes.iter().any(|n| n.contains("below the ground by 0.1000 m")),
        "{:?}",
        s.notes
    );
    // At β = 0 the disk lies flat: its contact is undefined, and said so.
    let flat = spec("disk_ground");
    let bind = rollgen_derive::control::bindings(&flat, &[]).unwrap();
    let s = scene_at(&flat, &bind, vec![0.0; flat.coords.len()], vec![]).unwrap();
    assert!(s.notes.iter().any(|n| n.contains("lies flat")), "{:?}", s.notes);
    assert_eq!(s.traces[0].points[0], None);
    assert!(data::to_json(&s).contains("\"points\":[[null,null,null]]"));
}

#[test]
fn the_data_script_is_valid_json_and_the_same_bytes_every_time() {
    let (_, run, scene) = run("bicycle_5ms");
    let a = data::script("bicycle_5ms", &scene);
    let path = root().join("model-specs/scenarios/bicycle_5ms.toml");
    let b = data::script("bicycle_5ms", &crate::simulate::scene(&path, &run).unwrap());
    assert_eq!(a, b);
    let prefix = "(window.ROLLGEN_SCENES = window.ROLLGEN_SCENES || {})[\"bicycle_5ms\"] = ";
    assert!(a.starts_with(prefix) && a.ends_with(";\n"));
    let v: serde_json::Value = serde_json::from_str(&a[prefix.len()..a.len() - 2]).unwrap();
    let frames = v["frames"].as_array().unwrap().len();
    let poses = v["poses"].as_array().unwrap();
    assert_eq!(poses.len(), v["t"].as_array().unwrap().len());
    assert!(poses.iter().all(|p| p.as_array().unwrap().len() == 7 * frames));
    assert_eq!(v["bodies"].as_array().unwrap().len(), 4);
    assert!(a.len() < 600_000, "{} bytes", a.len());
}

#[test]
fn view_writes_a_page_that_loads_the_scene_and_its_assets() {
    let dir = std::env::temp_dir().join(format!("rollgen-view-test-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut out = crate::output::OutDir::open(&dir, false).unwrap();
    let files = view::view_spec(&root().join("model-specs/disk_ground_holonomic.toml"), &mut out).unwrap();
    assert_eq!(files.len(), 2);
    let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert!(html.contains("data-scene=\"disk_ground_holonomic\""));
    assert!(html.contains("<script src=\"disk_ground_holonomic.scene.js\"></script>"));
    assert!(
        dir.join("assets/scene.js").is_file() && dir.join("assets/vendor/three/three.iife.min.js").is_file()
    );
    // Z is dependent: put on its holonomic constraint Z = R sin β, so nothing is off the ground.
    let js = std::fs::read_to_string(dir.join("disk_ground_holonomic.scene.js")).unwrap();
    assert!(!js.contains("the ground by"), "{js}");
    drop(out);
    let _ = std::fs::remove_dir_all(&dir);
}
