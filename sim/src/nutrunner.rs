//! The nutrunner at the flange: housing, spindle with a hex socket, passive lateral compliance,
//! and the 6-axis force/torque sensor between flange and housing.
//!
//! The spindle is a rotor with its own state (angle, velocity) rather than a rapier body: it
//! turns about a fixed axis of the housing, and the only things it talks to are its motor and
//! the bolt it is engaged with ([`crate::bolt`]). The motor reaction acts on the housing, so
//! the arm and the F/T sensor feel it.
//!
//! Velocity mode is a PI loop whose integral ramps the torque at stall (as the air motor of a
//! pneumatic nutrunner builds up to its stall torque), so a controller watching the measured
//! torque can stop at the 5 Nm insert limit instead of seeing a jump to the maximum.

use glamx::{DMat3, DPose3, DVec3};
use shared_types::SpindleMode;

/// The nutrunner's geometry and physics. Defaults: a pneumatic nutrunner of the paper's kind.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NutrunnerSpec {
    /// Flange to socket tip along the flange z axis, m.
    pub length_m: f64,
    /// Radius of the housing cylinder, m.
    pub housing_radius_m: f64,
    /// Length of the slim socket + extension at the tip, m (the rest is housing).
    pub socket_length_m: f64,
    /// Outer radius of the socket, m.
    pub socket_outer_radius_m: f64,
    /// Housing mass, kg.
    pub mass_kg: f64,
    /// Rotor + socket inertia about the spindle axis, kg m^2.
    pub rotor_inertia_kgm2: f64,
    /// Largest motor torque (stall torque), Nm.
    pub max_torque_nm: f64,
    /// Proportional gain of the velocity mode, Nm s/rad.
    pub velocity_kp: f64,
    /// Integral gain of the velocity mode, Nm/rad: the torque ramp at stall is `ki * error`.
    pub velocity_ki: f64,
    /// Radial play of the socket on the head plus its entry chamfer, m.
    pub socket_clearance_m: f64,
    /// Passive lateral compliance of the socket (the limit shell's travel), m.
    pub compliance_m: f64,
    /// Stiffness of that compliance, N/m.
    pub compliance_stiffness_n_per_m: f64,
    /// Hex flats must line up within this angle for the socket to drop over the head, deg.
    pub hex_phase_tolerance_deg: f64,
    /// Largest tilt between socket and bolt axis that still engages, deg.
    pub tilt_tolerance_deg: f64,
    /// Depth of the hex pocket: the head bottoms out at this depth, m.
    pub pocket_depth_m: f64,
    /// Axial stiffness between a seated socket and the head (float spring + pocket), N/m.
    pub axial_stiffness_n_per_m: f64,
    /// Axial force beyond which the socket cams out of a turning or pulled head, N.
    pub camout_force_n: f64,
    /// Penalty stiffness of socket-rim contact on a head it is not engaged with, N/m.
    pub contact_stiffness_n_per_m: f64,
    /// Damping of that contact, N s/m.
    pub contact_damping_n_s_per_m: f64,
    /// Friction coefficient socket rim on head.
    pub friction: f64,
}

impl Default for NutrunnerSpec {
    fn default() -> Self {
        Self {
            length_m: 0.20,
            housing_radius_m: 0.03,
            socket_length_m: 0.06,
            socket_outer_radius_m: 0.011,
            mass_kg: 1.6,
            rotor_inertia_kgm2: 2e-4,
            max_torque_nm: 30.0,
            velocity_kp: 2.0,
            velocity_ki: 30.0,
            socket_clearance_m: 0.5e-3,
            compliance_m: 1.0e-3,
            compliance_stiffness_n_per_m: 1.0e4,
            hex_phase_tolerance_deg: 4.0,
            tilt_tolerance_deg: 5.0,
            pocket_depth_m: 4.0e-3,
            axial_stiffness_n_per_m: 2.0e4,
            // A slip-fit socket on a head that turns in its thread holds little axially: about
            // 0.75 mm of float-spring travel (15 N) pulls it off or lets the rising head push
            // it off, so a feed 20% off the pitch cams out well before the thread is out,
            // while a pitch-matched one never comes near.
            camout_force_n: 15.0,
            contact_stiffness_n_per_m: 5.0e4,
            contact_damping_n_s_per_m: 100.0,
            friction: 0.3,
        }
    }
}

impl NutrunnerSpec {
    /// Largest lateral offset at which the socket still engages: clearance plus compliance.
    pub fn engagement_tolerance(&self) -> f64 {
        self.socket_clearance_m + self.compliance_m
    }

    /// Radius of the socket's clearance zone around the bolt axis, m: the socket's outer
    /// radius plus the engagement tolerance. A socket that engages is off the bolt axis by at
    /// most the tolerance, so on its way down over the head it sweeps this disc around the
    /// axis; anything whose footprint reaches into it is in the way (`target_clear` is false).
    pub fn clearance_zone_radius(&self) -> f64 {
        self.socket_outer_radius_m + self.engagement_tolerance()
    }

    /// The socket tip frame in the flange frame: along flange z, same orientation.
    pub fn tip_in_flange(&self) -> DPose3 {
        DPose3::from_translation(DVec3::new(0.0, 0.0, self.length_m))
    }

    /// Housing mass properties in the flange frame (a solid cylinder from the flange to the
    /// socket, the socket's own mass folded in).
    pub fn payload(&self) -> crate::arm::Payload {
        let l = self.length_m - self.socket_length_m;
        let r = self.housing_radius_m;
        let m = self.mass_kg;
        let ixx = m * (3.0 * r * r + l * l) / 12.0;
        crate::arm::Payload {
            mass: m,
            com: DVec3::new(0.0, 0.0, l * 0.5),
            inertia: DMat3::from_diagonal(DVec3::new(ixx, ixx, 0.5 * m * r * r)),
        }
    }
}

/// What the rotor is coupled to this tick (decided by the bolt interaction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RotorLoad {
    /// Nothing: the socket is in the air.
    Free,
    /// Coulomb friction up to this torque, Nm (a rim on a head, a loose thread).
    Friction(f64),
    /// Held still by a seated bolt.
    Locked,
}

/// The spindle's state and motor.
#[derive(Debug, Clone)]
pub struct Spindle {
    /// Angle, rad, unwrapped; positive clockwise seen from the tool (about the tool axis).
    pub angle: f64,
    /// Velocity, rad/s.
    pub velocity: f64,
    /// Motor torque of the last step, Nm (what the nutrunner measures).
    pub motor_torque: f64,
    integral: f64,
    mode: SpindleMode,
    setpoint: f64,
}

impl Default for Spindle {
    fn default() -> Self {
        Self {
            angle: 0.0,
            velocity: 0.0,
            motor_torque: 0.0,
            integral: 0.0,
            mode: SpindleMode::Off,
            setpoint: 0.0,
        }
    }
}

impl Spindle {
    /// Takes the spindle part of a command (already checked finite).
    pub fn command(&mut self, mode: SpindleMode, setpoint: f64) {
        if mode != self.mode {
            self.integral = 0.0;
        }
        self.mode = mode;
        self.setpoint = setpoint;
    }

    /// The motor torque for this step at the present velocity, Nm; in velocity mode this also
    /// advances the loop's integral. A seated bolt decides from it whether it breaks loose.
    pub fn motor(&mut self, spec: &NutrunnerSpec, dt: f64) -> f64 {
        let max = spec.max_torque_nm;
        let tau = match self.mode {
            SpindleMode::Off => {
                self.integral = 0.0;
                0.0
            }
            SpindleMode::Torque => self.setpoint.clamp(-max, max),
            SpindleMode::Velocity => {
                let e = self.setpoint - self.velocity;
                self.integral = (self.integral + spec.velocity_ki * e * dt).clamp(-max, max);
                (spec.velocity_kp * e + self.integral).clamp(-max, max)
            }
        };
        self.motor_torque = tau;
        tau
    }

    /// Integrates the rotor one step under its motor and `load`; returns the angle increment.
    /// The proportional part of the velocity loop is implicit (it may be stiff against the
    /// small rotor inertia); Coulomb friction can stop the rotor but never reverse it.
    pub fn integrate(&mut self, spec: &NutrunnerSpec, load: RotorLoad, dt: f64) -> f64 {
        let j = spec.rotor_inertia_kgm2;
        let max = spec.max_torque_nm;
        let v = self.velocity;
        let velocity_mode = self.mode == SpindleMode::Velocity;
        // Motor torque = tau0 - k * w_new (k = 0 outside velocity mode).
        let (tau0, k) = if velocity_mode {
            (
                self.integral + spec.velocity_kp * self.setpoint,
                spec.velocity_kp,
            )
        } else {
            (self.motor_torque, 0.0)
        };
        // Backward Euler with Coulomb friction `fr`: friction can stop the rotor, never
        // reverse it.
        let solve = |tau_c: f64, k: f64, fr: f64| {
            let w0 = (j * v + dt * tau_c) / (j + dt * k);
            if fr == 0.0 || w0 == 0.0 {
                return w0;
            }
            let s = w0.signum();
            let w = (j * v + dt * (tau_c - fr * s)) / (j + dt * k);
            if w.signum() == s { w } else { 0.0 }
        };
        let friction = match load {
            RotorLoad::Friction(f) => f.abs(),
            _ => 0.0,
        };
        self.velocity = if load == RotorLoad::Locked {
            0.0
        } else {
            let w = solve(tau0, k, friction);
            let tau = tau0 - k * w;
            if tau.abs() > max {
                solve(max.copysign(tau), 0.0, friction)
            } else {
                w
            }
        };
        if velocity_mode {
            self.motor_torque = (tau0 - k * self.velocity).clamp(-max, max);
        }
        let d = self.velocity * dt;
        self.angle += d;
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_mode_ramps_torque_at_stall_up_to_the_maximum() {
        let spec = NutrunnerSpec::default();
        let mut s = Spindle::default();
        s.command(SpindleMode::Velocity, 1.0);
        let mut seen = Vec::new();
        for _ in 0..2000 {
            seen.push(s.motor(&spec, 0.001));
            s.integrate(&spec, RotorLoad::Locked, 0.001);
        }
        // Monotone ramp, no jump larger than a few tenths of a newton metre per tick.
        assert!(seen.windows(2).all(|w| w[1] >= w[0] && w[1] - w[0] < 0.1));
        assert_eq!(*seen.last().unwrap(), spec.max_torque_nm);
    }

    #[test]
    fn velocity_mode_tracks_the_setpoint_when_free() {
        let spec = NutrunnerSpec::default();
        let mut s = Spindle::default();
        s.command(SpindleMode::Velocity, -3.0);
        for _ in 0..3000 {
            s.motor(&spec, 0.001);
            s.integrate(&spec, RotorLoad::Friction(0.2), 0.001);
        }
        assert!((s.velocity + 3.0).abs() < 1e-3, "{}", s.velocity);
        assert!((s.motor_torque + 0.2).abs() < 1e-3, "holds the friction");
    }

    #[test]
    fn torque_mode_saturates_at_the_tool_maximum() {
        let spec = NutrunnerSpec::default();
        let mut s = Spindle::default();
        s.command(SpindleMode::Torque, -100.0);
        assert_eq!(s.motor(&spec, 0.001), -30.0);
    }
}
