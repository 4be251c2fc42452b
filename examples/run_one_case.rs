//! Run one case from a TOML string and print its headline metrics: `cargo run --release --example run_one_case`.

const EXPERIMENT: &str = r#"
name = "one_case"
robot = "planar4r"
task = "planar_xy"
dt = 0.002
methods = ["ts_hd"]
path = { points = [{ name = "a", position = [0.85, 0.35, 0.0] }, { name = "b", position = [0.85, -0.05, 0.0] }], sequence = ["a", "b"], peak_speed = 0.4, rest = 0.0, initial_q_deg = [135.0, -90.0, -45.0, -45.0] }
impedance = { k_pos = 500.0, k_rot = 0.0, zeta = 0.7 }
nullspace = { k_ns = 0.5, d_ns = 5.0 }
scaling = { alpha_min = 0.3, filter_time_constant = 0.02, laws = { ts_hd = { k_h = 10.0, k_hdot = 5.0 } } }
"#;

fn main() -> Result<(), tsbench::Error> {
    let study = tsbench::Experiment::from_toml_str(EXPERIMENT, &[])?.run(&Default::default())?;
    for (id, m) in study.metrics() {
        let (t, h) = (m["cycle_time"], m["h_mean_sigma"]);
        println!("{id}: cycle time {t:.3} s, mean reflected mass over σ {h:.4} kg");
    }
    Ok(())
}
