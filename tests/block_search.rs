//! The oracle's optimiser (`run::block_search`) on closed forms: a known minimum, blocks against one whole
//! search, blocks side by side, partial visits judged by a surrogate, whole rounds, the plateau rule, and the
//! cancel flag on every worker thread.

use std::sync::Arc;
use tsbench::run::block_search::Blocks;

/// The LWR's blocks: 6 segments of 8 knots, 25 evaluations a visit, `side_by_side` at a time, no plateau.
fn segment_blocks(side_by_side: usize) -> Blocks {
    Blocks {
        ranges: (0..6).map(|b| b * 8..(b + 1) * 8).collect(),
        evaluations_per_visit: 25,
        plateau: None,
        side_by_side,
    }
}

/// `f` in a pool of `threads` worker threads.
fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(f)
}

#[test]
fn the_search_finds_the_minimum_of_a_quadratic_in_the_oracles_dimension() {
    // the 4R's problem has 8 knots; an ill-conditioned quadratic with its minimum inside the box
    let centre: Vec<f64> = (0..8).map(|i| 1.2 + 0.25 * i as f64).collect();
    let f = |x: &[f64]| -> f64 {
        x.iter()
            .zip(&centre)
            .enumerate()
            .map(|(i, (a, c))| (1.0 + i as f64) * (a - c).powi(2))
            .sum()
    };
    let found = tsbench::run::block_search::minimise(&f, &[1.0; 8], 0.3, 1.0 / 0.3, 3000);
    assert!(found.best_value <= found.start_value);
    assert!(found.best_value < 1e-8, "{}", found.best_value);
    for (a, c) in found.best.iter().zip(&centre) {
        assert!((a - c).abs() < 1e-4, "{a} against {c}");
    }
    assert!(found.history.len() <= 3000);
    assert!(
        found.history.windows(2).all(|w| w[1] <= w[0]),
        "the best never gets worse"
    );
}

/// A quadratic in the LWR's dimension (6 segments of 8 knots) whose neighbouring knots are coupled, as a run
/// couples them through the state, with its minimum inside the box.
fn coupled_quadratic(x: &[f64]) -> f64 {
    let centre = |i: usize| 1.3 + 0.1 * (i % 8) as f64 + 0.05 * (i / 8) as f64;
    let d: Vec<f64> = x.iter().enumerate().map(|(i, a)| a - centre(i)).collect();
    let diagonal: f64 = d
        .iter()
        .enumerate()
        .map(|(i, e)| (1.0 + (i % 5) as f64) * e * e)
        .sum();
    let coupling: f64 = d.windows(2).map(|w| 0.4 * w[0] * w[1]).sum();
    diagonal + coupling
}

#[test]
fn the_segment_blocks_beat_one_whole_search_at_equal_evaluations() {
    use tsbench::run::block_search::{minimise, minimise_in_blocks};
    let start = [1.0; 48];
    let blocks = segment_blocks(1);
    let by_blocks = minimise_in_blocks(&coupled_quadratic, &start, &blocks, 0.3, 1.0 / 0.3, 1000);
    let whole = minimise(&coupled_quadratic, &start, 0.3, 1.0 / 0.3, 1000);
    assert_eq!(by_blocks.history.len(), 1000);
    assert_eq!(by_blocks.start_value, whole.start_value);
    assert!(
        by_blocks.history.windows(2).all(|w| w[1] <= w[0]),
        "the best never gets worse"
    );
    // measured: blocks 0.25 from a start of 106, one whole search 57
    assert!(
        by_blocks.best_value < 0.01 * by_blocks.start_value,
        "{} of {}",
        by_blocks.best_value,
        by_blocks.start_value
    );
    assert!(by_blocks.best_value < 0.1 * whole.best_value);
    // with 20 times the budget the blocks close in on the minimum (measured 3.7e-4; coupled blocks converge
    // slowly, as block-coordinate descent does)
    let long = minimise_in_blocks(&coupled_quadratic, &start, &blocks, 0.3, 1.0 / 0.3, 20_000);
    assert!(long.best_value < 1e-3, "{}", long.best_value);
}

#[test]
fn blocks_side_by_side_merge_their_gains_and_match_any_thread_count() {
    use tsbench::run::block_search::minimise_in_blocks;
    let start = [1.0; 48];
    let blocks = segment_blocks;
    let in_turn = minimise_in_blocks(&coupled_quadratic, &start, &blocks(1), 0.3, 1.0 / 0.3, 1000);
    let run = |threads| {
        in_pool(threads, || {
            minimise_in_blocks(&coupled_quadratic, &start, &blocks(2), 0.3, 1.0 / 0.3, 1000)
        })
    };
    let (pairs, pairs_1) = (run(2), run(1));
    assert_eq!(pairs, pairs_1, "the same search on 1 and 2 threads");
    assert_eq!(pairs.history.len(), 1000);
    assert!(pairs.history.windows(2).all(|w| w[1] <= w[0]));
    // the merged point of a pair is where the gains of both visits meet: on a nearly separable objective the
    // Jacobi pairs converge about as fast per evaluation as the visits in turn (measured: in turn 0.25,
    // pairs 0.27 from 106)
    assert!(
        pairs.best_value < 2.0 * in_turn.best_value,
        "pairs {} against in turn {}",
        pairs.best_value,
        in_turn.best_value
    );
    // and the merge itself lands on the sum of separable gains: on a separable objective one round of pairs
    // ends where one round in turn ends
    let separable = |x: &[f64]| {
        x.iter()
            .enumerate()
            .map(|(i, v)| (1.0 + (i % 5) as f64) * v * v)
            .sum::<f64>()
    };
    let round = |g| minimise_in_blocks(&separable, &start, &blocks(g), 0.3, 1.0 / 0.3, 6 * 25 + 3);
    let (one, two) = (round(1), round(2));
    assert!(
        (one.best_value - two.best_value).abs() <= 1e-12 * one.start_value,
        "in turn {} against pairs {}",
        one.best_value,
        two.best_value
    );
}

/// The coupled quadratic with a surrogate for each block: the block's own diagonal and inner coupling terms
/// (what a partial run of its segments sees), shifted by 1000 so that a surrogate value that leaked into the
/// search's best or history would show.
struct Surrogate;

impl tsbench::run::block_search::BlockObjective for Surrogate {
    fn cost(&self, x: &[f64], _: &std::ops::Range<usize>) -> f64 {
        coupled_quadratic(x)
    }
    fn partial(&self, _: &std::ops::Range<usize>) -> bool {
        true
    }
    fn partial_cost(&self, x: &[f64], block: &std::ops::Range<usize>) -> f64 {
        let centre = |i: usize| 1.3 + 0.1 * (i % 8) as f64 + 0.05 * (i / 8) as f64;
        let d: Vec<f64> = block.clone().map(|i| x[i] - centre(i)).collect();
        let own: f64 = block
            .clone()
            .zip(&d)
            .map(|(i, e)| (1.0 + (i % 5) as f64) * e * e)
            .sum();
        1000.0 + own + d.windows(2).map(|w| 0.4 * w[0] * w[1]).sum::<f64>()
    }
}

#[test]
fn partial_visits_compare_whole_values_only_and_match_any_thread_count() {
    use tsbench::run::block_search::{minimise_in_blocks, search_blocks};
    let start = [1.0; 48];
    let blocks = segment_blocks;
    for side_by_side in [1, 2] {
        let run = |threads| {
            in_pool(threads, || {
                search_blocks(
                    &Surrogate,
                    &start,
                    &blocks(side_by_side),
                    0.3,
                    1.0 / 0.3,
                    1000,
                )
            })
        };
        let (two, one) = (run(2), run(1));
        assert_eq!(two, one, "side by side {side_by_side}: 1 and 2 threads");
        // every partial run is counted; only the last visit may leave some of its budget unspent (the whole
        // runs it keeps for its best candidates, three at most)
        let n = two.history.len();
        assert!((997..=1000).contains(&n), "{n} evaluations");
        assert_eq!(two.start_value, coupled_quadratic(&start));
        assert_eq!(
            two.history[0], two.start_value,
            "the start runs whole first"
        );
        assert!(two.history.windows(2).all(|w| w[1] <= w[0]));
        assert!(
            two.history.iter().all(|h| *h < 1000.0),
            "no surrogate value is kept"
        );
        assert_eq!(
            two.best_value.to_bits(),
            coupled_quadratic(&two.best).to_bits()
        );
        // a block's surrogate misses only the coupling to its neighbours, so the search gets about as far as
        // on whole values (measured: 0.32 in turn and 0.34 side by side from 106, against 0.25 and 0.27)
        let whole = minimise_in_blocks(
            &coupled_quadratic,
            &start,
            &blocks(side_by_side),
            0.3,
            1.0 / 0.3,
            1000,
        );
        eprintln!(
            "side by side {side_by_side}: partial {} whole {}",
            two.best_value, whole.best_value
        );
        assert!(
            two.best_value < 0.01 * two.start_value,
            "{} of {}",
            two.best_value,
            two.start_value
        );
    }
}

#[test]
fn a_round_is_whole_only_when_every_visit_had_its_budget() {
    use tsbench::run::block_search::minimise_in_blocks;
    let start = [1.0; 48];
    for side_by_side in [1, 2, 4] {
        let blocks = segment_blocks(side_by_side);
        // 6 visits of 25, and one merge per group of more than one block
        let merges = [0, 3, 2][side_by_side / 2];
        assert_eq!(blocks.round_evaluations(), 150 + merges);
        let search = |budget| {
            minimise_in_blocks(&coupled_quadratic, &start, &blocks, 0.3, 1.0 / 0.3, budget)
        };
        let round = blocks.round_evaluations();
        assert_eq!(search(round).rounds, 1, "side by side {side_by_side}");
        assert_eq!(search(round - 26).rounds, 0, "side by side {side_by_side}");
        assert_eq!(search(2 * round).rounds, 2, "side by side {side_by_side}");
    }
}

#[test]
fn every_evaluation_of_visits_side_by_side_runs_under_the_cases_cancel_flag() {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    use tsbench::run::block_search::minimise_in_blocks;
    use tsbench::run::cancel;
    let blocks = segment_blocks(2);
    let (evaluated, flagged) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let objective = |x: &[f64]| {
        evaluated.fetch_add(1, Ordering::Relaxed);
        if cancel::requested() {
            flagged.fetch_add(1, Ordering::Relaxed);
        }
        // as slow as a short run, so that the other worker steals visits and vertices
        std::thread::sleep(std::time::Duration::from_millis(1));
        coupled_quadratic(x)
    };
    let flag = Arc::new(AtomicBool::new(true));
    in_pool(2, || {
        cancel::with_flag(Some(flag), || {
            minimise_in_blocks(&objective, &[1.0; 48], &blocks, 0.3, 1.0 / 0.3, 200)
        })
    });
    // the closed-loop runs behind an oracle's objective stop at their next step when they see the flag; a
    // visit run on another worker thread must see it too
    let n = evaluated.load(Ordering::Relaxed);
    assert!(n > 100, "{n} evaluations");
    assert_eq!(flagged.load(Ordering::Relaxed), n);
}

#[test]
fn a_plateau_ends_the_search_before_its_budget() {
    use tsbench::run::block_search::minimise_in_blocks;
    let start = [1.0; 48];
    let blocks = |plateau| Blocks {
        plateau,
        ..segment_blocks(1)
    };
    let full = minimise_in_blocks(
        &coupled_quadratic,
        &start,
        &blocks(None),
        0.3,
        1.0 / 0.3,
        20_000,
    );
    let flat = minimise_in_blocks(
        &coupled_quadratic,
        &start,
        &blocks(Some((500, 1e-3))),
        0.3,
        1.0 / 0.3,
        20_000,
    );
    assert_eq!(full.history.len(), 20_000);
    assert!(flat.history.len() < 20_000, "{}", flat.history.len());
    let h = &flat.history;
    let (first, now) = (h[0], h[h.len() - 1]);
    let then = h[h.len() - 1 - 500];
    assert!(then - now <= 1e-3 * (first - now));
    // the plateau only cuts the search short: the same evaluations in the same order up to where it stopped
    assert_eq!(flat.history[..], full.history[..flat.history.len()]);
}
