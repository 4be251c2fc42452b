//! The energy bookkeeping of `run::energy`: the storage H = ½q̇ᵀMq̇ + ½eᵀKe balances against the power the
//! controller's torque delivers, the port split adds up to it, and `ts_hd_tank` never empties its tank while
//! plain TS_Hd does on the 4R hierarchy.

use std::path::Path;
use tsbench::run::energy::EnergyMonitor;
use tsbench::run::{run, CaseResult};
use tsbench::study::LoadedExperiment;

fn load_with(name: &str, sets: &[&str]) -> LoadedExperiment {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("experiments/{name}.toml"));
    let overrides: Vec<tsbench::study::Override> =
        sets.iter().map(|s| s.parse().unwrap()).collect();
    tsbench::study::load_with(&[file], &Default::default(), &overrides)
        .unwrap()
        .remove(0)
}

fn run_only(name: &str, method: &str, extra: &[&str]) -> CaseResult {
    let methods = format!(r#"methods=["{method}"]"#);
    let mut sets = vec![methods.as_str(), "sweeps=[]"];
    sets.extend_from_slice(extra);
    let l = load_with(name, &sets);
    run(&l.model, &l.cases[0]).unwrap()
}

fn energy(r: &CaseResult) -> &EnergyMonitor {
    r.energy
        .as_ref()
        .expect("a run that just finished has its monitor")
}

/// The largest absolute port work, the scale against which the balance residual is judged [J].
fn scale(e: &EnergyMonitor) -> f64 {
    let p = &e.ports;
    [
        p.impedance,
        p.feedforward,
        p.scaling,
        p.compensation,
        p.rest,
    ]
    .iter()
    .fold(0.0, |m: f64, x| m.max(x.abs()))
}

#[test]
fn the_kinetic_energy_balances_against_the_ports_on_both_robots() {
    for (name, method) in [
        ("lwr_pick_place", "ts_hd"),
        ("lwr_pick_place", "nominal"),
        ("lwr_pick_place", "priority_switch"),
        ("planar4r_hierarchy", "ts_hd"),
    ] {
        let r = run_only(name, method, &[]);
        let e = energy(&r);
        let s = scale(e);
        assert!(
            s > 1e-2,
            "{name}/{method}: the run exchanges energy ({s} J)"
        );
        // ΔT against the work of the held torque: what is left is the plant's integration error
        let residual = e.balance_residual();
        println!(
            "{name}/{method}: ports {:?}, ΔT − Σ = {residual:e} J, scale {s} J",
            e.ports
        );
        assert!(
            residual.abs() < 1e-4 * s, // measured ≤ 1.2e-5 · s (priority_switch), ≤ 1e-6 · s for the clock methods
            "{name}/{method}: ΔT − Σ ports = {residual:e} J against a scale of {s} J"
        );
        match method {
            "nominal" => {
                assert_eq!(e.ports.scaling, 0.0, "α ≡ 1 injects nothing");
                assert_eq!(r.metrics["energy_injected_scaling"], 0.0);
            }
            "priority_switch" => {
                // a set-point method: no clock, no tank metrics
                assert!(e.off_clock_steps > 0);
                assert!(!r.metrics.contains_key("tank_energy_min"));
            }
            _ => {
                assert!(e.ports.scaling.abs() > 1e-6);
                // the causal tank and the trapezoid ledger count the same energy up to the change of ẋ within
                // a step
                let drawn = 0.0 - e.tank;
                assert!(
                    (drawn - e.ports.scaling).abs() < 1e-2 * e.injected,
                    "{name}: tank drew {drawn} J, the ledger says {} J",
                    e.ports.scaling
                );
                assert_eq!(r.metrics["tank_energy_min"], e.tank_min);
                assert_eq!(r.samples.last().unwrap().tank, Some(e.tank));
            }
        }
    }
}

#[test]
fn the_tank_law_keeps_the_tank_non_negative_where_ts_hd_empties_it() {
    // plain TS_Hd on the 4R re-injects more than its slow-downs returned
    let plain = run_only("planar4r_hierarchy", "ts_hd", &[]);
    assert!(
        plain.metrics["tank_energy_min"] < -1e-3,
        "TS_Hd empties the tank on the 4R: {}",
        plain.metrics["tank_energy_min"]
    );
    for name in ["planar4r_hierarchy", "lwr_pick_place"] {
        let r = run_only(name, "ts_hd_tank", &[]);
        let e = energy(&r);
        assert!(e.tank_min >= -1e-12, "{name}: tank minimum {}", e.tank_min);
        assert!(r
            .samples
            .iter()
            .all(|s| s.tank.is_some_and(|t| t >= -1e-12)));
        assert!(r.metrics["cycle_time"].is_finite());
    }
    // with an initial charge the limit binds later: never slower than with an empty tank
    let empty = run_only("planar4r_hierarchy", "ts_hd_tank", &[]);
    let charged = run_only(
        "planar4r_hierarchy",
        "ts_hd_tank",
        &["scaling.tank_initial=1.0"],
    );
    assert!(charged.metrics["cycle_time"] <= empty.metrics["cycle_time"]);
    assert!(energy(&charged).tank_min >= -1e-12);
}
