//! `Insert`: descend along the tool axis under force control, turn slowly clockwise until the
//! socket drops over the head, stop when the seating torque is felt.
//!
//! Phases:
//! - 0 descending: the target runs down the tool axis at [`DESCENT_SPEED`], but never more
//!   than `press_force / k_axial` ahead of the tool, so the axis is a force limit, not a
//!   position servo: on contact the socket presses with at most the press force;
//! - 1 searching: resting on the head, the spindle turns clockwise at the search speed so
//!   the socket's hex finds the head's flats and drops over them (the depth below the
//!   expected head top reaches the pocket depth);
//! - 2 tightening: seated, the spindle keeps turning until the torque reaches the seating
//!   torque;
//! - 3 releasing: the spindle torque ramps down to zero over [`RELEASE_S`] (the wrist carries
//!   its reaction, and letting go of it at once would snap the tool's roll), then the outcome
//!   is reported.
//!
//! The spindle runs in torque mode from a velocity loop here (during an Insert goal the safety
//! layer refuses velocity mode and caps the torque at 5 Nm, whatever this primitive asks, so
//! seating can never exceed it).
//! Failures: `NoEngagement` after `max_search_revolutions` on the head without dropping (the
//! axis is off by more than the socket's engagement tolerance, or nothing is there);
//! `DepthNotReached` when the seating torque is felt before the depth (jammed).

use nalgebra::{Isometry3, Point3, Vector3};
use shared_types::primitive_params::InsertParams;
use shared_types::{PrimitiveOutcome, SpindleMode};

use super::{Action, Dwell, Progress, Release, Tick, z_axis};
use crate::impedance::{ImpedanceGains, TaskTarget};

/// Descent speed of the target along the tool axis far above the head, m/s.
pub const DESCENT_SPEED: f64 = 0.04;
/// Descent speed within [`SLOW_ZONE`] of the expected head top, m/s.
pub const CONTACT_SPEED: f64 = 0.008;
/// Height above the expected head top where the descent slows down, m.
pub const SLOW_ZONE: f64 = 0.006;
/// Axial stiffness while descending, N/m.
const K_AXIAL: f64 = 1500.0;
/// Axial speed below which the descent has stopped on something, m/s.
const STALL_SPEED: f64 = 0.001;
/// Ticks of stall that mean contact.
const STALL_TICKS: u32 = 60;
/// Time over which the spindle torque is released at the end, s.
pub const RELEASE_S: f64 = 0.15;
/// Ticks at the seating torque that end the tightening.
const SEAT_TICKS: u32 = 20;
/// Spindle velocity loop: proportional gain, Nm s/rad, and integral gain, Nm/rad.
const SPINDLE_KP: f64 = 0.02;
const SPINDLE_KI: f64 = 1.5;

/// The gains of Insert: force-limited along the axis with its integral frozen (nothing winds
/// up against the contact); across it, the motion gains while the socket looks for the head
/// (their integral keeps the axis where Approach or Mate put it), then soft and frozen once
/// engaged, so the socket's own compliance centres it on the head.
fn gains(engaged: bool) -> ImpedanceGains {
    let motion = ImpedanceGains::default();
    if engaged {
        ImpedanceGains {
            k_pos: [600.0, 600.0, K_AXIAL],
            d_pos: [60.0, 60.0, 60.0],
            ki_pos: [0.0; 3],
            ki_rot: [0.0; 3],
            ..motion
        }
    } else {
        ImpedanceGains {
            k_pos: [motion.k_pos[0], motion.k_pos[1], K_AXIAL],
            d_pos: [motion.d_pos[0], motion.d_pos[1], 60.0],
            ki_pos: [motion.ki_pos[0], motion.ki_pos[1], 0.0],
            ..motion
        }
    }
}

/// The Insert controller.
#[derive(Debug, Clone, Default)]
pub struct Insert {
    params: Option<InsertParams>,
    /// Head-top centre and bolt axis (out of the hole) from the goal.
    head: Point3<f64>,
    up: Vector3<f64>,
    /// The target the axis servo tracks.
    target: Isometry3<f64>,
    phase: u32,
    stalled: Dwell,
    seated: Dwell,
    descent_ticks: u32,
    search_start_angle: f64,
    spindle_integral: f64,
    /// The outcome decided, reported once the spindle is released.
    pending: Option<PrimitiveOutcome>,
    release: Release,
    last_spindle: f64,
}

impl Insert {
    /// Starts descending from the held pose `from`, towards the bolt of pose `bolt`.
    pub fn start(
        &mut self,
        t: &Tick,
        from: &Isometry3<f64>,
        bolt: &Isometry3<f64>,
        params: InsertParams,
    ) {
        self.params = Some(params);
        self.head = Point3::from(bolt.translation.vector);
        self.up = z_axis(bolt);
        self.target = *from;
        self.phase = 0;
        self.stalled.reset();
        self.seated.reset();
        self.descent_ticks = 0;
        self.search_start_angle = t.state.spindle_angle;
        self.spindle_integral = 0.0;
        self.pending = None;
        self.last_spindle = 0.0;
    }

    /// How far the socket mouth is below the expected head top, m.
    fn depth(&self, t: &Tick) -> f64 {
        (self.head.coords - t.position()).dot(&self.up)
    }

    /// Clockwise spindle torque that turns it at `speed`, from a PI loop on its velocity,
    /// never above `limit`.
    fn spindle_torque(&mut self, t: &Tick, speed: f64, limit: f64) -> f64 {
        let error = speed - t.state.spindle_velocity;
        self.spindle_integral =
            (self.spindle_integral + SPINDLE_KI * error * t.dt).clamp(0.0, limit);
        (SPINDLE_KP * error + self.spindle_integral).clamp(0.0, limit)
    }

    /// One tick.
    pub fn step(&mut self, t: &Tick) -> (Action, Progress) {
        let Some(p) = self.params else {
            let action = Action::hold(TaskTarget::hold(t.tool));
            return (action, Progress::Done(PrimitiveOutcome::InvalidGoal));
        };
        let axis = z_axis(&self.target);
        let depth = self.depth(t);
        let seated_depth = p.pocket_depth_m - p.depth_tolerance_m;
        // Force-limited descent: the target leads the tool down the axis by at most the
        // press force's worth of spring.
        let lead_max = p.press_force_n / K_AXIAL;
        let along = (self.target.translation.vector - t.position()).dot(&axis);
        let target_height = (self.target.translation.vector - self.head.coords).dot(&self.up);
        let speed = if target_height > SLOW_ZONE {
            DESCENT_SPEED
        } else {
            CONTACT_SPEED
        };
        let step = (speed * t.dt).min((lead_max - along).max(0.0));
        self.target.translation.vector += axis * step;
        let mut outcome = None;
        let mut spindle = 0.0;
        match self.phase {
            0 => {
                self.descent_ticks += 1;
                let axial_speed = t.tool_velocity.fixed_rows::<3>(0).dot(&axis);
                // Contact: the target leads by (nearly) the whole press force and the tool
                // does not follow.
                let stalled = self.descent_ticks > 100
                    && axial_speed.abs() < STALL_SPEED
                    && along > 0.8 * lead_max;
                if self.stalled.hold(stalled, STALL_TICKS) {
                    self.phase = if depth >= seated_depth { 2 } else { 1 };
                    self.search_start_angle = t.state.spindle_angle;
                }
            }
            1 => {
                spindle = self.spindle_torque(t, p.search_speed_rad_s, p.seat_torque_nm);
                let turned =
                    (t.state.spindle_angle - self.search_start_angle).abs() / std::f64::consts::TAU;
                if depth >= seated_depth {
                    self.phase = 2;
                } else if t.state.spindle_torque >= p.seat_torque_nm {
                    outcome = Some(PrimitiveOutcome::DepthNotReached);
                } else if turned > p.max_search_revolutions {
                    outcome = Some(PrimitiveOutcome::NoEngagement);
                }
            }
            3 => {
                let (torque, released) = self.release.step(t.dt);
                spindle = torque;
                if released {
                    outcome = self.pending;
                }
            }
            _ => {
                spindle = self.spindle_torque(t, p.search_speed_rad_s, p.seat_torque_nm);
                if self.seated.hold(
                    t.state.spindle_torque >= p.seat_torque_nm - 0.05,
                    SEAT_TICKS,
                ) {
                    outcome = Some(if depth >= seated_depth {
                        PrimitiveOutcome::Succeeded
                    } else {
                        PrimitiveOutcome::DepthNotReached
                    });
                }
            }
        }
        if self.phase < 3 && outcome.is_some() {
            self.pending = outcome.take();
            self.release.start(self.last_spindle, RELEASE_S);
            self.phase = 3;
            spindle = self.last_spindle;
        }
        self.last_spindle = spindle;
        if self.phase >= 2 {
            // Engaged, the socket's compliance centres it: follow across the axis.
            let ahead = (self.target.translation.vector - t.position()).dot(&axis);
            self.target.translation.vector = t.position() + axis * ahead;
        }
        let action = Action {
            target: TaskTarget::hold(self.target),
            gains: gains(self.phase >= 2),
            spindle_mode: if outcome.is_some() {
                SpindleMode::Off
            } else {
                SpindleMode::Torque
            },
            spindle_setpoint: if outcome.is_some() { 0.0 } else { spindle },
        };
        let progress = match outcome {
            Some(o) => Progress::Done(o),
            None => Progress::Running {
                fraction: match self.phase {
                    0 => 0.3,
                    1 => 0.6,
                    2 => 0.8,
                    _ => 0.95,
                },
                phase: self.phase,
            },
        };
        (action, progress)
    }
}
