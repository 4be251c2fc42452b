//! Spatial algebra (Featherstone, Pinocchio conventions) on fixed-size nalgebra types.
//!
//! A motion vector is (angular ω, linear v) of a body, expressed in some frame at that frame's origin.
//! A force vector is (angular n, linear f), the dual of a motion. `Se3` is a rigid placement
//! `aMb` mapping coordinates in frame b to frame a: `p_a = R p_b + t`.
//! Everything here is stack-allocated.

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// Skew-symmetric matrix `[a]×` with `[a]× b = a × b`.
#[inline]
pub fn skew(a: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0)
}

/// Rigid placement `aMb`: rotation `rotation` (a from b) and translation `translation` \[m\] of b's origin in a.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Se3 {
    pub rotation: Matrix3<f64>,
    pub translation: Vector3<f64>,
}

impl Default for Se3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl Se3 {
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// Placement from URDF `xyz` \[m\] and `rpy` \[rad\] (fixed-axis roll, pitch, yaw: R = Rz(y) Ry(p) Rx(r)).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        let rotation = *Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).matrix();
        Self {
            rotation,
            translation: Vector3::from(xyz),
        }
    }

    /// Pure rotation by `angle` \[rad\] about the unit `axis`.
    #[inline]
    pub fn from_axis_angle(axis: &Unit<Vector3<f64>>, angle: f64) -> Self {
        Self {
            rotation: *Rotation3::from_axis_angle(axis, angle).matrix(),
            translation: Vector3::zeros(),
        }
    }

    /// Composition `aMc = aMb * bMc`.
    #[inline]
    pub fn compose(&self, other: &Se3) -> Se3 {
        Se3 {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    #[inline]
    pub fn inverse(&self) -> Se3 {
        let rt = self.rotation.transpose();
        Se3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Point in b coordinates to a coordinates.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Motion expressed in b to motion expressed in a.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rotation * m.angular;
        Motion {
            angular: w,
            linear: self.rotation * m.linear + self.translation.cross(&w),
        }
    }

    /// Motion expressed in a to motion expressed in b.
    #[inline]
    pub fn act_inv_motion(&self, m: &Motion) -> Motion {
        let rt = self.rotation.transpose();
        Motion {
            angular: rt * m.angular,
            linear: rt * (m.linear - self.translation.cross(&m.angular)),
        }
    }

    /// Force expressed in b to force expressed in a.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rotation * f.linear;
        Force {
            angular: self.rotation * f.angular + self.translation.cross(&lin),
            linear: lin,
        }
    }

    /// Spatial inertia expressed in b to spatial inertia expressed in a.
    #[inline]
    pub fn act_inertia(&self, y: &Inertia) -> Inertia {
        Inertia {
            mass: y.mass,
            com: self.transform_point(&y.com),
            inertia_com: self.rotation * y.inertia_com * self.rotation.transpose(),
        }
    }
}

/// Spatial motion vector (twist or spatial acceleration).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// angular part [rad/s] or [rad/s²]
    pub angular: Vector3<f64>,
    /// linear part [m/s] or [m/s²] of the point at the frame origin
    pub linear: Vector3<f64>,
}

impl Motion {
    pub fn zero() -> Self {
        Self::default()
    }

    pub fn new(angular: Vector3<f64>, linear: Vector3<f64>) -> Self {
        Self { angular, linear }
    }

    /// Motion cross product `self ×ₘ m`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            angular: self.angular.cross(&m.angular),
            linear: self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
        }
    }

    /// Force cross product `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            angular: self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
            linear: self.angular.cross(&f.linear),
        }
    }

    /// Dual pairing `mᵀ f` (power \[W\]).
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.angular.dot(&f.angular) + self.linear.dot(&f.linear)
    }

    #[inline]
    pub fn add(&self, o: &Motion) -> Motion {
        Motion {
            angular: self.angular + o.angular,
            linear: self.linear + o.linear,
        }
    }

    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion {
            angular: self.angular * s,
            linear: self.linear * s,
        }
    }
}

/// Spatial force vector (wrench or momentum).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// moment about the frame origin [N·m]
    pub angular: Vector3<f64>,
    /// force \[N\]
    pub linear: Vector3<f64>,
}

impl Force {
    pub fn zero() -> Self {
        Self::default()
    }

    #[inline]
    pub fn add(&self, o: &Force) -> Force {
        Force {
            angular: self.angular + o.angular,
            linear: self.linear + o.linear,
        }
    }
}

/// Spatial inertia of a rigid body: mass, centre of mass and rotational inertia about the centre of mass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// mass \[kg\]
    pub mass: f64,
    /// centre of mass in the body frame \[m\]
    pub com: Vector3<f64>,
    /// rotational inertia about the centre of mass, body axes [kg·m²]
    pub inertia_com: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// `Y v`: the momentum of the body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let lin = self.mass * (v.linear - self.com.cross(&v.angular));
        Force {
            angular: self.inertia_com * v.angular + self.com.cross(&lin),
            linear: lin,
        }
    }

    /// Sum of two inertias expressed in the same frame (parallel-axis theorem).
    pub fn add(&self, o: &Inertia) -> Inertia {
        let m = self.mass + o.mass;
        if m <= 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: self.inertia_com + o.inertia_com,
            };
        }
        let com = (self.com * self.mass + o.com * o.mass) / m;
        let d = skew(&(self.com - o.com));
        Inertia {
            mass: m,
            com,
            inertia_com: self.inertia_com + o.inertia_com - d * d * (self.mass * o.mass / m),
        }
    }

    /// Rotational inertia about the frame origin [kg·m²].
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = skew(&self.com);
        self.inertia_com - c * c * self.mass
    }
}

/// A spatial inertia about the world origin: mass m, first moment h = m c and rotational inertia I_O about the
/// origin. Inertias of different bodies expressed at the same origin simply add.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct OriginInertia {
    /// mass \[kg\]
    pub mass: f64,
    /// first moment m c [kg·m]
    pub first_moment: Vector3<f64>,
    /// rotational inertia about the origin [kg·m²]
    pub rotational: Matrix3<f64>,
}

impl OriginInertia {
    /// The inertia `y` of a body placed at `x` (body to world), about the world origin:
    /// I_O = R I_c Rᵀ + m (|c|² 1 − c cᵀ) with c the world centre of mass.
    #[inline]
    pub fn from_body(y: &Inertia, x: &Se3) -> Self {
        let c = x.transform_point(&y.com);
        let i_c = x.rotation * y.inertia_com * x.rotation.transpose();
        let m = y.mass;
        let cc = c.dot(&c);
        let mut i_o = i_c;
        for r in 0..3 {
            for k in 0..3 {
                i_o[(r, k)] -= m * c[r] * c[k];
            }
            i_o[(r, r)] += m * cc;
        }
        Self {
            mass: m,
            first_moment: c * m,
            rotational: i_o,
        }
    }

    #[inline]
    pub fn add_assign(&mut self, o: &OriginInertia) {
        self.mass += o.mass;
        self.first_moment += o.first_moment;
        self.rotational += o.rotational;
    }

    /// `Y v` for a twist at the origin: [I_O ω + h × v; m v − h × ω].
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let h = &self.first_moment;
        Force {
            angular: self.rotational * v.angular + h.cross(&v.linear),
            linear: v.linear * self.mass - h.cross(&v.angular),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn act_inverse_roundtrip_and_power_invariance() {
        let x = Se3::from_xyz_rpy([0.1, -0.2, 0.3], [0.4, -0.5, 0.6]);
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-1.0, 0.5, 0.2));
        let f = Force {
            angular: Vector3::new(0.3, -0.1, 0.7),
            linear: Vector3::new(2.0, 1.0, -1.0),
        };
        let back = x.act_inv_motion(&x.act_motion(&m));
        assert_relative_eq!(back.angular, m.angular, epsilon = 1e-12);
        assert_relative_eq!(back.linear, m.linear, epsilon = 1e-12);
        // power is frame independent
        assert_relative_eq!(
            x.act_motion(&m).dot(&x.act_force(&f)),
            m.dot(&f),
            epsilon = 1e-12
        );
        let inv = x.compose(&x.inverse());
        assert_relative_eq!(inv.rotation, Matrix3::identity(), epsilon = 1e-12);
    }

    #[test]
    fn inertia_act_commutes_with_momentum() {
        let y = Inertia {
            mass: 2.0,
            com: Vector3::new(0.1, 0.2, -0.1),
            inertia_com: Matrix3::new(0.3, 0.01, 0.0, 0.01, 0.2, 0.02, 0.0, 0.02, 0.1),
        };
        let x = Se3::from_xyz_rpy([0.5, 0.0, -0.3], [0.1, 0.2, 0.3]);
        let v = Motion::new(Vector3::new(0.2, -1.0, 0.4), Vector3::new(1.0, 0.0, 2.0));
        let lhs = x.act_inertia(&y).mul_motion(&x.act_motion(&v));
        let rhs = x.act_force(&y.mul_motion(&v));
        assert_relative_eq!(lhs.angular, rhs.angular, epsilon = 1e-12);
        assert_relative_eq!(lhs.linear, rhs.linear, epsilon = 1e-12);
        // sum of inertias gives the sum of momenta
        let y2 = x.act_inertia(&y);
        let s = y.add(&y2);
        let ms = s.mul_motion(&v);
        let m1 = y.mul_motion(&v).add(&y2.mul_motion(&v));
        assert_relative_eq!(ms.angular, m1.angular, epsilon = 1e-12);
        assert_relative_eq!(ms.linear, m1.linear, epsilon = 1e-12);
    }
}
