//! URDF → [`Model`], with `urdf-rs` doing the parsing.
//!
//! Supported: revolute and continuous joints (one DOF each) and fixed joints (the child link is lumped into
//! its moving ancestor), arbitrary joint origins (xyz + rpy), arbitrary axes, inertial origins with rpy.
//! tsbench extension: an optional `<gravity xyz="gx gy gz"/>` element directly under `<robot>` sets the
//! gravitational acceleration [m/s²] (default 0 0 −9.81). Other URDF tools ignore unknown elements.
//! Robot names are the built-in robots ([`BUILTIN_ROBOTS`], compiled into the binary).

use crate::error::ModelError;
use crate::robot::model::{Frame, JointKind, Model};
use crate::robot::select::{self, Held, HeldJoint, Selection};
use crate::robot::spatial::{Inertia, Se3};
use crate::robot::urdf_text::{joints_without_limit, parse_gravity, xml_shape};
use nalgebra::{Matrix3, SymmetricEigen, Unit, Vector3};
use std::collections::HashMap;
use std::path::Path;

pub use super::urdf_text::STANDARD_GRAVITY;

pub use super::builtin::{default_ee, known_robots, BUILTIN_EE, BUILTIN_LOCKS, BUILTIN_ROBOTS};

/// Whether `name_or_path` names a URDF file rather than a built-in robot.
fn is_path(name_or_path: &str) -> bool {
    name_or_path.ends_with(".urdf") || name_or_path.contains('/') || name_or_path.contains('\\')
}

/// Load a robot by built-in name (`lwr4`) or URDF path; a relative path is taken against `base_dir` (the
/// experiment file's folder) when given, else against the current directory.
pub fn load_robot_from(
    name_or_path: &str,
    base_dir: Option<&Path>,
    locked: &Locked,
) -> Result<Model, ModelError> {
    load_robot_selected(name_or_path, base_dir, locked, &Selection::default())
}

/// [`load_robot_from`] simulating only the chain `selection` picks; the other movable joints are held (see
/// [`crate::robot::select`]) and listed in [`Model::held`].
pub fn load_robot_selected(
    name_or_path: &str,
    base_dir: Option<&Path>,
    locked: &Locked,
    selection: &Selection,
) -> Result<Model, ModelError> {
    if is_path(name_or_path) {
        let p = Path::new(name_or_path);
        let path = match base_dir {
            Some(dir) if p.is_relative() => dir.join(p),
            _ => p.to_path_buf(),
        };
        let text = read_urdf(&path)?;
        return load_urdf_str_held(&text, &path, locked, &Locked::new(), selection);
    }
    match BUILTIN_ROBOTS.iter().find(|(n, _)| *n == name_or_path) {
        Some((name, text)) => {
            let path = format!("experiments/robots/{name}.urdf");
            let mut defaults = Locked::new();
            for (robot, joints) in BUILTIN_LOCKS {
                if robot == name {
                    for (joint, value) in joints.iter() {
                        defaults.insert(joint.to_string(), *value);
                    }
                }
            }
            load_urdf_str_held(text, Path::new(&path), locked, &defaults, selection)
        }
        None => Err(ModelError::UnknownRobot {
            name: name_or_path.to_owned(),
            known: known_robots().join(", "),
        }),
    }
}

/// Load a robot by built-in name or by a path taken against the current directory.
pub fn load_robot(name_or_path: &str) -> Result<Model, ModelError> {
    load_robot_from(name_or_path, None, &Locked::new())
}

/// Largest URDF file read \[bytes\].
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Deepest element nesting accepted (a URDF needs 4; the XML parser recurses per level).
pub const MAX_XML_DEPTH: usize = 64;

/// Most `<joint>` elements and most `<link>` elements in a URDF: far beyond any arm, and small enough that
/// every n × n workspace of the dynamics stays in megabytes. Counted in the text before anything is parsed.
pub const MAX_URDF_ELEMENTS: usize = 1024;

/// Load a URDF file.
pub fn load_urdf_file(path: &Path) -> Result<Model, ModelError> {
    load_urdf_str(&read_urdf(path)?, path)
}

/// The text of a URDF file of at most [`MAX_URDF_BYTES`].
fn read_urdf(path: &Path) -> Result<String, ModelError> {
    crate::files::read_bounded(path, MAX_URDF_BYTES, "a URDF file").map_err(|message| {
        ModelError::Read {
            path: path.to_path_buf(),
            message,
        }
    })
}

fn pose(p: &urdf_rs::Pose) -> Se3 {
    Se3::from_xyz_rpy(p.xyz.0, p.rpy.0)
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Parse URDF text; `path` is used in error messages only.
pub fn load_urdf_str(text: &str, path: &Path) -> Result<Model, ModelError> {
    load_urdf_str_locked(text, path, &Locked::new())
}

/// Joints held at a value \[rad\] or \[m\]: each becomes a fixed joint at that value (a gripper finger, say).
pub type Locked = std::collections::BTreeMap<String, f64>;

/// [`load_urdf_str`] with the joints of `locked` held at their values.
pub fn load_urdf_str_locked(text: &str, path: &Path, locked: &Locked) -> Result<Model, ModelError> {
    load_urdf_str_held(text, path, locked, &Locked::new(), &Selection::default())
}

/// [`load_urdf_str`] holding the joints of `locked`, then those of `defaults` the caller did not lock, then
/// every movable joint `selection` leaves out (at [`crate::robot::select::rest_value`]).
pub fn load_urdf_str_held(
    text: &str,
    path: &Path,
    locked: &Locked,
    defaults: &Locked,
    selection: &Selection,
) -> Result<Model, ModelError> {
    let shape = xml_shape(text);
    let refuse = |message: String| ModelError::Structure {
        path: path.to_path_buf(),
        message,
    };
    if shape.depth > MAX_XML_DEPTH {
        return Err(refuse(format!(
            "elements nested {} deep: allowed: at most {MAX_XML_DEPTH}",
            shape.depth
        )));
    }
    for (what, n) in [("<joint>", shape.joints), ("<link>", shape.links)] {
        if n > MAX_URDF_ELEMENTS {
            return Err(refuse(format!(
                "{n} {what} elements: allowed: at most {MAX_URDF_ELEMENTS}"
            )));
        }
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    if let Some(name) = joints_without_limit(text).first() {
        return Err(ModelError::Structure {
            path: path.to_path_buf(),
            message: format!(
                "<joint name=\"{name}\">: a revolute or prismatic joint without <limit>: allowed: \
                 <limit lower=\"…\" upper=\"…\" effort=\"…\" velocity=\"…\"/> (or type=\"continuous\")"
            ),
        });
    }
    let gravity = parse_gravity(text, path)?;
    check_names_and_limits(&robot, path)?;
    let mut held: Vec<HeldJoint> = Vec::new();
    for (name, &value) in locked {
        held.push(HeldJoint {
            name: name.clone(),
            value,
            why: Held::Caller,
        });
    }
    for (name, &value) in defaults {
        if !locked.contains_key(name) {
            held.push(HeldJoint {
                name: name.clone(),
                value,
                why: Held::Default,
            });
        }
    }
    let by_selection =
        select::held_by_selection(&robot, selection).map_err(|message| ModelError::Structure {
            path: path.to_path_buf(),
            message,
        })?;
    for h in by_selection {
        if !held.iter().any(|k| k.name == h.name) {
            held.push(h);
        }
    }
    let order = |name: &str| robot.joints.iter().position(|j| j.name == name);
    held.sort_by_key(|h| order(&h.name).unwrap_or(usize::MAX));
    let locked: Locked = held.iter().map(|h| (h.name.clone(), h.value)).collect();
    let locked = &locked;
    check_locked_and_mimic(&robot, path, locked)?;
    let graph = LinkGraph::new(&robot, path)?;
    let mut model = Model {
        name: robot.name.clone(),
        nv: 0,
        joint_names: vec![],
        parents: vec![],
        joint_placements: vec![],
        axes: vec![],
        kinds: vec![],
        inertias: vec![],
        armature: vec![],
        lower_limits: vec![],
        upper_limits: vec![],
        velocity_limits: vec![],
        effort_limits: vec![],
        gravity,
        frames: vec![],
        support: vec![],
        held,
    };
    add_subtree(&mut model, &robot, &graph, locked, path)?;
    if model.nv == 0 {
        return Err(ModelError::NoJoints { robot: model.name });
    }
    if model.frames.len() != robot.links.len() {
        let reached: std::collections::HashSet<&str> =
            model.frames.iter().map(|f| f.name.as_str()).collect();
        let detached: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !reached.contains(n))
            .collect();
        return Err(ModelError::Structure {
            path: path.to_path_buf(),
            message: format!(
                "links not connected to the root `{}` (a detached cycle of joints?): [{}]",
                graph.root,
                detached.join(", ")
            ),
        });
    }
    model.rebuild_support();
    Ok(model)
}

/// The links of a URDF as a tree: each link's index, the joints leaving it, and the one root.
struct LinkGraph<'r> {
    link_index: HashMap<&'r str, usize>,
    children: HashMap<&'r str, Vec<usize>>,
    root: &'r str,
}

impl<'r> LinkGraph<'r> {
    /// Check that every joint joins known links, that no link has two parent joints, that joint origins are finite
    /// and that there is exactly one root.
    fn new(robot: &'r urdf_rs::Robot, path: &Path) -> Result<Self, ModelError> {
        let structure = |message: String| ModelError::Structure {
            path: path.to_path_buf(),
            message,
        };
        let link_index: HashMap<&str, usize> = robot
            .links
            .iter()
            .enumerate()
            .map(|(i, l)| (l.name.as_str(), i))
            .collect();
        let mut child_of: HashMap<&str, usize> = HashMap::new();
        let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
        for (j, joint) in robot.joints.iter().enumerate() {
            for l in [&joint.parent.link, &joint.child.link] {
                if !link_index.contains_key(l.as_str()) {
                    return Err(structure(format!(
                        "joint `{}` refers to unknown link `{l}`",
                        joint.name
                    )));
                }
            }
            if child_of.insert(joint.child.link.as_str(), j).is_some() {
                return Err(structure(format!(
                    "link `{}` is the child of more than one joint",
                    joint.child.link
                )));
            }
            children
                .entry(joint.parent.link.as_str())
                .or_default()
                .push(j);
            if !finite3(&joint.origin.xyz.0) || !finite3(&joint.origin.rpy.0) {
                return Err(ModelError::NonFinite {
                    path: path.to_path_buf(),
                    key: format!("joint `{}` origin", joint.name),
                });
            }
        }
        let roots: Vec<&str> = robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|n| !child_of.contains_key(n))
            .collect();
        if roots.len() != 1 {
            return Err(structure(format!(
                "expected exactly one root link, found {}: [{}]",
                roots.len(),
                roots.join(", ")
            )));
        }
        Ok(Self {
            link_index,
            children,
            root: roots[0],
        })
    }
}

/// Add the moving joints, frames and lumped inertias depth-first from the root, so that parents[i] < i.
fn add_subtree(
    model: &mut Model,
    robot: &urdf_rs::Robot,
    graph: &LinkGraph,
    locked: &Locked,
    path: &Path,
) -> Result<(), ModelError> {
    // a stack entry: a link to visit, the joint that leads to it (None for the root), the moving body it belongs
    // to and its placement in that body's frame
    let mut stack: Vec<(&str, Option<usize>, Option<usize>, Se3)> =
        vec![(graph.root, None, None, Se3::identity())];
    while let Some((link_name, via_joint, parent_body, placement)) = stack.pop() {
        let (body, placement) = match via_joint {
            Some(j)
                if robot.joints[j].joint_type != urdf_rs::JointType::Fixed
                    && !locked.contains_key(&robot.joints[j].name) =>
            {
                let idx = add_joint(model, &robot.joints[j], parent_body, placement, path)?;
                (Some(idx), Se3::identity())
            }
            _ => (parent_body, placement),
        };
        let link = &robot.links[graph.link_index[link_name]];
        model.frames.push(Frame {
            name: link.name.clone(),
            parent: body,
            placement,
        });
        if let Some(b) = body {
            let y = link_inertia(link, path)?;
            model.inertias[b] = model.inertias[b].add(&placement.act_inertia(&y));
        }
        // children pushed in reverse so that they are visited in file order
        for &j in graph
            .children
            .get(link_name)
            .map(|v| v.as_slice())
            .unwrap_or(&[])
            .iter()
            .rev()
        {
            let joint = &robot.joints[j];
            let mut child = placement.compose(&pose(&joint.origin));
            if let Some(&value) = locked.get(&joint.name) {
                child = child.compose(&joint_motion(joint, value));
            }
            stack.push((joint.child.link.as_str(), Some(j), body, child));
        }
    }
    Ok(())
}

/// The placement a one-DOF joint adds at `value` [rad] or \[m\] (its axis was checked by [`check_locked_and_mimic`]).
fn joint_motion(joint: &urdf_rs::Joint, value: f64) -> Se3 {
    let axis = Unit::new_normalize(Vector3::from(joint.axis.xyz.0));
    match joint.joint_type {
        urdf_rs::JointType::Prismatic => Se3::new(Matrix3::identity(), axis.into_inner() * value),
        _ => Se3::from_axis_angle(&axis, value),
    }
}

/// Every locked joint exists, moves and is held inside its limits; a mimic joint that is not locked is refused.
fn check_locked_and_mimic(
    robot: &urdf_rs::Robot,
    path: &Path,
    locked: &Locked,
) -> Result<(), ModelError> {
    let structure = |message: String| ModelError::Structure {
        path: path.to_path_buf(),
        message,
    };
    let moving = |j: &urdf_rs::Joint| {
        matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
        )
    };
    for (name, &value) in locked {
        let Some(joint) = robot.joints.iter().find(|j| &j.name == name) else {
            let names: Vec<&str> = robot
                .joints
                .iter()
                .filter(|j| moving(j))
                .map(|j| j.name.as_str())
                .collect();
            return Err(structure(format!(
                "locked_joints: no joint `{name}`: allowed: {}",
                names.join(", ")
            )));
        };
        let axis = Vector3::from(joint.axis.xyz.0);
        if !moving(joint) || !finite3(&joint.axis.xyz.0) || axis.norm() < 1e-12 {
            return Err(structure(format!(
                "locked_joints: `{name}` is not a revolute, continuous or prismatic joint with an axis"
            )));
        }
        let lim = &joint.limit;
        let bounded = joint.joint_type != urdf_rs::JointType::Continuous;
        if !value.is_finite() || (bounded && !(lim.lower <= value && value <= lim.upper)) {
            return Err(structure(format!(
                "locked_joints: `{name}` = {value}: allowed: a finite value within [{}, {}]",
                lim.lower, lim.upper
            )));
        }
    }
    for joint in robot.joints.iter().filter(|j| moving(j)) {
        let Some(m) = &joint.mimic else { continue };
        if m.joint == joint.name {
            return Err(structure(format!(
                "<joint name=\"{}\"> <mimic joint=\"{}\">: a joint cannot mimic itself",
                joint.name, m.joint
            )));
        }
        if !robot.joints.iter().any(|j| j.name == m.joint) {
            return Err(structure(format!(
                "<joint name=\"{}\"> <mimic joint=\"{}\">: no such joint: allowed: the name of another joint",
                joint.name, m.joint
            )));
        }
        if !locked.contains_key(&joint.name) {
            return Err(structure(format!(
                "joint `{}` mimics `{}`: mimic joints are not followed; allowed: hold it with \
                 `locked_joints = {{ {} = <value> }}` in the experiment",
                joint.name, m.joint, joint.name
            )));
        }
    }
    Ok(())
}

/// Unique link and joint names, no joint that is its own parent, finite revolute and prismatic limits with
/// lower ≤ upper.
fn check_names_and_limits(robot: &urdf_rs::Robot, path: &Path) -> Result<(), ModelError> {
    let structure = |message: String| ModelError::Structure {
        path: path.to_path_buf(),
        message,
    };
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(l.name.as_str(), i).is_some() {
            return Err(structure(format!(
                "<link name=\"{}\"> is defined twice: allowed: unique link names",
                l.name
            )));
        }
    }
    let mut joint_names = std::collections::HashSet::new();
    for joint in &robot.joints {
        if !joint_names.insert(joint.name.as_str()) {
            return Err(structure(format!(
                "<joint name=\"{}\"> is defined twice: allowed: unique joint names",
                joint.name
            )));
        }
        if joint.parent.link == joint.child.link {
            return Err(structure(format!(
                "<joint name=\"{}\">: parent and child are both `{}`",
                joint.name, joint.parent.link
            )));
        }
        let lim = &joint.limit;
        if matches!(
            joint.joint_type,
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic
        ) && !(lim.lower.is_finite() && lim.upper.is_finite() && lim.lower <= lim.upper)
        {
            return Err(structure(format!(
                "<joint name=\"{}\"> <limit lower=\"{}\" upper=\"{}\">: allowed: finite lower ≤ upper",
                joint.name, lim.lower, lim.upper
            )));
        }
    }
    Ok(())
}

/// Append one moving joint (revolute, continuous or prismatic) to `model`; returns its index.
fn add_joint(
    model: &mut Model,
    joint: &urdf_rs::Joint,
    parent_body: Option<usize>,
    placement: Se3,
    path: &Path,
) -> Result<usize, ModelError> {
    let axis = Vector3::from(joint.axis.xyz.0);
    if !finite3(&joint.axis.xyz.0) || axis.norm() < 1e-12 {
        return Err(ModelError::BadAxis {
            path: path.to_path_buf(),
            joint: joint.name.clone(),
        });
    }
    let (kind, continuous) = match joint.joint_type {
        urdf_rs::JointType::Revolute => (JointKind::Revolute, false),
        urdf_rs::JointType::Continuous => (JointKind::Revolute, true),
        urdf_rs::JointType::Prismatic => (JointKind::Prismatic, false),
        ref other => {
            return Err(ModelError::UnsupportedJoint {
                path: path.to_path_buf(),
                joint: joint.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
            })
        }
    };
    let idx = model.nv;
    model.nv += 1;
    model.joint_names.push(joint.name.clone());
    model.parents.push(parent_body);
    model.joint_placements.push(placement);
    model.axes.push(Unit::new_normalize(axis));
    model.kinds.push(kind);
    model.inertias.push(Inertia::zero());
    model.armature.push(0.0);
    let lim = &joint.limit;
    model.lower_limits.push(if continuous {
        f64::NEG_INFINITY
    } else {
        lim.lower
    });
    model
        .upper_limits
        .push(if continuous { f64::INFINITY } else { lim.upper });
    model.velocity_limits.push(if lim.velocity > 0.0 {
        lim.velocity
    } else {
        f64::INFINITY
    });
    model.effort_limits.push(if lim.effort > 0.0 {
        lim.effort
    } else {
        f64::INFINITY
    });
    Ok(idx)
}

/// Inertia of a URDF link in its link frame, validated (positive definite, triangle inequality).
fn link_inertia(link: &urdf_rs::Link, path: &Path) -> Result<Inertia, ModelError> {
    let inl = &link.inertial;
    let i = &inl.inertia;
    let vals = [inl.mass.value, i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if vals.iter().any(|v| !v.is_finite())
        || !finite3(&inl.origin.xyz.0)
        || !finite3(&inl.origin.rpy.0)
    {
        return Err(ModelError::NonFinite {
            path: path.to_path_buf(),
            key: format!("link `{}` inertial", link.name),
        });
    }
    let bad = |reason: String| ModelError::BadInertia {
        path: path.to_path_buf(),
        link: link.name.clone(),
        reason,
    };
    if inl.mass.value < 0.0 {
        return Err(bad(format!("negative mass {}", inl.mass.value)));
    }
    let ic = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let eig = SymmetricEigen::new(ic).eigenvalues;
    let scale = eig.iter().fold(0.0f64, |a, &b| a.max(b.abs())).max(1e-300);
    if eig.iter().any(|&e| e < -1e-9 * scale) {
        return Err(bad(format!(
            "rotational inertia has a negative eigenvalue ({eig:?})"
        )));
    }
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let tol = 1e-9 * scale;
    if a + b < c - tol || a + c < b - tol || b + c < a - tol {
        return Err(bad(format!(
            "principal moments {eig:?} violate the triangle inequality"
        )));
    }
    let frame = pose(&inl.origin);
    Ok(Inertia {
        mass: inl.mass.value,
        com: frame.translation,
        inertia_com: frame.rotation * ic * frame.rotation.transpose(),
    })
}
