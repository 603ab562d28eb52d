//! The scene as the data script the viewer (`assets/scene.js`) reads: a classic script that
//! registers one JSON object under `window.ROLLGEN_SCENES[ID]`. Numbers are printed to 6
//! significant digits (magnitudes below 1e-10 as 0), so the same scene is the same bytes.

use super::geometry::Shape;
use super::poses::quaternion;
use super::Scene;
use std::fmt::Write;

/// A number to 6 significant digits, shortest form; `null` for a non-finite one.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return "null".into();
    }
    if v.abs() < 1e-10 {
        return "0".into();
    }
    let r: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    if (1e-4..1e15).contains(&r.abs()) {
        format!("{r}")
    } else {
        format!("{r:e}")
    }
}

fn nums(vs: &[f64]) -> String {
    let parts: Vec<String> = vs.iter().map(|v| num(*v)).collect();
    format!("[{}]", parts.join(","))
}

fn string(s: &str) -> String {
    serde_json::to_string(s).unwrap_or_else(|_| "\"\"".into())
}

/// A deterministic colour per body.
const PALETTE: [&str; 8] = [
    "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948", "#b07aa1", "#9c755f",
];

fn shape_json(shape: &Shape) -> String {
    match shape {
        Shape::Disk {
            radius,
            thickness,
            axis,
        } => format!(
            "\"shape\":\"disk\",\"radius\":{},\"thickness\":{},\"axis\":{}",
            num(*radius),
            num(*thickness),
            nums(axis)
        ),
        Shape::Sphere { radius } => format!("\"shape\":\"sphere\",\"radius\":{}", num(*radius)),
        Shape::Ellipsoid { semi, axes } => format!(
            "\"shape\":\"ellipsoid\",\"semi\":{},\"axes\":{}",
            nums(semi),
            nums(&axes.concat())
        ),
        Shape::Point { radius } => format!("\"shape\":\"point\",\"radius\":{}", num(*radius)),
    }
}

/// The scene's static part: frames, bodies, contacts, the ground and the notes.
fn header(s: &Scene, o: &mut String) {
    let _ = write!(
        o,
        "\"version\":1,\"title\":{},\"model\":{},\"up\":{},\"incline\":{},\"size\":{},\"axes\":{},",
        string(&s.title),
        string(&s.model),
        nums(&s.up),
        num(s.incline),
        num(s.size),
        s.axes
    );
    let frames: Vec<String> = s
        .frames
        .iter()
        .map(|(n, p)| match p {
            Some(p) => format!("{{\"name\":{},\"parent\":{p}}}", string(n)),
            None => format!("{{\"name\":{},\"parent\":null}}", string(n)),
        })
        .collect();
    let _ = write!(o, "\"frames\":[{}],", frames.join(","));
    let bodies: Vec<String> = s
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| {
            format!(
                "{{\"name\":{},\"frame\":{},\"center\":{},\"color\":\"{}\",{}}}",
                string(&b.name),
                b.frame,
                nums(&b.center),
                PALETTE[i % PALETTE.len()],
                shape_json(&b.shape)
            )
        })
        .collect();
    let _ = write!(o, "\"bodies\":[{}],", bodies.join(","));
    let traces: Vec<String> = s
        .traces
        .iter()
        .map(|t| format!("{{\"name\":{},\"contact\":{}}}", string(&t.name), t.contact))
        .collect();
    let _ = write!(o, "\"traces\":[{}],", traces.join(","));
    let notes: Vec<String> = s.notes.iter().map(|n| string(n)).collect();
    let _ = write!(o, "\"notes\":[{}],", notes.join(","));
}

/// The scene as JSON.
pub fn to_json(s: &Scene) -> String {
    let mut o = String::from("{");
    header(s, &mut o);
    let _ = write!(o, "\"t\":{},", nums(&s.t));
    o.push_str("\"poses\":[");
    for (k, frame) in s.poses.iter().enumerate() {
        if k > 0 {
            o.push(',');
        }
        let mut v = Vec::with_capacity(7 * frame.len());
        for p in frame {
            v.extend_from_slice(&p.origin);
            v.extend_from_slice(&quaternion(&p.rotation));
        }
        o.push_str(&nums(&v));
    }
    o.push_str("],\"points\":[");
    for (k, trace) in s.traces.iter().enumerate() {
        if k > 0 {
            o.push(',');
        }
        let v: Vec<f64> = trace
            .points
            .iter()
            .flat_map(|p| p.unwrap_or([f64::NAN; 3]))
            .collect();
        o.push_str(&nums(&v));
    }
    o.push_str("]}");
    o
}

/// The data script: `(window.ROLLGEN_SCENES = window.ROLLGEN_SCENES || {})["ID"] = {…};`.
pub fn script(id: &str, s: &Scene) -> String {
    format!(
        "(window.ROLLGEN_SCENES = window.ROLLGEN_SCENES || {{}})[{}] = {};\n",
        string(id),
        to_json(s)
    )
}

#[cfg(test)]
mod tests {
    use super::num;

    #[test]
    fn numbers_have_six_significant_digits_and_no_noise() {
        assert_eq!(num(0.123456789), "0.123457");
        assert_eq!(num(-1234567.0), "-1234570");
        assert_eq!(num(6.123e-17), "0");
        assert_eq!(num(-0.0), "0");
        assert_eq!(num(1.5e-5), "1.5e-5");
        assert_eq!(num(f64::NAN), "null");
        assert_eq!(num(1.0), "1");
    }
}
