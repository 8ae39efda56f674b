//! Conversions from the bus's numbers to Foxglove's well-known message parts, stamped in
//! robot time: tick k is k milliseconds after the epoch, so a file of one seed is the same
//! bytes on every run.

use foxglove::messages::{Color, Pose, Quaternion, Timestamp, Vector3};
use nalgebra::Isometry3;

/// Nanoseconds of robot time at `tick` (1 ms per tick).
pub fn tick_ns(tick: u64) -> u64 {
    tick.saturating_mul(1_000_000)
}

/// The Foxglove time stamp of `tick`.
pub fn stamp(tick: u64) -> Timestamp {
    let sec = u32::try_from(tick / 1000).unwrap_or(u32::MAX);
    // Below 1e9: no overflow into the seconds.
    Timestamp::new(sec, ((tick % 1000) * 1_000_000) as u32)
}

/// A vector.
pub fn vector(v: [f64; 3]) -> Vector3 {
    Vector3 {
        x: v[0],
        y: v[1],
        z: v[2],
    }
}

/// A quaternion from the bus's scalar-first `[w, x, y, z]`.
pub fn quaternion_wxyz(q: [f64; 4]) -> Quaternion {
    Quaternion {
        x: q[1],
        y: q[2],
        z: q[3],
        w: q[0],
    }
}

/// A pose from the bus's [`shared_types::Pose`].
pub fn wire_pose(p: &shared_types::Pose) -> Pose {
    Pose {
        position: Some(vector(p.position)),
        orientation: Some(quaternion_wxyz(p.rotation)),
    }
}

/// A pose at `position` with no rotation.
pub fn at(position: [f64; 3]) -> Pose {
    Pose {
        position: Some(vector(position)),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

/// Translation and rotation of an isometry.
pub fn isometry(p: &Isometry3<f64>) -> (Vector3, Quaternion) {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    (
        vector([t.x, t.y, t.z]),
        Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        },
    )
}

/// An RGBA colour, components 0..1.
pub fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_milliseconds_of_robot_time() {
        assert_eq!(tick_ns(15_487), 15_487_000_000);
        let s = stamp(15_487);
        assert_eq!((s.sec(), s.nsec()), (15, 487_000_000));
    }
}
