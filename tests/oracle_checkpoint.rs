//! The oracle's checkpoints: a run of schedule A stopped before segment b's start and resumed with schedule B,
//! which commands what A commands before that start, gives B's whole run bit for bit (every sample and
//! metric), on the 4R and the LWR; and a block's equal-time map leaves the command before its segment alone.

use std::sync::Arc;
use tsbench::methods::table::Driver;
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
