//! The robot-side conformance suite: the duties of `docs/robot_side_contract.md`, checked over
//! the real bus against a robot side started as a real child process, written once and run
//! against every implementation.
//!
//! The suite plays the controller ([`controller::StandInController`]) on a fresh instance per
//! check, so checks run in parallel. Instantiate it for an implementation with
//! [`robot_side_conformance!`](crate::robot_side_conformance), which makes one test per
//! [`Duty`]; a failing duty panics with a [`DutyFailure`] that names the implementation and
//! the duty, says what was seen, and ends with the robot side's last stderr lines.

pub mod controller;
pub mod duties;
pub mod robot;
pub mod session;

use std::fmt;

pub use robot::RobotSide;
pub use session::Verdict;

/// Attempts at a duty before an inconclusive result counts as a failure.
const ATTEMPTS: usize = 3;

/// One duty of the contract.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Duty {
    /// Waits for the controller, then starts at tick 0.
    Start,
    /// A state every tick, ticks and sequence numbers rising together, a tick a millisecond.
    StateEveryTick,
    /// Only the command of the tick it names is applied.
    CommandsApplyToTheirTick,
    /// A silent controller: hold on misses 1-19, brake on the 20th, latched.
    HoldThenBrake,
    /// NaN, infinity or an unknown spindle mode: refused, previous command kept.
    NonFiniteRefused,
    /// Torques above the drive limits: clipped and reported.
    TorqueSaturated,
    /// The spindle follows its command and reports its angle.
    ToolSpindle,
    /// The controller restarts mid-run: the robot side goes on.
    ControllerRestart,
    /// SIGTERM: `Shutdown` on `sim/control`, exit 0, nothing left behind.
    CleanShutdown,
    /// SIGTERM: the arm is braked before the robot side lets go, the last state says so.
    BrakeAtStop,
    /// The episode's last tick is braked, then `EpisodeEnd`.
    BrakeAtEnd,
    /// A hardware failure: braked, `Shutdown`, a failed exit.
    BrakeOnError,
}

impl Duty {
    /// Every duty, in the contract's order.
    pub const ALL: [Duty; 12] = [
        Duty::Start,
        Duty::StateEveryTick,
        Duty::CommandsApplyToTheirTick,
        Duty::HoldThenBrake,
        Duty::NonFiniteRefused,
        Duty::TorqueSaturated,
        Duty::ToolSpindle,
        Duty::ControllerRestart,
        Duty::CleanShutdown,
        Duty::BrakeAtStop,
        Duty::BrakeAtEnd,
        Duty::BrakeOnError,
    ];

    /// The duty in words, as failures name it.
    pub fn title(self) -> &'static str {
        match self {
            Duty::Start => "start: wait for the controller, then tick 0",
            Duty::StateEveryTick => "state every tick with increasing sequence numbers",
            Duty::CommandsApplyToTheirTick => "commands apply to the tick they name",
            Duty::HoldThenBrake => "hold, then brake at the 20th missed tick",
            Duty::NonFiniteRefused => "refuse non-finite commands",
            Duty::TorqueSaturated => "saturate and report torques above the limits",
            Duty::ToolSpindle => "tool: the spindle follows its command",
            Duty::ControllerRestart => "survive a controller restart",
            Duty::CleanShutdown => "clean shutdown on SIGTERM",
            Duty::BrakeAtStop => "brake at stop",
            Duty::BrakeAtEnd => "brake at the end of the episode",
            Duty::BrakeOnError => "brake on an error",
        }
    }

    fn tag(self) -> &'static str {
        match self {
            Duty::Start => "start",
            Duty::StateEveryTick => "every-tick",
            Duty::CommandsApplyToTheirTick => "own-tick",
            Duty::HoldThenBrake => "brake",
            Duty::NonFiniteRefused => "non-finite",
            Duty::TorqueSaturated => "saturate",
            Duty::ToolSpindle => "spindle",
            Duty::ControllerRestart => "restart",
            Duty::CleanShutdown => "shutdown",
            Duty::BrakeAtStop => "brk-stop",
            Duty::BrakeAtEnd => "brk-end",
            Duty::BrakeOnError => "brk-err",
        }
    }

    fn judge(self, side: &RobotSide, tag: &str) -> Verdict {
        match self {
            Duty::Start => duties::start(side, tag),
            Duty::StateEveryTick => duties::state_every_tick(side, tag),
            Duty::CommandsApplyToTheirTick => duties::commands_apply_to_their_tick(side, tag),
            Duty::HoldThenBrake => duties::hold_then_brake(side, tag),
            Duty::NonFiniteRefused => duties::non_finite_refused(side, tag),
            Duty::TorqueSaturated => duties::torque_saturated(side, tag),
            Duty::ToolSpindle => duties::tool_spindle(side, tag),
            Duty::ControllerRestart => duties::controller_restart(side, tag),
            Duty::CleanShutdown => duties::clean_shutdown(side, tag),
            Duty::BrakeAtStop => duties::brake_at_stop(side, tag),
            Duty::BrakeAtEnd => duties::brake_at_end(side, tag),
            Duty::BrakeOnError => duties::brake_on_error(side, tag),
        }
    }
}

/// A robot side broke a duty (or the duty could not be judged in three attempts).
#[derive(Debug, Clone)]
pub struct DutyFailure {
    /// The implementation, e.g. `robot_driver`.
    pub robot_side: String,
    /// The duty.
    pub duty: Duty,
    /// What was seen.
    pub reason: String,
}

impl fmt::Display for DutyFailure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "robot side '{}' breaks the duty '{}': {}",
            self.robot_side,
            self.duty.title(),
            self.reason
        )
    }
}

/// Judges `duty` of `side`, repeating an attempt that could not judge it.
pub fn check(side: &RobotSide, duty: Duty) -> Result<(), DutyFailure> {
    let stem: String = side
        .program
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
        .chars()
        .filter(char::is_ascii_alphanumeric)
        .take(8)
        .collect();
    let mut last = String::new();
    for attempt in 1..=ATTEMPTS {
        let tag = format!("conf-{stem}-{}-{attempt}-{}", duty.tag(), fault_tag(side));
        match duty.judge(side, &tag) {
            Verdict::Pass => return Ok(()),
            Verdict::Fail(reason) => {
                return Err(DutyFailure {
                    robot_side: side.name.clone(),
                    duty,
                    reason,
                });
            }
            Verdict::Inconclusive(reason) => {
                eprintln!("{}: attempt {attempt} inconclusive: {reason}", duty.title());
                last = reason;
            }
        }
    }
    Err(DutyFailure {
        robot_side: side.name.clone(),
        duty,
        reason: format!("could not be judged in {ATTEMPTS} attempts; the last: {last}"),
    })
}

/// A short tag of the injected fault, so a faulty and a sound run never share an instance.
fn fault_tag(side: &RobotSide) -> String {
    side.args
        .iter()
        .position(|a| a == "--fault")
        .and_then(|i| side.args.get(i + 1))
        .map_or("ok".to_owned(), |f| f.chars().take(6).collect())
}

/// Panics with the [`DutyFailure`] if `side` breaks `duty`.
pub fn assert_duty(side: &RobotSide, duty: Duty) {
    if let Err(e) = check(side, duty) {
        panic!("{e}");
    }
}

/// One test per [`Duty`] for a robot side: `robot_side_conformance!(name, RobotSide::...)`
/// makes a module `name` with the tests `name::start`, `name::hold_then_brake`, ... The
/// expression may also be an `Option<RobotSide>` ([`RobotSide::from_env`]): with `None` the
/// tests say they were skipped.
#[macro_export]
macro_rules! robot_side_conformance {
    ($module:ident, $side:expr) => {
        $crate::robot_side_conformance!(@tests $module, $side,
            start: Start,
            state_every_tick: StateEveryTick,
            commands_apply_to_their_tick: CommandsApplyToTheirTick,
            hold_then_brake: HoldThenBrake,
            non_finite_refused: NonFiniteRefused,
            torque_saturated: TorqueSaturated,
            tool_spindle: ToolSpindle,
            controller_restart: ControllerRestart,
            clean_shutdown: CleanShutdown,
            brake_at_stop: BrakeAtStop,
            brake_at_end: BrakeAtEnd,
            brake_on_error: BrakeOnError,
        );
    };
    (@tests $module:ident, $side:expr, $($test:ident: $duty:ident,)+) => {
        mod $module {
            use $crate::conformance::{Duty, RobotSide, assert_duty};

            fn side() -> Option<RobotSide> {
                $side.into()
            }

            $(
                #[test]
                fn $test() {
                    match side() {
                        Some(side) => assert_duty(&side, Duty::$duty),
                        None => eprintln!("skipped: no robot side given (ROBOT_SIDE_UNDER_TEST)"),
                    }
                }
            )+
        }
    };
}
