//! Every claim across the choices the paper leaves open (`[multiverse]`, a one-at-a-time design around the
//! file's own setting). Per claim:
//! - **at the file's setting**: the share of geometries where it holds (the claims table's row);
//! - **sensitivity**: per axis value, the share of geometries where it holds when only that choice changes.
//!   Axes: each simulation axis of the file (a generated variant per value), the segments claims 1 and 4 judge,
//!   the start rule (the family's geometries split by their start, when `scenarios.start = "either"`) and,
//!   for claim 3, the tolerance (0, 2, 5 % of NS's gap);
//! - **robustness**: over geometries, the mean share of the design's settings (the file's and each changed
//!   one) under which it holds, with a 95 % percentile-bootstrap interval over geometries;
//! - **calibrated**: with `[calibration]`, the share of the out-of-sample geometries where it holds at the
//!   calibrated setting (`report::calibration`);
//! - **verdict**: *holds* (≥ 80 % at the calibrated setting, or the file's without a calibration or
//!   out-of-sample geometries, and no axis value below 50 %), *fails* (≤ 20 % and no axis value above 50 %),
//!   otherwise *depends on* the axes whose values fall on both sides of 50 % (or *depends on the geometry* when
//!   no axis moves it across 50 %).

use super::claims::{self, ClaimSet, Evidence};
use crate::run::CaseResult;
use crate::study::experiment::MultiverseConfig;
use std::collections::BTreeMap;

/// Share at the file's setting at or above which a claim can hold (and at or below which it can fail).
pub const HOLDS_AT: f64 = 0.8;
pub const FAILS_AT: f64 = 0.2;
/// No axis value may fall on the other side of this share for a claim to hold or fail.
pub const AXIS_LINE: f64 = 0.5;
/// Bootstrap seed of the robustness intervals.
const SEED: u64 = 20_261_218;

/// One experiment's design, as the report sees it.
pub struct Design<'a> {
    pub config: &'a MultiverseConfig,
    /// generated variants: (axis key, value label, variant name)
    pub variants: Vec<(String, String, String)>,
}

pub use super::claim_core::{Across, AxisValue};

use super::claims::Verdicts;

fn share(axis: &str, value: &str, own: bool, v: &Verdicts) -> AxisValue {
    let judged: Vec<bool> = v.values().filter_map(|h| *h).collect();
    let k = judged.iter().filter(|h| **h).count();
    let n = judged.len();
    AxisValue {
        axis: axis.into(),
        value: value.into(),
        own,
        n,
        fraction: if n == 0 {
            f64::NAN
        } else {
            k as f64 / n as f64
        },
        ci95: claims::wilson(k, n),
    }
}

/// The verdict word from the share at the file's setting and the sensitivity.
pub fn verdict(evidence: Evidence, at_file: f64, sensitivity: &[AxisValue]) -> String {
    let judged: Vec<&AxisValue> = sensitivity.iter().filter(|a| a.n > 0).collect();
    if evidence == Evidence::ByConstruction {
        let all = at_file == 1.0 && judged.iter().all(|a| a.fraction == 1.0);
        return if all {
            "by construction (checked)".into()
        } else {
            "by construction violated".into()
        };
    }
    if at_file.is_nan() {
        return "not judged".into();
    }
    if at_file >= HOLDS_AT && judged.iter().all(|a| a.fraction >= AXIS_LINE) {
        return "holds".into();
    }
    if at_file <= FAILS_AT && judged.iter().all(|a| a.fraction <= AXIS_LINE) {
        return "fails".into();
    }
    let mut axes: Vec<&str> = Vec::new();
    for a in &judged {
        let values: Vec<f64> = judged
            .iter()
            .filter(|b| b.axis == a.axis)
            .map(|b| b.fraction)
            .collect();
        let above = values.iter().any(|f| *f >= AXIS_LINE);
        let below = values.iter().any(|f| *f < AXIS_LINE);
        if above && below && !axes.contains(&a.axis.as_str()) {
            axes.push(&a.axis);
        }
    }
    if axes.is_empty() {
        "depends on the geometry".into()
    } else {
        format!("depends on {}", axes.join(", "))
    }
}

/// Every claim of `set` across `design`, by claim id (claims 3_2pct and 3_5pct are claim 3's tolerance axis).
pub fn judge(
    set: ClaimSet,
    alpha_min: f64,
    cases: &[&CaseResult],
    design: &Design,
    calibration: Option<&super::calibration::Calibration>,
    tuned: Option<&super::claims_tuned::Tuned>,
) -> BTreeMap<String, Across> {
    let cfg = design.config;
    let judged_set: Option<&[String]> = cfg
        .judged
        .as_ref()
        .and_then(|j| cfg.segments.get(j))
        .map(|v| v.as_slice());
    let base_groups = claims::geometries(cases, None);
    let base = claims::verdicts(set, alpha_min, &base_groups, judged_set);
    let base_of = |id: &str| -> Verdicts {
        base.iter()
            .find(|(i, _)| *i == id)
            .map(|(_, h)| h.clone())
            .unwrap_or_default()
    };
    // (axis, value, own, per-claim verdicts by geometry) of every changed setting
    let mut changed: Vec<(String, String, BTreeMap<&'static str, Verdicts>)> = Vec::new();
    let mut by_variant: BTreeMap<&str, usize> = BTreeMap::new();
    for (axis, value, name) in &design.variants {
        let groups = claims::geometries(cases, Some(name));
        let v = claims::verdicts(set, alpha_min, &groups, judged_set)
            .into_iter()
            .collect();
        by_variant.insert(name, changed.len());
        changed.push((axis.clone(), value.clone(), v));
    }
    for (name, labels) in &cfg.segments {
        if Some(name) == cfg.judged.as_ref() {
            continue;
        }
        let v = claims::verdicts(set, alpha_min, &base_groups, Some(labels))
            .into_iter()
            .collect();
        changed.push(("segments".into(), name.clone(), v));
    }
    // the start of each geometry, read from its NS run (None when the family has one start rule)
    let starts: BTreeMap<Option<usize>, bool> = base_groups
        .iter()
        .filter_map(|(k, g)| {
            let r = g.iter().find(|c| c.key.sweep.is_empty())?;
            let x = r.metric("scenario_start_random");
            x.is_finite().then_some((*k, x == 1.0))
        })
        .collect();
    let both_starts = starts.values().any(|r| *r) && starts.values().any(|r| !*r);
    // the start axis: the file's verdicts split by each geometry's start
    let by_start = |own: &Verdicts| -> Vec<AxisValue> {
        if !both_starts {
            return Vec::new();
        }
        [("minimum", false), ("random", true)]
            .iter()
            .map(|(label, random)| {
                let part: Verdicts = own
                    .iter()
                    .filter(|(k, _)| starts.get(k) == Some(random))
                    .map(|(k, h)| (*k, *h))
                    .collect();
                share("start", label, false, &part)
            })
            .collect()
    };
    let mut out = BTreeMap::new();
    for (id, _) in &base {
        if id.starts_with("3_") {
            continue;
        }
        let own = base_of(id);
        let mut sens = Vec::new();
        let mut settings: Vec<Verdicts> = vec![own.clone()];
        let mut axes: Vec<&str> = design.variants.iter().map(|v| v.0.as_str()).collect();
        axes.dedup();
        for axis in axes {
            let own_label = cfg.own.get(axis).cloned().unwrap_or_default();
            sens.push(share(axis, &own_label, true, &own));
            for (a, value, v) in changed.iter().filter(|c| c.0 == axis) {
                let mine = v.get(id).cloned().unwrap_or_default();
                sens.push(share(a, value, false, &mine));
                settings.push(mine);
            }
        }
        if let Some(j) = &cfg.judged {
            sens.push(share("segments", j, true, &own));
            for (a, value, v) in changed.iter().filter(|c| c.0 == "segments") {
                let mine = v.get(id).cloned().unwrap_or_default();
                sens.push(share(a, value, false, &mine));
                settings.push(mine);
            }
        }
        sens.extend(by_start(&own));
        if *id == "3" {
            sens.push(share("tolerance", "0 %", true, &own));
            for (tid, label) in [("3_2pct", "2 %"), ("3_5pct", "5 %")] {
                let mine = base_of(tid);
                sens.push(share("tolerance", label, false, &mine));
                settings.push(mine);
            }
        }
        let calibrated = calibration.map(|c| {
            let at = match c.chosen_variant.as_deref() {
                None => own.clone(),
                Some(v) => by_variant
                    .get(v)
                    .and_then(|i| changed[*i].2.get(id).cloned())
                    .unwrap_or_default(),
            };
            out_of_sample(c, at)
        });
        out.insert(
            id.to_string(),
            finish(claims::evidence_of(id), &own, sens, &settings, calibrated),
        );
    }
    if let Some(t) = tuned {
        let of = |id: &str| t.verdicts.get(id).cloned().unwrap_or_default();
        for (id, refined) in super::claims_tuned::REFINED {
            let own = of(id);
            let mut sens = vec![
                share("points", "declared grid", true, &own),
                share("points", "with refinement", false, &of(refined)),
            ];
            let mut settings = vec![own.clone(), of(refined)];
            if id == "3_tuned" {
                sens.push(share("tolerance", "0 %", true, &own));
                for (tid, label) in [("3_tuned_2pct", "2 %"), ("3_tuned_5pct", "5 %")] {
                    sens.push(share("tolerance", label, false, &of(tid)));
                    settings.push(of(tid));
                }
            }
            sens.extend(by_start(&own));
            // the tuned grids need the file's sweeps: judged out of sample when the file's setting is calibrated
            let calibrated = calibration
                .filter(|c| c.chosen_variant.is_none())
                .map(|c| out_of_sample(c, own.clone()));
            out.insert(
                id.into(),
                finish(claims::evidence_of(id), &own, sens, &settings, calibrated),
            );
        }
    }
    out
}

/// The share of the out-of-sample geometries of calibration `c` where `at` holds.
fn out_of_sample(c: &super::calibration::Calibration, at: Verdicts) -> AxisValue {
    let out: Verdicts = at
        .into_iter()
        .filter(|(k, _)| k.is_some_and(|k| k >= c.out_of_sample_from))
        .collect();
    share("calibrated", &c.chosen, false, &out)
}

/// A claim across the design from its verdicts at the file's setting, its sensitivity, every setting's
/// verdicts and its calibrated share.
fn finish(
    evidence: claims::Evidence,
    own: &Verdicts,
    sens: Vec<AxisValue>,
    settings: &[Verdicts],
    calibrated: Option<AxisValue>,
) -> Across {
    let at_file = match &calibrated {
        Some(c) if c.n > 0 => c.fraction,
        _ => share("", "", true, own).fraction,
    };
    let (robustness, robustness_ci95) = robustness(own, settings);
    Across {
        verdict: verdict(evidence, at_file, &sens),
        settings: settings.len(),
        robustness,
        robustness_ci95,
        sensitivity: sens,
        calibrated,
    }
}

/// Mean over the geometries judged at the file's setting of the share of `settings` under which the claim
/// holds, and its percentile-bootstrap interval.
fn robustness(own: &Verdicts, settings: &[Verdicts]) -> (f64, [f64; 2]) {
    let per: Vec<f64> = own
        .iter()
        .filter(|(_, h)| h.is_some())
        .filter_map(|(k, _)| {
            let judged: Vec<bool> = settings
                .iter()
                .filter_map(|s| s.get(k).copied().flatten())
                .collect();
            (!judged.is_empty())
                .then(|| judged.iter().filter(|h| **h).count() as f64 / judged.len() as f64)
        })
        .collect();
    if per.is_empty() {
        return (f64::NAN, [f64::NAN; 2]);
    }
    let mut stream = crate::study::scenarios::Stream::new(SEED, per.len() as u64);
    super::bootstrap::bootstrap_mean(&per, &mut stream)
}

/// The design of one experiment from its file's `[multiverse]` and generated variants.
pub fn design<'a>(
    config: &'a MultiverseConfig,
    variants: &[super::fidelity::VariantInfo],
) -> Design<'a> {
    Design {
        config,
        variants: variants
            .iter()
            .filter_map(|v| {
                v.axis
                    .as_ref()
                    .map(|(a, l)| (a.clone(), l.clone(), v.name.clone()))
            })
            .collect(),
    }
}

/// Markdown table of the claims across the design.
pub fn markdown(across: &BTreeMap<String, Across>, at_file: &[claims::Claim]) -> String {
    let mut s = String::from(
        "| claim | at the file's setting (95 % interval) | at the calibrated setting, out of sample | robustness (95 % interval) | sensitivity: share holding per axis value | verdict |\n|---|---|---|---|---|---|\n",
    );
    for (id, a) in across {
        let file = at_file
            .iter()
            .find(|c| &c.id == id && c.variant.is_none())
            .and_then(|c| c.family.as_ref())
            .map_or("–".to_string(), |f| {
                format!(
                    "{:.0} % of {} [{:.0}, {:.0} %]",
                    100.0 * f.fraction,
                    f.n,
                    100.0 * f.ci95[0],
                    100.0 * f.ci95[1]
                )
            });
        let sens = a
            .sensitivity
            .iter()
            .map(|v| {
                let star = if v.own { "*" } else { "" };
                if v.n == 0 {
                    format!("{}={}{star}: not judged", v.axis, v.value)
                } else {
                    format!(
                        "{}={}{star}: {:.0} % of {}",
                        v.axis,
                        v.value,
                        100.0 * v.fraction,
                        v.n
                    )
                }
            })
            .collect::<Vec<_>>()
            .join("; ");
        let calibrated = match &a.calibrated {
            Some(c) if c.n > 0 => format!(
                "{}: {:.0} % of {} [{:.0}, {:.0} %]",
                c.value,
                100.0 * c.fraction,
                c.n,
                100.0 * c.ci95[0],
                100.0 * c.ci95[1]
            ),
            Some(c) => format!("{}: no geometry out of sample", c.value),
            None => "–".into(),
        };
        s.push_str(&format!(
            "| ({id}) | {file} | {calibrated} | {:.0} % [{:.0}, {:.0} %] over {} settings | {sens} | **{}** |\n",
            100.0 * a.robustness,
            100.0 * a.robustness_ci95[0],
            100.0 * a.robustness_ci95[1],
            a.settings,
            a.verdict
        ));
    }
    s
}

/// Colour of a share: red at 0, pale yellow at ½, green at 1.
fn colour(f: f64) -> plotters::style::RGBColor {
    let lerp = |a: u8, b: u8, t: f64| (a as f64 + (b as f64 - a as f64) * t).round() as u8;
    let (lo, mid, hi) = ((215, 48, 39), (255, 255, 191), (26, 152, 80));
    let (a, b, t) = if f < 0.5 {
        (lo, mid, f / 0.5)
    } else {
        (mid, hi, (f - 0.5) / 0.5)
    };
    plotters::style::RGBColor(lerp(a.0, b.0, t), lerp(a.1, b.1, t), lerp(a.2, b.2, t))
}

/// The figure: claims (rows) × axis values (columns), each cell coloured by the share of geometries where the
/// claim holds and labelled with it; grey where the claim is not judged, the file's own values starred.
pub fn figure(
    path: &std::path::Path,
    title: &str,
    across: &BTreeMap<String, Across>,
) -> Result<(), Box<dyn std::error::Error>> {
    use plotters::prelude::*;
    let mut columns: Vec<(String, String, bool)> = Vec::new();
    for a in across.values() {
        for v in a
            .calibrated
            .iter()
            .filter(|c| c.n > 0)
            .chain(&a.sensitivity)
        {
            if !columns.iter().any(|c| c.0 == v.axis && c.1 == v.value) {
                columns.push((v.axis.clone(), v.value.clone(), v.own));
            }
        }
    }
    let (left, top, cw, rh) = (170i32, 90i32, 74i32, 38i32);
    let width = (left + cw * columns.len() as i32 + 20).max(500) as u32;
    let height = (top + rh * across.len() as i32 + 40) as u32;
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let font = |size: f64| ("sans-serif", size).into_font();
    root.draw(&Text::new(title.to_string(), (10, 10), font(16.0)))?;
    root.draw(&Text::new(
        "share of geometries where the claim holds when one choice changes (* the file's own value; \
         calibrated: at the calibrated setting, out of sample)"
            .to_string(),
        (10, 32),
        font(12.0),
    ))?;
    for (j, (axis, value, own)) in columns.iter().enumerate() {
        let x = left + cw * j as i32 + 4;
        root.draw(&Text::new(short_axis(axis), (x, top - 38), font(12.0)))?;
        let star = if *own { "*" } else { "" };
        // a setting label `<axis>=<value>` (the calibrated one) shortens its axis only, never a number
        let value = match value.split_once('=') {
            Some((a, v)) => format!("{}={v}", short_axis(a)),
            None => value.clone(),
        };
        root.draw(&Text::new(
            format!("{value}{star}"),
            (x, top - 20),
            font(12.0),
        ))?;
    }
    for (i, (id, a)) in across.iter().enumerate() {
        let y = top + rh * i as i32;
        root.draw(&Text::new(format!("({id})"), (10, y + 6), font(14.0)))?;
        let short = a.sensitivity.iter().fold(a.verdict.clone(), |v, x| {
            v.replace(&x.axis, &short_axis(&x.axis))
        });
        root.draw(&Text::new(short, (10, y + 22), font(10.0)))?;
        for (j, (axis, value, _)) in columns.iter().enumerate() {
            let x = left + cw * j as i32;
            let cell = a
                .calibrated
                .iter()
                .chain(&a.sensitivity)
                .find(|v| &v.axis == axis && &v.value == value);
            let (fill, text) = match cell {
                Some(v) if v.n > 0 => (colour(v.fraction), format!("{:.0} %", 100.0 * v.fraction)),
                Some(_) => (RGBColor(220, 220, 220), "–".to_string()),
                None => (WHITE, String::new()),
            };
            root.draw(&Rectangle::new(
                [(x + 1, y + 1), (x + cw - 1, y + rh - 1)],
                fill.filled(),
            ))?;
            let tx = x + cw / 2 - 4 * text.chars().count() as i32;
            root.draw(&Text::new(text, (tx, y + 12), font(13.0)))?;
        }
    }
    root.present()?;
    Ok(())
}

/// An axis name without its table path: `k_ns`, `ts_g.k_hdot` (a law's gain), `k_ns × d_ns` for a pair.
fn short_axis(axis: &str) -> String {
    axis.split(" × ")
        .map(|a| match a.strip_prefix("scaling.laws.") {
            Some(law_gain) => law_gain,
            None => a.rsplit('.').next().unwrap_or(a),
        })
        .collect::<Vec<_>>()
        .join(" × ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_names_lose_their_table_path_but_keep_the_law() {
        assert_eq!(short_axis("nullspace.k_ns"), "k_ns");
        assert_eq!(short_axis("scaling.laws.ts_gh.k_hdot"), "ts_gh.k_hdot");
        assert_eq!(short_axis("nullspace.k_ns × nullspace.d_ns"), "k_ns × d_ns");
    }

    fn value(axis: &str, fraction: f64) -> AxisValue {
        AxisValue {
            axis: axis.into(),
            value: String::new(),
            own: false,
            n: 10,
            fraction,
            ci95: [0.0, 1.0],
        }
    }

    #[test]
    fn verdict_words_follow_the_stated_thresholds() {
        let o = Evidence::Outcome;
        assert_eq!(
            verdict(o, 0.8, &[value("a", 0.5), value("b", 0.9)]),
            "holds"
        );
        assert_eq!(
            verdict(o, 0.8, &[value("a", 0.5), value("a", 0.4), value("b", 0.9)]),
            "depends on a"
        );
        assert_eq!(
            verdict(o, 0.2, &[value("a", 0.5), value("b", 0.0)]),
            "fails"
        );
        assert_eq!(
            verdict(
                o,
                0.1,
                &[
                    value("a", 0.6),
                    value("a", 0.1),
                    value("b", 0.7),
                    value("b", 0.0)
                ]
            ),
            "depends on a, b"
        );
        // between the thresholds with no axis crossing ½: the geometry decides
        assert_eq!(
            verdict(o, 0.6, &[value("a", 0.7)]),
            "depends on the geometry"
        );
        // a value that could not be judged does not count
        let mut unjudged = value("a", f64::NAN);
        unjudged.n = 0;
        assert_eq!(verdict(o, 0.9, &[unjudged]), "holds");
        assert_eq!(verdict(o, f64::NAN, &[]), "not judged");
        let c = Evidence::ByConstruction;
        assert_eq!(
            verdict(c, 1.0, &[value("a", 1.0)]),
            "by construction (checked)"
        );
        assert_eq!(
            verdict(c, 1.0, &[value("a", 0.9)]),
            "by construction violated"
        );
    }

    #[test]
    fn robustness_is_the_mean_share_of_settings_over_geometries() {
        let g = |v: &[Option<bool>]| -> Verdicts {
            v.iter().enumerate().map(|(k, h)| (Some(k), *h)).collect()
        };
        let own = g(&[Some(true), Some(false), None]);
        let other = g(&[Some(false), Some(false), Some(true)]);
        // geometry 0: 1 of 2, geometry 1: 0 of 2; geometry 2 is not judged at the file's setting
        let (r, ci) = robustness(&own, &[own.clone(), other]);
        assert_eq!(r, 0.25);
        assert!(ci[0] <= r && r <= ci[1]);
    }
}
