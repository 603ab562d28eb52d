//! Units: every `unit` is parsed, and the spec's expressions are checked against the
//! quantities they state, with located errors naming both sides of an inconsistency.

use crate::common::root;

fn disk_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(root().join("model-specs/disk_ground.toml")).unwrap();
    assert!(text.contains(from), "{from}");
    text.replacen(from, to, 1)
}

fn error_of(text: &str) -> String {
    match rollgen_derive::resolve::load_str("my_disk.toml", text) {
        Ok(_) => panic!("accepted"),
        Err(d) => d.render(),
    }
}

#[test]
fn an_unknown_unit_is_a_located_error() {
    let e = error_of(&disk_with(r#"unit = "kg m^2""#, r#"unit = "banana""#));
    assert!(
        e.starts_with("my_disk.toml:15:7: error: parameter `I_x`: unit `banana`: unknown unit `banana`"),
        "{e}"
    );
}

#[test]
fn unlike_terms_are_named_with_both_sides() {
    let e = error_of(&disk_with(r#""2*I_x"]"#, r#""2*I_x + m*R"]"#));
    assert!(
        e.contains("`m*R` is in kg m but enters the inertia of body disk beside `I_x`, which is kg m^2"),
        "{e}"
    );
    let e = error_of(&disk_with(r#""R*sin(beta)"]"#, r#""R*sin(beta) + m"]"#));
    assert!(
        e.contains("origin of frame B (z)") && e.contains("which is kg"),
        "{e}"
    );
    let e = error_of(&disk_with(r#"unit = "m/s^2""#, r#"unit = "m/s""#));
    assert!(
        e.contains("the gravity vector: `-g` is in m s^-1, but it must be in m s^-2"),
        "{e}"
    );
    let e = error_of(&disk_with(r#"{ y = "beta" }"#, r#"{ y = "beta + R" }"#));
    assert!(e.contains("enters a rotation angle of frame B"), "{e}");
}

#[test]
fn the_energies_are_checked_in_joules() {
    // A fault injected after the spec's own checks: the derived T gains a term in kg m.
    let text = std::fs::read_to_string(root().join("model-specs/disk_ground.toml")).unwrap();
    let mut sys = rollgen_derive::resolve::load_str("my_disk.toml", &text).unwrap();
    let p = &mut sys.pool;
    let (m, r, g, ix, gd) = (p.sym("m"), p.sym("R"), p.sym("g"), p.sym("I_x"), p.sym("gammad"));
    let mr = p.mul2(m, r);
    let v = p.mul(&[m, g, r]);
    let t2 = p.mul(&[ix, gd, gd]);
    assert!(rollgen_derive::units::check_energy(&sys, t2, v).is_empty());
    let bad = sys.pool.add(&[t2, mr]);
    let e = rollgen_derive::units::check_energy(&sys, bad, v);
    assert_eq!(e.len(), 1);
    assert!(
        e[0].message.contains("enters the kinetic energy T beside"),
        "{}",
        e[0].message
    );
}

#[test]
fn gravity_along_plus_z_is_refused_where_wheels_roll() {
    // The bicycle benchmark's axes are z down; rollgen's ground has +z up. A disk written with
    // gravity along +z would have its contact at the top of the rim.
    let e = error_of(&disk_with(
        r#"vector = ["0", "0", "-g"]"#,
        r#"vector = ["0", "0", "g"]"#,
    ));
    assert!(
        e.starts_with("my_disk.toml:52:10: error: gravity points up, along +z of O"),
        "{e}"
    );
    assert!(e.contains("write the frames with z up"), "{e}");
}
