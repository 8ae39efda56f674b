//! Finding the process binaries a launch file names (`sim`, `rt_controller`, `perception`,
//! `planner`, `robot_driver`, ...): next to the running `disasm` first, so a build's
//! `target/release` or any folder the binaries were copied into together runs as one set
//! from any working directory; then as the launch file says.

use std::path::{Path, PathBuf};

/// A process binary was not found.
#[derive(Debug, thiserror::Error)]
pub enum FindBinaryError {
    /// The launch file gives a path (it has a `/`) that names no file.
    #[error(
        "binary '{path}' does not exist (a path in a launch file is taken as given, relative \
         to the current directory {cwd})"
    )]
    NoSuchPath {
        /// The path as the launch file gives it.
        path: String,
        /// The current directory it is relative to, when it is relative.
        cwd: String,
    },
    /// A bare name is neither next to `disasm` nor on `PATH`.
    #[error(
        "binary '{name}' is neither in {beside} (next to disasm) nor on PATH ({path}): build \
         the workspace (cargo build --release) or copy the binaries beside disasm"
    )]
    NotFound {
        /// The name looked for.
        name: String,
        /// The folder of the running `disasm`, or why it is unknown.
        beside: String,
        /// The `PATH` searched.
        path: String,
    },
}

/// Runs `binary` with `args` to its end and reads what it printed on stdout as JSON: how the
/// launcher asks a process binary a question (`sim scene`, `sim drive`) without linking it.
/// A failed run is an error naming the binary, with its stderr.
pub fn json_of<T: serde::de::DeserializeOwned>(
    binary: &Path,
    args: &[&std::ffi::OsStr],
) -> anyhow::Result<T> {
    use anyhow::Context as _;
    let out = std::process::Command::new(binary)
        .args(args)
        .output()
        .with_context(|| format!("starting {}", binary.display()))?;
    if !out.status.success() {
        anyhow::bail!(
            "{} {}: {}",
            binary.display(),
            args.first().map_or("".into(), |a| a.to_string_lossy()),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    serde_json::from_slice(&out.stdout).with_context(|| {
        format!(
            "reading what {} {} printed",
            binary.display(),
            args.first().map_or("".into(), |a| a.to_string_lossy())
        )
    })
}

/// Finds the binary `binary` of a launch file's process.
///
/// A bare name is looked up next to the running `disasm` (`std::env::current_exe()`'s
/// folder), then on `PATH`. A path (with a `/`) is the launch file's explicit choice and is
/// taken as given: it is not replaced by a file of the same name next to `disasm`.
pub fn resolve_binary(binary: &str) -> Result<PathBuf, FindBinaryError> {
    if binary.contains('/') {
        let p = PathBuf::from(binary);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(FindBinaryError::NoSuchPath {
                path: binary.to_owned(),
                cwd: std::env::current_dir()
                    .map_or_else(|e| format!("(unknown: {e})"), |d| d.display().to_string()),
            })
        };
    }
    let beside = disasm_folder();
    if let Ok(dir) = &beside {
        let p = dir.join(binary);
        if p.is_file() {
            return Ok(p);
        }
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    if let Some(p) = std::env::split_paths(&path)
        .map(|dir| dir.join(binary))
        .find(|p| p.is_file())
    {
        return Ok(p);
    }
    Err(FindBinaryError::NotFound {
        name: binary.to_owned(),
        beside: beside.map_or_else(
            |e| format!("(disasm's own folder is unknown: {e})"),
            |d| d.display().to_string(),
        ),
        path: path.to_string_lossy().into_owned(),
    })
}

/// The folder of the running executable, as text for messages when it is unknown.
fn disasm_folder() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    exe.parent()
        .map(Path::to_path_buf)
        .ok_or_else(|| format!("{} has no parent folder", exe.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_binary_next_to_the_running_executable_is_found_first() {
        // The unit-test executable stands in for disasm: it is itself next to itself.
        let exe = std::env::current_exe().unwrap();
        let name = exe.file_name().unwrap().to_str().unwrap();
        assert_eq!(resolve_binary(name).unwrap(), exe);
    }

    #[test]
    fn a_missing_binary_names_every_place_looked() {
        let e = resolve_binary("no-such-process-binary").unwrap_err();
        let text = e.to_string();
        let dir = disasm_folder().unwrap();
        assert!(text.contains(&dir.display().to_string()), "{text}");
        assert!(text.contains("nor on PATH ("), "{text}");
        let e = resolve_binary("./no/such/sim").unwrap_err().to_string();
        assert!(
            e.contains("'./no/such/sim'") && e.contains("current directory /"),
            "{e}"
        );
    }

    #[test]
    fn an_explicit_path_is_taken_as_given() {
        let exe = std::env::current_exe().unwrap();
        let given = exe.display().to_string();
        assert_eq!(resolve_binary(&given).unwrap(), exe);
    }
}
