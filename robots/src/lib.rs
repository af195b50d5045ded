//! Robot descriptions shipped with the project.
//!
//! Each robot lives in its own folder (`robots/<name>/`) with an MJCF file and a README that gives
//! the source of every number. The MJCF is the single source of truth: the twin compiles it with
//! MuJoCo and the controller builds its kinematic chain and limits from the same text.

use std::path::PathBuf;

/// The Rethink Sawyer arm with the Rethink electric parallel gripper.
pub mod sawyer {
    use super::*;

    /// MJCF text of the Sawyer, embedded at build time.
    pub const MJCF: &str = include_str!("../sawyer/sawyer.xml");

    /// Path of the MJCF file in the source tree (for users who want to open it).
    pub fn mjcf_path() -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("sawyer")
            .join("sawyer.xml")
    }

    /// Names of the seven arm joints, base to wrist.
    pub const ARM_JOINTS: [&str; 7] = [
        "right_j0", "right_j1", "right_j2", "right_j3", "right_j4", "right_j5", "right_j6",
    ];

    /// Names of the two gripper finger joints (opening of each finger [m], 0 = closed).
    pub const FINGER_JOINTS: [&str; 2] = [
        "right_gripper_l_finger_joint",
        "right_gripper_r_finger_joint",
    ];

    /// Name of the grasp site between the finger pads (the controller's end-effector frame).
    pub const GRASP_SITE: &str = "grasp_site";

    /// Name of the root body of the robot (everything below it is "robot" in segmentation).
    pub const ROOT_BODY: &str = "base";

    /// Name of the gripper actuator (commanded opening per finger [m]).
    pub const GRIPPER_ACTUATOR: &str = "right_gripper_motor";

    /// Per-finger travel [m] from the Rethink URDF (`upper="0.020833"`).
    pub const FINGER_TRAVEL_M: f64 = 0.020833;
}
