//! The oracle's checkpoints: a run of schedule A stopped before segment b's start and resumed with schedule B,
//! which commands what A commands before that start, gives B's whole run bit for bit (every sample and
//! metric), on the 4R and the LWR; a block's equal-time map leaves the command before its segment alone (and,
//! meeting the budget within a horizon of segments, the command after them too); and a run stopped after a
//! segment has that segment's metrics.

use std::sync::Arc;
use tsbench::methods::table::Driver;
use tsbench::run::metrics::segment_metric;
use tsbench::run::{run_driver, CaseResult, Runner, StepStatus};
use tsbench::scaling::schedule::{RecordedCommand, Schedule};
use tsbench::study::LoadedExperiment;

mod common;

fn load(file: &str) -> LoadedExperiment {
    common::load_experiment_with_methods(file, r#"["ts_hd"]"#)
}

fn pseudo_random(n: usize, mut x: f64, spread: f64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            x = (x * 9.73 + 0.17).fract();
            spread * (2.0 * x - 1.0)
        })
        .collect()
}

fn same(a: &CaseResult, b: &CaseResult, what: &str) {
    assert_eq!(a.samples.len(), b.samples.len(), "{what}: samples");
    for (i, (x, y)) in a.samples.iter().zip(&b.samples).enumerate() {
        assert_eq!(x.h.to_bits(), y.h.to_bits(), "{what}: H at sample {i}");
        assert_eq!(x.alpha.to_bits(), y.alpha.to_bits(), "{what}: α at {i}");
        assert_eq!(x.clock.to_bits(), y.clock.to_bits(), "{what}: τ at {i}");
    }
    let mut keys: Vec<_> = a.metrics.keys().collect();
    keys.sort();
    for k in keys {
        if k.contains("step_cost") || k.contains("wall") {
            continue;
        }
        assert_eq!(
            a.metrics[k].to_bits(),
            b.metrics[k].to_bits(),
            "{what}: metric {k}: {} vs {}",
            a.metrics[k],
            b.metrics[k]
        );
    }
}

fn check(file: &str) {
    let l = load(file);
    let c = &l.cases[0];
    let path = tsbench::run::setup::build_path(&c.settings, &l.model);
    let clock = c.settings.clock_model(&path);
    let around = Schedule::around(&clock, 6, Arc::new(RecordedCommand::constant(0.8)));
    let k = around.knots_per_segment();
    let delta_a = pseudo_random(around.len(), 0.61, 0.2);
    let shift = around
        .equal_time(&clock, &delta_a, 1.2 * clock.nominal())
        .unwrap();
    let a = around.with(&delta_a, shift);
    let budget = a.cycle_time_of(&clock, &delta_a, shift);
    for b in 0..a.segments() {
        // B: other knots in segment b, the budget met by the offsets from b on
        let mut delta_b = delta_a.clone();
        let other = pseudo_random(k, 0.23 + b as f64 * 0.1, 0.25);
        delta_b[b * k..(b + 1) * k].copy_from_slice(&other);
        let offsets = a.equal_time_from(&clock, &delta_b, b, budget).unwrap();
        assert!(
            offsets[..b].iter().all(|o| *o == 0.0),
            "the offsets before b stay"
        );
        let sb = a.with(&delta_b, shift).with_offsets(&offsets);
        let t = sb.cycle_time_of(&clock, &delta_b, shift);
        assert!(
            (t - budget).abs() < clock.dt,
            "segment {b}: {t} vs {budget}"
        );
        let from = a.segment_start(b);
        let mut tau = 0.0;
        while tau < from {
            assert_eq!(
                a.command(tau).to_bits(),
                sb.command(tau).to_bits(),
                "τ = {tau}"
            );
            tau += 1e-4;
        }
        check_horizon(&l, &a, &delta_b, b..(b + 2).min(a.segments()), budget, file);
        let sb = Arc::new(sb);
        let whole = run_driver(&l.model, c, &Driver::Schedule(sb.clone()), None).unwrap();
        let mut runner = Runner::new(&l.model, c, &Driver::Schedule(Arc::new(a.clone()))).unwrap();
        while runner.clock() < from {
            assert_eq!(runner.step().unwrap(), StepStatus::Running);
        }
        let mut resumed = runner.resumed_with(sb).expect("a schedule's run resumes");
        while resumed.step().unwrap() == StepStatus::Running {}
        same(
            &resumed.finish(None).unwrap(),
            &whole,
            &format!("{file}, segment {b}"),
        );
    }
}

/// The map of `equal_time = "horizon"`: only the offsets of the covered segments move (one amount), the
/// command outside their rests and motions is the same function of the clock bit for bit, the budget is met;
/// and a run resumed at the first one's start and stopped at the end of the last one's motion has each covered
/// segment's means as the whole run reports them.
fn check_horizon(
    l: &LoadedExperiment,
    a: &Schedule,
    delta_b: &[f64],
    covered: std::ops::Range<usize>,
    budget: f64,
    file: &str,
) {
    let c = &l.cases[0];
    let path = tsbench::run::setup::build_path(&c.settings, &l.model);
    let clock = c.settings.clock_model(&path);
    let shift = a.shift;
    let offsets = a
        .equal_time_within(&clock, delta_b, covered.clone(), budget)
        .unwrap();
    let moved = offsets[covered.start] - a.offsets[covered.start];
    for (k, o) in offsets.iter().enumerate() {
        if covered.contains(&k) {
            assert_eq!(o - a.offsets[k], moved, "one amount for offset {k}");
        } else {
            assert_eq!(o.to_bits(), a.offsets[k].to_bits(), "offset {k} stays");
        }
    }
    let own = a.with(delta_b, shift).with_offsets(&offsets);
    let t = own.cycle_time_of(&clock, delta_b, shift);
    assert!(
        (t - budget).abs() < clock.dt,
        "{covered:?}: {t} vs {budget}"
    );
    // the base with the same knots: it differs from `own` in the covered offsets only
    let same_knots = a.with(delta_b, shift);
    let from = a.segment_start(covered.start);
    let to = if covered.end < a.segments() {
        a.segment_start(covered.end)
    } else {
        f64::INFINITY
    };
    let mut tau = 0.0;
    while tau < clock.nominal() + 0.5 {
        if tau < from || tau >= to {
            assert_eq!(
                same_knots.command(tau).to_bits(),
                own.command(tau).to_bits(),
                "τ = {tau} outside {covered:?}"
            );
        }
        tau += 1e-4;
    }
    let own = Arc::new(own);
    let whole = run_driver(&l.model, c, &Driver::Schedule(own.clone()), None).unwrap();
    let mut runner = Runner::new(&l.model, c, &Driver::Schedule(Arc::new(a.clone()))).unwrap();
    while runner.clock() < from {
        assert_eq!(runner.step().unwrap(), StepStatus::Running);
    }
    let mut part = runner.resumed_with(own).unwrap();
    while part.clock() < a.motion_end(covered.end - 1) {
        assert_eq!(part.step().unwrap(), StepStatus::Running);
    }
    let alpha_min = c.settings.scaling.alpha_min;
    for k in covered.clone() {
        for key in ["h_mean_sigma", "hd_gap_mean_sigma"] {
            assert_eq!(
                segment_metric(part.samples(), k, alpha_min, key).to_bits(),
                whole.metrics[&format!("{key}@seg{}", k + 1)].to_bits(),
                "{file}: {key} of segment {k} from the partial run"
            );
        }
    }
}

#[test]
fn a_resumed_run_is_the_whole_run_on_the_4r() {
    check("planar4r_hierarchy.toml");
}

#[test]
fn a_resumed_run_is_the_whole_run_on_the_lwr() {
    check("lwr_pick_place.toml");
}

#[test]
fn only_a_schedules_run_resumes() {
    let l = load("planar4r_hierarchy.toml");
    let c = &l.cases[0];
    let law = Runner::new(&l.model, c, &c.driver).unwrap();
    let path = tsbench::run::setup::build_path(&c.settings, &l.model);
    let clock = c.settings.clock_model(&path);
    let s = Schedule::around(&clock, 4, Arc::new(RecordedCommand::constant(0.8)));
    assert!(law.resumed_with(Arc::new(s)).is_none());
}
