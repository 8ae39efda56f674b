//! Rigid-body mass properties and how they combine.
//!
//! Folding a fixed joint merges two links into one rigid body. Each URDF `<inertial>` gives a
//! mass, a centre-of-mass pose in the link frame and an inertia tensor about the centre of mass
//! in the axes of that pose. To add it to a body we express it in the body frame (rotate the
//! tensor, `R I R^T`, and move the centre of mass), then combine about the joint centre of mass
//! with the parallel-axis theorem.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};

/// Mass, centre of mass and rotational inertia of a rigid body, in the body's own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidInertia {
    /// Mass in kg (zero for a massless frame).
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in body-frame axes, kg m^2.
    pub inertia_com: Matrix3<f64>,
}

impl RigidInertia {
    /// A body with no mass.
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// A body of `mass` at `com` with `inertia_com` about it, all in body-frame axes.
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia_com,
        }
    }

    /// The same body expressed in another frame: `pose` maps this body's frame into the new
    /// one (new_from_old).
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        let r = pose.rotation.to_rotation_matrix();
        let r = r.matrix();
        Self {
            mass: self.mass,
            com: pose.transform_point(&Point3::from(self.com)).coords,
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }

    /// The rigid union of two bodies expressed in the same frame.
    pub fn combined(&self, other: &Self) -> Self {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Self::zero();
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let inertia_com = self.inertia_com
            + parallel_axis(self.mass, &(self.com - com))
            + other.inertia_com
            + parallel_axis(other.mass, &(other.com - com));
        Self {
            mass,
            com,
            inertia_com,
        }
    }

    /// Inertia tensor about the frame origin (not the centre of mass).
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        self.inertia_com + parallel_axis(self.mass, &self.com)
    }
}

/// `m (|d|^2 E - d d^T)`: what moving the reference point by `d` away from the centre of mass
/// adds to an inertia tensor.
pub fn parallel_axis(mass: f64, d: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * mass
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// Two halves of a solid cylinder (radius r, length L along z) make the whole cylinder.
    #[test]
    fn two_half_cylinders_make_a_cylinder() {
        let (m, r, l) = (2.0, 0.05, 0.3);
        let half = |zc: f64| {
            let mh = m / 2.0;
            let lh = l / 2.0;
            let a = mh * (3.0 * r * r + lh * lh) / 12.0;
            let c = mh * r * r / 2.0;
            RigidInertia::new(
                mh,
                Vector3::new(0.0, 0.0, zc),
                Matrix3::from_diagonal(&Vector3::new(a, a, c)),
            )
        };
        let whole = half(l / 4.0).combined(&half(-l / 4.0));
        let a = m * (3.0 * r * r + l * l) / 12.0;
        let c = m * r * r / 2.0;
        assert!((whole.mass - m).abs() < 1e-15);
        assert!(whole.com.norm() < 1e-15);
        let expected = Matrix3::from_diagonal(&Vector3::new(a, a, c));
        assert!((whole.inertia_com - expected).norm() < 1e-15);
    }

    /// Rotating a body's frame rotates the tensor and moves the centre of mass.
    #[test]
    fn transform_rotates_tensor() {
        let body = RigidInertia::new(
            1.5,
            Vector3::new(0.1, 0.0, 0.0),
            Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0)),
        );
        let pose = Isometry3::from_parts(
            Translation3::new(0.0, 0.0, 1.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
        );
        let t = body.transformed(&pose);
        assert!((t.com - Vector3::new(0.0, 0.1, 1.0)).norm() < 1e-15);
        let expected = Matrix3::from_diagonal(&Vector3::new(2.0, 1.0, 3.0));
        assert!((t.inertia_com - expected).norm() < 1e-14);
    }
}
