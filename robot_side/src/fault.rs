//! Deliberate contract violations, for proving that the conformance suite catches them.
//!
//! A suite that every implementation passes proves little until it has been seen to fail: each
//! fault here breaks exactly one duty of the real-time loop, and the suite's own tests start
//! the model driver with one of them (a hidden `--fault NAME` flag) and check that the failure
//! names that duty. Nothing but those tests should ever set one.

use std::fmt;
use std::str::FromStr;

/// One duty of the loop broken on purpose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InjectedFault {
    /// Holds the last command for ever instead of braking after 20 misses (`never-brake`).
    NeverBrake,
    /// Applies NaN and infinite commands instead of refusing them (`accept-non-finite`).
    AcceptNonFinite,
    /// Passes torques above the drive limits on unclipped and unreported (`no-saturation`).
    NoSaturation,
    /// Applies the newest command whatever tick it names (`any-tick`).
    AnyTick,
    /// Starts ticking without waiting for its peers (`start-early`).
    StartEarly,
    /// Leaves the arm holding its last command when asked to stop, instead of braking
    /// (`never-brake-at-stop`).
    NeverBrakeAtStop,
}

impl InjectedFault {
    /// Every fault with its command-line name.
    pub const ALL: [(&'static str, InjectedFault); 6] = [
        ("never-brake", InjectedFault::NeverBrake),
        ("accept-non-finite", InjectedFault::AcceptNonFinite),
        ("no-saturation", InjectedFault::NoSaturation),
        ("any-tick", InjectedFault::AnyTick),
        ("start-early", InjectedFault::StartEarly),
        ("never-brake-at-stop", InjectedFault::NeverBrakeAtStop),
    ];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, f)| *f == self)
            .map_or("unknown", |(n, _)| n)
    }
}

impl fmt::Display for InjectedFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for InjectedFault {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, f)| *f)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|(n, _)| *n).collect();
                format!("unknown fault '{s}' (known: {})", names.join(", "))
            })
    }
}

/// Which faults are on; all off in every real run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Faults(Option<InjectedFault>);

impl Faults {
    /// No fault: the contract as written.
    pub const NONE: Faults = Faults(None);

    /// Exactly `fault`.
    pub fn only(fault: InjectedFault) -> Self {
        Self(Some(fault))
    }

    /// True when `fault` is on.
    pub fn has(self, fault: InjectedFault) -> bool {
        self.0 == Some(fault)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_ones_are_listed() {
        for (name, fault) in InjectedFault::ALL {
            assert_eq!(name.parse::<InjectedFault>(), Ok(fault));
            assert_eq!(fault.to_string(), name);
        }
        let e = "sometimes-brake".parse::<InjectedFault>().unwrap_err();
        assert!(e.contains("never-brake"), "{e}");
        assert!(Faults::only(InjectedFault::AnyTick).has(InjectedFault::AnyTick));
        assert!(!Faults::NONE.has(InjectedFault::AnyTick));
    }
}
