//! The user's program: their model, generated at build time from `specs/hoop_with_mass.toml`,
//! integrated with rollgen's runtime, printing the final state.

use runtime::integrate::Dopri5;
use runtime::Model as _;

// The generated module is a whole API (every constant, name list and matrix of the model):
// what a program does not use is not dead code of its own.
#[allow(dead_code)]
mod hoop {
    include!(concat!(env!("OUT_DIR"), "/rollgen/hoop_with_mass.rs"));
}

fn main() {
    let p = hoop::Params::default();
    // Released from rest with the mass a quarter turn up: it rocks about the bottom.
    let mut x0 = [0.0; hoop::N_STATE];
    x0[hoop::state::phi] = std::f64::consts::FRAC_PI_2;
    // What the right-hand side computes from the parameters alone, computed once and read
    // on every evaluation (the same numbers as `hoop::Model::rhs(&p, …)`).
    let pp = hoop::Model::prepare(&p);
    let mut f = |_t: f64, x: &[f64], dx: &mut [f64]| {
        hoop::Model::rhs_prepared(&pp, x, &[], &[], dx).map_err(|e| e.to_string())
    };
    // rollgen simulate's defaults (rtol 1e-9, atol 1e-12): the same trajectory as a scenario
    // with no [integrator] section.
    let sol = Dopri5::default()
        .run(&mut f, 0.0, &x0, 2.0)
        .expect("the hoop integrates");
    let energy = |x: &[f64]| hoop::Model::energy(&p, x, &[]).expect("finite");
    println!(
        "model {} ({})",
        <hoop::Model as runtime::Model>::NAME,
        hoop::FINGERPRINT
    );
    for (name, v) in hoop::STATE_NAMES.iter().zip(&sol.x_end) {
        println!("{name} = {v:.12}");
    }
    println!(
        "energy drift {:.3e}",
        (energy(&sol.x_end) - energy(&x0)).abs() / energy(&x0).abs()
    );
}
