//! The scenario shapes of `[scenarios]`: the paper's pick and place (fixed moves, drawn free choices) and the
//! file's own path with a drawn speed and level target. Every draw is a pure function of (seed, k).

use std::path::Path;
use tsbench::methods::table::MethodTable;
use tsbench::study::{load_experiment_with, LoadedExperiment, Override};

fn load(file: &str, sets: &[&str]) -> LoadedExperiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(file);
    let overrides: Vec<Override> = sets.iter().map(|s| s.parse().unwrap()).collect();
    load_experiment_with(&path, &MethodTable::default(), &overrides).unwrap()
}

#[test]
fn pick_place_scenarios_keep_the_papers_moves_and_draw_the_rest_within_their_ranges() {
    let sets = [
        "scenarios.count=6",
        "methods=[\"ns\"]",
        "sweeps=[]",
        "variants=[]",
        "multiverse.axes={}",
        "multiverse.pairs=[]",
    ];
    let l = load("lwr_paper_family.toml", &sets);
    let again = load("lwr_paper_family.toml", &sets);
    assert_eq!(l.cases.len(), 6);
    let mut starts = [0, 0];
    for (c, d) in l.cases.iter().zip(&again.cases) {
        let p = &c.settings.path;
        assert_eq!(
            format!("{:?}", c.settings),
            format!("{:?}", d.settings),
            "deterministic draws"
        );
        let names: Vec<&str> = p.points.iter().map(|x| x.0.as_str()).collect();
        assert_eq!(names, ["1", "2", "1", "3", "4", "3", "5"]);
        let at = |i: usize| p.points[i].1;
        let drop12 = at(0) - at(1);
        let drop34 = at(3) - at(4);
        let lateral = at(3) - at(0);
        for (v, want) in [
            (drop12, [0.0, 0.0, 0.25]),
            (drop34, [0.0, 0.0, 0.25]),
            (lateral, [0.0, 0.5, 0.0]),
        ] {
            for i in 0..3 {
                assert!(
                    (v[i] - want[i]).abs() < 1e-12,
                    "{}: {v:?} against {want:?}",
                    c.id()
                );
            }
        }
        let (x0, z1, yc) = (at(0).x, at(0).z, 0.5 * (at(0).y + at(3).y));
        assert!(
            (0.45..=0.65).contains(&x0) && (0.45..=0.65).contains(&z1),
            "{x0} {z1}"
        );
        assert!((-0.1..=0.1).contains(&yc), "{yc}");
        let retreat = at(6).z - z1;
        assert!((0.1..=0.2).contains(&retreat) && (at(6).y - yc).abs() < 1e-12);
        assert!((0.0..=0.5).contains(&p.rest), "{}", p.rest);
        assert_eq!(p.peak_speed, 0.8, "the paper's speed is not drawn");
        starts[usize::from(p.start_at_minimum)] += 1;
        // the tool stays within the 10° cone about the file's orientation
        let file_rotation = tsbench::run::setup::build_path(&l.settings, &l.model).rotation;
        let tilt = (file_rotation.transpose() * p.orientation.unwrap()).trace();
        let angle = ((tilt - 1.0) / 2.0).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(angle <= 10.0 + 1e-9, "{angle}°");
    }
    assert!(
        starts[0] > 0 && starts[1] > 0,
        "both start rules drawn: {starts:?}"
    );
}

#[test]
fn file_path_scenarios_draw_speed_and_plane_and_keep_the_papers_path() {
    let l = load(
        "planar4r_paper_family.toml",
        &[
            "scenarios.count=8",
            "variants=[]",
            "multiverse.axes={}",
            "multiverse.pairs=[]",
        ],
    );
    for c in &l.cases {
        let st = &c.settings;
        assert_eq!(st.path.points, l.settings.path.points, "the paper's path");
        assert_eq!(
            st.path.initial_q, l.settings.path.initial_q,
            "the paper's q0"
        );
        assert!((0.2..=0.8).contains(&st.path.peak_speed));
        let target = st.hierarchy.as_ref().unwrap().levels[0].target;
        assert!((0.4..=0.6).contains(&target), "{target}");
    }
    // the two methods of one scenario share its draw; scenarios differ
    let of = |k: usize| {
        l.cases
            .iter()
            .filter(|c| c.key.scenario == Some(k))
            .map(|c| c.settings.path.peak_speed)
            .collect::<Vec<_>>()
    };
    assert_eq!(of(0).len(), 2);
    assert_eq!(of(0)[0], of(0)[1]);
    assert_ne!(of(0)[0], of(1)[0]);
}

#[test]
fn variants_are_cases_of_their_own_with_the_overrides_applied() {
    let l = load("planar4r_hierarchy.toml", &[]);
    let find = |id: &str| {
        l.cases
            .iter()
            .find(|c| c.id() == id)
            .unwrap_or_else(|| panic!("{id}"))
    };
    let base = find("planar4r_hierarchy/ts_hd");
    let task = find("planar4r_hierarchy/ts_hd/variant=task_damping");
    use tsbench::control::levels::{LevelCriterion, LevelDamping};
    assert_eq!(
        base.settings.hierarchy.as_ref().unwrap().level_damping,
        LevelDamping::Local
    );
    assert_eq!(
        task.settings.hierarchy.as_ref().unwrap().level_damping,
        LevelDamping::Task
    );
    let distance = find("planar4r_hierarchy/ns/variant=distance");
    assert_eq!(
        distance.settings.hierarchy.as_ref().unwrap().levels[0].form,
        LevelCriterion::Distance { smoothing: 0.01 }
    );
    // a variant runs only its methods, and its sweeps only when asked
    assert!(l
        .cases
        .iter()
        .all(|c| c.key.variant.as_deref() != Some("no_level2_scaling") || c.key.method == "ts_hd"));
    let lwr = load("lwr_pick_place.toml", &[]);
    let probe: Vec<String> = lwr
        .cases
        .iter()
        .filter(|c| c.key.variant.as_deref() == Some("paper_probe"))
        .map(|c| c.id())
        .collect();
    // ts_gh itself and every point of the file's own ts_gh sweep
    let points = lwr
        .base
        .sweeps
        .iter()
        .filter(|s| s.method == "ts_gh")
        .map(|s| s.axes.values().map(Vec::len).product::<usize>())
        .sum::<usize>();
    assert!(points >= 2);
    assert_eq!(
        probe.len(),
        1 + points,
        "ts_gh and its {points} sweep points: {probe:?}"
    );
    assert!(probe
        .iter()
        .all(|id| id.starts_with("lwr_pick_place/ts_gh/variant=paper_probe")));
}
