//! The robot-side conformance suite against every robot side of the workspace: the simulator
//! on its own clock and the simulator-free model driver. A new robot side (a hardware driver)
//! gets the same tests with one more line.

use system_tests::robot_side_conformance;

robot_side_conformance!(sim_realtime, RobotSide::sim_realtime());
robot_side_conformance!(model_driver, RobotSide::model_driver());
