//! Real-time settings of a process: SCHED_FIFO priority, CPU affinity, locked memory.
//!
//! Each process applies its own settings at start-up (the launcher passes them as flags):
//! `mlockall` does not survive `exec`, and a process started by hand should behave the same
//! as one started by the launcher. When the kernel refuses (no `CAP_SYS_NICE`, no
//! `RLIMIT_MEMLOCK`), the process warns, says what it got instead, and carries on with
//! normal scheduling.

use std::fmt;
use std::str::FromStr;

/// A set of CPU indices, written `0,2-3`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CpuList(pub Vec<usize>);

impl FromStr for CpuList {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut cpus = Vec::new();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let parse = |v: &str| {
                v.trim()
                    .parse::<usize>()
                    .map_err(|_| format!("'{v}' in CPU list '{s}' is not a CPU index"))
            };
            match part.split_once('-') {
                Some((a, b)) => {
                    let (a, b) = (parse(a)?, parse(b)?);
                    if a > b {
                        return Err(format!("CPU range '{part}' in '{s}' runs backwards"));
                    }
                    cpus.extend(a..=b);
                }
                None => cpus.push(parse(part)?),
            }
        }
        if cpus.is_empty() {
            return Err(format!("CPU list '{s}' names no CPU"));
        }
        if let Some(&c) = cpus.iter().find(|&&c| c >= libc::CPU_SETSIZE as usize) {
            return Err(format!(
                "CPU {c} in '{s}' is beyond the kernel's CPU set size"
            ));
        }
        cpus.sort_unstable();
        cpus.dedup();
        Ok(Self(cpus))
    }
}

impl fmt::Display for CpuList {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(usize::to_string).collect();
        f.write_str(&parts.join(","))
    }
}

/// Real-time flags shared by every process of the set.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RtArgs {
    /// Run under SCHED_FIFO at this priority (1-99).
    #[arg(long, value_parser = clap::value_parser!(i32).range(1..=99))]
    pub rt_priority: Option<i32>,
    /// Pin the process to these CPUs, e.g. `1` or `0,2-3`.
    #[arg(long)]
    pub cpus: Option<CpuList>,
    /// Lock all current and future memory (no page faults in the loop).
    #[arg(long)]
    pub mlockall: bool,
}

impl RtArgs {
    /// The same settings as command-line flags, for a launcher to pass on.
    pub fn to_flags(&self) -> Vec<String> {
        let mut flags = Vec::new();
        if let Some(p) = self.rt_priority {
            flags.extend(["--rt-priority".to_owned(), p.to_string()]);
        }
        if let Some(c) = &self.cpus {
            flags.extend(["--cpus".to_owned(), c.to_string()]);
        }
        if self.mlockall {
            flags.push("--mlockall".to_owned());
        }
        flags
    }

    /// Applies what was asked and returns one line per setting saying what was granted.
    pub fn apply(&self) -> Vec<String> {
        let mut granted = Vec::new();
        if let Some(cpus) = &self.cpus {
            granted.push(match set_affinity(&cpus.0) {
                Ok(()) => format!("affinity: CPUs {cpus}"),
                Err(e) => warn(format!(
                    "affinity to CPUs {cpus} refused ({e}); running on any CPU"
                )),
            });
        }
        if let Some(priority) = self.rt_priority {
            granted.push(match set_fifo(priority) {
                Ok(()) => format!("scheduler: SCHED_FIFO priority {priority}"),
                Err(e) => warn(format!(
                    "SCHED_FIFO {priority} refused ({e}); normal scheduling"
                )),
            });
        }
        if self.mlockall {
            granted.push(match lock_memory() {
                Ok(()) => "memory: locked (mlockall)".to_owned(),
                Err(e) => warn(format!("mlockall refused ({e}); memory may page")),
            });
        }
        if granted.is_empty() {
            granted.push("real-time: none requested".to_owned());
        }
        for line in &granted {
            tracing::info!("{line}");
        }
        granted
    }
}

/// Puts the calling thread under normal scheduling (SCHED_OTHER) and, with `cpus`, pins it
/// there; returns one line per setting saying what was granted, each starting with `who`.
///
/// For a helper thread of a real-time process: a thread starts with its creator's scheduling
/// policy and CPUs, so one spawned by a SCHED_FIFO thread would compete with it at the same
/// priority. Leaving SCHED_FIFO needs no privilege; where the kernel refuses anyway, the line
/// says so and the thread carries on as it is.
pub fn normal_thread(who: &str, cpus: Option<&CpuList>) -> Vec<String> {
    let mut granted = Vec::new();
    let param = libc::sched_param { sched_priority: 0 };
    // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
    granted.push(
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_OTHER, &param) } == 0 {
            format!("{who}: normal scheduling (SCHED_OTHER)")
        } else {
            warn(format!(
                "{who}: SCHED_OTHER refused ({}); keeping the creator's scheduling",
                std::io::Error::last_os_error()
            ))
        },
    );
    if let Some(cpus) = cpus {
        granted.push(match set_affinity(&cpus.0) {
            Ok(()) => format!("{who}: affinity: CPUs {cpus}"),
            Err(e) => warn(format!(
                "{who}: affinity to CPUs {cpus} refused ({e}); keeping the creator's CPUs"
            )),
        });
    }
    for line in granted.iter().filter(|l| !l.starts_with("warning")) {
        tracing::info!("{line}");
    }
    granted
}

fn warn(line: String) -> String {
    tracing::warn!("{line}");
    format!("warning: {line}")
}

fn set_affinity(cpus: &[usize]) -> std::io::Result<()> {
    // SAFETY: cpu_set_t is plain data; CPU_ZERO/CPU_SET only write inside it, and every index
    // was checked against CPU_SETSIZE when the list was parsed.
    unsafe {
        let mut set: libc::cpu_set_t = core::mem::zeroed();
        libc::CPU_ZERO(&mut set);
        for &c in cpus {
            libc::CPU_SET(c, &mut set);
        }
        if libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set) != 0 {
            return Err(std::io::Error::last_os_error());
        }
    }
    Ok(())
}

fn set_fifo(priority: i32) -> std::io::Result<()> {
    let param = libc::sched_param {
        sched_priority: priority,
    };
    // SAFETY: `param` is a valid sched_param; pid 0 is the calling thread.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

fn lock_memory() -> std::io::Result<()> {
    // SAFETY: mlockall takes flags only.
    if unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) } != 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpu_lists_parse_ranges_and_refuse_nonsense() {
        assert_eq!("0,2-3".parse::<CpuList>(), Ok(CpuList(vec![0, 2, 3])));
        assert_eq!(
            "1".parse::<CpuList>().map(|c| c.to_string()),
            Ok("1".to_owned())
        );
        assert!("3-1".parse::<CpuList>().unwrap_err().contains("backwards"));
        assert!(
            "a".parse::<CpuList>()
                .unwrap_err()
                .contains("not a CPU index")
        );
        assert!("".parse::<CpuList>().is_err());
    }

    #[test]
    fn flags_round_trip_through_the_command_line() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            rt: RtArgs,
        }
        let rt = RtArgs {
            rt_priority: Some(80),
            cpus: Some(CpuList(vec![1])),
            mlockall: true,
        };
        let mut argv = vec!["x".to_owned()];
        argv.extend(rt.to_flags());
        let parsed = Cli::parse_from(argv).rt;
        assert_eq!(parsed.rt_priority, Some(80));
        assert_eq!(parsed.cpus, Some(CpuList(vec![1])));
        assert!(parsed.mlockall);
    }
}
