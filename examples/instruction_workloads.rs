//! Fixed workloads for the instruction-count regression check (`scripts/check_instructions.sh` runs each under
//! `valgrind --tool=callgrind` and compares the total with `benches/instructions.baseline`). Instruction counts
//! repeat exactly on a loaded machine, unlike wall-clock benches.
//!
//! `cargo run --release --example instruction_workloads -- <lwr_terms | lwr_ts_hd_step | r4_hierarchy_step |
//! lwr_oracle_eval_step>`

use std::path::Path;

fn load(file: &str, sets: &[&str]) -> tsbench::study::LoadedExperiment {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(file);
    let overrides: Vec<tsbench::study::Override> =
        sets.iter().map(|s| s.parse().unwrap()).collect();
    tsbench::study::load_with(&[path], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

/// The LWR pick and place cut to TS_Hd on one straight segment from (0.55, −0.25, 0.55) down to z = `end_z` [m],
/// without rest or settling.
fn lwr_segment(end_z: &str) -> tsbench::study::LoadedExperiment {
    let points = format!(
        r#"path.points=[{{name="1",position=[0.55,-0.25,0.55]}},{{name="2",position=[0.55,-0.25,{end_z}]}}]"#
    );
    load(
        "lwr_pick_place.toml",
        &[
            r#"methods=["ts_hd"]"#,
            "sweeps=[]",
            "variants=[]",
            "path.rest=0.0",
            "settle_time=0.0",
            &points,
            r#"path.sequence=["1","2"]"#,
        ],
    )
}

fn main() {
    let which = std::env::args().nth(1).unwrap_or_default();
    match which.as_str() {
        "lwr_terms" => {
            // 2000 updates of every per-step dynamics term of the LWR
            let model = tsbench::robot::urdf::load_robot("lwr4").unwrap();
            let frame = model.frame_id("ee").unwrap();
            let mut terms =
                tsbench::control::TaskTerms::new(&model, frame, tsbench::control::TaskSpace::Pose);
            let mut q = nalgebra::DVector::from_vec(vec![0.1, 0.5, -0.2, -1.2, 0.3, 0.8, 0.1]);
            let qd = nalgebra::DVector::from_element(7, 0.2);
            for _ in 0..2000 {
                q[0] += 1e-4;
                terms.update(&model, &q, &qd).unwrap();
            }
            std::hint::black_box(&terms.lambda);
        }
        "lwr_ts_hd_step" => {
            // one short TS_Hd case on the LWR: a 2 cm segment, ≈ 60 control steps after the start search
            let l = lwr_segment("0.53");
            std::hint::black_box(tsbench::run::run(&l.model, &l.cases[0]).unwrap());
        }
        "r4_hierarchy_step" => {
            // one short TS_Hd case on the 4R hierarchy: a 2 cm line
            let l = load(
                "planar4r_hierarchy.toml",
                &[
                    r#"methods=["ts_hd"]"#,
                    "sweeps=[]",
                    "variants=[]",
                    "settle_time=0.0",
                    r#"path.points=[{name="start",position=[0.8535533905932737,0.3535533905932738,0.0]},{name="end",position=[0.8535533905932737,0.3335533905932738,0.0]}]"#,
                ],
            );
            std::hint::black_box(tsbench::run::run(&l.model, &l.cases[0]).unwrap());
        }
        "lwr_oracle_eval_step" => {
            // one oracle evaluation on the LWR's first segment: a schedule (the command α = 0.8 through the α
            // filter, 8 knots) with the H_d searches off, as the oracle's evaluations run
            use tsbench::scaling::schedule::{RecordedCommand, Schedule};
            let l = lwr_segment("0.45");
            let case = &l.cases[0];
            let path = tsbench::run::setup::build_path(&case.settings, &l.model);
            let schedule = Schedule::around(
                &case.settings.clock_model(&path),
                8,
                std::sync::Arc::new(RecordedCommand::constant(0.8)),
            );
            let driver = tsbench::methods::table::Driver::Schedule(std::sync::Arc::new(schedule));
            let mut runner = tsbench::run::Runner::new(&l.model, case, &driver)
                .unwrap()
                .without_hd_search();
            while runner.step().unwrap() != tsbench::run::StepStatus::Finished {}
            std::hint::black_box(runner.samples().len());
        }
        other => {
            eprintln!(
                "unknown workload `{other}`: allowed: lwr_terms, lwr_ts_hd_step, r4_hierarchy_step, lwr_oracle_eval_step"
            );
            std::process::exit(2);
        }
    }
}
