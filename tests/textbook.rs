//! Five textbook rolling systems written as a user would, in a folder of the user's own (copied
//! out of the repository to a scratch folder): a disk with general inertia, the Chaplygin
//! sleigh, a ball on a turntable, a coin on an incline, a ball on a plane. None is compiled
//! into rollgen; each simulates at once on the runtime-compiled model, and the turntable
//! matches its closed form: the ball's centre circles at 2Ω/7 for a homogeneous ball.

use crate::common::root;
use crate::hostile::run;

#[test]
fn textbook_systems_outside_the_repository_simulate_without_a_rebuild() {
    let dir = std::env::temp_dir().join(format!("rollgen-textbook-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for e in std::fs::read_dir(root().join("tests/textbook"))
        .unwrap()
        .flatten()
    {
        std::fs::copy(e.path(), dir.join(e.file_name())).unwrap();
    }
    let out = dir.join("out");
    let sim = |name: &str| {
        let args: Vec<String> = vec![
            "simulate".into(),
            dir.join(format!("{name}.toml")).display().to_string(),
            "--out".into(),
            out.display().to_string(),
        ];
        let o = run(&args).unwrap();
        assert_eq!(o.code, 0, "{name}: {}", o.err);
        o
    };
    for name in [
        "disk_general_sim",
        "sleigh_sim",
        "coin_slope_sim",
        "ball_plane_sim",
        "turntable_sim",
    ] {
        let o = sim(name);
        let model = name.trim_end_matches("_sim");
        assert!(
            o.err.contains(&format!(
                "{model}: not compiled into this binary; using the runtime-compiled model"
            )),
            "{name}: {}",
            o.err
        );
    }
    // A linear plant needs no generated code at all.
    let o = sim("disk_general_linear");
    assert!(!o.err.contains("runtime-compiled"), "{}", o.err);
    // The turntable: a circle traversed at 2Ω/7 (Ω = 2 rad/s).
    let csv = std::fs::read_to_string(out.join("turntable_sim.csv")).unwrap();
    // A comment line with the columns' units comes first.
    assert!(csv.starts_with("# units: s,m,m,"), "{}", &csv[..80]);
    let mut lines = csv.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (it, ix, iy) = (col("t"), col("X"), col("Y"));
    let pts: Vec<(f64, f64, f64)> = lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[it], v[ix], v[iy])
        })
        .collect();
    // The circle through three points, then every point's distance from its centre.
    let (a, b, c) = (pts[0], pts[pts.len() / 3], pts[2 * pts.len() / 3]);
    let d = 2.0 * (a.1 * (b.2 - c.2) + b.1 * (c.2 - a.2) + c.1 * (a.2 - b.2));
    let sq = |p: (f64, f64, f64)| p.1 * p.1 + p.2 * p.2;
    let cx = (sq(a) * (b.2 - c.2) + sq(b) * (c.2 - a.2) + sq(c) * (a.2 - b.2)) / d;
    let cy = (sq(a) * (c.1 - b.1) + sq(b) * (a.1 - c.1) + sq(c) * (b.1 - a.1)) / d;
    let r = ((a.1 - cx).powi(2) + (a.2 - cy).powi(2)).sqrt();
    let worst = pts
        .iter()
        .map(|p| (((p.1 - cx).powi(2) + (p.2 - cy).powi(2)).sqrt() - r).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-7 * r, "off the circle by {worst} (radius {r})");
    let mut angle = 0.0;
    for w in pts.windows(2) {
        let t0 = (w[0].2 - cy).atan2(w[0].1 - cx);
        let t1 = (w[1].2 - cy).atan2(w[1].1 - cx);
        let mut dt = t1 - t0;
        if dt > std::f64::consts::PI {
            dt -= 2.0 * std::f64::consts::PI;
        }
        if dt < -std::f64::consts::PI {
            dt += 2.0 * std::f64::consts::PI;
        }
        angle += dt;
    }
    let rate = angle / (pts.last().unwrap().0 - pts[0].0);
    assert!(
        (rate.abs() - 2.0 * 2.0 / 7.0).abs() < 1e-8,
        "rate {rate} vs 2Ω/7 = {}",
        4.0 / 7.0
    );
    let _ = std::fs::remove_dir_all(&dir);
}
