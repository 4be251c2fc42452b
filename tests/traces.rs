//! Traces one can replay and join: every trace has q, q̇, τ and the end-effector position with the joint names
//! in the header and a column dictionary with units; a numerical failure names its cause and keeps the trace up
//! to it in `failed/`, which the next successful run drops.

mod common;

use common::cli::tmp;
use std::path::Path;

fn run_r4(out: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec!["--set", r#"methods=["ns"]"#];
    args.extend_from_slice(extra);
    common::cli::run_r4(out, &args)
}

#[test]
fn a_trace_has_the_joints_the_end_effector_and_a_dictionary_of_units() {
    let out = tmp("traces", "columns").join("out");
    let (code, _, err) = run_r4(&out, &[]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(out.join("traces/planar4r_hierarchy__ns.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "time");
    for c in [
        "ee_x",
        "ee_y",
        "q_joint1",
        "qd_joint4",
        "tau_joint2",
        "alpha",
        "h",
    ] {
        assert!(header.contains(&c), "{c}: {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 100 && rows.iter().all(|r| r.len() == header.len()));
    // the end-effector column is the forward kinematics of the q columns (planar 4R, links 0.5 m)
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let model = tsbench::robot::urdf::load_robot("planar4r").unwrap();
    let ee = model.frame_id("ee").unwrap();
    for r in rows.iter().step_by(97) {
        let q = nalgebra::DVector::from_iterator(
            4,
            (1..=4).map(|j| r[col(&format!("q_joint{j}"))].parse::<f64>().unwrap()),
        );
        let mut d = tsbench::robot::Data::new(&model);
        tsbench::robot::algorithms::forward_kinematics(&model, &mut d, &q);
        let p = tsbench::robot::algorithms::frame_placement(&model, &d, ee).translation;
        let x: f64 = r[col("ee_x")].parse().unwrap();
        let y: f64 = r[col("ee_y")].parse().unwrap();
        // q is kept as f32 in the trace: 1e-6 m of rounding at most over 2 m of arm
        assert!(
            (p.x - x).abs() < 1e-5 && (p.y - y).abs() < 1e-5,
            "{p:?} vs {x}, {y}"
        );
    }
    let dictionary = std::fs::read_to_string(out.join("traces/columns.csv")).unwrap();
    for line in [
        "time,s,",
        "q_<joint>,rad or m,",
        "tau_<joint>,N·m or N,",
        "ee_x,m,",
    ] {
        assert!(dictionary.contains(line), "{line}: {dictionary}");
    }
    // every trace column is in the dictionary (joint columns by their pattern)
    for h in &header {
        let pattern = ["q_", "qd_", "tau_"]
            .iter()
            .find(|p| h.starts_with(**p) && h.contains("joint"))
            .map(|p| format!("{p}<joint>"))
            .unwrap_or_else(|| h.to_string());
        assert!(dictionary.contains(&format!("\n{pattern},")), "{h}");
    }
}

#[test]
fn a_numerical_failure_names_its_cause_and_keeps_the_trace_up_to_it() {
    let out = tmp("traces", "failed").join("out");
    let (code, _, err) = run_r4(&out, &["--set", "impedance.k_pos=1e9"]);
    assert_eq!(code, 2, "{err}");
    for part in [
        "planar4r_hierarchy/ns",
        "likely cause: the closed loop diverged",
        "the trace up to the failure is in",
    ] {
        assert!(err.contains(part), "{part}: {err}");
    }
    let kept = out.join("failed/planar4r_hierarchy__ns.csv");
    let text = std::fs::read_to_string(&kept).unwrap();
    assert!(text.starts_with("# failed at t = "), "{text}");
    assert!(text.lines().nth(1).unwrap().starts_with("time,clock,"));
    assert!(!out.join("metrics.json").exists());
    // the next successful run drops it
    let (code, _, err) = run_r4(&out, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.join("failed").exists());
    assert!(out.join("metrics.json").exists());
}

#[test]
fn no_traces_writes_the_same_metrics_and_no_trace_files() {
    let with = tmp("traces", "with").join("out");
    let without = tmp("traces", "without").join("out");
    let (code, _, err) = run_r4(&with, &[]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = run_r4(&without, &["--no-traces"]);
    assert_eq!(code, 0, "{err}");
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&with, "metrics.json"), read(&without, "metrics.json"));
    assert_eq!(read(&with, "claims.json"), read(&without, "claims.json"));
    assert!(with.join("traces/planar4r_hierarchy__ns.csv").exists());
    let traces: Vec<String> = std::fs::read_dir(without.join("traces"))
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    assert!(traces.iter().all(|f| f == "columns.csv"), "{traces:?}");
}
