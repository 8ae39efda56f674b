//! Reading a URDF file with urdf-rs, errors tagged with the file's path.
//!
//! urdf-rs 0.10 (`read_from_string`) first parses the XML into a tree, keeps only the `<link>`,
//! `<joint>` and `<material>` children of `<robot>` (and only `<inertial>`, `<visual>` and
//! `<collision>` inside a link), then deserializes that with serde, which ignores unknown child
//! elements of a joint. So `<transmission>`, `<gazebo>`, `<ros2_control>`, xacro namespace
//! attributes, `<mesh>` geometry (never opened here) and `<safety_controller>` /
//! `<calibration>` inside joints all load unchanged: no pre-filtering of the XML is needed
//! (checked by `tests/foreign_urdf.rs` on `tests/data/xmate7_ros.urdf`).
//!
//! We read the file ourselves (rather than `urdf_rs::read_file`) so that an I/O error and a
//! parse error are told apart and both carry the path.

use std::path::Path;

use crate::error::ModelError;

/// Reads and parses the URDF file at `path`.
pub(crate) fn read_urdf_file(path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse_urdf(&text, path)
}

/// Parses URDF text; `path` is only used to name the source in errors.
pub(crate) fn parse_urdf(text: &str, path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    urdf_rs::read_from_string(text).map_err(|source| ModelError::Parse {
        path: path.to_path_buf(),
        source,
    })
}
