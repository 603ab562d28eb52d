//! The user's program: their model, generated at build time from `specs/hoop_with_mass.toml`,
//! integrated with rollgen's runtime. It releases the hoop with the mass a quarter turn up
//! (it rocks), then balances the mass on top with an LQR designed here on the generated linear
//! model, and prints both final states.

use runtime::control::Linear;
use runtime::integrate::Dopri5;
use runtime::Model as _;

// One module per spec of build.rs (`hoop_with_mass`), generated into OUT_DIR.
include!(concat!(env!("OUT_DIR"), "/rollgen/models.rs"));
use hoop_with_mass as hoop;

fn main() -> Result<(), String> {
    let p = hoop::Params::default();
    println!(
        "model {} ({})",
        <hoop::Model as runtime::Model>::NAME,
        hoop::FINGERPRINT
    );
    rocking(&p)?;
    balancing(&p)
}

/// Released from rest with the mass a quarter turn up, no torque: it rocks about the bottom.
fn rocking(p: &hoop::Params) -> Result<(), String> {
    let mut x0 = [0.0; hoop::N_STATE];
    x0[hoop::state::phi] = std::f64::consts::FRAC_PI_2;
    // What the right-hand side computes from the parameters alone, computed once and read
    // on every evaluation (the same numbers as `hoop::Model::rhs(&p, …)`).
    let pp = hoop::Model::prepare(p);
    let u = [0.0; hoop::N_INPUTS];
    let mut f = |_t: f64, x: &[f64], dx: &mut [f64]| {
        hoop::Model::rhs_prepared(&pp, x, &u, &u, dx).map_err(|e| e.to_string())
    };
    // rollgen simulate's defaults (rtol 1e-9, atol 1e-12): the same trajectory as a scenario
    // with no [integrator] section.
    let sol = Dopri5::default()
        .run(&mut f, 0.0, &x0, 2.0)
        .map_err(|e| e.to_string())?;
    for (name, v) in hoop::STATE_NAMES.iter().zip(&sol.x_end) {
        println!("{name} = {v:.12}");
    }
    let energy = |x: &[f64]| hoop::Model::energy(p, x, &u).map_err(|e| e.to_string());
    let e0 = energy(&x0)?;
    println!("energy drift {:.3e}", (energy(&sol.x_end)? - e0).abs() / e0.abs());
    Ok(())
}

/// The mass on top (φ = π) is unstable; an LQR on `[linear.balance]`, designed here, holds it
/// from 0.3 rad off: `τ = τ* − K (x − x*)` on the linear model's states.
fn balancing(p: &hoop::Params) -> Result<(), String> {
    use hoop::linear_balance as lb;
    let lin = Linear::of::<hoop::Model>(p, "balance")?;
    let design = lin.lqr_diagonal(&[10.0, 1.0], &[1.0])?;
    let (xs, us) = hoop::operating_point(p);
    let k = |j: usize| design.k[(0, j)];
    println!(
        "lqr K = [{:.12}, {:.12}] (residual {:.1e})",
        k(lb::state::phi),
        k(lb::state::phid),
        design.residual
    );
    let mut x0 = xs;
    x0[hoop::state::phi] -= 0.3;
    let pp = hoop::Model::prepare(p);
    let mut f = |_t: f64, x: &[f64], dx: &mut [f64]| {
        let mut u = us;
        let mut v = 0.0;
        for (j, &i) in lb::IN_STATE.iter().enumerate() {
            v -= k(j) * (x[i] - xs[i]);
        }
        u[lb::IN_INPUTS[0]] += v;
        hoop::Model::rhs_prepared(&pp, x, &u, &[0.0; hoop::N_INPUTS], dx).map_err(|e| e.to_string())
    };
    let sol = Dopri5::default()
        .run(&mut f, 0.0, &x0, 5.0)
        .map_err(|e| e.to_string())?;
    for (name, v) in hoop::STATE_NAMES.iter().zip(&sol.x_end) {
        println!("balanced {name} = {v:.12}");
    }
    Ok(())
}
