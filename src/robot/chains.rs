//! Generated URDFs of planar n-R chains, the scaling robots of the benches (`planar64_terms`) and of the Pinocchio
//! comparison (`scripts/compare_pinocchio.sh`): links of length 2/n m (the chain is 2 m long whatever n), a
//! point mass of 2/n kg at each link centre with a small rotational inertia, joints about z, gravity along −y,
//! and an `ee` frame at the tip.

/// The URDF text of the planar chain with `n` ≥ 1 joints.
pub fn planar_chain_urdf(n: usize) -> String {
    assert!(n >= 1, "a chain has at least one joint");
    let length = 2.0 / n as f64;
    let mass = 2.0 / n as f64;
    let inertia = 1e-3 * mass * length * length;
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"planar{n}\">\n  <gravity xyz=\"0 -9.81 0\"/>\n  <link name=\"base\"/>\n"
    );
    for i in 1..=n {
        s += &format!(
            "  <link name=\"link{i}\"><inertial><origin xyz=\"{c} 0 0\"/><mass value=\"{mass}\"/><inertia ixx=\"{inertia}\" ixy=\"0\" ixz=\"0\" iyy=\"{inertia}\" iyz=\"0\" izz=\"{inertia}\"/></inertial></link>\n",
            c = length / 2.0
        );
    }
    s += "  <link name=\"ee\"/>\n";
    for i in 1..=n {
        let parent = if i == 1 {
            "base".to_string()
        } else {
            format!("link{}", i - 1)
        };
        let x = if i == 1 { 0.0 } else { length };
        s += &format!(
            "  <joint name=\"joint{i}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"link{i}\"/><origin xyz=\"{x} 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-3.1\" upper=\"3.1\" effort=\"50\" velocity=\"3.0\"/></joint>\n"
        );
    }
    s += &format!(
        "  <joint name=\"ee_fixed\" type=\"fixed\"><parent link=\"link{n}\"/><child link=\"ee\"/><origin xyz=\"{length} 0 0\"/></joint>\n</robot>\n"
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_generated_chain_loads_with_its_joints_and_tip_frame() {
        for n in [1, 4, 64] {
            let text = planar_chain_urdf(n);
            let m = crate::robot::urdf::load_urdf_str(&text, std::path::Path::new("planar.urdf"))
                .unwrap();
            assert_eq!(m.nv, n);
            let ee = m.frame_id("ee").unwrap();
            // straight along x at q = 0: the tip is 2 m out
            let mut d = crate::robot::data::Data::new(&m);
            let q = nalgebra::DVector::zeros(n);
            crate::robot::algorithms::forward_kinematics(&m, &mut d, &q);
            let p = crate::robot::algorithms::frame_placement(&m, &d, ee).translation;
            assert!((p.x - 2.0).abs() < 1e-12 && p.y.abs() < 1e-12, "{p:?}");
        }
    }
}
