//! A bolt with a screw model, and the analytic socket-bolt interaction.
//!
//! The bolt is kinematic: its pose follows its own state (phase, angle, rise), not contact
//! forces. That keeps a 1 mm-scale, 1 kHz screw exact and stable where a contact-driven thread
//! would need sub-millimetre contact geometry at a tiny time step. The socket-bolt contact is
//! computed from the socket frame too, because a hex pocket is not a convex collider:
//!
//! - Engagement: the socket drops over the head only when the lateral offset of the axes is
//!   within clearance + compliance, the tilt is small, and the hex flats line up (within a
//!   tolerance, every 60 degrees). Otherwise its rim rests on the head (a penalty contact with
//!   rim friction), so rotating slowly in the fastening direction finds the flats.
//! - Torque: a seated bolt holds the socket until the loosening motor torque exceeds its
//!   break-loose torque; a loose bolt turns with the socket against a small running torque and
//!   its head rises by the pitch per turn, until the thread length is out.
//! - Axial: once the head has bottomed in the pocket, the socket is held on it by a spring
//!   (float + pocket). Feeding away faster or slower than the pitch stretches or compresses
//!   it; past the cam-out force (pulling, or pushing while the thread turns) the socket slips
//!   off the head and disengages.
//! - Lateral: inside the clearance nothing; across the compliance a spring pulls the tool
//!   onto the bolt axis; beyond it a stiff wall.

use std::f64::consts::{PI, TAU};

use glamx::{DQuat, DVec3};

use crate::nutrunner::{NutrunnerSpec, RotorLoad};

/// Geometry and thread of a hex bolt. Defaults: ISO 4017 M8 x 1.25.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoltSpec {
    /// Thread pitch, m per turn.
    pub pitch_m: f64,
    /// Hex across flats, m.
    pub across_flats_m: f64,
    /// Head height, m.
    pub head_height_m: f64,
    /// Engaged thread length: the head rises this much before the bolt is out, m.
    pub thread_length_m: f64,
    /// Shank diameter, m.
    pub shank_diameter_m: f64,
    /// Torque to turn a loose bolt, Nm.
    pub running_torque_nm: f64,
}

impl Default for BoltSpec {
    fn default() -> Self {
        Self {
            pitch_m: 1.25e-3,
            across_flats_m: 13.0e-3,
            head_height_m: 5.3e-3,
            thread_length_m: 10.0e-3,
            shank_diameter_m: 8.0e-3,
            running_torque_nm: 0.4,
        }
    }
}

impl BoltSpec {
    /// Radius of the hex's corners, m.
    pub fn corner_radius(&self) -> f64 {
        self.across_flats_m / 3f64.sqrt()
    }
}

/// Where the bolt is in its thread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum BoltPhase {
    /// Tight in its thread: turns only past the break-loose torque.
    Seated,
    /// Broken loose, turning in its thread.
    Loose,
    /// The thread is out: the bolt is free.
    Out,
}

/// The socket's relation to this bolt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum SocketContact {
    /// No contact.
    Free,
    /// The socket rim rests on (or pushes against) the head without engaging.
    Resting,
    /// The head is in the socket; `seated` once it has reached the pocket bottom.
    Engaged {
        /// The head has bottomed in the pocket at least once since engaging.
        seated: bool,
    },
    /// Cammed out; no interaction until the socket has left the head.
    CammedOut,
}

/// The socket as the interaction needs it, world frame.
#[derive(Debug, Clone, Copy)]
pub struct SocketFrame {
    /// Centre of the socket's mouth (tip), m.
    pub tip: DVec3,
    /// Unit spindle axis, pointing out of the socket (flange to tip).
    pub axis: DVec3,
    /// Unit x axis of the tool (the socket's hex reference at spindle angle 0).
    pub x_axis: DVec3,
    /// Velocity of the tip, m/s.
    pub tip_velocity: DVec3,
    /// Spindle angle, rad.
    pub spindle_angle: f64,
}

/// What the bolt does to the socket this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SocketLoad {
    /// Force on the tool at the socket tip, world frame, N.
    pub force: DVec3,
    /// What holds the rotor.
    pub rotor: RotorLoad,
}

impl SocketLoad {
    const NONE: SocketLoad = SocketLoad {
        force: DVec3::ZERO,
        rotor: RotorLoad::Free,
    };
}

/// One bolt.
#[derive(Debug, Clone)]
pub struct Bolt {
    /// Geometry and thread.
    pub spec: BoltSpec,
    /// Centre of the head's bearing face when seated, world, m.
    pub seat: DVec3,
    /// Unit bolt axis, pointing out of the hole (up).
    pub axis: DVec3,
    /// Unit reference direction in the bearing plane, for angles.
    pub x_ref: DVec3,
    /// Loosening torque needed to break the bolt loose, Nm.
    pub break_loose_nm: f64,
    /// Thread state.
    pub phase: BoltPhase,
    /// Head angle about the downward axis (the fastening sense), rad, unwrapped.
    pub angle: f64,
    /// Head lift above the seat, m.
    pub rise: f64,
    /// The socket's relation to it.
    pub contact: SocketContact,
    /// Number of cam-outs so far.
    pub camouts: u32,
    /// Largest axial socket force seen while engaged, N (positive pushes the socket away).
    pub peak_axial_force: f64,
    /// Largest loosening torque applied to it, Nm.
    pub peak_torque: f64,
    angle_at_seat: f64,
}

/// `a` wrapped into `[-period/2, period/2)`.
fn wrap(a: f64, period: f64) -> f64 {
    (a + 0.5 * period).rem_euclid(period) - 0.5 * period
}

impl Bolt {
    /// A seated bolt at `seat` with axis `axis`, its hex turned by `angle` about the down axis.
    pub fn seated(
        spec: BoltSpec,
        seat: DVec3,
        axis: DVec3,
        angle: f64,
        break_loose_nm: f64,
    ) -> Self {
        let axis = axis.normalize();
        let helper = if axis.x.abs() < 0.9 {
            DVec3::X
        } else {
            DVec3::Y
        };
        let x_ref = (helper - axis * helper.dot(axis)).normalize();
        Self {
            spec,
            seat,
            axis,
            x_ref,
            break_loose_nm,
            phase: BoltPhase::Seated,
            angle,
            rise: 0.0,
            contact: SocketContact::Free,
            camouts: 0,
            peak_axial_force: 0.0,
            peak_torque: 0.0,
            angle_at_seat: angle,
        }
    }

    /// Centre of the head's top face, world.
    pub fn head_top(&self) -> DVec3 {
        self.seat + self.axis * (self.rise + self.spec.head_height_m)
    }

    /// Pose of the bolt body: origin at the head's centre, z along the bolt axis, hex turned
    /// by the head angle (a hex corner on the local x axis at angle 0).
    pub fn body_pose(&self) -> (DVec3, DQuat) {
        let centre = self.seat + self.axis * (self.rise + 0.5 * self.spec.head_height_m);
        let base = DQuat::from_rotation_arc(DVec3::Z, self.axis);
        // The angle runs about the downward axis: a rotation by -angle about the body z.
        let x_in_base = base.inverse() * self.x_ref;
        let ref_yaw = x_in_base.y.atan2(x_in_base.x);
        (centre, base * DQuat::from_rotation_z(ref_yaw - self.angle))
    }

    /// True when the socket has been engaged with this bolt.
    pub fn is_engaged(&self) -> bool {
        matches!(self.contact, SocketContact::Engaged { .. })
    }

    /// The hex angle of the socket about this bolt's downward axis.
    fn socket_hex_angle(&self, s: &SocketFrame) -> f64 {
        let y_ref = self.axis.cross(self.x_ref);
        let xp = s.x_axis - self.axis * s.x_axis.dot(self.axis);
        -xp.dot(y_ref).atan2(xp.dot(self.x_ref)) + s.spindle_angle
    }

    /// Decides contact and returns the socket load, given the motor torque this step.
    /// Breaking loose happens here; turning happens in [`Bolt::turn`].
    pub fn interact(
        &mut self,
        s: &SocketFrame,
        tool: &NutrunnerSpec,
        motor_torque: f64,
    ) -> SocketLoad {
        let rel = s.tip - self.head_top();
        let x = rel.dot(self.axis);
        let lat = rel - self.axis * x;
        let e = lat.length();
        let depth = -x; // how far the head is inside the socket mouth
        let outward = if e > 1e-12 { lat / e } else { DVec3::ZERO };
        let reach = tool.socket_outer_radius_m + self.spec.corner_radius();
        let v_axial = s.tip_velocity.dot(self.axis);

        match self.contact {
            SocketContact::CammedOut => {
                if depth < 0.0 || e > reach {
                    self.contact = SocketContact::Free;
                }
                SocketLoad::NONE
            }
            SocketContact::Engaged { seated } => {
                let lateral_limit = tool.engagement_tolerance();
                if depth <= 0.0 {
                    self.contact = SocketContact::Free;
                    return SocketLoad::NONE;
                }
                // Lateral: free play, then the compliance spring, then a stiff wall, both
                // damped against outward motion (a penalty wall without damping returns
                // every impact's energy and rattles).
                let mut f_lat = 0.0;
                let v_out = s.tip_velocity.dot(outward);
                if e > tool.socket_clearance_m {
                    f_lat += tool.compliance_stiffness_n_per_m
                        * (e - tool.socket_clearance_m).min(tool.compliance_m);
                }
                if e > lateral_limit {
                    f_lat += tool.contact_stiffness_n_per_m * (e - lateral_limit)
                        + tool.contact_damping_n_s_per_m * v_out;
                    f_lat = f_lat.max(0.0);
                }
                if f_lat > 2.0 * tool.camout_force_n {
                    // Levered off sideways.
                    self.cam_out();
                    return SocketLoad::NONE;
                }
                let mut force = -outward * f_lat;
                // Axial.
                let mut seated = seated;
                if !seated && depth >= tool.pocket_depth_m {
                    seated = true;
                }
                if seated && self.phase != BoltPhase::Out {
                    let f_up = tool.axial_stiffness_n_per_m * (depth - tool.pocket_depth_m);
                    self.peak_axial_force = self.peak_axial_force.max(f_up.abs());
                    let turning = self.phase == BoltPhase::Loose;
                    if f_up < -tool.camout_force_n || (turning && f_up > tool.camout_force_n) {
                        self.cam_out();
                        return SocketLoad::NONE;
                    }
                    force += self.axis * f_up;
                } else if depth > tool.pocket_depth_m {
                    force +=
                        self.axis * tool.axial_stiffness_n_per_m * (depth - tool.pocket_depth_m);
                }
                self.contact = SocketContact::Engaged { seated };
                // Torque.
                let rotor = match self.phase {
                    BoltPhase::Seated => {
                        self.peak_torque = self.peak_torque.max(-motor_torque);
                        if -motor_torque > self.break_loose_nm {
                            self.phase = BoltPhase::Loose;
                            RotorLoad::Friction(self.spec.running_torque_nm)
                        } else {
                            RotorLoad::Locked
                        }
                    }
                    BoltPhase::Loose => {
                        self.peak_torque = self.peak_torque.max(-motor_torque);
                        RotorLoad::Friction(self.spec.running_torque_nm)
                    }
                    BoltPhase::Out => RotorLoad::Free,
                };
                SocketLoad { force, rotor }
            }
            SocketContact::Free | SocketContact::Resting => {
                if depth < 0.0 || e > reach {
                    self.contact = SocketContact::Free;
                    return SocketLoad::NONE;
                }
                let tilt = (-s.axis.dot(self.axis)).clamp(-1.0, 1.0).acos();
                let phase_error = wrap(self.socket_hex_angle(s) - self.angle, PI / 3.0);
                let entering = depth < 1.5e-3;
                if entering
                    && e <= tool.engagement_tolerance()
                    && tilt <= tool.tilt_tolerance_deg.to_radians()
                    && phase_error.abs() <= tool.hex_phase_tolerance_deg.to_radians()
                {
                    self.contact = SocketContact::Engaged { seated: false };
                    return SocketLoad {
                        force: DVec3::ZERO,
                        rotor: if self.phase == BoltPhase::Seated {
                            RotorLoad::Locked
                        } else {
                            RotorLoad::Friction(self.spec.running_torque_nm)
                        },
                    };
                }
                self.contact = SocketContact::Resting;
                let side = reach - e;
                if depth <= side.min(2e-3) {
                    // Rim on the head's top face: push the socket back up, rim friction.
                    let f = (tool.contact_stiffness_n_per_m * depth
                        - tool.contact_damping_n_s_per_m * v_axial)
                        .max(0.0);
                    let r_mean =
                        0.5 * (self.spec.across_flats_m * 0.5 + tool.socket_outer_radius_m);
                    SocketLoad {
                        force: self.axis * f,
                        rotor: RotorLoad::Friction(tool.friction * f * r_mean),
                    }
                } else {
                    // Against the side of the head: push it away sideways.
                    SocketLoad {
                        force: outward * tool.contact_stiffness_n_per_m * side,
                        rotor: RotorLoad::Free,
                    }
                }
            }
        }
    }

    fn cam_out(&mut self) {
        self.contact = SocketContact::CammedOut;
        self.camouts += 1;
    }

    /// Turns an engaged bolt with the socket by `d_angle` (rad, positive fastening): a loose
    /// bolt moves in its thread, and reseats or comes out at the ends of it.
    pub fn turn(&mut self, d_angle: f64) {
        if !self.is_engaged() || d_angle == 0.0 {
            return;
        }
        match self.phase {
            BoltPhase::Seated => {}
            BoltPhase::Out => self.angle += d_angle,
            BoltPhase::Loose => {
                self.angle += d_angle;
                let loosened = self.angle_at_seat - self.angle;
                if loosened <= 0.0 {
                    // Run back down onto its seat: hand-tight again.
                    self.angle = self.angle_at_seat;
                    self.rise = 0.0;
                    self.phase = BoltPhase::Seated;
                    self.break_loose_nm = 2.0 * self.spec.running_torque_nm;
                } else {
                    self.rise = self.spec.pitch_m * loosened / TAU;
                    if self.rise >= self.spec.thread_length_m {
                        self.rise = self.spec.thread_length_m;
                        self.phase = BoltPhase::Out;
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nutrunner::Spindle;
    use shared_types::SpindleMode;

    const DT: f64 = 0.001;

    fn bolt() -> Bolt {
        Bolt::seated(BoltSpec::default(), DVec3::ZERO, DVec3::Z, 0.0, 20.0)
    }

    /// A socket pointing straight down with its tip at `tip`, moving at `v`.
    fn socket(tip: DVec3, v: DVec3, spindle: &Spindle) -> SocketFrame {
        SocketFrame {
            tip,
            axis: -DVec3::Z,
            x_axis: DVec3::X,
            tip_velocity: v,
            spindle_angle: spindle.angle,
        }
    }

    /// One step of socket + spindle + bolt; returns the load.
    fn step(
        b: &mut Bolt,
        sp: &mut Spindle,
        tool: &NutrunnerSpec,
        tip: DVec3,
        v: DVec3,
    ) -> SocketLoad {
        let tau = sp.motor(tool, DT);
        let load = b.interact(&socket(tip, v, sp), tool, tau);
        let d = sp.integrate(tool, load.rotor, DT);
        b.turn(d);
        load
    }

    /// Lowers a socket at lateral offset `offset` onto the head while turning slowly in the
    /// fastening direction; returns whether it engaged within `ticks`.
    fn lower_onto(b: &mut Bolt, offset: f64, ticks: usize) -> bool {
        let tool = NutrunnerSpec::default();
        let mut sp = Spindle::default();
        sp.command(SpindleMode::Velocity, 0.5);
        let top = b.head_top();
        // Hold the tip 0.3 mm into the head: resting on it, or dropping in once aligned.
        for _ in 0..ticks {
            let depth = if b.is_engaged() { 4.5e-3 } else { 0.3e-3 };
            step(
                b,
                &mut sp,
                &tool,
                top + DVec3::new(offset, 0.0, -depth),
                DVec3::ZERO,
            );
            if b.is_engaged() {
                return true;
            }
        }
        false
    }

    #[test]
    fn an_offset_within_the_tolerance_engages_once_the_flats_line_up() {
        let tol = NutrunnerSpec::default().engagement_tolerance();
        let mut b = bolt();
        // Start misaligned by 30 degrees (the worst case).
        b.angle = PI / 6.0;
        assert!(lower_onto(&mut b, tol - 0.2e-3, 3000));
    }

    #[test]
    fn an_offset_beyond_the_tolerance_never_engages() {
        let tol = NutrunnerSpec::default().engagement_tolerance();
        for offset in [tol + 0.05e-3, tol + 0.5e-3, 3e-3] {
            let mut b = bolt();
            assert!(!lower_onto(&mut b, offset, 20_000), "engaged at {offset}");
            assert_eq!(b.contact, SocketContact::Resting);
        }
    }

    /// An engaged, seated socket on `b`.
    fn engaged() -> (Bolt, Spindle, NutrunnerSpec) {
        let mut b = bolt();
        assert!(lower_onto(&mut b, 0.0, 3000));
        let tool = NutrunnerSpec::default();
        let mut sp = Spindle::default();
        let tip = b.head_top() - DVec3::Z * tool.pocket_depth_m;
        step(&mut b, &mut sp, &tool, tip, DVec3::ZERO);
        assert_eq!(b.contact, SocketContact::Engaged { seated: true });
        (b, sp, tool)
    }

    #[test]
    fn break_loose_needs_more_than_the_break_loose_torque() {
        let (mut b, mut sp, tool) = engaged();
        let tip = b.head_top() - DVec3::Z * tool.pocket_depth_m;
        sp.command(SpindleMode::Torque, -(b.break_loose_nm - 0.5));
        for _ in 0..2000 {
            step(&mut b, &mut sp, &tool, tip, DVec3::ZERO);
        }
        assert_eq!(b.phase, BoltPhase::Seated);
        assert_eq!(sp.angle, 0.0, "a seated bolt holds the socket still");
        sp.command(SpindleMode::Torque, -(b.break_loose_nm + 0.5));
        step(&mut b, &mut sp, &tool, tip, DVec3::ZERO);
        assert_eq!(b.phase, BoltPhase::Loose);
        for _ in 0..50 {
            let tip = b.head_top() - DVec3::Z * tool.pocket_depth_m;
            step(&mut b, &mut sp, &tool, tip, DVec3::ZERO);
        }
        assert!(sp.velocity < -1.0, "once loose it turns: {}", sp.velocity);
        assert!(b.rise > 0.0);
    }

    #[test]
    fn a_seized_bolt_never_breaks_loose_within_the_tool_maximum() {
        let (mut b, mut sp, tool) = engaged();
        b.break_loose_nm = 45.0;
        sp.command(SpindleMode::Velocity, -3.0);
        let tip = b.head_top() - DVec3::Z * tool.pocket_depth_m;
        for _ in 0..5000 {
            step(&mut b, &mut sp, &tool, tip, DVec3::ZERO);
        }
        assert_eq!(b.phase, BoltPhase::Seated);
        assert_eq!(sp.motor_torque, -tool.max_torque_nm);
    }

    /// Unscrews with the socket fed away at `feed_factor` x pitch; returns the bolt.
    fn unscrew(feed_factor: f64, ticks: usize) -> (Bolt, Spindle) {
        let (mut b, mut sp, tool) = engaged();
        sp.command(SpindleMode::Velocity, -2.0 * PI); // one turn per second, loosening
        let mut tip = b.head_top() - DVec3::Z * tool.pocket_depth_m;
        for _ in 0..ticks {
            let v = DVec3::Z * feed_factor * b.spec.pitch_m * (-sp.velocity / TAU).max(0.0);
            tip += v * DT;
            step(&mut b, &mut sp, &tool, tip, v);
            if b.contact == SocketContact::CammedOut {
                break;
            }
        }
        (b, sp)
    }

    #[test]
    fn the_head_rises_by_the_pitch_per_turn() {
        let (b, sp) = unscrew(1.0, 3000);
        let turns = -sp.angle / TAU;
        assert!(turns > 1.0, "{turns}");
        assert_eq!(b.phase, BoltPhase::Loose);
        let expected = b.spec.pitch_m * turns;
        assert!((b.rise - expected).abs() < 1e-9, "{} vs {expected}", b.rise);
        assert_eq!(b.camouts, 0);
    }

    #[test]
    fn a_matched_feed_takes_the_bolt_out_and_a_mismatched_one_cams_out() {
        let (b, _) = unscrew(1.0, 12_000);
        assert_eq!(b.phase, BoltPhase::Out, "8 turns at 1.25 mm take 10 mm out");
        assert_eq!(b.camouts, 0);
        assert_eq!(b.rise, b.spec.thread_length_m);
        for factor in [0.0, 2.5] {
            let (b, _) = unscrew(factor, 12_000);
            assert_eq!(b.contact, SocketContact::CammedOut, "feed x{factor}");
            assert_eq!(b.camouts, 1);
            assert_ne!(b.phase, BoltPhase::Out, "feed x{factor}");
        }
    }

    #[test]
    fn body_pose_turns_the_hex_with_the_angle_and_lifts_with_the_rise() {
        let mut b = bolt();
        b.rise = 2e-3;
        b.angle = 0.3;
        let (c, q) = b.body_pose();
        assert!((c.z - (2e-3 + 0.5 * b.spec.head_height_m)).abs() < 1e-12);
        let x = q * DVec3::X;
        // Fastening sense is clockwise seen from above: the corner moves to -y.
        assert!((x.y.atan2(x.x) + 0.3).abs() < 1e-12);
    }
}
