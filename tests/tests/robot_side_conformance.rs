//! The robot-side conformance suite against every robot side of the workspace: the simulator
//! on its own clock and the simulator-free model driver. A new robot side (a hardware driver)
//! gets the same tests with one more line here, or without one through the environment:
//! `ROBOT_SIDE_UNDER_TEST="/path/to/driver --peers rt_controller"` runs the `external` tests
//! against it (they are skipped when it is not set).

use system_tests::robot_side_conformance;

robot_side_conformance!(sim_realtime, RobotSide::sim_realtime());
robot_side_conformance!(model_driver, RobotSide::model_driver());
robot_side_conformance!(external, RobotSide::from_env());
