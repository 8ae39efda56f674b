//! The conformance suite fails a robot side that breaks a duty, and names that duty: the
//! model driver started with one duty broken on purpose (`--fault NAME`) must fail exactly
//! there.

use system_tests::conformance::{Duty, RobotSide, check};

fn assert_caught(fault: &str, duty: Duty, seen: &str) {
    let side = RobotSide::model_driver().with_fault(fault);
    let err = match check(&side, duty) {
        Err(e) => e,
        Ok(()) => panic!(
            "the suite passed a robot side with --fault {fault} on '{}'",
            duty.title()
        ),
    };
    let message = err.to_string();
    eprintln!("caught as expected: {message}");
    assert_eq!(err.duty, duty, "{message}");
    assert!(message.contains(duty.title()), "{message}");
    assert!(message.contains(&format!("--fault {fault}")), "{message}");
    assert!(message.contains(seen), "{message}");
}

#[test]
fn a_driver_that_never_brakes_fails_the_brake_duty() {
    assert_caught("never-brake", Duty::HoldThenBrake, "must be BRAKED");
}

#[test]
fn a_driver_that_applies_nan_fails_the_refusal_duty() {
    // The NaN reaches the model's dynamics, which give up: the driver stops publishing.
    assert_caught(
        "accept-non-finite",
        Duty::NonFiniteRefused,
        "stopped publishing",
    );
}

#[test]
fn a_driver_that_does_not_saturate_fails_the_saturation_duty() {
    assert_caught("no-saturation", Duty::TorqueSaturated, "TORQUE_SATURATED");
}

#[test]
fn a_driver_that_applies_any_tick_fails_the_own_tick_duty() {
    assert_caught(
        "any-tick",
        Duty::CommandsApplyToTheirTick,
        "named another tick",
    );
}

#[test]
fn a_driver_that_starts_before_the_controller_fails_the_start_duty() {
    assert_caught(
        "start-early",
        Duty::Start,
        "before the controller's command port existed",
    );
}

#[test]
fn a_driver_that_never_brakes_at_stop_fails_the_stop_duty() {
    assert_caught("never-brake-at-stop", Duty::BrakeAtStop, "it is not BRAKED");
    // The same fault leaves the end of an episode and the error path braked: it breaks
    // exactly one duty.
    let side = RobotSide::model_driver().with_fault("never-brake-at-stop");
    for duty in [Duty::BrakeAtEnd, Duty::BrakeOnError] {
        if let Err(e) = check(&side, duty) {
            panic!("{e}");
        }
    }
}

#[test]
fn a_sound_driver_passes_the_duty_the_faults_break() {
    // The control experiment: the same duties against the same binary without a fault.
    for duty in [
        Duty::Start,
        Duty::HoldThenBrake,
        Duty::TorqueSaturated,
        Duty::BrakeAtStop,
    ] {
        if let Err(e) = check(&RobotSide::model_driver(), duty) {
            panic!("{e}");
        }
    }
}
