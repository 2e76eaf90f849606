#pragma once
// The arithmetic of Table I, apart from the robot: which vision object is which cube (for
// evaluation, against ground truth), the average offset of vision centroids seen through an
// extrinsic to the true centroids, the rows over seeds (mean and standard deviation), and the
// report as JSON, a text table and pictures (Fig. 5 left and right, seen from above).
#include <optional>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/coordinator/camera_to_base.h"
#include "report.pb.h"

namespace proxfusion::coordinator {

struct TruthCube {
  std::string id;
  Vector3 centroid = Vector3::Zero();      ///< base frame
  Vector3 centroid_arm = Vector3::Zero();  ///< the same point in the arm's own frame (GroundTruth)
};

struct VisionCube {
  uint32_t track_id = 0;
  Vector3 p_camera = Vector3::Zero();  ///< vision centroid, camera optical frame (averaged over frames)
  /// vision_centroid MODEL_CENTER: the recognised cube's centre minus the centroid, averaged over
  /// frames, in perception's output frame (base through the extrinsics it used).
  Vector3 model_offset_base = Vector3::Zero();
  int truth_index = -1;  ///< matched ground-truth cube, or -1
};

/// Matches each vision object (through `X_BaseCamera`) to the nearest unmatched true cube within
/// `max_distance`, nearest pairs first. Sets VisionCube::truth_index.
void match_to_truth(std::vector<VisionCube>& vision, const std::vector<TruthCube>& truth, const Isometry3& X_BaseCamera,
                    double max_distance);

/// Which truth an offset is measured against. kWorld: the cube's true centre. kArm: the same
/// centre in the arm's own frame, where touch finds it and where a robot acting on vision must
/// send its tool; the paper's "actual centroid relative to the robot" is this one. The two differ
/// only by the arm's kinematic error, which no camera calibration can remove.
enum class TruthFrame { kWorld, kArm };

/// Mean and largest distance (m) from X_BaseCamera * p_camera (with its camera scale) to the matched true centroids.
struct Offsets {
  double mean = 0.0;
  double max = 0.0;
  size_t count = 0;
};
Offsets offsets(const std::vector<VisionCube>& vision, const std::vector<TruthCube>& truth,
                const CameraToBase& X_BaseCamera, TruthFrame frame = TruthFrame::kWorld);

/// Rows over seeds: for each k, mean and sd of the seeds' mean offsets (cm). The paper's figures
/// are attached for comparison.
std::vector<pb::TableRow> aggregate_rows(const std::vector<pb::SeedRun>& runs);

/// The paper's Table I, average offset per cubes verified (cm).
const std::vector<double>& paper_table1();
/// The update type the paper's Table I names for k cubes verified.
std::string paper_update(uint32_t k);

/// Table I as text, beside the paper's numbers.
std::string format_table(const pb::SceneCalibrationReport& report);
/// Protobuf JSON of the report into `path`. Throws std::runtime_error.
void write_json(const google::protobuf::Message& message, const std::string& path);
/// A top view (x forward, y left) of the true cubes and their vision centroids through the raw
/// (before) or the final corrected (after) extrinsics, with the offset drawn as a line.
void draw_offsets(const pb::SeedRun& run, bool corrected, const std::string& path);

}  // namespace proxfusion::coordinator
