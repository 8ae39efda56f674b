//! The parameters of each primitive, as they travel in [`crate::PrimitiveGoal::params`].
//!
//! One typed struct per primitive, written into the eight `f64` slots by `encode` and read
//! back by `decode`, which checks every value: the controller refuses a goal with a
//! non-finite or out-of-range parameter (`InvalidGoal`) instead of guessing. The planner and
//! any other client build goals with the same structs, so the slot layout is defined once.
//! Lengths are metres, angles radians, torques Nm, speeds per second.

/// A parameter that is missing its meaning: which primitive, which field, what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{primitive} goal: {field} = {value}: {reason}")]
pub struct ParamError {
    /// The primitive whose goal it is.
    pub primitive: &'static str,
    /// The parameter's name.
    pub field: &'static str,
    /// The value received.
    pub value: f64,
    /// What was expected.
    pub reason: &'static str,
}

/// Reads slot `i` of a goal, checking it lies in `[lo, hi]`.
fn read(
    params: &[f64; 8],
    primitive: &'static str,
    field: &'static str,
    i: usize,
    lo: f64,
    hi: f64,
) -> Result<f64, ParamError> {
    let value = params[i];
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(ParamError {
            primitive,
            field,
            value,
            reason: if value.is_finite() {
                "out of range"
            } else {
                "not a finite number"
            },
        })
    }
}

/// `Approach`: go to the hover pose above the target (the coarse bolt pose of the goal:
/// head-top centre, z along the bolt axis, out of the hole), tool axis along the bolt axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachParams {
    /// Height of the socket tip above the head top, m.
    pub hover_m: f64,
    /// Position error at which the pose counts as reached, m.
    pub tolerance_m: f64,
    /// Time to hold the reached pose before reporting success, s: the arm waits there,
    /// still, while the global camera surveys the cover.
    pub dwell_s: f64,
}

impl Default for ApproachParams {
    fn default() -> Self {
        Self {
            hover_m: 0.04,
            tolerance_m: 0.001,
            dwell_s: 0.0,
        }
    }
}

impl ApproachParams {
    /// Into goal slots.
    pub fn encode(&self) -> [f64; 8] {
        [
            self.hover_m,
            self.tolerance_m,
            self.dwell_s,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    }

    /// From goal slots, checked.
    pub fn decode(p: &[f64; 8]) -> Result<Self, ParamError> {
        const P: &str = "approach";
        Ok(Self {
            hover_m: read(p, P, "hover_m", 0, 0.005, 0.5)?,
            tolerance_m: read(p, P, "tolerance_m", 1, 1e-5, 0.01)?,
            dwell_s: read(p, P, "dwell_s", 2, 0.0, 60.0)?,
        })
    }
}

/// `Mate`: centre the tool axis on the bolt head seen by the wrist camera, closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MateParams {
    /// Height of the socket tip above the head top while mating, m.
    pub hover_m: f64,
    /// Lateral residual below which the tool counts as aligned, m (below the engagement
    /// tolerance of the socket, clearance + compliance).
    pub tolerance_m: f64,
    /// Corrections tried before giving up.
    pub max_corrections: f64,
}

impl Default for MateParams {
    fn default() -> Self {
        Self {
            hover_m: 0.04,
            tolerance_m: 0.0008,
            max_corrections: 6.0,
        }
    }
}

impl MateParams {
    /// Into goal slots.
    pub fn encode(&self) -> [f64; 8] {
        [
            self.hover_m,
            self.tolerance_m,
            self.max_corrections,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    }

    /// From goal slots, checked.
    pub fn decode(p: &[f64; 8]) -> Result<Self, ParamError> {
        const P: &str = "mate";
        Ok(Self {
            hover_m: read(p, P, "hover_m", 0, 0.005, 0.5)?,
            tolerance_m: read(p, P, "tolerance_m", 1, 1e-5, 0.01)?,
            max_corrections: read(p, P, "max_corrections", 2, 1.0, 50.0)?.floor(),
        })
    }
}

/// `Push`: sweep obstacles out of the clearance zone around the bolt axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PushParams {
    /// Radius of the zone around the bolt axis that must be free, m.
    pub clearance_radius_m: f64,
    /// Height of the socket tip above the head top before and after sweeping, m.
    pub hover_m: f64,
    /// Sweeps tried before giving up.
    pub max_sweeps: f64,
    /// Outer radius of the socket that does the pushing, m.
    pub tool_radius_m: f64,
}

impl Default for PushParams {
    fn default() -> Self {
        Self {
            clearance_radius_m: 0.02,
            hover_m: 0.04,
            max_sweeps: 3.0,
            tool_radius_m: 0.012,
        }
    }
}

impl PushParams {
    /// Into goal slots.
    pub fn encode(&self) -> [f64; 8] {
        [
            self.clearance_radius_m,
            self.hover_m,
            self.max_sweeps,
            self.tool_radius_m,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    }

    /// From goal slots, checked.
    pub fn decode(p: &[f64; 8]) -> Result<Self, ParamError> {
        const P: &str = "push";
        Ok(Self {
            clearance_radius_m: read(p, P, "clearance_radius_m", 0, 0.005, 0.2)?,
            hover_m: read(p, P, "hover_m", 1, 0.005, 0.5)?,
            max_sweeps: read(p, P, "max_sweeps", 2, 1.0, 20.0)?.floor(),
            tool_radius_m: read(p, P, "tool_radius_m", 3, 0.001, 0.1)?,
        })
    }
}

/// `Insert`: descend along the tool axis under force control, turn slowly clockwise until
/// the socket drops over the head, stop when the seating torque is felt.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsertParams {
    /// Spindle speed while searching for the hex flats, rad/s (clockwise).
    pub search_speed_rad_s: f64,
    /// Spindle torque at which the socket counts as seated, Nm (the safety layer caps the
    /// spindle at 5 Nm during Insert whatever this says).
    pub seat_torque_nm: f64,
    /// Force pressing the socket onto the head, N.
    pub press_force_n: f64,
    /// Depth of the socket's hex pocket: how far the tip goes below the head top when
    /// seated, m.
    pub pocket_depth_m: f64,
    /// Allowed shortfall of the seated depth, m.
    pub depth_tolerance_m: f64,
    /// Spindle revolutions on the head without dropping before giving up.
    pub max_search_revolutions: f64,
}

impl Default for InsertParams {
    fn default() -> Self {
        Self {
            search_speed_rad_s: 3.0,
            seat_torque_nm: 4.8,
            press_force_n: 8.0,
            pocket_depth_m: 0.004,
            depth_tolerance_m: 0.001,
            max_search_revolutions: 2.0,
        }
    }
}

impl InsertParams {
    /// Into goal slots.
    pub fn encode(&self) -> [f64; 8] {
        [
            self.search_speed_rad_s,
            self.seat_torque_nm,
            self.press_force_n,
            self.pocket_depth_m,
            self.depth_tolerance_m,
            self.max_search_revolutions,
            0.0,
            0.0,
        ]
    }

    /// From goal slots, checked.
    pub fn decode(p: &[f64; 8]) -> Result<Self, ParamError> {
        const P: &str = "insert";
        Ok(Self {
            search_speed_rad_s: read(p, P, "search_speed_rad_s", 0, 0.1, 20.0)?,
            seat_torque_nm: read(p, P, "seat_torque_nm", 1, 0.5, 5.0)?,
            press_force_n: read(p, P, "press_force_n", 2, 1.0, 30.0)?,
            pocket_depth_m: read(p, P, "pocket_depth_m", 3, 0.0005, 0.02)?,
            depth_tolerance_m: read(p, P, "depth_tolerance_m", 4, 1e-4, 0.005)?,
            max_search_revolutions: read(p, P, "max_search_revolutions", 5, 0.2, 20.0)?,
        })
    }
}

/// `Disassemble`: turn counter-clockwise and feed away by the pitch per revolution until the
/// thread is out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisassembleParams {
    /// Thread pitch, m per revolution.
    pub pitch_m: f64,
    /// Engaged thread length: the travel at which the bolt is out, m.
    pub thread_length_m: f64,
    /// Spindle speed, revolutions per second (counter-clockwise).
    pub speed_rev_s: f64,
    /// Feed per revolution as a multiple of the pitch: 1 is pitch-matched; anything else is
    /// a deliberate mismatch (calibration and fault-injection experiments).
    pub feed_ratio: f64,
    /// The tool's largest torque, Nm: a bolt that does not turn at it is seized.
    pub tool_max_torque_nm: f64,
    /// Spindle torque below which the socket turns nothing, Nm (below the running torque of
    /// a loose bolt): felt before the travel is done, it is a cam-out.
    pub free_torque_nm: f64,
    /// Height the tool lifts the socket off the loose bolt at the end, m.
    pub retract_m: f64,
}

impl Default for DisassembleParams {
    fn default() -> Self {
        Self {
            pitch_m: 1.25e-3,
            thread_length_m: 0.010,
            speed_rev_s: 2.0,
            feed_ratio: 1.0,
            tool_max_torque_nm: 30.0,
            free_torque_nm: 0.15,
            retract_m: 0.03,
        }
    }
}

impl DisassembleParams {
    /// Into goal slots.
    pub fn encode(&self) -> [f64; 8] {
        [
            self.pitch_m,
            self.thread_length_m,
            self.speed_rev_s,
            self.feed_ratio,
            self.tool_max_torque_nm,
            self.free_torque_nm,
            self.retract_m,
            0.0,
        ]
    }

    /// From goal slots, checked.
    pub fn decode(p: &[f64; 8]) -> Result<Self, ParamError> {
        const P: &str = "disassemble";
        Ok(Self {
            pitch_m: read(p, P, "pitch_m", 0, 1e-4, 0.01)?,
            thread_length_m: read(p, P, "thread_length_m", 1, 5e-4, 0.1)?,
            speed_rev_s: read(p, P, "speed_rev_s", 2, 0.05, 10.0)?,
            feed_ratio: read(p, P, "feed_ratio", 3, 0.0, 3.0)?,
            tool_max_torque_nm: read(p, P, "tool_max_torque_nm", 4, 1.0, 500.0)?,
            free_torque_nm: read(p, P, "free_torque_nm", 5, 0.0, 5.0)?,
            retract_m: read(p, P, "retract_m", 6, 0.0, 0.3)?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_through_the_slots() {
        assert_eq!(
            ApproachParams::decode(&ApproachParams::default().encode()),
            Ok(ApproachParams::default())
        );
        assert_eq!(
            MateParams::decode(&MateParams::default().encode()),
            Ok(MateParams::default())
        );
        assert_eq!(
            PushParams::decode(&PushParams::default().encode()),
            Ok(PushParams::default())
        );
        assert_eq!(
            InsertParams::decode(&InsertParams::default().encode()),
            Ok(InsertParams::default())
        );
        assert_eq!(
            DisassembleParams::decode(&DisassembleParams::default().encode()),
            Ok(DisassembleParams::default())
        );
    }

    #[test]
    fn a_bad_slot_is_named() {
        let mut p = InsertParams::default().encode();
        p[1] = 9.0;
        let e = InsertParams::decode(&p).unwrap_err();
        assert_eq!(e.field, "seat_torque_nm");
        assert_eq!(
            e.to_string(),
            "insert goal: seat_torque_nm = 9: out of range"
        );
        p[1] = f64::NAN;
        let e = InsertParams::decode(&p).unwrap_err();
        assert_eq!(e.reason, "not a finite number");
        // All zeros is not a valid goal: nothing defaults silently.
        assert!(DisassembleParams::decode(&[0.0; 8]).is_err());
    }
}
