//! The JSON that `model --urdf FILE --q ...` prints, and parsing of its joint lists.
//!
//! Matrices are lists of rows: `rotation` is 3 rows of 3 (row-major), `jacobian` 6 rows of 7
//! (linear rows first), `mass_matrix` 7 rows of 7. `tests/pinocchio_check.py` prints the same
//! shape, so the two can be compared field by field.

use serde::{Deserialize, Serialize};

use crate::{DOF, JointVector, RobotModel};

/// Kinematics and dynamics of the tip for one joint position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelReport {
    /// The URDF root link (the base frame).
    pub base: String,
    /// The tip link.
    pub tip: String,
    /// The joint positions used.
    pub q: [f64; DOF],
    /// Tip origin in the base frame, m.
    pub position: [f64; 3],
    /// Tip orientation in the base frame: 3 rows of 3 (row-major); columns are the tip axes.
    pub rotation: [[f64; 3]; 3],
    /// Geometric Jacobian at the tip origin, base axes: 6 rows of 7, linear rows first.
    pub jacobian: [[f64; DOF]; 6],
    /// Gravity torques g(q), Nm.
    pub gravity: [f64; DOF],
    /// RNEA torques M qdd + C qd + g, when velocities or accelerations were given, Nm.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inverse_dynamics: Option<[f64; DOF]>,
    /// Joint-space mass matrix M(q), 7 rows of 7, when velocities or accelerations were given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_matrix: Option<[[f64; DOF]; DOF]>,
}

impl ModelReport {
    /// Evaluates `model` at `q`; with `Some((qd, qdd))` also RNEA and the mass matrix.
    pub fn evaluate(
        model: &RobotModel,
        q: &JointVector,
        motion: Option<(&JointVector, &JointVector)>,
    ) -> Self {
        let poses = model.link_poses(q);
        let jac = model.jacobian(&poses);
        let rot = poses.tip.rotation.to_rotation_matrix();
        let t = poses.tip.translation.vector;
        let (inverse_dynamics, mass_matrix) = match motion {
            Some((qd, qdd)) => {
                let tau = model.inverse_dynamics(&poses, qd, qdd);
                let m = model.mass_matrix(&poses);
                (
                    Some(tau.into()),
                    Some(std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))),
                )
            }
            None => (None, None),
        };
        Self {
            base: model.base_link().to_string(),
            tip: model.tip_link().to_string(),
            q: (*q).into(),
            position: [t.x, t.y, t.z],
            rotation: std::array::from_fn(|r| std::array::from_fn(|c| rot[(r, c)])),
            jacobian: std::array::from_fn(|r| std::array::from_fn(|c| jac[(r, c)])),
            gravity: model.gravity_torques(&poses).into(),
            inverse_dynamics,
            mass_matrix,
        }
    }
}

/// Why a comma-separated joint list was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JointListError {
    /// Not exactly seven values.
    #[error("{field}: expected {DOF} comma-separated values, got {found}")]
    WrongCount {
        /// The option or field name, e.g. `--q`.
        field: String,
        /// How many values were given.
        found: usize,
    },
    /// A value is not a number.
    #[error("{field}: value {index} (`{text}`) is not a number")]
    NotANumber {
        /// The option or field name.
        field: String,
        /// 1-based position in the list.
        index: usize,
        /// The offending text.
        text: String,
    },
    /// A value is NaN or infinite.
    #[error("{field}: value {index} ({value}) is not finite")]
    NotFinite {
        /// The option or field name.
        field: String,
        /// 1-based position in the list.
        index: usize,
        /// The value.
        value: f64,
    },
}

/// Parses `"q1,q2,...,q7"` (spaces allowed) into a joint vector; `field` names the option in
/// errors.
///
/// # Errors
/// [`JointListError`] when there are not exactly seven values or one is not a finite number.
pub fn parse_joint_list(field: &str, text: &str) -> Result<JointVector, JointListError> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != DOF {
        return Err(JointListError::WrongCount {
            field: field.to_string(),
            found: if text.trim().is_empty() {
                0
            } else {
                parts.len()
            },
        });
    }
    let mut q = JointVector::zeros();
    for (i, part) in parts.iter().enumerate() {
        let value: f64 = part.parse().map_err(|_| JointListError::NotANumber {
            field: field.to_string(),
            index: i + 1,
            text: part.to_string(),
        })?;
        if !value.is_finite() {
            return Err(JointListError::NotFinite {
                field: field.to_string(),
                index: i + 1,
                value,
            });
        }
        q[i] = value;
    }
    Ok(q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_seven_values() {
        let q = parse_joint_list("--q", "0, -1.5,2,3e-1,0,0,-0").unwrap();
        assert_eq!(q[1], -1.5);
        assert_eq!(q[3], 0.3);
    }

    #[test]
    fn refuses_bad_lists() {
        assert!(matches!(
            parse_joint_list("--q", "1,2,3"),
            Err(JointListError::WrongCount { found: 3, .. })
        ));
        assert!(matches!(
            parse_joint_list("--q", ""),
            Err(JointListError::WrongCount { found: 0, .. })
        ));
        assert!(matches!(
            parse_joint_list("--q", "1,2,x,4,5,6,7"),
            Err(JointListError::NotANumber { index: 3, .. })
        ));
        assert!(matches!(
            parse_joint_list("--q", "1,2,3,4,5,6,NaN"),
            Err(JointListError::NotFinite { index: 7, .. })
        ));
    }
}
