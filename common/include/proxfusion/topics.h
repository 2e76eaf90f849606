#pragma once
// Default topic names (DDS topics; the "rt/" prefix is what ROS 2 uses for its topics, so ROS 2
// tools see them as /camera/points etc.). Every service takes its topic names from its config,
// whose defaults are these; a second camera chain renames its topics in its own config.
namespace proxfusion::topics {

// robot_sim device streams (a real robot replaces these with its own drivers)
inline constexpr const char* kSimRgbd = "rt/sim/camera/rgbd";            // RgbdFrame
inline constexpr const char* kSimFingerCounts = "rt/sim/finger/counts";  // FingerRawCounts
inline constexpr const char* kSimGroundTruth = "rt/sim/ground_truth";    // SimGroundTruth (evaluation only)
inline constexpr const char* kSimCommand = "rt/sim/command";             // SimCommand

// robot driver interface (the simulator, or a real robot's driver)
inline constexpr const char* kArmCommand = "rt/robot/arm/command";          // ArmCommand
inline constexpr const char* kArmState = "rt/robot/arm/state";              // ArmState
inline constexpr const char* kGripperCommand = "rt/robot/gripper/command";  // GripperCommand
inline constexpr const char* kGripperState = "rt/robot/gripper/state";      // GripperState
inline constexpr const char* kJointStates = "rt/joint_states";              // sensor_msgs/JointState
inline constexpr const char* kTf = "rt/tf";                                 // tf2_msgs/TFMessage

// camera_capture
inline constexpr const char* kColorImage = "rt/camera/color/image_raw";    // Image rgb8
inline constexpr const char* kDepthImage = "rt/camera/depth/image_raw";    // Image 16UC1 (mm)
inline constexpr const char* kCameraInfo = "rt/camera/color/camera_info";  // CameraInfo
inline constexpr const char* kPoints = "rt/camera/points";                 // PointCloud2 XYZRGB, organized
inline constexpr const char* kCameraFrame = "rt/camera/frame";             // PlainRgbdFrame (data-sharing)

// artag_extrinsics
inline constexpr const char* kRawExtrinsics = "rt/artag/extrinsics";                 // TransformStamped X_BaseCamera
inline constexpr const char* kRawExtrinsicsQuality = "rt/artag/extrinsics_quality";  // ExtrinsicsQuality
inline constexpr const char* kTagDetections = "rt/artag/detections";                 // TagDetectionArray

// perception
inline constexpr const char* kObjects = "rt/perception/objects";    // DetectedObjectArray
inline constexpr const char* kTable = "rt/perception/table";        // TablePlane
inline constexpr const char* kClusters = "rt/perception/clusters";  // PointCloud2 (only when subscribed)

// finger_sensing
inline constexpr const char* kFingerState = "rt/finger/state";                 // FingerState
inline constexpr const char* kProximityPoints = "rt/finger/proximity_points";  // PointCloud2
inline constexpr const char* kScanRequest = "rt/finger/scan/request";          // ProximityScanRequest
inline constexpr const char* kScanReply = "rt/finger/scan/reply";              // ProximityScanReply
inline constexpr const char* kFingerCalibrationRequest = "rt/finger/calibration/request";
inline constexpr const char* kFingerCalibrationReply = "rt/finger/calibration/reply";

// calibration
inline constexpr const char* kCorrectedExtrinsics = "rt/calibration/extrinsics";  // TransformStamped
inline constexpr const char* kCalibrationStatus = "rt/calibration/status";        // CalibrationStatus
inline constexpr const char* kCalibrationGoal = "rt/calibration/goal";
inline constexpr const char* kCalibrationFeedback = "rt/calibration/feedback";
inline constexpr const char* kCalibrationResult = "rt/calibration/result";
inline constexpr const char* kCalibrationCancel = "rt/calibration/cancel";

// exploration
inline constexpr const char* kExplorationGoal = "rt/exploration/goal";
inline constexpr const char* kExplorationFeedback = "rt/exploration/feedback";
inline constexpr const char* kExplorationResult = "rt/exploration/result";
inline constexpr const char* kExplorationCancel = "rt/exploration/cancel";

// every service's heartbeat
inline constexpr const char* kDiagnostics = "rt/proxfusion/diagnostics";  // ServiceDiagnostics, keyed by instance

// active/standby replicas' election (LeadershipAnnouncement, keyed by group and replica)
inline constexpr const char* kLeadership = "rt/proxfusion/leadership";

// coordinator
inline constexpr const char* kExperimentProgress = "rt/experiment/progress";  // ExperimentProgress

}  // namespace proxfusion::topics
