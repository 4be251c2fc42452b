//! URDF loading: structure of the shipped robots and clear errors for bad files.

mod common;
use std::path::Path;
use tsbench::error::ModelError;
use tsbench::robot::urdf::{load_robot, load_urdf_str};

#[test]
fn shipped_robots_have_the_spec_structure() {
    let lwr = load_robot("lwr4").unwrap();
    assert_eq!(lwr.nv, 7);
    let axes: Vec<[f64; 3]> = lwr.axes.iter().map(|a| [a.x, a.y, a.z]).collect();
    assert_eq!(
        axes,
        vec![
            [0., 0., 1.],
            [0., -1., 0.],
            [0., 0., 1.],
            [0., 1., 0.],
            [0., 0., 1.],
            [0., -1., 0.],
            [0., 0., 1.]
        ]
    );
    let ee = lwr.frame_id("ee").unwrap();
    assert_eq!(lwr.frames[ee].parent, Some(6));
    assert!((lwr.upper_limits[1] - 120f64.to_radians()).abs() < 1e-12);
    assert!((lwr.velocity_limits[4] - 204f64.to_radians()).abs() < 1e-12);
    assert_eq!(
        lwr.effort_limits,
        vec![176., 176., 100., 100., 100., 38., 38.]
    );
    assert_eq!(lwr.gravity, nalgebra::Vector3::new(0.0, 0.0, -9.81));
    let r4 = load_robot("planar4r").unwrap();
    assert_eq!(r4.nv, 4);
    assert_eq!(r4.gravity, nalgebra::Vector3::new(0.0, -9.81, 0.0));
    assert!((r4.total_mass() - 2.0).abs() < 1e-12);
    // fixed joints lump their child link into the moving parent
    let tree = common::fixture_robot("skewed_tree.urdf");
    assert_eq!(tree.nv, 5);
    assert_eq!(tree.parents, vec![None, Some(0), Some(1), Some(2), Some(0)]);
    assert!((tree.inertias[1].mass - 1.9).abs() < 1e-12);
    assert!(
        tree.lower_limits[2].is_infinite(),
        "continuous joint has no position limit"
    );
}

fn err(text: &str) -> String {
    load_urdf_str(text, Path::new("bad.urdf"))
        .unwrap_err()
        .to_string()
}

const LINK: &str = r#"<link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>"#;

#[test]
fn bad_files_give_clear_errors() {
    let e = err("<robot name='x'><link name='base'/>");
    assert!(e.starts_with("bad.urdf: cannot read URDF"), "{e}");
    let prismatic = format!(
        r#"<robot name="x"><link name="base"/>{LINK}<joint name="slide" type="prismatic"><parent link="base"/><child link="a"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint></robot>"#
    );
    let e = err(&prismatic.replace("prismatic", "planar"));
    assert!(
        e.contains("joint `slide` has type `planar`")
            && e.contains("revolute, continuous, prismatic, fixed")
            && e.contains("locked_joints"),
        "{e}"
    );
    let prismatic_bad_limits =
        prismatic.replace(r#"lower="0" upper="1""#, r#"lower="1" upper="0""#);
    assert!(err(&prismatic_bad_limits).contains("allowed: finite lower ≤ upper"));
    let zero_axis = prismatic
        .replace("prismatic", "revolute")
        .replace("1 0 0", "0 0 0");
    assert!(err(&zero_axis).contains("zero or non-finite axis"));
    let bad_inertia = prismatic
        .replace("prismatic", "revolute")
        .replace(r#"ixx="0.1""#, r#"ixx="0.5""#);
    let e = err(&bad_inertia);
    assert!(
        e.contains("link `a` has a non-physical inertia") && e.contains("triangle"),
        "{e}"
    );
    let unknown_link = prismatic
        .replace("prismatic", "revolute")
        .replace(r#"child link="a""#, r#"child link="zz""#);
    assert!(err(&unknown_link).contains("unknown link `zz`"));
    let bad_gravity = prismatic.replace("prismatic", "revolute").replace(
        "<link name=\"base\"/>",
        "<gravity xyz=\"0 0\"/><link name=\"base\"/>",
    );
    assert!(err(&bad_gravity).contains("<gravity> needs xyz"));
    let no_dof = r#"<robot name="x"><link name="base"/></robot>"#;
    assert!(err(no_dof).contains("no degrees of freedom"));
}

#[test]
fn unknown_robot_lists_the_known_ones() {
    match load_robot("nosuchbot") {
        Err(ModelError::UnknownRobot { known, .. }) => {
            assert!(known.contains("lwr4") && known.contains("planar4r"))
        }
        other => panic!("{other:?}"),
    }
    let e = load_robot("/nonexistent/robot.urdf")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("/nonexistent/robot.urdf: cannot read URDF"),
        "{e}"
    );
}

/// A revolute joint and a prismatic finger that mimics it.
const GRIPPER: &str = r#"<robot name="g"><link name="base"/>
<link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
<link name="b"><inertial><mass value="0.5"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
<joint name="finger" type="prismatic"><parent link="a"/><child link="b"/><origin xyz="0.1 0 0"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.2"/><mimic joint="j1" multiplier="0.01"/></joint>
</robot>"#;

#[test]
fn locked_joints_become_fixed_and_mimic_joints_are_refused() {
    use tsbench::robot::urdf::{load_urdf_str_locked, Locked};
    let e = err(GRIPPER);
    assert!(
        e.contains("joint `finger` mimics `j1`")
            && e.contains("locked_joints = { finger = <value> }"),
        "{e}"
    );
    let locked = |name: &str, v: f64| Locked::from([(name.to_string(), v)]);
    let m = load_urdf_str_locked(GRIPPER, Path::new("g.urdf"), &locked("finger", 0.02)).unwrap();
    assert_eq!(
        (m.nv, m.joint_names.as_slice()),
        (1, &["j1".to_string()][..])
    );
    assert!(
        (m.total_mass() - 1.5).abs() < 1e-15,
        "the finger's mass is lumped into link a"
    );
    let b = m.frame_id("b").unwrap();
    let placement = m.frames[b].placement.translation;
    assert!(
        (placement - nalgebra::Vector3::new(0.1, 0.02, 0.0)).norm() < 1e-15,
        "{placement}"
    );
    let e = load_urdf_str_locked(GRIPPER, Path::new("g.urdf"), &locked("fingr", 0.0))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no joint `fingr`: allowed: j1, finger"), "{e}");
    let e = load_urdf_str_locked(GRIPPER, Path::new("g.urdf"), &locked("finger", 0.5))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`finger` = 0.5: allowed: a finite value within [0, 0.04]"),
        "{e}"
    );
}
