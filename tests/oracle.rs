//! The offline oracle over time-scaling schedules: the equal-time map in closed loop (the optimiser alone is
//! `tests/block_search.rs`), a family that contains TS_Hd's own schedule, thread-count independence, and nested
//! refinement.

use std::path::Path;
use std::sync::Arc;
use tsbench::methods::table::Driver;
use tsbench::run::{run, run_driver};
use tsbench::scaling::schedule::{RecordedCommand, Schedule};
use tsbench::study::{load_with, LoadedExperiment, Override};

fn load(file: &str, sets: &[&str]) -> LoadedExperiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(file);
    let mut all = vec![
        r#"methods=["ts_hd","oracle"]"#.to_string(),
        "sweeps=[]".to_string(),
        "variants=[]".to_string(),
    ];
    all.extend(sets.iter().map(|s| s.to_string()));
    let overrides: Vec<Override> = all.iter().map(|s| s.parse().unwrap()).collect();
    load_with(&[path], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

fn case<'a>(l: &'a LoadedExperiment, method: &str) -> &'a tsbench::run::Case {
    l.cases.iter().find(|c| c.key.method == method).unwrap()
}

/// Run `c` in a pool of `threads` worker threads.
fn in_pool(
    threads: usize,
    l: &LoadedExperiment,
    c: &tsbench::run::Case,
) -> tsbench::run::CaseResult {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(|| run(&l.model, c).unwrap())
}

#[test]
fn the_equal_time_map_meets_the_budget_in_closed_loop_within_one_step() {
    let l = load("planar4r_hierarchy.toml", &[]);
    let c = case(&l, "ts_hd");
    let path = tsbench::run::setup::build_path(&c.settings, &l.model);
    let clock = c.settings.clock_model(&path);
    let base = Schedule::around(&clock, 8, Arc::new(RecordedCommand::constant(0.8)));
    let mut x = 0.61_f64;
    for budget in [2.2, 3.0, 4.5] {
        let delta: Vec<f64> = (0..base.len())
            .map(|_| {
                x = (x * 9.73 + 0.17).fract();
                0.6 * x - 0.3
            })
            .collect();
        let shift = base.equal_time(&clock, &delta, budget).unwrap();
        let schedule = base.with(&delta, shift);
        let r = run_driver(&l.model, c, &Driver::Schedule(Arc::new(schedule)), None).unwrap();
        let t = r.metrics["cycle_time"];
        // the continuous clock crosses the end inside the step that the run counts in full
        assert!(
            t >= budget - 1e-9 && t <= budget + c.settings.dt + 1e-9,
            "budget {budget} s, simulated {t} s"
        );
    }
}

/// The oracle at TS_Hd's cycle time: (oracle result, TS_Hd result).
fn oracle_against_ts_hd(
    file: &str,
    evaluations: usize,
    equal_time: &str,
) -> (tsbench::run::CaseResult, tsbench::run::CaseResult) {
    let l = load(
        file,
        &[&format!(
            "baselines.oracle={{max_evaluations={evaluations},equal_time=\"{equal_time}\"}}"
        )],
    );
    (
        run(&l.model, case(&l, "oracle")).unwrap(),
        run(&l.model, case(&l, "ts_hd")).unwrap(),
    )
}

/// The oracle's family contains TS_Hd's own schedule (its command through the same α filter): the search's
/// start reproduces TS_Hd's objective, so the oracle is never worse than TS_Hd.
fn check_oracle(file: &str, evaluations: usize, equal_time: &str) {
    let (o, hd) = oracle_against_ts_hd(file, evaluations, equal_time);
    let m = &o.metrics;
    let (start, best) = (m["oracle_objective_start"], m["oracle_objective_best"]);
    let reference = hd.metrics["h_mean_sigma"];
    eprintln!(
        "{file}: TS_Hd {reference} kg, start {start} kg, best {best} kg, {} evaluations",
        m["oracle_evaluations"]
    );
    assert!(
        (start - reference).abs() <= 1e-6,
        "the start is TS_Hd's own schedule: {start} vs {reference}"
    );
    assert_eq!(m["oracle_reference_objective"], reference);
    assert!(best <= start, "never worse than its start");
    assert_eq!(
        m["h_mean_sigma"].to_bits(),
        best.to_bits(),
        "the rerun with every metric reproduces the best evaluation"
    );
    assert_eq!(m["oracle_budget"], hd.metrics["cycle_time"]);
    assert!(
        (m["cycle_time"] - hd.metrics["cycle_time"]).abs() <= 0.0011,
        "equal time"
    );
    assert!(m["oracle_evaluations"] <= evaluations as f64);
    // the oracle's α is a filtered one: no faster than a law's, (1 − α_min)/(e T_f) for the filter's largest
    // step of command (12.9 /s at α_min = 0.3, T_f = 20 ms)
    let s = load(file, &[]).settings;
    let bound =
        (1.0 - s.scaling.alpha_min) / (std::f64::consts::E * s.scaling.filter_time_constant);
    let rate = o
        .samples
        .windows(2)
        .map(|w| (w[1].alpha - w[0].alpha).abs() / s.dt)
        .fold(0.0, f64::max);
    assert!(
        rate <= bound * 1.001,
        "{file}: |α̇| up to {rate} /s, bound {bound} /s"
    );
}

#[test]
fn the_oracle_is_never_worse_than_its_start_on_the_4r() {
    check_oracle("planar4r_hierarchy.toml", 40, "later_segments");
}

#[test]
fn the_oracle_is_never_worse_than_its_start_on_both_lwr_geometries() {
    // two visits of a segment's block (25 evaluations each) and a start: what a CI run affords
    check_oracle("lwr_pick_place.toml", 52, "later_segments");
    check_oracle("lwr_pick_place_asym.toml", 52, "later_segments");
    // partial runs over two segments, the best of each visit run whole: the same guarantees
    check_oracle("lwr_pick_place.toml", 52, "horizon");
}

#[test]
fn a_stored_oracle_case_keeps_its_knots_and_history_bit_for_bit() {
    // what a cached or sharded run reads back is what `oracle_<experiment>.json` is written from
    let l = load(
        "planar4r_hierarchy.toml",
        &["baselines.oracle={max_evaluations=12}"],
    );
    let r = run(&l.model, case(&l, "oracle")).unwrap();
    let dir = std::env::temp_dir().join(format!("tsbench-oracle-record-{}", std::process::id()));
    let table = tsbench::methods::table::builtin();
    tsbench::study::records::write(&dir, "oracle", &r, false).unwrap();
    let back = tsbench::study::records::read(&dir, "oracle", &table, true)
        .unwrap()
        .expect("the record just written");
    let (a, b) = (r.oracle.unwrap(), back.oracle.expect("the oracle record"));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(a.history.len(), 12);
    assert_eq!(bits(&a.history), bits(&b.history));
    assert_eq!(bits(&a.knots_delta), bits(&b.knots_delta));
    assert_eq!(a.shift.to_bits(), b.shift.to_bits());
    assert_eq!(a.levels, b.levels);
    assert_eq!(bits(&a.knot_times), bits(&b.knot_times));
    assert_eq!(a.search_seconds.to_bits(), b.search_seconds.to_bits());
    assert!(a.search_seconds > 0.0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn thread_count_does_not_change_a_bit() {
    let l = load(
        "planar4r_hierarchy.toml",
        &["baselines.oracle={max_evaluations=20}"],
    );
    let c = case(&l, "oracle");
    let (a, b) = (in_pool(1, &l, c), in_pool(2, &l, c));
    assert_eq!(a.metrics.len(), b.metrics.len());
    for (k, v) in &a.metrics {
        assert_eq!(v.to_bits(), b.metrics[k].to_bits(), "{k}");
    }
    assert_eq!(a.oracle.unwrap().history, b.oracle.unwrap().history);
}

#[test]
fn side_by_side_pieces_and_the_headroom_rule_keep_every_bit_on_any_thread_count() {
    let l = load(
        "lwr_pick_place.toml",
        &[
            "baselines.oracle={knots_per_segment=5,max_evaluations=30,side_by_side=2,block_knots=4,\
             refinements=1,refine_tol=0.0,refine_relative_to=\"headroom\"}",
        ],
    );
    let c = case(&l, "oracle");
    let (a, b) = (in_pool(1, &l, c), in_pool(2, &l, c));
    for (k, v) in &a.metrics {
        assert_eq!(v.to_bits(), b.metrics[k].to_bits(), "{k}");
    }
    let o = a.oracle.unwrap();
    assert_eq!(o.history, b.oracle.unwrap().history);
    assert_eq!(o.levels.len(), 2);
    assert_eq!(o.levels[1].knots_per_segment, 9);
    let m = &a.metrics;
    assert!(m["oracle_objective_best"] <= m["oracle_objective_start"]);
    // the constant slowdown at the budget is the headroom's other end: TS_Hd does better on this path
    assert!(
        m["oracle_constant_objective"] > m["oracle_objective_start"],
        "constant {} against TS_Hd {}",
        m["oracle_constant_objective"],
        m["oracle_objective_start"]
    );
}

#[test]
fn a_refined_level_starts_where_the_coarser_one_ended() {
    let l = load(
        "planar4r_hierarchy.toml",
        &["baselines.oracle={max_evaluations=16,refinements=1,refine_tol=0.0}"],
    );
    let r = run(&l.model, case(&l, "oracle")).unwrap();
    let o = r.oracle.unwrap();
    assert_eq!(o.levels.len(), 2, "{:?}", o.levels);
    assert_eq!(o.levels[0].knots_per_segment, 8);
    assert_eq!(o.levels[1].knots_per_segment, 15);
    assert_eq!(o.knots_delta.len(), o.knot_times.len());
    assert_eq!(o.history.len(), 32);
    // the finer level's first evaluation is the coarse optimum on nested knots: the same run up to rounding
    let first_fine = o.history[16];
    assert!(
        (first_fine - o.levels[0].best_value).abs() < 1e-9,
        "{first_fine} vs {}",
        o.levels[0].best_value
    );
    assert!(o.levels[1].best_value <= o.levels[0].best_value);
    assert_eq!(r.metrics["oracle_knots_per_segment"], 15.0);
}

#[test]
fn random_starts_check_the_search_and_report_their_spread() {
    let l = load(
        "planar4r_hierarchy.toml",
        &["baselines.oracle={max_evaluations=8,random_starts=2,start_spread=0.3}"],
    );
    let c = case(&l, "oracle");
    let (r, again) = (in_pool(2, &l, c), in_pool(1, &l, c));
    let o = r.oracle.clone().unwrap();
    assert_eq!(o.start_bests.len(), 3);
    assert_eq!(o.history.len(), 24, "every start spends its own budget");
    let best = r.metrics["oracle_objective_best"];
    let lo = o.start_bests.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = o
        .start_bests
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(best, lo, "the best of every start is kept");
    assert_eq!(r.metrics["oracle_start_spread"], hi - lo);
    assert!(hi > lo, "random starts land elsewhere: {:?}", o.start_bests);
    // the reference's start is still the first evaluation
    assert_eq!(
        r.metrics["oracle_objective_start"],
        r.metrics["oracle_reference_objective"]
    );
    // the starts search side by side: every evaluation, in start order, whatever the threads
    let a = again.oracle.clone().unwrap();
    assert_eq!(o.start_bests, a.start_bests);
    assert_eq!(o.history, a.history);
    assert_eq!(o.searches, a.searches);
    let bits = |m: &tsbench::run::CaseResult| -> Vec<(String, u64)> {
        m.metrics
            .iter()
            .map(|(k, v)| (k.clone(), v.to_bits()))
            .collect()
    };
    assert_eq!(bits(&r), bits(&again));
}

#[test]
fn a_constant_start_is_searched_beside_the_reference() {
    let l = load(
        "planar4r_hierarchy.toml",
        &["baselines.oracle={max_evaluations=8,constant_start=true}"],
    );
    let r = in_pool(2, &l, case(&l, "oracle"));
    let o = r.oracle.clone().unwrap();
    assert_eq!(o.start_bests.len(), 2);
    assert_eq!(o.searches, [8, 8], "each start spends its own budget");
    // the reference's search still starts at the reference; the constant's starts elsewhere
    assert_eq!(
        r.metrics["oracle_objective_start"],
        r.metrics["oracle_reference_objective"]
    );
    assert_ne!(o.history[8], o.history[0]);
    let lo = o.start_bests.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(r.metrics["oracle_objective_best"], lo);
}

#[test]
fn partial_visits_add_the_starts_whole_run_to_a_levels_round() {
    let l = load(
        "lwr_pick_place.toml",
        &["baselines.oracle={knots_per_segment=2,max_evaluations=4,block_evaluations=2,level_rounds=1,\
           equal_time=\"horizon\"}"],
    );
    let r = run(&l.model, case(&l, "oracle")).unwrap();
    let level = &r.oracle.as_ref().unwrap().levels[0];
    // 14 for the round, one for the start's whole run that partial visits are judged against
    assert_eq!(level.budget, 15, "{level:?}");
    assert!(level.rounds >= 1 && level.evaluations <= 15, "{level:?}");
}

#[test]
fn every_level_covers_a_whole_round_and_the_rule_says_whether_it_converged() {
    for tol in [0.0, 0.99] {
        let l = load(
            "lwr_pick_place.toml",
            &[&format!(
                "baselines.oracle={{knots_per_segment=2,max_evaluations=4,block_evaluations=2,refinements=1,\
                 level_rounds=1,refine_tol={tol},refine_relative_to=\"headroom\"}}"
            )],
        );
        let r = run(&l.model, case(&l, "oracle")).unwrap();
        let o = r.oracle.as_ref().unwrap();
        // six segments and the offsets' block, two evaluations a visit: a round needs 14, not the 4 asked for
        for level in &o.levels {
            assert_eq!(level.budget, 14, "{level:?}");
            assert!(level.rounds >= 1 && level.evaluations <= 14, "{level:?}");
        }
        let gain = r.metrics["oracle_last_level_gain"];
        assert!(gain.is_finite() && gain >= 0.0, "{gain}");
        // the rule ended the refinement only if the last level gained at most `tol` of the headroom;
        // otherwise it reached the cap of one refinement
        assert_eq!(
            r.metrics["oracle_converged"],
            f64::from(u8::from(gain <= tol))
        );
        assert_eq!(o.levels.len(), 2);
    }
}
