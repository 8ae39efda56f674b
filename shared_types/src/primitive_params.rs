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

/// How far the tool may run ahead of the head while it unscrews, m: its travel away from the
/// head beyond the goal's pitch times the spindle's turns (lifting the socket off the head).
/// The controller checks it below the primitive and stops the spindle outside it
/// (`PrimitiveOutcome::FeedMismatch`); [`FEED_BEHIND_TOLERANCE_M`] is the other side.
///
/// Geometry does not bind either side: a hex socket on an M8 head (5.3 mm high) engages the
/// 4 mm of its pocket and loses it only millimetres off. What holds a turning head axially is
/// the slip-fit socket's float, which lets go at 15 N, 0.75 mm of travel (the tool file's
/// cam-out force over its 20 kN/m axial stiffness), and Insert leaves it pressed on the head
/// with 8 N. Hence two sides. Ahead, a pull must undo the press and then pull the 15 N: a feed
/// 20 % too fast cams the socket out 1.08 mm ahead (measured in the simulator). A
/// pitch-matched unscrew runs up to 0.31 mm ahead while the bolt breaks loose, the spindle not
/// yet turning, as the press relaxes onto the feed's axial stiffness, and 0.01 mm ahead by the
/// end of the thread (measured on the 14 bolts of the pack and every shipped arm). 0.6 mm is
/// twice that offset and under the pull-off; one tolerance for both sides would have had
/// 0.05 mm to spare on either.
pub const FEED_AHEAD_TOLERANCE_M: f64 = 0.6e-3;

/// How far the tool may fall behind the head while it unscrews, m: travel short of the
/// goal's pitch times the turns. Behind, the feed pushes a float already pressed with 8 N
/// towards its 15 N: a feed 20 % too slow cams the socket out 0.42 mm behind, an M8 x 1 bolt
/// unscrewed as M8 x 1.25 at 0.39 mm (measured in the simulator), while a pitch-matched
/// unscrew is never more than 0.034 mm behind. 0.25 mm stops the spindle at least 0.14 mm
/// short of a cam-out, at seven times the largest pitch-matched lag.
pub const FEED_BEHIND_TOLERANCE_M: f64 = 0.25e-3;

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
    /// Feed per revolution as a multiple of the pitch: 1 is pitch-matched; anything else is a
    /// deliberate mismatch for calibration, bounded by what the thread allows. A ratio whose
    /// mismatch over the thread length exceeds the feed tolerance cannot be unscrewed without
    /// the controller stopping it, so `|feed_ratio - 1| * thread_length_m` may be at most
    /// [`FEED_MISMATCH_MAX_M`], half the smaller tolerance (1.25 % over the default 10 mm): the
    /// mismatch grows with the turns while the tool's own compliance offset (up to 0.31 mm
    /// ahead at break-loose) decays with them, so the two never add up to a tolerance. A
    /// mismatch the controller must stop comes from the world (a bolt of another pitch) or a
    /// wrong primitive, not a goal.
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
            feed_ratio: read_feed_ratio(p, P)?,
            tool_max_torque_nm: read(p, P, "tool_max_torque_nm", 4, 1.0, 500.0)?,
            free_torque_nm: read(p, P, "free_torque_nm", 5, 0.0, 5.0)?,
            retract_m: read(p, P, "retract_m", 6, 0.0, 0.3)?,
        })
    }
}

/// The largest feed mismatch a goal may ask for over its whole thread, m: half the smaller of
/// the feed tolerances, [`FEED_BEHIND_TOLERANCE_M`].
pub const FEED_MISMATCH_MAX_M: f64 = 0.5 * FEED_BEHIND_TOLERANCE_M;

/// Slot 3, the feed ratio, within what the thread of slot 1 allows: a mismatch of at most
/// [`FEED_MISMATCH_MAX_M`] over the thread's length.
fn read_feed_ratio(p: &[f64; 8], primitive: &'static str) -> Result<f64, ParamError> {
    let thread = read(p, primitive, "thread_length_m", 1, 5e-4, 0.1)?;
    let off = FEED_MISMATCH_MAX_M / thread;
    read(p, primitive, "feed_ratio", 3, 1.0 - off, 1.0 + off).map_err(|e| ParamError {
        reason: if e.value.is_finite() {
            "mismatch over the thread length beyond what the feed tolerance allows"
        } else {
            e.reason
        },
        ..e
    })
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

    #[test]
    fn a_feed_ratio_the_thread_cannot_take_pitch_matched_is_refused() {
        let goal = |feed_ratio: f64, thread_length_m: f64| {
            DisassembleParams {
                feed_ratio,
                thread_length_m,
                ..DisassembleParams::default()
            }
            .encode()
        };
        // Over 10 mm of thread, half the 0.25 mm tolerance is a ratio off by 1.25 %.
        assert!(DisassembleParams::decode(&goal(1.012, 0.010)).is_ok());
        assert!(DisassembleParams::decode(&goal(0.988, 0.010)).is_ok());
        for ratio in [1.2, 0.8, 1.013, 0.987, 0.0, 3.0] {
            let e = DisassembleParams::decode(&goal(ratio, 0.010)).unwrap_err();
            assert_eq!(e.field, "feed_ratio", "{ratio}");
            assert_eq!(
                e.reason, "mismatch over the thread length beyond what the feed tolerance allows",
                "{ratio}"
            );
        }
        // A short thread allows more: 20 % over 0.5 mm is 0.1 mm.
        assert!(DisassembleParams::decode(&goal(1.2, 0.0005)).is_ok());
        assert_eq!(
            DisassembleParams::decode(&goal(f64::NAN, 0.010))
                .unwrap_err()
                .reason,
            "not a finite number"
        );
    }
}
