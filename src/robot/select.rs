//! Chain selection: which movable joints of a URDF tree are simulated. A branched robot (two arms, a mobile base,
//! a head, grippers) is controlled along one chain, from the root to the end-effector link `ee`, optionally
//! narrowed to the joints listed in `joints`; every other movable joint is held, so the rest of the tree is a rigid
//! load on the chain (its mass lumped into the body it hangs from).

use std::collections::BTreeMap;

/// Why a joint is held still rather than simulated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Held {
    /// the caller's `locked_joints`
    Caller,
    /// a built-in robot's default (the Panda's fingers)
    Default,
    /// not on the chain from the root to the end-effector link
    OffChain,
    /// on the chain but not in the selected `joints`
    NotSelected,
}

/// A joint held at a value \[rad\] or \[m\] and the reason.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct HeldJoint {
    pub name: String,
    /// held position \[rad\] or \[m\]
    pub value: f64,
    pub why: Held,
}

/// What to simulate of a URDF tree: the chain to the link `ee` (every movable joint when `None`), narrowed to
/// `joints` when given.
#[derive(Clone, Debug, Default)]
pub struct Selection {
    /// end-effector link: movable joints off the root → `ee` chain are held
    pub ee: Option<String>,
    /// joints to simulate, a subset of the chain's movable joints (default: all of them)
    pub joints: Option<Vec<String>>,
}

fn movable(j: &urdf_rs::Joint) -> bool {
    matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

/// The value an automatically held joint takes: 0 when it lies within the joint's limits, else the middle of the
/// range \[rad\] or \[m\].
pub fn rest_value(j: &urdf_rs::Joint) -> f64 {
    if j.joint_type == urdf_rs::JointType::Continuous {
        0.0
    } else {
        rest_position(j.limit.lower, j.limit.upper)
    }
}

/// 0 when it lies within `lower` … `upper`, else the middle of the range \[rad\] or \[m\].
pub fn rest_position(lower: f64, upper: f64) -> f64 {
    if lower <= 0.0 && 0.0 <= upper {
        0.0
    } else {
        0.5 * (lower + upper)
    }
}

/// The movable joints `selection` holds, each at [`rest_value`], in file order; `Err` names the key and what is
/// allowed (an unknown `ee` link, a `joints` entry that is not a movable joint of the chain).
pub fn held_by_selection(
    robot: &urdf_rs::Robot,
    selection: &Selection,
) -> Result<Vec<HeldJoint>, String> {
    let chain: Vec<usize> = match &selection.ee {
        None => (0..robot.joints.len()).collect(),
        Some(ee) => {
            if !robot.links.iter().any(|l| &l.name == ee) {
                let mut names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
                names.sort_unstable();
                return Err(format!(
                    "ee: the robot has no link `{ee}`; allowed: {}",
                    names.join(", ")
                ));
            }
            let parent_joint: BTreeMap<&str, usize> = robot
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| (j.child.link.as_str(), i))
                .collect();
            let mut chain = Vec::new();
            let mut link = ee.as_str();
            // at most one joint per link, so the walk ends within `joints.len()` steps even on a cycle
            while let Some(&j) = parent_joint.get(link) {
                if chain.len() > robot.joints.len() || chain.contains(&j) {
                    break;
                }
                chain.push(j);
                link = robot.joints[j].parent.link.as_str();
            }
            chain
        }
    };
    if let Some(wanted) = &selection.joints {
        let on_chain: Vec<&str> = chain
            .iter()
            .rev()
            .map(|&j| &robot.joints[j])
            .filter(|j| movable(j))
            .map(|j| j.name.as_str())
            .collect();
        for (k, name) in wanted.iter().enumerate() {
            if !on_chain.contains(&name.as_str()) {
                return Err(format!(
                    "joints: `{name}` is not a movable joint between the root and `{}`; allowed: {}",
                    selection.ee.as_deref().unwrap_or("the tips"),
                    on_chain.join(", ")
                ));
            }
            if wanted[..k].contains(name) {
                return Err(format!("joints: `{name}` is listed twice"));
            }
        }
    }
    Ok(robot
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| movable(j))
        .filter_map(|(i, j)| {
            let why = if !chain.contains(&i) {
                Held::OffChain
            } else if selection
                .joints
                .as_ref()
                .is_some_and(|w| !w.contains(&j.name))
            {
                Held::NotSelected
            } else {
                return None;
            };
            Some(HeldJoint {
                name: j.name.clone(),
                value: rest_value(j),
                why,
            })
        })
        .collect())
}

/// The held joints grouped by reason, `reason: name = value, …; reason: …`, for a run's terminal output.
pub fn describe(held: &[HeldJoint]) -> String {
    let reasons = [
        (Held::Caller, "locked_joints"),
        (Held::Default, "built-in default"),
        (Held::OffChain, "off the chain to ee"),
        (Held::NotSelected, "not in joints"),
    ];
    reasons
        .iter()
        .filter_map(|(why, label)| {
            let mine: Vec<String> = held
                .iter()
                .filter(|h| h.why == *why)
                .map(|h| format!("{} = {}", h.name, h.value))
                .collect();
            (!mine.is_empty()).then(|| format!("{label}: {}", mine.join(", ")))
        })
        .collect::<Vec<_>>()
        .join("; ")
}
