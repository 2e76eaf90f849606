#pragma once
// perception's DDS side: the camera's plain frame (PlainRgbdFrame, back-projected here) or, for
// a camera chain that only publishes ROS types, its organized XYZRGB PointCloud2 in
// (config camera_input), through the current camera extrinsics,
// DetectedObjectArray, TablePlane and (only while someone subscribes) the clusters' points out.
// IDL types <-> core types here; no PCL and no Fast DDS header.
//
// Extrinsics: the corrected X_BaseCamera (calibration) when it has been received, the raw one
// (AR tag) otherwise, none (results in the camera frame) when neither has; the choice is in every
// DetectedObjectArray (extrinsics_source, extrinsics_stamp, header.frame_id). Extrinsics whose
// child frame is not the cloud's frame are not used (counted as extrinsics/frame_mismatch).
// With the corrected extrinsics comes the calibration's camera scale (CalibrationStatus
// camera_xy_scale, a focal-length correction): the cloud's x and y are multiplied by it before
// the pipeline, but only while the status's corrected extrinsics are the ones in use (counted as
// frames/camera_scaled), so a scale is never applied with extrinsics it was not fitted with.
// Everything perception publishes in the camera frame (centroid_camera) is then the scaled one.
//
// Bad input never throws: a malformed cloud (sizes that disagree, a header claiming more than
// msgs::kMaxPayloadBytes, missing or non-FLOAT32 x/y/z, empty, (nearly) no finite point) and a
// malformed transform are dropped, counted as "malformed/<topic>" and logged (throttled).
// Frames without a table are counted as "frames/no_table" and publish nothing. Clouds that arrive
// while one is processed wait in a mailbox of one: older ones are dropped and counted by the
// transport as "dropped/<topic>", so the service always works on the latest frame.
#include <functional>
#include <memory>
#include <string>

#include "perception.pb.h"
#include "proxfusion/perception/pipeline.h"
#include "proxfusion/perception/sharing.h"
#include "proxfusion/transport/node.h"

namespace proxfusion::perception {

/// PointCloud2 -> Cloud (x, y, z FLOAT32 at any offset; rgb or rgba, FLOAT32 or UINT32, optional).
/// Returns "" when usable, else why not.
std::string from_point_cloud2(const sensor_msgs::msg::PointCloud2& msg, Cloud* cloud);

/// PlainRgbdFrame -> organized Cloud (every pixel back-projected; NaN where depth is 0).
/// Returns "" when usable, else why not (msgs::validate_plain_frame).
std::string from_plain_frame(const proxfusion_msgs::msg::PlainRgbdFrame& frame, Cloud* cloud);

/// Points of the given objects in the output frame: x y z rgb (FLOAT32, rgb packed as PCL does)
/// and track_id (UINT32), point_step 20, unorganized.
sensor_msgs::msg::PointCloud2 clusters_to_point_cloud2(const Cloud& cloud, const FrameResult& frame,
                                                       const Isometry3& X_OutCamera,
                                                       const std_msgs::msg::Header& header);

/// This replica's share of the frames now (perception/sharing.h); asked on every frame.
using ShareProvider = std::function<ReplicaShare()>;

class PerceptionAdapter {
 public:
  /// Subscribes and advertises on `node` with the config's topics. `library` may be null when
  /// recognition is disabled. With `share` (replicas sharing the frames), the adapter processes
  /// only the frames of its share (the others are counted as frames/other_replicas), gives track
  /// ids from its slot, and takes in the other replicas' objects (subscribing to its own output
  /// topic) so that all of them keep one set of track ids and labels.
  PerceptionAdapter(Node& node, const pb::PerceptionConfig& config, std::shared_ptr<const ModelLibrary> library,
                    ShareProvider share = nullptr);

  /// What the input subscription does with a cloud or a frame (public for tests and benchmarks).
  void on_cloud(const sensor_msgs::msg::PointCloud2& msg);
  /// `check`: whether the frame's memory was still the writer's once read (subscribe_in_place).
  void on_frame(const proxfusion_msgs::msg::PlainRgbdFrame& msg, const SampleCheck& check);
  void on_extrinsics(const geometry_msgs::msg::TransformStamped& msg, bool corrected);
  void on_calibration_status(const proxfusion_msgs::msg::CalibrationStatus& msg);
  /// Another replica's (or this one's own) published objects, when sharing.
  void on_shared_objects(const proxfusion_msgs::msg::DetectedObjectArray& msg);

  const Pipeline& pipeline() const { return pipeline_; }

 private:
  struct Extrinsics {
    bool received = false;
    Isometry3 X_ParentCamera = Isometry3::Identity();
    std::string parent, child;
    StampNs stamp = 0;
  };

  /// Runs the pipeline on cloud_ (filled from a message of `topic`; `problem` non-empty when it
  /// was not usable) and publishes the results.
  void process_cloud(std::string problem, StampNs stamp, const std::string& cloud_frame, const std::string& topic);
  /// False (counted) when the frame of `stamp` is another replica's to process.
  bool is_mine(StampNs stamp);

  Diagnostics& diagnostics_;
  pb::PerceptionConfig config_;
  Pipeline pipeline_;
  Extrinsics raw_, corrected_;
  struct CameraScale {
    bool received = false;
    Isometry3 X_BaseCamera_corrected = Isometry3::Identity();  ///< the extrinsics it was fitted with
    double xy_scale = 1.0;
  };
  CameraScale camera_scale_;
  Cloud cloud_;  // reused between frames
  ShareProvider share_;
  Publisher<proxfusion_msgs::msg::DetectedObjectArray> objects_pub_;
  Publisher<proxfusion_msgs::msg::TablePlane> table_pub_;
  Publisher<sensor_msgs::msg::PointCloud2> clusters_pub_;
  Subscription input_sub_, raw_sub_, corrected_sub_, status_sub_, shared_sub_;
};

}  // namespace proxfusion::perception
