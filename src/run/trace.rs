//! The per-case trace CSV (`traces/<case>.csv`, one row per control step) and its column dictionary
//! (`traces/columns.csv`: column, unit, definition). The names are those of the law inputs and the Python API
//! (`time`, `alpha`, `h`, …); the joint columns carry the joint names of the model.

use crate::run::Sample;
use std::fmt::Write as _;

/// The columns of a trace, unit and definition; `<joint>` stands for each simulated joint's name.
pub const COLUMNS: &[(&str, &str, &str)] = &[
    (
        "time",
        "s",
        "simulated time at the start of the control step",
    ),
    (
        "clock",
        "s",
        "trajectory clock τ (advances by α Δt per step)",
    ),
    ("segment", "–", "path segment, 1-based"),
    (
        "moving",
        "–",
        "1 while the reference moves (not resting, σ < 1)",
    ),
    ("sigma", "–", "path parameter σ of the segment, 0 … 1"),
    ("alpha", "–", "time-scaling factor α applied at the step"),
    ("h", "kg", "criterion H (reflected mass m_u)"),
    (
        "hd",
        "kg",
        "H_d, the next constrained local minimum of H (empty cell: no search)",
    ),
    ("hdot", "kg/s", "Ḣ = ∇H q̇"),
    (
        "path_dev",
        "m",
        "distance of the end-effector from the geometric segment",
    ),
    ("orient_dev", "rad", "‖log(R_d Rᵀ)‖ (0 for position tasks)"),
    (
        "track_err",
        "m",
        "‖x_d(τ) − x‖ to the method's own reference",
    ),
    ("lag", "m", "along-path lag (σ_ref − σ_ee) L"),
    (
        "tau_frac",
        "–",
        "max_i |τ_i| / τ_max,i (above 1: an effort limit is exceeded)",
    ),
    (
        "qd_frac",
        "–",
        "max_i |q̇_i| / q̇_max,i (above 1: a velocity limit is exceeded)",
    ),
    (
        "qmargin",
        "rad or m",
        "smallest distance of a joint to its position limit",
    ),
    ("ref_speed", "m/s", "reference speed |ẋ_d| = α |dx_p/dτ|"),
    (
        "h2",
        "kg",
        "H of the second priority level (hierarchies only)",
    ),
    (
        "hd2",
        "kg",
        "H_d of the second priority level (hierarchies only)",
    ),
    (
        "curvature",
        "kg",
        "h′_n of eq. 13 (laws that compute it only)",
    ),
    (
        "tank",
        "J",
        "energy tank of the scaling's port (clock methods only)",
    ),
    ("ee_x", "m", "end-effector position, base frame x"),
    ("ee_y", "m", "end-effector position, base frame y"),
    ("ee_z", "m", "end-effector position, base frame z"),
    (
        "q_<joint>",
        "rad or m",
        "joint position (revolute: rad, prismatic: m)",
    ),
    ("qd_<joint>", "rad/s or m/s", "joint velocity"),
    (
        "tau_<joint>",
        "N·m or N",
        "commanded joint torque (force for a prismatic joint)",
    ),
];

/// `traces/columns.csv`: the dictionary of [`COLUMNS`].
pub fn columns_csv() -> String {
    let mut s = String::from("column,unit,definition\n");
    for (c, u, d) in COLUMNS {
        let _ = writeln!(s, "{c},{u},\"{}\"", d.replace('"', "\"\""));
    }
    s
}

/// The trace of `samples` with the joint columns of `joint_trace` (3 n values per sample: q, q̇, τ); `failed`
/// puts a first line `# failed …` (read with `pandas.read_csv(…, comment="#")`).
pub fn csv(
    samples: &[Sample],
    joint_trace: &[f32],
    joint_names: &[String],
    failed: Option<&str>,
) -> String {
    let n = joint_names.len();
    let mut s = String::with_capacity(256 + (200 + 36 * n) * samples.len());
    if let Some(note) = failed {
        let _ = writeln!(s, "# {}", note.replace('\n', " "));
    }
    s.push_str("time,clock,segment,moving,sigma,alpha,h,hd,hdot,path_dev,orient_dev,track_err,lag,tau_frac,qd_frac,qmargin,ref_speed,h2,hd2,curvature,tank,ee_x,ee_y,ee_z");
    let has_joints = n > 0 && joint_trace.len() == 3 * n * samples.len();
    if has_joints {
        for prefix in ["q", "qd", "tau"] {
            for j in joint_names {
                let _ = write!(s, ",{prefix}_{j}");
            }
        }
    }
    s.push('\n');
    // every real value as the shortest text that reads back as the f32 nearest it (about 7 significant
    // digits: a trace is for plots and replay, metrics come from the f64 samples); an empty cell: the column
    // does not apply to this case or step
    let mut text = zmij::Buffer::new();
    let mut put = |s: &mut String, v: Option<f64>| {
        s.push(',');
        if let Some(x) = v {
            s.push_str(text.format(x as f32));
        }
    };
    for (k, x) in samples.iter().enumerate() {
        let _ = write!(s, "{}", x.t as f32);
        put(&mut s, Some(x.clock));
        let _ = write!(s, ",{},{}", x.segment + 1, x.moving as u8);
        for v in [
            x.sigma,
            x.alpha,
            x.h,
            x.hd,
            x.hdot,
            x.path_dev,
            x.orient_dev,
            x.track_err,
            x.lag,
            x.tau_frac,
            x.qd_frac,
            x.qmargin,
            x.ref_speed,
        ] {
            put(&mut s, Some(v));
        }
        for v in [x.h2, x.hd2, x.curvature, x.tank] {
            put(&mut s, v);
        }
        for v in x.ee {
            put(&mut s, Some(v));
        }
        if has_joints {
            for v in &joint_trace[3 * n * k..3 * n * (k + 1)] {
                put(&mut s, Some(*v as f64));
            }
        }
        s.push('\n');
    }
    s
}
