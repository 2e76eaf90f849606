#pragma once
// Synthetic RGB-D scenes for perception tests: a table, a floor, boxes and meshes seen by a pinhole
// camera, ray-cast (only surfaces the camera sees), with Kinect-like depth noise. This stands in
// for the simulator's renders until robot_sim publishes them; tests build a scene, render it to an
// organized cloud in the camera's optical frame, and compare results with the scene's ground
// truth. Ray-cast, independent of the z-buffer renderer the model library uses
// (proxfusion/mesh/depth_render.h), so a bug there cannot hide in both the models and the scenes.
#include <cstdint>
#include <string>
#include <vector>

#include "proxfusion/mesh/depth_render.h"
#include "proxfusion/mesh/triangle_mesh.h"
#include "proxfusion/perception/cloud.h"
#include "proxfusion/perception/pipeline.h"

namespace proxfusion::perception::testing {

struct SceneObject {
  std::string name;
  /// Pose of the object's frame in the world (base) frame; bottom centre, like the YCB meshes.
  Isometry3 X_WorldObject = Isometry3::Identity();
  /// A box of this size (bottom face at z = 0 of its frame, centred in x and y)...
  Vector3 box_size = Vector3::Zero();
  /// ...or a mesh (not owned; must outlive render()).
  const mesh::TriangleMesh* mesh = nullptr;
  uint32_t rgb = 0xA0522D;
};

struct SyntheticScene {
  mesh::PinholeCamera camera;
  Isometry3 X_WorldCamera = Isometry3::Identity();  ///< optical frame (z forward, x right, y down)
  double table_height = 0.0;                        ///< table top at world z
  Eigen::Vector2d table_center = Eigen::Vector2d::Zero();
  Eigen::Vector2d table_size = Eigen::Vector2d(1.6, 1.2);  ///< x, y (m)
  bool floor = true;
  double floor_height = -0.75;
  std::vector<SceneObject> objects;
  /// Depth noise: this times sigma_z(z) = 0.0012 + 0.0019 (z - 0.4)^2 m (Nguyen et al. 2012).
  double noise_scale = 1.0;
  bool quantize_mm = true;  ///< depth in whole millimetres, like a 16UC1 depth image
  uint32_t seed = 1;
};

struct RenderedScene {
  Cloud cloud;                                 ///< organized, camera optical frame, NaN = no return
  std::vector<int> object_of_pixel;            ///< -1: table, floor or nothing; else the object's index
  std::vector<Eigen::Vector3f> hit_in_object;  ///< where the pixel's ray hit, in the object's frame
};

RenderedScene render(const SyntheticScene& scene);

/// The pipeline's defaults (the schema's) without the per-frame recognition budget: every object
/// of a frame is recognised, for tests and benchmarks that look at one frame.
inline PipelineParams every_object_params() {
  PipelineParams params;
  params.max_recognitions_per_frame = 0;
  return params;
}

/// Camera optical frame at `distance` from `target`, `elevation_deg` above the horizontal, from
/// the direction `azimuth_deg` (about +z from +x), looking at the target, image up = world up.
Isometry3 camera_looking_at(const Vector3& target, double distance, double elevation_deg, double azimuth_deg);

/// The standard test view: a 1.6 x 1.2 m table, top at world z = 0, centred on kTableTarget; the
/// camera 1 m from the target, 40 degrees above the table, on the +x side, looking at it.
inline const Vector3 kTableTarget(0.6, 0.0, 0.0);
SyntheticScene tabletop_scene(uint32_t seed = 1);

/// Adds `count` cubes of side `size` (m) at seeded random places within +-`spread` of the target,
/// at least 7 cm apart, with random yaw; returns their centres (world frame).
std::vector<Vector3> add_cubes(SyntheticScene* scene, int count, uint32_t seed, double size = 0.025,
                               double spread = 0.15);

/// Pixels of object `index` whose hit point satisfies `predicate` (in the object's frame).
template <class Predicate>
int count_pixels(const RenderedScene& rendered, int index, Predicate predicate) {
  int n = 0;
  for (size_t i = 0; i < rendered.object_of_pixel.size(); ++i) {
    if (rendered.object_of_pixel[i] == index && is_finite(rendered.cloud.points[i]) &&
        predicate(rendered.hit_in_object[i]))
      ++n;
  }
  return n;
}

}  // namespace proxfusion::perception::testing
