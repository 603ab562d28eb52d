//! The bodies the FMI 3.0 and 2.0 functions share: array checks and the calls on [`Core`],
//! each an error message naming the function, which the version's wrapper logs and turns
//! into its own error status.

use super::{slice, slice_mut};
use rollgen::fmu::Core;

fn states_len(core: &Core, f: &str, n: usize) -> Result<(), String> {
    let want = core.n_states();
    if n == want {
        Ok(())
    } else {
        Err(format!("{f}: {n} states given, the model has {want}"))
    }
}

pub unsafe fn set_states(core: &mut Core, f: &str, x: *const f64, n: usize) -> Result<(), String> {
    states_len(core, f, n)?;
    let x = slice(x, n).ok_or_else(|| format!("{f}: a null array"))?;
    if let Some(k) = x.iter().position(|v| !v.is_finite()) {
        return Err(format!("{f}: state {k} is {}", x[k]));
    }
    core.x.copy_from_slice(x);
    Ok(())
}

pub unsafe fn get_states(core: &Core, f: &str, x: *mut f64, n: usize) -> Result<(), String> {
    states_len(core, f, n)?;
    let x = slice_mut(x, n).ok_or_else(|| format!("{f}: a null array"))?;
    x.copy_from_slice(&core.x);
    Ok(())
}

pub unsafe fn derivatives(core: &mut Core, f: &str, dx: *mut f64, n: usize) -> Result<(), String> {
    states_len(core, f, n)?;
    let dx = slice_mut(dx, n).ok_or_else(|| format!("{f}: a null array"))?;
    core.derivatives(dx)
}

pub unsafe fn nominals(core: &Core, f: &str, x: *mut f64, n: usize) -> Result<(), String> {
    states_len(core, f, n)?;
    slice_mut(x, n)
        .ok_or_else(|| format!("{f}: a null array"))?
        .fill(1.0);
    Ok(())
}

pub unsafe fn get_reals(
    core: &mut Core,
    f: &str,
    vr: *const u32,
    nvr: usize,
    values: *mut f64,
) -> Result<(), String> {
    let (Some(vr), Some(out)) = (slice(vr, nvr), slice_mut(values, nvr)) else {
        return Err(format!("{f}: a null array"));
    };
    for (r, o) in vr.iter().zip(out.iter_mut()) {
        *o = core.get(*r)?;
    }
    Ok(())
}

pub unsafe fn set_reals(
    core: &mut Core,
    f: &str,
    vr: *const u32,
    nvr: usize,
    values: *const f64,
) -> Result<(), String> {
    let (Some(vr), Some(vals)) = (slice(vr, nvr), slice(values, nvr)) else {
        return Err(format!("{f}: a null array"));
    };
    for (r, v) in vr.iter().zip(vals) {
        core.set(*r, *v)?;
    }
    Ok(())
}

/// The start of an experiment: the importer's tolerance (when it gives one) and start time.
pub fn setup(core: &mut Core, tol: Option<f64>, start: f64) -> Result<Option<f64>, String> {
    if let Some(t) = tol {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("the tolerance {t} is not a positive number"));
        }
    }
    if !start.is_finite() {
        return Err(format!("the start time {start} is not finite"));
    }
    core.t = start;
    Ok(tol)
}

pub fn set_time(core: &mut Core, f: &str, t: f64) -> Result<(), String> {
    if !t.is_finite() {
        return Err(format!("{f}: {t} is not finite"));
    }
    core.t = t;
    Ok(())
}

/// A communication step from `t` by `h`: the reason when a `[[stop]]` ended it early.
pub fn step(core: &mut Core, f: &str, t: f64, h: f64, tol: Option<f64>) -> Result<Option<String>, String> {
    if !(t.is_finite() && h.is_finite() && h >= 0.0) {
        return Err(format!("{f}: a step of {h} s from t = {t} s"));
    }
    if (t - core.t).abs() > 1e-9 * t.abs().max(1.0) {
        return Err(format!(
            "{f}: the step starts at t = {t} s, but the FMU is at t = {} s",
            core.t
        ));
    }
    core.t = t;
    core.step(t + h, tol)
}
