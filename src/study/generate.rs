//! `[cases]`: case generators (grid, random, Latin hypercube) expanded into the study's cases
//! when the file is read, each case's name and values deterministic from the seed.
//!
//! The random numbers come from xoshiro256** (Blackman and Vigna), its state seeded by four
//! outputs of SplitMix64 from `seed`, both written out here so that a seed gives the same
//! cases on every machine and in every version. A uniform in the open interval (0, 1) is
//! `((w >> 11) + 0.5) / 2^53` of a 64-bit output `w`; an integer below `m` is the high 64 bits of
//! `w · m`. `random` draws, case by case, one uniform per parameter in the order they are
//! written; `latin_hypercube` takes, parameter by parameter, a Fisher–Yates shuffle of the
//! strata `0..count` (from the last position down, each swapped with an integer below its
//! position + 1) and then one uniform offset per case: case k's uniform is
//! `(stratum_k + offset_k) / count`. A uniform is mapped through the inverse CDF of the
//! parameter's distribution; a bounded (truncated) distribution is inverted on its truncated
//! CDF, `F⁻¹(F(lo) + u (F(hi) − F(lo)))`, so a Latin hypercube keeps one sample per stratum of
//! the truncated distribution.

use super::{CaseSpec, Loaded};
use crate::simulate::format::{check_plain_name, Name, Number};
use expr::limits::MAX_CASES;
use rollgen_derive::diag::Diagnostic;
use serde::de::{Deserializer, MapAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::ops::Range;
use toml::Spanned;

/// `[cases]` as written.
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct Generator {
    /// `grid`, `random` or `latin_hypercube`.
    pub kind: Name,
    /// The number of cases (`random`, `latin_hypercube`).
    #[serde(default)]
    pub count: Option<Spanned<i64>>,
    /// The seed of the random numbers (`random`, `latin_hypercube`): an integer ≥ 0.
    #[serde(default)]
    pub seed: Option<Spanned<i64>>,
    /// The cases' names are this followed by their zero-padded index (default `g`).
    #[serde(default)]
    pub name_prefix: Option<Name>,
    /// The parameter whose value is each case's `x` (the trend plots' abscissa).
    #[serde(default)]
    pub x: Option<Name>,
    /// The generated parameters, in the order written.
    pub params: Spanned<Ordered<Spanned<ParamSpec>>>,
    /// Parameters held at one value in every generated case.
    #[serde(default)]
    pub fixed: BTreeMap<Name, Number>,
}

/// A TOML table's entries in the order they are written.
#[derive(Debug, Clone)]
pub struct Ordered<V>(pub Vec<(Name, V)>);

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    /// The table's entries, in the document's order.
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        /// Collects a map's entries in order.
        struct Entries<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Entries<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a table of parameters")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Ordered<V>, A::Error> {
                let mut v = Vec::new();
                while let Some(entry) = m.next_entry::<Name, V>()? {
                    v.push(entry);
                }
                Ok(Ordered(v))
            }
        }
        d.deserialize_map(Entries(std::marker::PhantomData))
    }
}

/// One generated parameter as written: a grid axis (`values`, or `range` and `count`) or a
/// distribution (`dist` and its fields).
#[derive(Debug, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
pub struct ParamSpec {
    pub values: Option<Spanned<Vec<Number>>>,
    pub range: Option<Spanned<Vec<Number>>>,
    pub count: Option<Spanned<i64>>,
    pub dist: Option<Name>,
    pub lo: Option<Number>,
    pub hi: Option<Number>,
    pub mean: Option<Number>,
    pub std: Option<Number>,
    pub mu: Option<Number>,
    pub sigma: Option<Number>,
    pub around: Option<Number>,
    pub rel: Option<Number>,
}

impl ParamSpec {
    /// The fields written (but `dist`), with their spans.
    fn present(&self) -> Vec<(&'static str, Range<usize>)> {
        let numbers = [
            ("lo", &self.lo),
            ("hi", &self.hi),
            ("mean", &self.mean),
            ("std", &self.std),
            ("mu", &self.mu),
            ("sigma", &self.sigma),
            ("around", &self.around),
            ("rel", &self.rel),
        ];
        let mut v: Vec<(&'static str, Range<usize>)> = Vec::new();
        v.extend(self.values.as_ref().map(|x| ("values", x.span())));
        v.extend(self.range.as_ref().map(|x| ("range", x.span())));
        v.extend(self.count.as_ref().map(|x| ("count", x.span())));
        v.extend(
            numbers
                .iter()
                .filter_map(|(n, x)| x.as_ref().map(|x| (*n, x.span()))),
        );
        v
    }

    /// Every number written in the parameter.
    fn numbers(&self) -> Vec<&Number> {
        let lists = [&self.values, &self.range];
        let mut v: Vec<&Number> = lists
            .iter()
            .filter_map(|x| x.as_ref())
            .flat_map(|x| x.get_ref())
            .collect();
        let single = [
            &self.lo,
            &self.hi,
            &self.mean,
            &self.std,
            &self.mu,
            &self.sigma,
            &self.around,
            &self.rel,
        ];
        v.extend(single.into_iter().flatten());
        v
    }
}

/// A field's value (NaN when absent: read only after the fields are checked).
fn num(x: &Option<Number>) -> f64 {
    x.as_ref().map_or(f64::NAN, |x| *x.get_ref())
}

// ----- random numbers ------------------------------------------------------------------------

/// xoshiro256** (Blackman and Vigna, 2018), the generator of every random case.
#[derive(Debug, Clone)]
pub struct Xoshiro256 {
    s: [u64; 4],
}

/// SplitMix64's next output from `state` (Steele, Lea and Flood), advancing it.
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Xoshiro256 {
    /// The generator seeded by four SplitMix64 outputs from `seed`.
    pub fn seeded(seed: u64) -> Self {
        let mut sm = seed;
        Xoshiro256 {
            s: [0; 4].map(|_: u64| splitmix64(&mut sm)),
        }
    }
    /// The generator at a given state (not all zero).
    pub fn from_state(s: [u64; 4]) -> Self {
        Xoshiro256 { s }
    }
    /// The next 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }
    /// A uniform number in the open interval (0, 1): `((w >> 11) + 0.5) / 2^53`.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
    }
    /// An integer below `m` (> 0): the high 64 bits of `w · m`.
    pub fn below(&mut self, m: usize) -> usize {
        ((self.next_u64() as u128 * m as u128) >> 64) as usize
    }
}

// ----- the normal distribution ---------------------------------------------------------------

/// The standard normal CDF Φ(z) = erfc(−z/√2)/2 (accurate in the lower tail).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Φ⁻¹(p) for p ≤ 0.5: Acklam's rational approximation (relative error 1.15e-9) and one
/// Halley step on erfc, which brings it to double precision.
fn inverse_normal_lower(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.383577518672690e+02,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    let x = if p < 0.02425 {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    let e = normal_cdf(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    let refined = x - u / (1.0 + 0.5 * x * u);
    if refined.is_finite() {
        refined
    } else {
        x
    }
}

/// The standard normal quantile Φ⁻¹(p) (−∞ at 0, +∞ at 1); the upper half by symmetry, from
/// 1 − p, which is exact there.
pub fn inverse_normal_cdf(p: f64) -> f64 {
    if p <= 0.0 {
        f64::NEG_INFINITY
    } else if p >= 1.0 {
        f64::INFINITY
    } else if p > 0.5 {
        -inverse_normal_lower(1.0 - p)
    } else {
        inverse_normal_lower(p)
    }
}

/// A parameter's distribution, ready to map a uniform to a value.
#[derive(Debug, Clone)]
enum Sampler {
    Uniform {
        lo: f64,
        hi: f64,
    },
    /// A normal (of the logarithm, with `log`) truncated to the standardised [a, b]: sampled
    /// as Φ⁻¹(pa + u (pb − pa)), on the mirrored interval [−b, −a] (`flip`) when a > 0 so the
    /// probabilities stay in the accurate lower tail.
    Gauss {
        mean: f64,
        sd: f64,
        log: bool,
        a: f64,
        b: f64,
        flip: bool,
        pa: f64,
        pb: f64,
        bounds: (f64, f64),
    },
}

impl Sampler {
    /// A normal of mean and sd truncated to [lo, hi] in the normal's variable; `None` when
    /// the bounds hold no probability a double can represent.
    fn gauss(mean: f64, sd: f64, log: bool, lo: f64, hi: f64, bounds: (f64, f64)) -> Option<Sampler> {
        let (a, b) = ((lo - mean) / sd, (hi - mean) / sd);
        let flip = a > 0.0;
        let (a, b) = if flip { (-b, -a) } else { (a, b) };
        let (pa, pb) = (normal_cdf(a), normal_cdf(b));
        (pb > pa).then_some(Sampler::Gauss {
            mean,
            sd,
            log,
            a,
            b,
            flip,
            pa,
            pb,
            bounds,
        })
    }

    /// The value at the uniform u ∈ (0, 1) (the inverse of the truncated CDF).
    fn quantile(&self, u: f64) -> f64 {
        // (k + v)/count may round up to 1 in the last stratum: kept below it.
        let u = u.clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
        match *self {
            Sampler::Uniform { lo, hi } => (lo + u * (hi - lo)).clamp(lo, hi),
            Sampler::Gauss {
                mean,
                sd,
                log,
                a,
                b,
                flip,
                pa,
                pb,
                bounds,
            } => {
                let p = (pa + u * (pb - pa)).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
                let z = inverse_normal_cdf(p).clamp(a, b);
                let y = mean + sd * if flip { -z } else { z };
                let x = if log { y.exp() } else { y };
                x.clamp(bounds.0, bounds.1)
            }
        }
    }
}

// ----- reading [cases] ------------------------------------------------------------------------

/// How the generated parameters vary.
enum Axes {
    /// Each parameter's values; the cases are their Cartesian product (last fastest).
    Grid(Vec<Vec<f64>>),
    /// Each parameter's distribution, `count` cases, from `seed`; a Latin hypercube with `lhs`.
    Random {
        samplers: Vec<Sampler>,
        count: usize,
        seed: u64,
        lhs: bool,
    },
}

/// What the checks of one `[cases]` collect.
struct Checker<'a> {
    l: &'a Loaded,
    e: Vec<Diagnostic>,
}

impl Checker<'_> {
    /// An error at `span`.
    fn at(&mut self, span: Range<usize>, msg: impl Into<String>) {
        let d = self.l.at(span, msg);
        self.e.push(d);
    }

    /// Exactly the `required` fields, and only those and the `optional` ones, in a parameter.
    fn fields(
        &mut self,
        p: &Spanned<ParamSpec>,
        name: &str,
        what: &str,
        required: &[&str],
        optional: &[&str],
    ) {
        let present = p.get_ref().present();
        for (f, span) in &present {
            if !required.contains(f) && !optional.contains(f) {
                let takes = [required, optional].concat().join("`, `");
                let d = self
                    .l
                    .at(span.clone(), format!("`{f}` does not belong in {what}"));
                self.e
                    .push(d.label("extra field").help(format!("it takes `{takes}`")));
            }
        }
        for f in required {
            if !present.iter().any(|(g, _)| g == f) {
                self.at(p.span(), format!("{what} `{name}` needs `{f}`"));
            }
        }
    }

    /// A located error unless `x` satisfies `ok` (described by `want`).
    fn number(&mut self, x: &Option<Number>, what: &str, want: &str, ok: impl Fn(f64) -> bool) {
        if let Some(x) = x {
            let v = *x.get_ref();
            if !ok(v) {
                self.at(x.span(), format!("{what} is {v}; it must be {want}"));
            }
        }
    }

    /// A count written as an integer, within 1..=`max`.
    fn count(&mut self, c: &Spanned<i64>, min: i64, max: usize, what: &str) -> Option<usize> {
        let n = *c.get_ref();
        if n < min {
            self.at(c.span(), format!("{what} is {n}; it must be at least {min}"));
            None
        } else if n as u64 > max as u64 {
            let d = self.l.at(
                c.span(),
                format!("{what} is {n}: more than {max} cases (MAX_CASES)"),
            );
            self.e.push(d.label("too many cases"));
            None
        } else {
            Some(n as usize)
        }
    }

    /// A grid parameter's values: its `values`, or `count` evenly spaced over `range`
    /// (inclusive).
    fn grid_axis(&mut self, name: &str, p: &Spanned<ParamSpec>, room: usize) -> Option<Vec<f64>> {
        let s = p.get_ref();
        let before = self.e.len();
        if s.values.is_some() {
            self.fields(p, name, "a grid parameter", &["values"], &[]);
        } else {
            self.fields(p, name, "a grid parameter", &["range", "count"], &[]);
        }
        if let Some(d) = &s.dist {
            self.at(d.span(), "`dist` does not belong in a grid parameter");
        }
        if self.e.len() > before {
            return None;
        }
        if let Some(v) = &s.values {
            if v.get_ref().is_empty() {
                self.at(v.span(), format!("`{name}` has no values"));
            }
            return Some(v.get_ref().iter().map(|x| *x.get_ref()).collect());
        }
        let r = s.range.as_ref()?;
        let n = self.count(s.count.as_ref()?, 2, room, "a range's count");
        let [lo, hi] = r.get_ref().as_slice() else {
            self.at(r.span(), "a range is [lo, hi]: two numbers");
            return None;
        };
        let (lo, hi) = (*lo.get_ref(), *hi.get_ref());
        if lo >= hi {
            self.at(
                r.span(),
                format!("the range [{lo}, {hi}] is empty: lo must be below hi"),
            );
        }
        let n = n?;
        // t = k/(n − 1) from 0 to 1; the ends are lo and hi exactly.
        let t = |k: usize| k as f64 / (n - 1) as f64;
        Some((0..n).map(|k| lo * (1.0 - t(k)) + hi * t(k)).collect())
    }

    /// A random parameter's distribution, from `dist` and its fields.
    fn sampler(&mut self, name: &str, p: &Spanned<ParamSpec>) -> Option<Sampler> {
        let s = p.get_ref();
        let Some(dist) = &s.dist else {
            self.at(
                p.span(),
                format!("the random parameter `{name}` needs `dist` (uniform, normal or lognormal)"),
            );
            return None;
        };
        let before = self.e.len();
        let what = format!("a `{}` parameter", dist.get_ref());
        let positive = |v: f64| v > 0.0;
        match dist.get_ref().as_str() {
            "uniform" if s.around.is_some() || s.rel.is_some() => {
                self.fields(p, name, &what, &["around", "rel"], &[]);
                self.number(&s.rel, "rel", "positive", positive);
                self.number(&s.around, "around", "non-zero", |v| v != 0.0);
            }
            "uniform" => self.fields(p, name, &what, &["lo", "hi"], &[]),
            "normal" => {
                self.fields(p, name, &what, &["mean", "std"], &["lo", "hi"]);
                self.number(&s.std, "std", "positive", positive);
            }
            "lognormal" => {
                self.fields(p, name, &what, &["mu", "sigma"], &["lo", "hi"]);
                self.number(&s.sigma, "sigma", "positive", positive);
                self.number(&s.lo, "lo", "≥ 0 (a lognormal is positive)", |v| v >= 0.0);
                self.number(&s.hi, "hi", "positive (a lognormal is positive)", positive);
            }
            other => {
                let d = self.l.at(dist.span(), format!("unknown distribution `{other}`"));
                self.e.push(d.help("use uniform, normal or lognormal"));
                return None;
            }
        }
        (self.e.len() == before).then_some(())?;
        self.bounded(p, dist.get_ref())
    }

    /// The sampler of a distribution whose fields are checked; lo < hi checked.
    fn bounded(&mut self, p: &Spanned<ParamSpec>, dist: &str) -> Option<Sampler> {
        let s = p.get_ref();
        let (lo, hi) = if s.around.is_some() {
            let (c, r) = (num(&s.around), num(&s.rel));
            (c - c.abs() * r, c + c.abs() * r)
        } else {
            (
                s.lo.as_ref().map_or(f64::NEG_INFINITY, |x| *x.get_ref()),
                s.hi.as_ref().map_or(f64::INFINITY, |x| *x.get_ref()),
            )
        };
        if lo >= hi {
            let span = s.lo.as_ref().map_or(p.span(), |x| x.span());
            self.at(
                span,
                format!("the bounds are empty: lo = {lo} is not below hi = {hi}"),
            );
            return None;
        }
        let sampler = match dist {
            "uniform" => Some(Sampler::Uniform { lo, hi }),
            "normal" => Sampler::gauss(num(&s.mean), num(&s.std), false, lo, hi, (lo, hi)),
            _ => {
                let ln = |v: f64| if v <= 0.0 { f64::NEG_INFINITY } else { v.ln() };
                Sampler::gauss(num(&s.mu), num(&s.sigma), true, ln(lo), ln(hi), (lo.max(0.0), hi))
            }
        };
        if sampler.is_none() {
            self.at(p.span(), format!("the bounds [{lo}, {hi}] hold no probability a double can represent: they lie too far in the tail"));
        }
        sampler
    }
}

/// The numbers of `[cases]` all finite; `fixed` and the generated parameters apart; `x` one of
/// them; the name prefix plain.
fn check_common(c: &mut Checker, g: &Generator) {
    let params = &g.params.get_ref().0;
    if params.is_empty() {
        c.at(
            g.params.span(),
            "[cases] generates no parameter: give at least one under [cases.params]",
        );
    }
    for (name, p) in params {
        for x in p.get_ref().numbers() {
            if !x.get_ref().is_finite() {
                c.at(
                    x.span(),
                    format!("`{}`: {} is not a finite number", name.get_ref(), x.get_ref()),
                );
            }
        }
    }
    for (k, v) in &g.fixed {
        if !v.get_ref().is_finite() {
            c.at(
                v.span(),
                format!("`{}` = {} is not a finite number", k.get_ref(), v.get_ref()),
            );
        }
        if params.iter().any(|(n, _)| n.get_ref() == k.get_ref()) {
            let d =
                c.l.at(k.span(), format!("`{}` is both generated and fixed", k.get_ref()));
            c.e.push(d.label("also under [cases.params]"));
        }
    }
    if let Some(x) = &g.x {
        let known = params.iter().any(|(n, _)| n.get_ref() == x.get_ref())
            || g.fixed.keys().any(|k| k.get_ref() == x.get_ref());
        if !known {
            c.at(
                x.span(),
                format!("x = `{}` is not a parameter of [cases]", x.get_ref()),
            );
        }
    }
    if let Some(p) = &g.name_prefix {
        c.e.extend(check_plain_name(c.l.id, p, "the name prefix"));
    }
}

/// The axes of a grid: each parameter's values; their product within `room` cases, computed
/// before any case is built.
fn grid(c: &mut Checker, g: &Generator, room: usize) -> Option<Axes> {
    for (field, span) in [
        ("count", g.count.as_ref().map(|x| x.span())),
        ("seed", g.seed.as_ref().map(|x| x.span())),
    ] {
        if let Some(span) = span {
            let d = c.l.at(span, format!("a grid takes no `{field}`"));
            c.e.push(d.help("its cases are the product of its parameters' values (`values`, or `range` and `count` per parameter)"));
        }
    }
    let mut axes = Vec::new();
    let mut product: usize = 1;
    for (name, p) in &g.params.get_ref().0 {
        let axis = c.grid_axis(name.get_ref(), p, room)?;
        product = product.saturating_mul(axis.len());
        axes.push(axis);
    }
    if product > room {
        let d = c.l.at(g.params.span(), format!("the grid has {product} cases: more than {room} (MAX_CASES = {MAX_CASES}, with the [[case]]s)"));
        c.e.push(d.label("too many cases"));
        return None;
    }
    Some(Axes::Grid(axes))
}

/// The axes of a random or Latin hypercube generator: count, seed and each distribution.
fn random(c: &mut Checker, g: &Generator, room: usize, lhs: bool) -> Option<Axes> {
    let count = match &g.count {
        Some(n) => c.count(n, 1, room, "count"),
        None => {
            c.at(
                g.kind.span(),
                format!("a `{}` generator needs `count`", g.kind.get_ref()),
            );
            None
        }
    };
    let seed = match &g.seed {
        Some(s) if *s.get_ref() < 0 => {
            c.at(
                s.span(),
                format!("seed is {}; it must be an integer ≥ 0", s.get_ref()),
            );
            None
        }
        Some(s) => Some(*s.get_ref() as u64),
        None => {
            c.at(
                g.kind.span(),
                format!("a `{}` generator needs `seed` (an integer ≥ 0)", g.kind.get_ref()),
            );
            None
        }
    };
    let samplers: Vec<Option<Sampler>> = g
        .params
        .get_ref()
        .0
        .iter()
        .map(|(n, p)| c.sampler(n.get_ref(), p))
        .collect();
    let samplers = samplers.into_iter().collect::<Option<Vec<_>>>()?;
    Some(Axes::Random {
        samplers,
        count: count?,
        seed: seed?,
        lhs,
    })
}

/// Each parameter's values over the cases (column by column), from the axes.
fn columns(axes: &Axes) -> Vec<Vec<f64>> {
    match axes {
        Axes::Grid(values) => {
            let n: usize = values.iter().map(|v| v.len()).product();
            let mut stride = n;
            values
                .iter()
                .map(|v| {
                    stride /= v.len().max(1);
                    (0..n).map(|k| v[(k / stride) % v.len()]).collect()
                })
                .collect()
        }
        Axes::Random {
            samplers,
            count,
            seed,
            lhs: false,
        } => {
            let mut rng = Xoshiro256::seeded(*seed);
            let mut cols = vec![Vec::with_capacity(*count); samplers.len()];
            for _ in 0..*count {
                for (col, s) in cols.iter_mut().zip(samplers) {
                    col.push(s.quantile(rng.uniform()));
                }
            }
            cols
        }
        Axes::Random {
            samplers,
            count,
            seed,
            lhs: true,
        } => {
            let mut rng = Xoshiro256::seeded(*seed);
            let n = *count;
            let column = |s: &Sampler, rng: &mut Xoshiro256| {
                let mut strata: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    let j = rng.below(i + 1);
                    strata.swap(i, j);
                }
                strata
                    .iter()
                    .map(|&k| s.quantile((k as f64 + rng.uniform()) / n as f64))
                    .collect()
            };
            samplers.iter().map(|s| column(s, &mut rng)).collect()
        }
    }
}

/// The generated cases of `[cases]`, within `room` cases (what MAX_CASES leaves beside the
/// `[[case]]`s), checked before any is built; located errors otherwise.
pub(super) fn generate(
    l: &Loaded,
    g: &Spanned<Generator>,
    room: usize,
) -> Result<Vec<Spanned<CaseSpec>>, Vec<Diagnostic>> {
    let mut c = Checker { l, e: Vec::new() };
    let gen = g.get_ref();
    check_common(&mut c, gen);
    let axes = match gen.kind.get_ref().as_str() {
        "grid" => grid(&mut c, gen, room),
        "random" => random(&mut c, gen, room, false),
        "latin_hypercube" => random(&mut c, gen, room, true),
        other => {
            let d = l.at(gen.kind.span(), format!("unknown case generator `{other}`"));
            c.e.push(d.help("use grid, random or latin_hypercube"));
            None
        }
    };
    match axes {
        Some(axes) if c.e.is_empty() => Ok(build(g, &columns(&axes))),
        _ => Err(c.e),
    }
}

/// The cases from the parameters' columns: names `PREFIX` + the index zero-padded to the
/// count's width, the fixed parameters, `x`; spans at `[cases]`.
fn build(g: &Spanned<Generator>, cols: &[Vec<f64>]) -> Vec<Spanned<CaseSpec>> {
    let gen = g.get_ref();
    let n = cols.first().map_or(0, |c| c.len());
    let width = n.to_string().len();
    let prefix = gen.name_prefix.as_ref().map_or("g", |p| p.get_ref());
    let params = &gen.params.get_ref().0;
    (0..n)
        .map(|k| {
            let mut values: BTreeMap<Name, Number> = gen.fixed.clone();
            for ((name, p), col) in params.iter().zip(cols) {
                values.insert(name.clone(), Spanned::new(p.span(), col[k]));
            }
            let x = gen.x.as_ref().map(|x| {
                let v = values
                    .iter()
                    .find(|(n, _)| n.get_ref() == x.get_ref())
                    .map_or(f64::NAN, |(_, v)| *v.get_ref());
                Spanned::new(x.span(), v)
            });
            let name = Spanned::new(g.span(), format!("{prefix}{k:0width$}"));
            Spanned::new(
                g.span(),
                CaseSpec {
                    name,
                    base: None,
                    params: values,
                    x,
                },
            )
        })
        .collect()
}
