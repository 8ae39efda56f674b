//! Faults a process injects into what it publishes, on purpose, for fault campaigns
//! (`disasm chaos`): a NaN in a command, a state or a belief, a probability outside [0, 1],
//! a burst of stale commands, a camera that stops, a planner that stops answering.
//!
//! Each is one hidden flag, `--inject KIND@TICK`, on the process that publishes the message
//! (`ProcessArgs::inject`); the process acts it out from tick `TICK` of the robot's clock on,
//! so a campaign places a fault at a tick of its choosing, in lock-step or real time, without
//! a man in the middle of the bus. A process given a kind it does not publish refuses to
//! start, naming both. Off in every real run.

use std::fmt;
use std::str::FromStr;

/// How [`InjectKind::process`] names the robot side (the simulator or a driver).
pub const ROBOT_SIDE: &str = "robot side";

/// What is injected.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InjectKind {
    /// The controller's command of the tick has a NaN joint torque (`nan-command`).
    NanCommand,
    /// The controller's command asks ten times a drive's torque limit (`huge-command`).
    HugeCommand,
    /// The controller sends 40 commands naming an old tick instead of the current one
    /// (`stale-commands`).
    StaleCommands,
    /// The robot side's state of the tick has a NaN joint angle (`nan-state`).
    NanState,
    /// Perception's belief about the tick has a NaN bolt offset (`nan-belief`).
    NanBelief,
    /// Perception's belief about the tick has `target_aim` = [1.5, -0.5]
    /// (`bad-probability`).
    BadProbability,
    /// The robot side's cameras publish nothing from the tick on (`camera-stops`).
    CameraStops,
    /// The planner answers nothing from the first result at or after the tick on
    /// (`planner-silent`).
    PlannerSilent,
}

impl InjectKind {
    /// Every kind with its name and the process that injects it.
    pub const ALL: [(&'static str, InjectKind, &'static str); 8] = [
        ("nan-command", InjectKind::NanCommand, "rt_controller"),
        ("huge-command", InjectKind::HugeCommand, "rt_controller"),
        ("stale-commands", InjectKind::StaleCommands, "rt_controller"),
        ("nan-state", InjectKind::NanState, ROBOT_SIDE),
        ("nan-belief", InjectKind::NanBelief, "perception"),
        ("bad-probability", InjectKind::BadProbability, "perception"),
        ("camera-stops", InjectKind::CameraStops, ROBOT_SIDE),
        ("planner-silent", InjectKind::PlannerSilent, "planner"),
    ];

    /// The kind's name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k, _)| *k == self)
            .map_or("unknown", |(n, _, _)| n)
    }

    /// The process of the set that injects it ([`ROBOT_SIDE`] for the robot side's).
    pub fn process(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, k, _)| *k == self)
            .map_or("unknown", |(_, _, p)| p)
    }
}

/// Commands of a [`InjectKind::StaleCommands`] burst.
pub const STALE_BURST: u64 = 40;

/// One injected fault: its kind, from which tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Injection {
    /// What.
    pub kind: InjectKind,
    /// From which tick of the robot's clock.
    pub tick: u64,
}

impl Injection {
    /// True when this is `kind` and tick `tick` is the one it fires on.
    pub fn fires(self, kind: InjectKind, tick: u64) -> bool {
        self.kind == kind && self.tick == tick
    }

    /// True when this is `kind` and it is in force at `tick` (at or after its tick).
    pub fn active(self, kind: InjectKind, tick: u64) -> bool {
        self.kind == kind && tick >= self.tick
    }

    /// Refuses an injection that process `process` does not publish.
    pub fn check_for(self, process: &str) -> Result<Self, String> {
        if self.kind.process() == process {
            Ok(self)
        } else {
            Err(format!(
                "--inject {self}: {} injects it, not {process}",
                self.kind.process()
            ))
        }
    }
}

impl fmt::Display for Injection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}@{}", self.kind.name(), self.tick)
    }
}

impl FromStr for Injection {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (name, tick) = s
            .split_once('@')
            .ok_or_else(|| format!("'{s}': an injection is KIND@TICK, e.g. nan-state@500"))?;
        let kind = InjectKind::ALL
            .iter()
            .find(|(n, _, _)| *n == name)
            .map(|(_, k, _)| *k)
            .ok_or_else(|| {
                let names: Vec<&str> = InjectKind::ALL.iter().map(|(n, _, _)| *n).collect();
                format!("unknown injection '{name}' (known: {})", names.join(", "))
            })?;
        let tick = tick
            .parse()
            .map_err(|e| format!("'{s}': the tick '{tick}' is not a tick number: {e}"))?;
        Ok(Self { kind, tick })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn injections_round_trip_and_bad_ones_are_named() {
        for (name, kind, _) in InjectKind::ALL {
            let i: Injection = format!("{name}@42").parse().unwrap();
            assert_eq!(i, Injection { kind, tick: 42 });
            assert_eq!(i.to_string(), format!("{name}@42"));
        }
        assert!(
            "nan-state"
                .parse::<Injection>()
                .unwrap_err()
                .contains("KIND@TICK")
        );
        assert!(
            "nan-torque@3"
                .parse::<Injection>()
                .unwrap_err()
                .contains("nan-command")
        );
        assert!(
            "nan-state@soon"
                .parse::<Injection>()
                .unwrap_err()
                .contains("soon")
        );
        let i: Injection = "nan-state@10".parse().unwrap();
        assert!(i.check_for(ROBOT_SIDE).is_ok());
        assert!(
            i.check_for("planner")
                .unwrap_err()
                .contains("robot side injects it")
        );
        assert!(i.fires(InjectKind::NanState, 10) && !i.fires(InjectKind::NanState, 11));
        assert!(i.active(InjectKind::NanState, 11) && !i.active(InjectKind::NanState, 9));
    }
}
