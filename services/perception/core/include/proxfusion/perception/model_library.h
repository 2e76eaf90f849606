#pragma once
// The model library of the recogniser: one entry per object it can label, each with keypoints and
// SHOT descriptors of several partial views and a dense surface for pose refinement and
// verification, all in the model's frame (metres; the YCB convention: bottom at z = 0).
//
// Built ahead of time by `proxfusion build-models` (build_library from a ModelLibrarySpec) and
// stored as one binary Protobuf file (proxfusion.pb.ModelLibrary); the service only loads it.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "proxfusion/mesh/depth_render.h"
#include "proxfusion/mesh/triangle_mesh.h"
#include "proxfusion/perception/features.h"

namespace proxfusion::pb {
class ModelLibrarySpec;
}

namespace proxfusion::perception {

struct Model {
  std::string name;    ///< the label
  std::string source;  ///< what it was built from
  Points dense;        ///< surface seen from any view, thinned to dense_spacing
  Points keypoints;
  std::vector<float> descriptors;  ///< kDescriptorSize per keypoint
  int views = 0;
  Vector3 min_corner = Vector3::Zero(), max_corner = Vector3::Zero();
  bool has_handle = false;
  double body_radius = 0.0;                   ///< has_handle: body radius about the axis (m)
  Vector3 body_axis_point = Vector3::Zero();  ///< has_handle: a point of the vertical body axis
  /// Touch recognition (touch_recognition.h) tries this model when no candidates are named: the
  /// dense surface covers the model all round above its bottom (mesh and primitive models).
  bool touch = true;
  double diameter() const { return (max_corner - min_corner).norm(); }
};

struct ModelLibrary {
  FeatureParams features;
  double keypoint_spacing = 0.006;  ///< model keypoint spacing used (m)
  double dense_spacing = 0.002;
  std::vector<Model> models;
  /// Index of the model named `name`, or -1.
  int find(const std::string& name) const;
};

struct ViewOptions {
  int azimuths = 8;
  std::vector<double> elevations_deg = {30.0, 50.0};
  double distance_m = 1.0;
  mesh::PinholeCamera camera;
};

/// A model rendered from every view of `views` (camera on a sphere around the mesh's centre) with
/// the shared z-buffer renderer. Keypoints `keypoint_spacing` apart (0: the library's).
Model build_mesh_model(const std::string& name, const mesh::TriangleMesh& mesh, const ViewOptions& views,
                       const ModelLibrary& params, bool has_handle, double keypoint_spacing = 0);
/// A model from one recorded view (a PCD model) seen from `viewpoint`.
Model build_view_model(const std::string& name, const Points& view, const Eigen::Vector3f& viewpoint,
                       const ModelLibrary& params, double keypoint_spacing = 0);
/// Radius and axis of a vertical body with a handle along +x: a circle of the points of the
/// half-space x <= axis (away from the handle) in the middle of the height. Throws when it fails.
void measure_body(Model* model);

class LibraryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Builds every model of `spec`. A file path that starts with "${PROXFUSION_SHARED_DATA}" is in
/// `shared_data_dir` (the scene files' convention); other relative paths are relative to
/// `spec_dir`. Throws LibraryError.
ModelLibrary build_library(const pb::ModelLibrarySpec& spec, const std::string& spec_dir,
                           const std::string& shared_data_dir);
void save_library(const ModelLibrary& library, const std::string& path);
/// Throws LibraryError naming the file when it is missing, unreadable or inconsistent.
ModelLibrary load_library(const std::string& path);

}  // namespace proxfusion::perception
