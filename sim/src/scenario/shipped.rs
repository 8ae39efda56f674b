//! The scenarios shipped with the simulator, compiled into it: `sim --scenario accurate`
//! reads no file, so a copied or installed binary runs them from anywhere. The files in
//! `sim/scenarios/` stay the source of the text (edit them there; a build picks them up).
//!
//! They name no `[arm] urdf`: they run the built-in arm, which is compiled in too
//! (`robot_model::builtin`).

use std::path::PathBuf;

/// The shipped scenarios: (name for `--scenario`, the TOML text of `sim/scenarios/NAME.toml`).
pub const SHIPPED: [(&str, &str); 4] = [
    ("accurate", include_str!("../../scenarios/accurate.toml")),
    (
        "inaccurate",
        include_str!("../../scenarios/inaccurate.toml"),
    ),
    ("obstacle", include_str!("../../scenarios/obstacle.toml")),
    ("pack", include_str!("../../scenarios/pack.toml")),
];

/// The text of shipped scenario `name`, if there is one of that name.
pub(super) fn text(name: &str) -> Option<&'static str> {
    SHIPPED
        .iter()
        .find(|(shipped, _)| *shipped == name)
        .map(|(_, text)| *text)
}

/// How errors name shipped scenario `name`.
pub(super) fn source(name: &str) -> PathBuf {
    PathBuf::from(format!("{name} (built in)"))
}

/// Where a shipped scenario's relative paths would resolve: it names no file, so the
/// working directory.
pub(super) fn base_dir() -> PathBuf {
    PathBuf::new()
}
