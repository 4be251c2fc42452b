//! `[multiverse]`: the choices the paper leaves open as axes of a one-at-a-time design around the file's own
//! setting. Every value of a simulation axis other than the file's own becomes a generated variant
//! (`mv_<key>_<value>`; every method, or only the law whose gains a `scaling.laws.<law>.*` axis sets) whose
//! claims are evaluated and which gets a fidelity row; the report
//! (`crate::report::multiverse`) judges every claim across the design.

use super::experiment::{ExperimentFile, VariantConfig, VARIANT_FORBIDDEN_KEYS};
use super::validate::bad;
use crate::error::ExperimentError;
use std::path::Path;

/// Two axis values are the same choice (an integer and a float of equal value are).
fn same(a: &toml::Value, b: &toml::Value) -> bool {
    match (number(a), number(b)) {
        (Some(x), Some(y)) => x == y,
        _ => a == b,
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(x) => Some(*x),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The label of an axis value in tables and figures: `10`, `0.5`, `nominal`, a range `0.45–0.55`.
pub fn label(v: &toml::Value) -> String {
    match (number(v), v) {
        (Some(x), _) => format!("{x}"),
        (None, toml::Value::String(s)) => s.clone(),
        (None, toml::Value::Array(a)) if a.iter().all(|x| number(x).is_some()) => {
            a.iter().map(label).collect::<Vec<_>>().join("–")
        }
        (None, other) => other.to_string(),
    }
}

/// The generated variant name of `key = value`: letters, digits and `_` only.
pub fn variant_name(key: &str, value: &toml::Value) -> String {
    let clean = |s: &str| -> String {
        s.chars()
            .map(|c| match c {
                '.' => 'p',
                '-' => 'm',
                c if c.is_ascii_alphanumeric() || c == '_' => c,
                _ => '_',
            })
            .collect()
    };
    format!("mv_{}_{}", key.replace('.', "_"), clean(&label(value)))
}

/// The law whose own gains `key` sets (`scaling.laws.<law>.<gain>`), when the file runs it: a variant of that axis
/// runs only that law and takes every other method from the file's own runs.
fn law_of(key: &str, methods: &[String]) -> Option<String> {
    let law = key.strip_prefix("scaling.laws.")?.split('.').next()?;
    methods.iter().find(|m| *m == law).cloned()
}

/// Append the generated variants of `f.multiverse` to `f.variants` (validated against the file `raw`;
/// `[calibration]` is validated with the rest of the file, `validate::validate_file`).
pub fn expand(
    path: &Path,
    raw: &toml::Table,
    f: &mut ExperimentFile,
) -> Result<(), ExperimentError> {
    let Some(mut mv) = f.multiverse.clone() else {
        return Ok(());
    };
    if f.scenarios.is_none() {
        return Err(bad(
            path,
            "multiverse",
            "a design judges claims over a family: allowed only with [scenarios]".into(),
        ));
    }
    if f.claims.is_none() {
        return Err(bad(
            path,
            "multiverse",
            "a design judges claims: allowed only with `claims`".into(),
        ));
    }
    let judged_ok = match &mv.judged {
        None => mv.segments.is_empty(),
        Some(j) => mv.segments.contains_key(j),
    };
    if !judged_ok {
        return Err(bad(
            path,
            "multiverse.judged",
            format!(
                "{}: allowed: one of the sets of `multiverse.segments` ({})",
                mv.judged
                    .as_ref()
                    .map_or("missing".into(), |j| format!("`{j}`")),
                mv.segments.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    let pair_axes: Vec<String> = mv.pairs.iter().map(|[a, b]| format!("{a} × {b}")).collect();
    if let Some(k) = mv
        .sweeps
        .iter()
        .find(|k| !mv.axes.contains_key(*k) && !pair_axes.contains(k))
    {
        return Err(bad(
            path,
            "multiverse.sweeps",
            format!(
                "`{k}` is not an axis: allowed: keys of `multiverse.axes` ({}) or a pair `<a> × <b>` of `multiverse.pairs`",
                mv.axes.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        ));
    }
    for (key, values) in &mv.axes {
        let at = format!("multiverse.axes.{key}");
        let top = key.split('.').next().unwrap_or(key);
        // of `[scenarios]` only the family's geometry ranges: a range axis draws its own geometries (the k-th
        // draw from the same random numbers mapped onto its ranges); count, seed and the rest define the sample
        let geometry_range = key
            .strip_prefix("scenarios.pick_place.")
            .is_some_and(|k| !k.is_empty() && !k.contains('.'));
        if VARIANT_FORBIDDEN_KEYS.contains(&top) || (top == "scenarios" && !geometry_range) {
            return Err(bad(
                path,
                &at,
                format!(
                    "an axis may not set `{key}`: allowed: any key a variant may set (not {}; of `scenarios` only \
                     the geometry ranges `scenarios.pick_place.<range>`)",
                    VARIANT_FORBIDDEN_KEYS.join(", ")
                ),
            ));
        }
        let Some(own) = super::dotted::value_at(raw, key) else {
            return Err(bad(
                path,
                &at,
                format!("the file does not set `{key}`: allowed: a key the file sets (its value is the design's centre)"),
            ));
        };
        if !values.iter().any(|v| same(v, own)) {
            return Err(bad(
                path,
                &at,
                format!(
                    "{}: allowed: a list that holds the file's own value {}",
                    values.iter().map(label).collect::<Vec<_>>().join(", "),
                    label(own)
                ),
            ));
        }
        mv.own.insert(key.clone(), label(own));
        for (i, v) in values.iter().enumerate() {
            if values[..i].iter().any(|w| same(w, v)) {
                return Err(bad(path, &at, format!("{} is listed twice", label(v))));
            }
            if same(v, own) {
                continue;
            }
            // a declared variant that sets exactly this value for every method, claims on, is this value
            let methods = &f.methods;
            if let Some(d) = f.variants.iter_mut().find(|d| {
                d.axis.is_none()
                    && d.claims
                    && d.set.len() == 1
                    && d.set.get(key).is_some_and(|x| same(x, v))
                    && d.methods
                        .as_ref()
                        .is_none_or(|m| methods.iter().all(|x| m.contains(x)))
                    && (d.sweeps || !mv.sweeps.contains(key))
            }) {
                d.axis = Some((key.clone(), label(v)));
                continue;
            }
            let name = variant_name(key, v);
            push_generated(
                path,
                &at,
                f,
                VariantConfig {
                    name,
                    set: [(key.clone(), v.clone())].into_iter().collect(),
                    methods: law_of(key, &f.methods).map(|m| vec![m]),
                    sweeps: mv.sweeps.contains(key),
                    deviation: format!("{key} = {} (multiverse axis)", label(own)),
                    why: "a choice the paper leaves open; the design varies it one at a time"
                        .into(),
                    show: Vec::new(),
                    paper: false,
                    claims: true,
                    axis: Some((key.clone(), label(v))),
                    generated: true,
                },
            )?;
        }
    }
    for (i, pair) in mv.pairs.iter().enumerate() {
        add_pair(path, f, &mut mv.own, pair, i, &mv.axes, &mv.sweeps)?;
    }
    f.multiverse = Some(mv);
    Ok(())
}

/// Append a generated variant, refusing a name a declared variant already has.
fn push_generated(
    path: &Path,
    at: &str,
    f: &mut ExperimentFile,
    v: VariantConfig,
) -> Result<(), ExperimentError> {
    if f.variants.iter().any(|x| x.name == v.name) {
        return Err(bad(
            path,
            at,
            format!(
                "the generated variant `{}` is also declared in [[variants]]",
                v.name
            ),
        ));
    }
    f.variants.push(v);
    Ok(())
}

/// The generated variants of one pair of axes: every combination of two values other than the file's own.
fn add_pair(
    path: &Path,
    f: &mut ExperimentFile,
    own: &mut std::collections::BTreeMap<String, String>,
    [a, b]: &[String; 2],
    i: usize,
    axes: &std::collections::BTreeMap<String, Vec<toml::Value>>,
    swept: &[String],
) -> Result<(), ExperimentError> {
    let at = format!("multiverse.pairs[{i}]");
    let (Some(va), Some(vb)) = (axes.get(a), axes.get(b)) else {
        return Err(bad(
            path,
            &at,
            format!(
                "[{a}, {b}]: allowed: two keys of `multiverse.axes` ({})",
                axes.keys().cloned().collect::<Vec<_>>().join(", ")
            ),
        ));
    };
    let (la, lb) = (law_of(a, &f.methods), law_of(b, &f.methods));
    if a == b || la != lb {
        return Err(bad(
            path,
            &at,
            format!("[{a}, {b}]: allowed: two different axes, both of one law's gains or neither"),
        ));
    }
    let (oa, ob) = (own[a].clone(), own[b].clone());
    let axis = format!("{a} × {b}");
    own.insert(axis.clone(), format!("{oa}, {ob}"));
    for x in va.iter().filter(|x| label(x) != oa) {
        for y in vb.iter().filter(|y| label(y) != ob) {
            let name = format!(
                "{}__{}",
                variant_name(a, x),
                variant_name(b, y).trim_start_matches("mv_")
            );
            push_generated(
                path,
                &at,
                f,
                VariantConfig {
                    name,
                    set: [(a.clone(), x.clone()), (b.clone(), y.clone())]
                        .into_iter()
                        .collect(),
                    methods: la.clone().map(|m| vec![m]),
                    // a pair's variants run the sweeps only when asked: their count grows as the product
                    // of the axes' lengths
                    sweeps: swept.contains(&axis),
                    deviation: format!("{a} = {oa}, {b} = {ob} (multiverse pair)"),
                    why: "two choices the paper leaves open, changed together: their interaction"
                        .into(),
                    show: Vec::new(),
                    paper: false,
                    claims: true,
                    axis: Some((axis.clone(), format!("{}, {}", label(x), label(y)))),
                    generated: true,
                },
            )?;
        }
    }
    Ok(())
}
