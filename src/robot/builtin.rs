//! The robots built into the binary: their URDFs, the joints they hold by default and their end-effector links.

/// Robots built into the binary: name and URDF text (their files are `experiments/robots/<name>.urdf`).
pub const BUILTIN_ROBOTS: &[(&str, &str)] = &[
    ("lwr4", include_str!("../../experiments/robots/lwr4.urdf")),
    (
        "planar4r",
        include_str!("../../experiments/robots/planar4r.urdf"),
    ),
    ("panda", include_str!("../../experiments/robots/panda.urdf")),
    ("xarm7", include_str!("../../experiments/robots/xarm7.urdf")),
    ("ur5", include_str!("../../experiments/robots/ur5.urdf")),
];

/// Joints a built-in robot holds unless the caller locks them itself: the Panda's fingers (the second mimics
/// the first, which tsbench does not follow), half open at 0.02 m, as `experiments/panda_scenarios.toml` holds them.
pub const BUILTIN_LOCKS: &[(&str, &[(&str, f64)])] = &[(
    "panda",
    &[("panda_finger_joint1", 0.02), ("panda_finger_joint2", 0.02)],
)];

/// The end-effector link of each built-in robot, as its experiments name it (`ee` for any other robot).
pub const BUILTIN_EE: &[(&str, &str)] = &[
    ("lwr4", "ee"),
    ("planar4r", "ee"),
    ("panda", "panda_hand_tcp"),
    ("xarm7", "link_eef"),
    ("ur5", "tool0"),
];

/// The end-effector link a robot is inspected at when none is given: a built-in robot's own, else `ee`.
pub fn default_ee(name_or_path: &str) -> &'static str {
    BUILTIN_EE
        .iter()
        .find(|(n, _)| *n == name_or_path)
        .map(|(_, ee)| *ee)
        .unwrap_or("ee")
}

/// Names of the built-in robots, sorted.
pub fn known_robots() -> Vec<String> {
    let mut names: Vec<String> = BUILTIN_ROBOTS.iter().map(|(n, _)| n.to_string()).collect();
    names.sort();
    names
}
