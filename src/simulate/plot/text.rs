//! Text a figure draws: names as the spec's symbols (`beta` → β, `betad` → dβ/dt), column
//! ids in words (`critical_torque` → critical torque), and strings made drawable by the PNG
//! rasteriser, which does no shaping: a letter with a combining dot (β̇, as the scenario files
//! write rates) is drawn `dβ/dt` in both the SVG and the PNG, so the two read the same.

/// The Greek letters by name (lower case, then the capitals that differ from Latin ones).
const GREEK: [(&str, char); 35] = [
    ("alpha", 'α'),
    ("beta", 'β'),
    ("gamma", 'γ'),
    ("delta", 'δ'),
    ("epsilon", 'ε'),
    ("zeta", 'ζ'),
    ("eta", 'η'),
    ("theta", 'θ'),
    ("iota", 'ι'),
    ("kappa", 'κ'),
    ("lambda", 'λ'),
    ("mu", 'μ'),
    ("nu", 'ν'),
    ("xi", 'ξ'),
    ("pi", 'π'),
    ("rho", 'ρ'),
    ("sigma", 'σ'),
    ("tau", 'τ'),
    ("upsilon", 'υ'),
    ("phi", 'φ'),
    ("chi", 'χ'),
    ("psi", 'ψ'),
    ("omega", 'ω'),
    ("Gamma", 'Γ'),
    ("Delta", 'Δ'),
    ("Theta", 'Θ'),
    ("Lambda", 'Λ'),
    ("Xi", 'Ξ'),
    ("Pi", 'Π'),
    ("Sigma", 'Σ'),
    ("Upsilon", 'Υ'),
    ("Phi", 'Φ'),
    ("Psi", 'Ψ'),
    ("Omega", 'Ω'),
    ("varphi", 'φ'),
];

/// The Greek letter named `s`, if it is one.
fn greek(s: &str) -> Option<char> {
    GREEK.iter().find(|(n, _)| *n == s).map(|(_, c)| *c)
}

/// A name's head as a symbol: a Greek letter's name as the letter, a Greek name followed by
/// capitals or digits as the letter with them as its subscript (`thetaR` → θ_R).
fn head(h: &str) -> (String, String) {
    if let Some(c) = greek(h) {
        return (c.to_string(), String::new());
    }
    for (n, c) in GREEK {
        if let Some(rest) = h.strip_prefix(n) {
            if !rest.is_empty() && rest.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit()) {
                return (c.to_string(), rest.to_string());
            }
        }
    }
    // Trailing digits are a subscript: `u1` → u₁ (drawn u1: the digits stay as written).
    (h.to_string(), String::new())
}

/// A plain identifier (`beta_a`, `u1`, `thetaR`) as a symbol: `β_a`, `u1`, `θ_R`. Parts
/// after the first `_` are its subscript, Greek names in it as letters (`u_beta_a` → u_βa).
pub fn symbol(name: &str) -> String {
    let mut parts = name.split('_');
    let (h, mut sub) = head(parts.next().unwrap_or(""));
    for p in parts {
        sub.push_str(&greek(p).map_or_else(|| p.to_string(), |c| c.to_string()));
    }
    if sub.is_empty() {
        h
    } else {
        format!("{h}_{sub}")
    }
}

/// Is `name` made of words (`critical_torque`, `slipping_torque`): two or more parts joined
/// by `_`, each of three letters or more and none a Greek name?
fn is_words(name: &str) -> bool {
    let parts: Vec<&str> = name.split('_').collect();
    parts.len() >= 2
        && parts
            .iter()
            .all(|p| p.len() >= 3 && p.chars().all(|c| c.is_ascii_lowercase()) && greek(p).is_none())
}

/// The rate a name is: `betad` → `beta` when `beta` is a known column or a Greek name
/// (a coordinate's rate is its name with `d` appended, `gamma_ad` for `gamma_a`).
fn rate_of<'a>(name: &'a str, known: &dyn Fn(&str) -> bool) -> Option<&'a str> {
    let base = name.strip_suffix('d')?;
    let greek_head = greek(base.split('_').next().unwrap_or("")).is_some() || head(base).0 != base;
    (!base.is_empty() && (known(base) || greek_head || rate_of(base, known).is_some())).then_some(base)
}

/// A column or state name as the figure shows it: a rate as `dβ/dt`, a second rate as
/// `d²β/dt²`, words as words, any other name as its symbol. `known` says which names are
/// columns (so that `thetad` is the rate of `theta` only where `theta` is one, or Greek).
pub fn display(name: &str, known: &dyn Fn(&str) -> bool) -> String {
    // A controller's integral of a column (`int_thetad`, integral state feedback).
    if let Some(x) = name.strip_prefix("int_").filter(|x| known(x)) {
        return format!("∫{}", display(x, known));
    }
    if is_words(name) {
        return name.replace('_', " ");
    }
    if let Some(b) = rate_of(name, known) {
        if let Some(bb) = rate_of(b, known) {
            return format!("d²{}/dt²", symbol(bb));
        }
        return format!("d{}/dt", symbol(b));
    }
    symbol(name)
}

/// Words with names in them (a study's column, `phi overshoot [%]`, `betad peak frequency`):
/// each word that is a name shown as [`display`] shows it (`φ overshoot [%]`).
pub fn display_words(text: &str) -> String {
    let any = |_: &str| false;
    text.split(' ')
        .map(|w| {
            let plain = w.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
            let named = plain
                && (greek(w.split('_').next().unwrap_or("")).is_some()
                    || rate_of(w, &any).is_some()
                    || head(w.split('_').next().unwrap_or("")).1 != ""
                    || is_words(w));
            if named {
                display(w, &any)
            } else {
                w.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// `s` as the figures draw it: a letter with a combining dot above (U+0307) as `dX/dt`, with
/// two dots (U+0308) as `d²X/dt²`; other combining marks are left out (the rasteriser would
/// draw them beside their letter).
pub fn drawable(s: &str) -> String {
    let chars: Vec<char> = s.chars().collect();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        // The letter and its subscript (`β̇_a`, `γ̇ₐ`) take the dot together.
        let next = chars.get(i + 1).copied();
        match next {
            Some('\u{307}') => {
                out.push_str(&format!("d{c}/dt"));
                i += 2;
            }
            Some('\u{308}') => {
                out.push_str(&format!("d²{c}/dt²"));
                i += 2;
            }
            _ => {
                if !is_combining(c) {
                    out.push(c);
                }
                i += 1;
            }
        }
    }
    out
}

/// A combining mark (the blocks U+0300–U+036F and U+20D0–U+20FF).
fn is_combining(c: char) -> bool {
    matches!(c as u32, 0x300..=0x36F | 0x20D0..=0x20FF)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_become_the_specs_symbols() {
        let cols = ["beta", "alpha", "beta_a", "gamma_a", "thetaR", "x", "u1"];
        let known = |n: &str| cols.contains(&n);
        assert_eq!(display("beta", &known), "β");
        assert_eq!(display("betad", &known), "dβ/dt");
        assert_eq!(display("betadd", &known), "d²β/dt²");
        assert_eq!(display("beta_a", &known), "β_a");
        assert_eq!(display("gamma_ad", &known), "dγ_a/dt");
        assert_eq!(display("u_beta_a", &known), "u_βa");
        assert_eq!(display("thetaRd", &known), "dθ_R/dt");
        assert_eq!(display("u1", &known), "u1");
        assert_eq!(display("X", &known), "X");
        // `d` ending a name that is no rate stays.
        assert_eq!(display("speed", &known), "speed");
        assert_eq!(display("critical_torque", &known), "critical torque");
        assert_eq!(display("int_betad", &|n| n == "betad" || n == "beta"), "∫dβ/dt");
        assert_eq!(display_words("phi overshoot [%]"), "φ overshoot [%]");
        assert_eq!(display_words("gammad final"), "dγ/dt final");
        assert_eq!(
            display_words("roll linear frequency [Hz]"),
            "roll linear frequency [Hz]"
        );
    }

    #[test]
    fn combining_dots_become_derivatives() {
        assert_eq!(
            drawable("Rates: lean β̇, heading α̇"),
            "Rates: lean dβ/dt, heading dα/dt"
        );
        assert_eq!(drawable("γ̈ and φ"), "d²γ/dt² and φ");
        assert_eq!(drawable("plain"), "plain");
        assert!(!drawable("a\u{301}b").chars().any(is_combining));
    }
}
