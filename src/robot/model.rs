//! The constant robot `Model` (Pinocchio pattern): kinematic tree, inertias, limits and frames.
//! Per-run mutable state lives in [`crate::robot::data::Data`].

use crate::robot::spatial::{Inertia, Se3};
use nalgebra::{Unit, Vector3};

/// A named frame rigidly attached to a body (or to the fixed base).
#[derive(Clone, Debug)]
pub struct Frame {
    pub name: String,
    /// index of the joint (= moving body) the frame is attached to; `None` for the fixed base
    pub parent: Option<usize>,
    /// placement of the frame in the parent body's frame
    pub placement: Se3,
}

/// How a joint moves its body: about its axis or along it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// rotation about the axis, q \[rad\] (URDF `revolute` and `continuous`)
    Revolute,
    /// translation along the axis, q \[m\] (URDF `prismatic`)
    Prismatic,
}

/// Constant description of a fixed-base kinematic tree of one-DOF joints (revolute or prismatic).
///
/// Body `i` is the link moved by joint `i`; its frame is the joint frame, and links attached to it through
/// fixed joints are lumped into its inertia. Joints are ordered so that `parents[i] < i`.
#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    /// number of degrees of freedom
    pub nv: usize,
    pub joint_names: Vec<String>,
    /// parent body of each joint (`None`: the fixed base)
    pub parents: Vec<Option<usize>>,
    /// placement of joint frame `i` in the frame of its parent body at q = 0
    pub joint_placements: Vec<Se3>,
    /// unit axis of each joint in its own frame (of rotation or of translation, see `kinds`)
    pub axes: Vec<Unit<Vector3<f64>>>,
    /// whether each joint turns about its axis or slides along it
    pub kinds: Vec<JointKind>,
    /// spatial inertia of each body in its joint frame
    pub inertias: Vec<Inertia>,
    /// reflected rotor inertia added to diag M [kg·m²]; zero unless set (a documented modelling choice)
    pub armature: Vec<f64>,
    /// lower position limit \[rad\] or \[m\] (−∞ for continuous joints)
    pub lower_limits: Vec<f64>,
    /// upper position limit \[rad\] or \[m\] (+∞ for continuous joints)
    pub upper_limits: Vec<f64>,
    /// velocity limit [rad/s] or [m/s]
    pub velocity_limits: Vec<f64>,
    /// effort limit: torque [N·m] or force \[N\]
    pub effort_limits: Vec<f64>,
    /// gravitational acceleration in the base frame [m/s²]
    pub gravity: Vector3<f64>,
    /// named frames: every URDF link (by link name) plus anything added later
    pub frames: Vec<Frame>,
    /// `support[i]`: the joints from the root to `i` inclusive, ascending
    pub support: Vec<Vec<usize>>,
    /// movable URDF joints held still (locked by the caller, by a built-in default or by the chain selection)
    pub held: Vec<crate::robot::select::HeldJoint>,
}

impl Model {
    /// The motion subspace S_i of joint `i` in its own frame: the body twist per unit q̇_i.
    #[inline]
    pub fn subspace(&self, i: usize) -> crate::robot::spatial::Motion {
        let a = self.axes[i].into_inner();
        match self.kinds[i] {
            JointKind::Revolute => crate::robot::spatial::Motion::new(a, Vector3::zeros()),
            JointKind::Prismatic => crate::robot::spatial::Motion::new(Vector3::zeros(), a),
        }
    }

    /// Index of the frame named `name`.
    pub fn frame_id(&self, name: &str) -> Option<usize> {
        self.frames.iter().position(|f| f.name == name)
    }

    /// Comma-separated list of frame names (for error messages).
    pub fn frame_names(&self) -> String {
        self.frames
            .iter()
            .map(|f| f.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Whether joint `k` moves body `i` (k is `i` or one of its ancestors).
    #[inline]
    pub fn supports(&self, k: usize, i: usize) -> bool {
        self.support[i].binary_search(&k).is_ok()
    }

    /// Total moving mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.inertias.iter().map(|y| y.mass).sum()
    }

    /// Recompute `support` from `parents` (call after editing the tree by hand).
    pub fn rebuild_support(&mut self) {
        let mut support: Vec<Vec<usize>> = Vec::with_capacity(self.nv);
        for i in 0..self.nv {
            let mut s = match self.parents[i] {
                Some(p) => support[p].clone(),
                None => Vec::new(),
            };
            s.push(i);
            support.push(s);
        }
        self.support = support;
    }
}
