//! Values given on the command line: `NAME=VALUE,...` assignments, `PARAM=LO..HI` sweeps and
//! lists of numbers. A value is a constant expression in the spec language (`1.2`, `pi/2`,
//! `-3e-2`, `sqrt(2)/2`), evaluated exactly and then as an `f64`; every error names the option
//! and the text at fault, and every value must be a finite number.

use nalgebra::Complex;

/// A constant expression (numbers, `pi`, arithmetic and the spec's functions) as an `f64`.
pub fn constant(option: &str, text: &str) -> Result<f64, String> {
    let t = text.trim();
    if t.is_empty() {
        return Err(format!("{option}: a value is missing"));
    }
    let mut pool = expr::Pool::new();
    let mut unknown = None;
    let r = expr::parse(&mut pool, t, &mut |n: &str| {
        unknown.get_or_insert_with(|| n.to_string());
        None
    });
    let e = match (r, unknown) {
        (_, Some(n)) => {
            return Err(format!(
                "{option}: `{t}`: `{n}` is not a number (values are numbers or constant expressions such as pi/2)"
            ))
        }
        (Err(err), None) => return Err(format!("{option}: `{t}` is not a number: {}", err.message)),
        (Ok(e), None) => e,
    };
    if let Some((_, why)) = pool.undefined(e) {
        return Err(format!("{option}: `{t}` is undefined: it contains {why}"));
    }
    let v = pool
        .eval(e, &expr::Bindings::new())
        .map_err(|err| format!("{option}: `{t}`: {err}"))?;
    if !v.is_finite() {
        return Err(format!("{option}: `{t}` is {v}, not a finite number"));
    }
    Ok(v)
}

/// `NAME=VALUE,NAME=VALUE` (as given to `--params` and `--state`); a name may appear once.
pub fn assignments(option: &str, s: Option<&str>) -> Result<Vec<(String, f64)>, String> {
    let Some(s) = s else { return Ok(vec![]) };
    let mut out: Vec<(String, f64)> = Vec::new();
    for p in split_top(s) {
        if p.trim().is_empty() {
            continue;
        }
        let (k, v) = p
            .split_once('=')
            .ok_or_else(|| format!("{option}: `{p}`: expected NAME=VALUE"))?;
        let k = k.trim();
        if k.is_empty() {
            return Err(format!("{option}: `{p}`: the name is missing"));
        }
        if out.iter().any(|(n, _)| n == k) {
            return Err(format!("{option}: `{k}` is given twice"));
        }
        out.push((k.to_string(), constant(&format!("{option} {k}"), v)?));
    }
    Ok(out)
}

/// `NAME=FROM..TO` with finite FROM ≠ TO, in either order (a continuation's direction).
pub fn range(option: &str, s: &str) -> Result<(String, f64, f64), String> {
    let (k, v) = s
        .split_once('=')
        .ok_or_else(|| format!("{option}: `{s}`: expected NAME=FROM..TO"))?;
    let (a, b) = v
        .split_once("..")
        .ok_or_else(|| format!("{option}: `{s}`: expected NAME=FROM..TO"))?;
    let k = k.trim();
    if k.is_empty() {
        return Err(format!("{option}: `{s}`: the name is missing"));
    }
    let (a, b) = (constant(option, a)?, constant(option, b)?);
    if a == b {
        return Err(format!("{option}: `{s}`: the range is empty"));
    }
    Ok((k.to_string(), a, b))
}

/// `PARAM=LO..HI` with finite LO < HI.
pub fn sweep(s: &str) -> Result<(String, f64, f64), String> {
    let bad = || format!("--sweep: `{s}`: expected PARAM=LO..HI");
    let (k, range) = s.split_once('=').ok_or_else(bad)?;
    let (lo, hi) = range.split_once("..").ok_or_else(bad)?;
    let (lo, hi) = (constant("--sweep", lo)?, constant("--sweep", hi)?);
    if lo >= hi {
        return Err(format!("--sweep: `{s}`: the range must have LO < HI"));
    }
    if k.trim().is_empty() {
        return Err(bad());
    }
    Ok((k.trim().to_string(), lo, hi))
}

/// A comma-separated list of finite numbers.
pub fn numbers(option: &str, s: &str) -> Result<Vec<f64>, String> {
    split_top(s).iter().map(|t| constant(option, t)).collect()
}

/// A comma-separated list of finite real or complex numbers: `-2,-1+2i,-1-2i`.
pub fn complex_numbers(option: &str, s: &str) -> Result<Vec<Complex<f64>>, String> {
    split_top(s)
        .iter()
        .map(|t| {
            let t = t.trim();
            let Some(body) = t.strip_suffix('i') else {
                return Ok(Complex::new(constant(option, t)?, 0.0));
            };
            // Split at the last sign that is not the leading one or an exponent's.
            let bytes = body.as_bytes();
            let cut = (1..bytes.len())
                .rev()
                .find(|&k| (bytes[k] == b'+' || bytes[k] == b'-') && !matches!(bytes[k - 1], b'e' | b'E'))
                .ok_or_else(|| format!("{option}: `{t}` is not a number or a complex number like -1+2i"))?;
            let re = constant(option, &body[..cut])?;
            let im = match &body[cut..] {
                "+" => 1.0,
                "-" => -1.0,
                x => constant(option, x)?,
            };
            Ok(Complex::new(re, im))
        })
        .collect()
}

/// Split at the commas outside parentheses (`atan2(1, 2)` is one value).
fn split_top(s: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, c) in s.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => depth -= 1,
            ',' if depth == 0 => {
                out.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&s[start..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_constant_expressions() {
        assert_eq!(constant("--x", "pi/2").unwrap(), std::f64::consts::FRAC_PI_2);
        assert_eq!(constant("--x", " -3e-2 ").unwrap(), -0.03);
        let a = assignments("--state", Some("beta=pi/2,gammad=atan2(1, 1)")).unwrap();
        assert_eq!(a[1], ("gammad".to_string(), std::f64::consts::FRAC_PI_4));
    }

    #[test]
    fn bad_values_name_the_option() {
        let e = |r: Result<Vec<(String, f64)>, String>| r.unwrap_err();
        assert_eq!(
            e(assignments("--params", Some("m=2,m=3"))),
            "--params: `m` is given twice"
        );
        assert!(e(assignments("--params", Some("m=nan"))).contains("`nan` is not a number"));
        assert!(e(assignments("--params", Some("m=1e400"))).contains("--params m: `1e400`"));
        assert!(e(assignments("--params", Some("m=1/0"))).contains("division by zero"));
        assert!(numbers("--q-diag", "1,inf").unwrap_err().contains("--q-diag"));
        assert!(complex_numbers("--poles", "nan,-3")
            .unwrap_err()
            .contains("--poles"));
        assert_eq!(
            complex_numbers("--poles", "-1+2i").unwrap()[0],
            Complex::new(-1.0, 2.0)
        );
        assert!(sweep("v=3..1").unwrap_err().contains("LO < HI"));
    }
}
