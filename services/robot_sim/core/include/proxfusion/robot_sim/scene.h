#pragma once
// The simulated world of one trial: table, floor, objects (meshes with their poses, colours and
// IR reflectivity), the camera's true pose and intrinsics, and the AR tag's true and nominal
// mounting on the wrist. Built from a scene file (deploy/scenes/*.textproto) and a seed; the
// same file and seed always give the same world.
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "proxfusion/common/config.h"
#include "proxfusion/common/geometry.h"
#include "proxfusion/mesh/depth_render.h"
#include "proxfusion/mesh/ray_cast.h"
#include "proxfusion/mesh/triangle_mesh.h"
#include "proxfusion/robot/gripper_model.h"
#include "proxfusion/robot_sim/reality_gap.h"
#include "scene.pb.h"

namespace proxfusion::sim {

// The world's meshes and the camera come from the shared mesh library (common/).
using mesh::MeshBvh;
using mesh::RayHit;
using mesh::TriangleMesh;
/// The simulated camera's pinhole intrinsics.
using Intrinsics = mesh::PinholeCamera;

/// One part of how an object resists the fingers (contact and pushing), in the object frame.
struct ContactVolume {
  enum class Kind { kBox, kCylinder } kind = Kind::kBox;
  Vector3 center = Vector3::Zero();        ///< box: its centre (m, object frame)
  Vector3 half_extents = Vector3::Zero();  ///< box: half sizes along the object's axes (m)
  double radius = 0.0;                     ///< cylinder about +z from z = 0 (m)
  double height = 0.0;

  /// A box of `half` half sizes centred at `center`.
  static ContactVolume box(const Vector3& center, const Vector3& half);
  /// A cylinder about the object's +z from z = 0 to `height`.
  static ContactVolume cylinder(double radius, double height);
  /// The part's top above the object's origin (m).
  double top() const { return kind == Kind::kBox ? center.z() + half_extents.z() : height; }
};

/// A mesh's handle: the vertices that stand out of its body. The body's outline radius is the
/// 75th percentile, over 36 sectors of 10 deg about the object's z axis, of each sector's
/// farthest vertex (a handle fills a sector or three, a rim's lip is part of the outline); the
/// handle is every vertex farther than that plus `margin`, when they lie within 90 deg of each
/// other (a non-round body's corners are not a handle). The YCB mug: outline 4.91 cm (the lip
/// varies 4.4-5.0 cm round the rim), handle box x 5.04-6.74 cm, y -1.00-0.46 cm, z 1.5-6.8 cm.
struct MeshHandle {
  bool found = false;
  double body_radius = 0.0;       ///< the body's outline radius (m)
  Vector3 min = Vector3::Zero();  ///< bounding box of the handle's vertices, object frame (m)
  Vector3 max = Vector3::Zero();
  size_t vertices = 0;
  Vector3 center() const { return 0.5 * (min + max); }
};
MeshHandle measure_handle(const TriangleMesh& mesh, double margin = 0.002);

struct SimObject {
  std::string id;
  std::string type;                          ///< "box", "cylinder", "mesh:<file stem>", "basket"
  std::string label;                         ///< what perception should call it ("cube", "mug", ...)
  std::shared_ptr<const TriangleMesh> mesh;  ///< in the object frame (bottom centre at origin)
  std::shared_ptr<const MeshBvh> bvh;
  Isometry3 X_BaseObject = Isometry3::Identity();
  /// Where the object was last set down (trial start, or its release from the gripper): the
  /// reference of `displacement()` and of ground truth's "disturbed".
  Isometry3 X_BaseObject_initial = Isometry3::Identity();
  Eigen::Vector3f color = Eigen::Vector3f::Constant(0.5f);
  double reflectivity = 0.8;
  double mass = 0.01;  ///< kg
  double friction = 0.5;
  bool fixed = false;
  /// The union of these parts resists the fingers: a box, a cylinder, a basket's box, or a
  /// mesh's body cylinder plus its handle's box.
  std::vector<ContactVolume> contact;
  /// A mesh's handle (measure_handle), also the last part of `contact`; not found otherwise.
  MeshHandle handle;
  Vector3 centroid_in_object = Vector3::Zero();  ///< volume centroid
  /// A basket's inside: the box between its walls, from the floor's top to the rim (object
  /// frame, m). Empty (min > max) for every other shape.
  Vector3 inner_min = Vector3::Constant(1.0), inner_max = Vector3::Constant(-1.0);
  bool is_container() const { return (inner_min.array() < inner_max.array()).all(); }
  /// The radius of the object's footprint about its frame's z axis (m): what must clear a
  /// basket's walls and its neighbours when it is placed inside.
  double footprint_radius() const;

  Vector3 centroid_in_base() const { return X_BaseObject * centroid_in_object; }
  /// Distance moved in the table plane since it was last set down (m).
  double displacement() const { return (X_BaseObject.translation() - X_BaseObject_initial.translation()).norm(); }
  /// Height of the top surface above the object's origin (m).
  double height() const;
};

struct TableGeometry {
  double top_z = 0.0;
  double x_min = 0.15, x_max = 1.05, y_min = -0.6, y_max = 0.6;
  double floor_z = -0.75;
  Eigen::Vector3f color = Eigen::Vector3f(0.55f, 0.5f, 0.45f);
  double reflectivity = 0.7;
  bool contains_xy(double x, double y) const { return x >= x_min && x <= x_max && y >= y_min && y <= y_max; }
};

struct TagMounting {
  std::string family = "tag36h11";
  int id = 0;
  double size = 0.06;  ///< black square edge (m)
  Isometry3 X_WristTag_nominal = Isometry3::Identity();
  Isometry3 X_WristTag_true = Isometry3::Identity();
};

struct RobotParameters {
  robot::GripperGeometry gripper;
  Vector3 home_position = Vector3(0.35, 0.35, 0.30);
  double home_yaw = 0.0;
  double home_width = 0.08;
  double max_linear_speed = 0.25, default_linear_speed = 0.10;
  double max_angular_speed = 1.5, default_angular_speed = 0.8;
  double gripper_speed = 0.05;
  Vector3 workspace_min = Vector3(0.1, -0.6, -0.05);
  Vector3 workspace_max = Vector3(1.0, 0.6, 0.8);
  double push_compression = 0.0015;
  double grasp_stop_compression = 0.0004;
  double grasp_squeeze_compression = 0.0012;
};

struct World {
  std::string scene_name;
  uint32_t seed = 0;
  TableGeometry table;
  std::vector<SimObject> objects;
  Intrinsics intrinsics;
  Isometry3 X_BaseCamera = Isometry3::Identity();  ///< true pose of the optical frame
  double camera_fps = 15.0;
  TagMounting tag;
  RobotParameters robot;
  pb::FingerSensorModel finger_sensors;
  pb::DepthNoise depth_noise;
  /// The reality gap's sources of this seed (each disabled unless the scene turns it on).
  CameraTruth camera_truth;
  ArmTruth arm_truth;
  FingerTruth finger_truth;
  Vector3 light_direction = Vector3(0.3, 0.2, 1.0).normalized();

  SimObject* find(const std::string& id);
};

/// An object's centroid in the arm's own frame: where the arm reports the point between its
/// fingertips, the tool pointing down, when that point truly is on the centroid (base frame, m;
/// ArmTruth::reported_point). What touch finds; the centroid itself without arm errors.
Vector3 centroid_in_arm_frame(const World& world, const SimObject& object);

/// Caches meshes by path, so trials do not re-read them.
class MeshCache {
 public:
  std::shared_ptr<const TriangleMesh> load(const std::string& path, double scale);

 private:
  std::map<std::pair<std::string, double>, std::shared_ptr<const TriangleMesh>> meshes_;
};

/// Reads and validates a scene file. Throws ConfigError naming file, line and field (unknown
/// object types and negative sizes through the schema; missing meshes, objects without a shape,
/// impossible layouts here).
struct SceneFile {
  std::shared_ptr<pb::Scene> scene;
  std::shared_ptr<ConfigFile> config;  ///< field locations for error messages
  std::string path;
};
SceneFile load_scene_file(const std::string& path);

/// Builds the world of a trial. `seed` draws random layouts, poses and the random part of the
/// tag mounting error. Throws ConfigError (with the file's locations) when the scene cannot be
/// built, e.g. a mesh that does not exist or a layout that cannot be placed.
World build_world(const SceneFile& file, uint32_t seed, MeshCache& meshes);

/// The shared data folder: $PROXFUSION_SHARED_DATA, else the build's default.
std::string shared_data_dir();

}  // namespace proxfusion::sim
