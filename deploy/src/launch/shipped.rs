//! The launch files shipped in `deploy/launch/`, compiled into `disasm`, so a shipped set
//! runs from any directory, with or without the source tree beside it.

/// A shipped launch file.
#[derive(Debug, Clone, Copy)]
pub struct ShippedLaunch {
    /// Its name: the file's stem in `deploy/launch/` (`sim` for `sim.toml`).
    pub name: &'static str,
    /// Its text, as committed.
    pub text: &'static str,
}

impl ShippedLaunch {
    /// How messages name it: its place in the source tree, which is where to read it.
    pub fn source(&self) -> String {
        format!("deploy/launch/{}.toml", self.name)
    }
}

/// The set `disasm` runs when no launch file is given: the lock-step simulator with the
/// controller, perception and the planner.
pub const DEFAULT: &str = "sim";

/// Every shipped launch file, the default first.
pub const SHIPPED: [ShippedLaunch; 5] = [
    ShippedLaunch {
        name: "sim",
        text: include_str!("../../launch/sim.toml"),
    },
    ShippedLaunch {
        name: "sim-rt",
        text: include_str!("../../launch/sim-rt.toml"),
    },
    ShippedLaunch {
        name: "sim-realtime",
        text: include_str!("../../launch/sim-realtime.toml"),
    },
    ShippedLaunch {
        name: "sim-realtime-rt",
        text: include_str!("../../launch/sim-realtime-rt.toml"),
    },
    ShippedLaunch {
        name: "driver-realtime",
        text: include_str!("../../launch/driver-realtime.toml"),
    },
];

/// The shipped launch file named `name`, if there is one.
pub fn find(name: &str) -> Option<ShippedLaunch> {
    SHIPPED.iter().copied().find(|s| s.name == name)
}

/// The names of the shipped launch files, for help texts and messages.
pub fn names() -> Vec<&'static str> {
    SHIPPED.iter().map(|s| s.name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn every_file_of_the_launch_folder_is_built_in() {
        // The test reads the source tree; the binary does not.
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("launch");
        let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "toml"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        on_disk.sort();
        let mut built_in: Vec<String> = names().into_iter().map(str::to_owned).collect();
        built_in.sort();
        assert_eq!(
            on_disk,
            built_in,
            "a launch file added to {} is built in too",
            dir.display()
        );
        assert_eq!(SHIPPED[0].name, DEFAULT);
    }
}
