#include "proxfusion/robot_sim/scene.h"

#include <sys/stat.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "proxfusion/common/config.h"
#include "proxfusion/common/proto_geometry.h"

namespace proxfusion::sim {

namespace {

Eigen::Vector3f to_color(const pb::Color& c, const Eigen::Vector3f& fallback, bool present) {
  return present ? Eigen::Vector3f(static_cast<float>(c.r()), static_cast<float>(c.g()), static_cast<float>(c.b()))
                 : fallback;
}

bool file_exists(const std::string& path) {
  struct stat info {};
  return stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

std::string expand_mesh_path(const std::string& raw, const std::string& scene_dir) {
  const std::string token = "${PROXFUSION_SHARED_DATA}";
  if (raw.rfind(token, 0) == 0) return shared_data_dir() + raw.substr(token.size());
  return resolve_path(scene_dir, raw);
}

struct Builder {
  const SceneFile& file;
  const ConfigFile& config;
  MeshCache& meshes;
  std::mt19937_64 rng;

  SimObject make_object(const pb::SceneObject& spec, const std::string& field) {
    SimObject object;
    object.id = spec.id();
    object.label = spec.label();
    object.reflectivity = spec.reflectivity();
    object.mass = spec.mass();
    object.friction = spec.friction();
    object.fixed = spec.fixed();
    object.color = to_color(spec.color(), Eigen::Vector3f(0.6f, 0.45f, 0.3f), spec.has_color());
    switch (spec.shape_case()) {
      case pb::SceneObject::kBox: {
        const Vector3 size(spec.box().size_x(), spec.box().size_y(), spec.box().size_z());
        object.type = "box";
        object.mesh = std::make_shared<TriangleMesh>(mesh::make_box(size));
        object.contact = {ContactVolume::box(Vector3(0, 0, 0.5 * size.z()), 0.5 * size)};
        object.centroid_in_object = Vector3(0, 0, 0.5 * size.z());
        break;
      }
      case pb::SceneObject::kCylinder: {
        const auto& c = spec.cylinder();
        object.type = "cylinder";
        object.mesh =
            std::make_shared<TriangleMesh>(mesh::make_cylinder(c.radius(), c.height(), static_cast<int>(c.segments())));
        object.contact = {ContactVolume::cylinder(c.radius(), c.height())};
        object.centroid_in_object = Vector3(0, 0, 0.5 * c.height());
        break;
      }
      case pb::SceneObject::kMesh: {
        const std::string path = expand_mesh_path(spec.mesh().path(), directory_of(file.path));
        if (!file_exists(path)) config.fail(field + ".mesh.path", "no mesh file at " + path);
        try {
          object.mesh = meshes.load(path, spec.mesh().scale());
        } catch (const std::exception& error) {
          config.fail(field + ".mesh.path", error.what());
        }
        std::string stem = path.substr(path.find_last_of('/') + 1);
        stem = stem.substr(0, stem.find('.'));
        object.type = "mesh:" + stem;
        const auto [lo, hi] = object.mesh->bounds();
        object.handle = measure_handle(*object.mesh);
        double radius = spec.mesh().contact_radius();
        if (radius <= 0 && object.handle.found) {
          radius = object.handle.body_radius;  // the handle has a part of its own
        } else if (radius <= 0) {
          radius = 0;
          for (const auto& v : object.mesh->vertices)
            radius = std::max(radius, std::hypot(double(v.x()), double(v.y())));
        }
        object.contact = {ContactVolume::cylinder(radius, hi.z())};
        if (object.handle.found) {
          const MeshHandle& h = object.handle;
          object.contact.push_back(ContactVolume::box(h.center(), 0.5 * (h.max - h.min)));
        }
        object.centroid_in_object = 0.5 * (lo + hi).cast<double>();
        break;
      }
      case pb::SceneObject::kBasket: {
        const auto& b = spec.basket();
        const Vector3 size(b.size_x(), b.size_y(), b.size_z());
        if (2 * b.wall_thickness() >= std::min(size.x(), size.y())) {
          config.fail(field + ".basket.wall_thickness", "walls thicker than half the basket");
        }
        object.type = "basket";
        object.mesh = std::make_shared<TriangleMesh>(mesh::make_basket(size, b.wall_thickness()));
        // The floor and the four walls, as make_basket builds them: the fingers go inside, and
        // driving one into a wall or the floor is a collision (the basket is fixed).
        const double w = b.wall_thickness(), zc = 0.5 * size.z();
        object.contact = {
            ContactVolume::box(Vector3(0, 0, 0.5 * w), 0.5 * Vector3(size.x(), size.y(), w)),
            ContactVolume::box(Vector3(0.5 * (size.x() - w), 0, zc), 0.5 * Vector3(w, size.y(), size.z())),
            ContactVolume::box(Vector3(-0.5 * (size.x() - w), 0, zc), 0.5 * Vector3(w, size.y(), size.z())),
            ContactVolume::box(Vector3(0, 0.5 * (size.y() - w), zc), 0.5 * Vector3(size.x() - 2 * w, w, size.z())),
            ContactVolume::box(Vector3(0, -0.5 * (size.y() - w), zc), 0.5 * Vector3(size.x() - 2 * w, w, size.z()))};
        object.inner_min = Vector3(-0.5 * size.x() + w, -0.5 * size.y() + w, w);
        object.inner_max = Vector3(0.5 * size.x() - w, 0.5 * size.y() - w, size.z());
        object.centroid_in_object = Vector3(0, 0, 0.5 * size.z());
        object.fixed = true;  // fingers go inside it; its walls are obstacles, not pushable
        break;
      }
      case pb::SceneObject::SHAPE_NOT_SET:
        config.fail(field, "object '" + spec.id() + "' has no shape (box, cylinder, mesh or basket)");
    }
    object.bvh = std::make_shared<MeshBvh>(object.mesh);
    object.X_BaseObject = to_eigen(spec.pose());
    return object;
  }

  void rest_on(SimObject& object, const pb::SceneObject& spec, const World& world, const std::string& field) {
    if (!spec.on_table() && spec.stacked_on().empty()) return;
    const double yaw = spec.pose().has_quaternion() ? yaw_of(object.X_BaseObject.linear()) : spec.pose().rpy().z();
    double z = world.table.top_z;
    if (!spec.stacked_on().empty()) {
      const SimObject* below = nullptr;
      for (const auto& o : world.objects) {
        if (o.id == spec.stacked_on()) below = &o;
      }
      if (!below) config.fail(field + ".stacked_on", "no object '" + spec.stacked_on() + "' listed before it");
      z = below->X_BaseObject.translation().z() + below->height();
    }
    const Vector3 p(object.X_BaseObject.translation().x(), object.X_BaseObject.translation().y(), z);
    object.X_BaseObject = Isometry3::Identity();
    object.X_BaseObject.linear() = rotation_z(yaw);
    object.X_BaseObject.translation() = p;
  }
};

}  // namespace

ContactVolume ContactVolume::box(const Vector3& center, const Vector3& half) {
  ContactVolume v;
  v.kind = Kind::kBox;
  v.center = center;
  v.half_extents = half;
  return v;
}

ContactVolume ContactVolume::cylinder(double radius, double height) {
  ContactVolume v;
  v.kind = Kind::kCylinder;
  v.radius = radius;
  v.height = height;
  return v;
}

double SimObject::footprint_radius() const {
  double radius = 0.0;
  for (const auto& part : contact) {
    radius = std::max(radius, part.kind == ContactVolume::Kind::kCylinder
                                  ? part.radius
                                  : std::hypot(std::abs(part.center.x()) + part.half_extents.x(),
                                               std::abs(part.center.y()) + part.half_extents.y()));
  }
  return radius;
}

double SimObject::height() const {
  double top = 0.0;
  for (const auto& part : contact) top = std::max(top, part.top());
  return top;
}

MeshHandle measure_handle(const TriangleMesh& mesh, double margin) {
  MeshHandle handle;
  constexpr int kSectors = 36;
  std::array<double, kSectors> farthest{};
  const auto sector = [](double x, double y) {
    const int s = static_cast<int>(std::floor((std::atan2(y, x) + M_PI) / (2 * M_PI) * kSectors));
    return std::clamp(s, 0, kSectors - 1);
  };
  for (const auto& v : mesh.vertices) {
    const double r = std::hypot(double(v.x()), double(v.y()));
    double& f = farthest[static_cast<size_t>(sector(v.x(), v.y()))];
    f = std::max(f, r);
  }
  std::array<double, kSectors> sorted = farthest;
  std::sort(sorted.begin(), sorted.end());
  handle.body_radius = sorted[(3 * (kSectors - 1)) / 4];
  if (handle.body_radius <= 0) return handle;
  // The outliers, and the angular span they cover (the largest gap between them is outside it).
  std::vector<double> bearings;
  handle.min = Vector3::Constant(std::numeric_limits<double>::infinity());
  handle.max = -handle.min;
  for (const auto& v : mesh.vertices) {
    const Vector3 p = v.cast<double>();
    if (std::hypot(p.x(), p.y()) <= handle.body_radius + margin) continue;
    bearings.push_back(std::atan2(p.y(), p.x()));
    handle.min = handle.min.cwiseMin(p);
    handle.max = handle.max.cwiseMax(p);
  }
  handle.vertices = bearings.size();
  if (bearings.size() < 8) return handle;
  std::sort(bearings.begin(), bearings.end());
  double largest_gap = bearings.front() + 2 * M_PI - bearings.back();
  for (size_t i = 1; i < bearings.size(); ++i) largest_gap = std::max(largest_gap, bearings[i] - bearings[i - 1]);
  handle.found = 2 * M_PI - largest_gap <= 0.5 * M_PI;
  return handle;
}

SimObject* World::find(const std::string& id) {
  for (auto& object : objects) {
    if (object.id == id) return &object;
  }
  return nullptr;
}

std::shared_ptr<const TriangleMesh> MeshCache::load(const std::string& path, double scale) {
  auto& slot = meshes_[{path, scale}];
  if (!slot) slot = std::make_shared<TriangleMesh>(mesh::load_obj(path, scale));
  return slot;
}

std::string shared_data_dir() {
  if (const char* env = std::getenv("PROXFUSION_SHARED_DATA"); env && *env) return env;
#ifdef PROXFUSION_SHARED_DATA_DIR
  return PROXFUSION_SHARED_DATA_DIR;
#else
  return "../shared/data";
#endif
}

SceneFile load_scene_file(const std::string& path) {
  SceneFile file;
  file.path = path;
  file.scene = std::make_shared<pb::Scene>();
  // Schema rules (sizes, ranges) and unknown fields (e.g. an unknown object type) fail here.
  file.config = std::make_shared<ConfigFile>(ConfigFile::load(path, file.scene.get()));
  return file;
}

Vector3 centroid_in_arm_frame(const World& world, const SimObject& object) {
  return world.arm_truth.reported_point(object.centroid_in_base(),
                                        Vector3(0.0, 0.0, -world.robot.gripper.finger_length));
}

World build_world(const SceneFile& file, uint32_t seed, MeshCache& meshes) {
  const ConfigFile& config = *file.config;
  const pb::Scene& scene = *file.scene;
  Builder builder{file, config, meshes, std::mt19937_64(seed)};
  World world;
  world.scene_name = scene.name();
  world.seed = seed;

  const auto& t = scene.table();
  world.table.top_z = t.top_z();
  world.table.x_min = t.center_x() - 0.5 * t.size_x();
  world.table.x_max = t.center_x() + 0.5 * t.size_x();
  world.table.y_min = t.center_y() - 0.5 * t.size_y();
  world.table.y_max = t.center_y() + 0.5 * t.size_y();
  world.table.floor_z = t.top_z() - t.height_above_floor();
  world.table.color = to_color(t.color(), world.table.color, t.has_color());
  world.table.reflectivity = t.reflectivity();

  // Objects inside a basket: their pose in the basket's frame, composed with the basket's once
  // every random pose is drawn (the basket's own included).
  struct Inside {
    size_t container;
    Isometry3 X_ContainerObject;
  };
  std::map<size_t, Inside> inside;
  const auto fits_inside = [&](size_t o, const Inside& in, double clearance) {
    const SimObject& c = world.objects[in.container];
    const double r = world.objects[o].footprint_radius() + clearance;
    const Vector3 p = in.X_ContainerObject.translation();
    return p.x() - r >= c.inner_min.x() && p.x() + r <= c.inner_max.x() && p.y() - r >= c.inner_min.y() &&
           p.y() + r <= c.inner_max.y();
  };
  for (int i = 0; i < scene.object_size(); ++i) {
    const std::string field = "object[" + std::to_string(i) + "]";
    const pb::SceneObject& spec = scene.object(i);
    SimObject object = builder.make_object(spec, field);
    if (world.find(object.id)) config.fail(field + ".id", "id '" + object.id + "' is used twice");
    if (!spec.inside().empty()) {
      const SimObject* container = world.find(spec.inside());
      if (!container) config.fail(field + ".inside", "no object '" + spec.inside() + "' listed before it");
      if (!container->is_container()) config.fail(field + ".inside", "'" + spec.inside() + "' is not a basket");
      Inside in{static_cast<size_t>(container - world.objects.data()), Isometry3::Identity()};
      const double yaw = spec.pose().has_quaternion() ? yaw_of(object.X_BaseObject.linear()) : spec.pose().rpy().z();
      in.X_ContainerObject.linear() = rotation_z(yaw);
      in.X_ContainerObject.translation() =
          Vector3(spec.pose().translation().x(), spec.pose().translation().y(), container->inner_min.z());
      world.objects.push_back(std::move(object));
      inside.emplace(world.objects.size() - 1, in);
      continue;
    }
    builder.rest_on(object, spec, world, field);
    world.objects.push_back(std::move(object));
  }

  for (int i = 0; i < scene.random_pose_size(); ++i) {
    const auto& rp = scene.random_pose(i);
    const std::string field = "random_pose[" + std::to_string(i) + "]";
    SimObject* object = world.find(rp.object_id());
    if (!object) config.fail(field + ".object_id", "no object '" + rp.object_id() + "'");
    if (rp.yaw_min() > rp.yaw_max()) config.fail(field + ".yaw_max", "must be >= yaw_min");
    std::uniform_real_distribution<double> jitter(-rp.xy_jitter(), rp.xy_jitter());
    std::uniform_real_distribution<double> yaw(rp.yaw_min(), rp.yaw_max());
    const size_t index = static_cast<size_t>(object - world.objects.data());
    const auto in = inside.find(index);
    if (rp.anywhere_inside() && in == inside.end()) {
      config.fail(field + ".anywhere_inside", "'" + rp.object_id() + "' is not inside a basket");
    }
    if (rp.anywhere_inside()) {
      // Uniform over the floor where the footprint clears the walls and the other objects inside
      // (where they are now); the draws come from the scene's stream, so a seed gives one layout.
      const SimObject& c = world.objects[in->second.container];
      const double r = object->footprint_radius() + rp.clearance();
      if (c.inner_max.x() - c.inner_min.x() < 2 * r || c.inner_max.y() - c.inner_min.y() < 2 * r) {
        config.fail(field + ".object_id", "'" + rp.object_id() + "' does not fit in '" + c.id + "'");
      }
      std::uniform_real_distribution<double> ux(c.inner_min.x() + r, c.inner_max.x() - r);
      std::uniform_real_distribution<double> uy(c.inner_min.y() + r, c.inner_max.y() - r);
      bool placed = false;
      for (int attempt = 0; attempt < 10000 && !placed; ++attempt) {
        const Vector3 p(ux(builder.rng), uy(builder.rng), c.inner_min.z());
        placed = true;
        for (const auto& [other, other_in] : inside) {
          if (other == index || other_in.container != in->second.container) continue;
          const double gap = (other_in.X_ContainerObject.translation() - p).head<2>().norm();
          const double object_gap = rp.object_gap() >= 0 ? rp.object_gap() : rp.clearance();
          if (gap < object->footprint_radius() + object_gap + world.objects[other].footprint_radius()) placed = false;
        }
        if (placed) in->second.X_ContainerObject.translation() = p;
      }
      if (!placed) config.fail(field + ".object_id", "no room for '" + rp.object_id() + "' in '" + c.id + "'");
      in->second.X_ContainerObject.linear() = rotation_z(yaw(builder.rng)) * in->second.X_ContainerObject.linear();
      continue;
    }
    const double dx = jitter(builder.rng), dy = jitter(builder.rng), a = yaw(builder.rng);
    Isometry3& X = in == inside.end() ? object->X_BaseObject : in->second.X_ContainerObject;
    X.translation() += Vector3(dx, dy, 0);
    X.linear() = rotation_z(a) * X.linear();
  }
  for (const auto& [index, in] : inside) {
    // Drawn poses fit by construction; the scene file's own must too.
    if (!fits_inside(index, in, 0.0)) {
      config.fail("object[" + std::to_string(index) + "].pose", "'" + world.objects[index].id +
                                                                    "' does not fit on the floor of '" +
                                                                    world.objects[in.container].id + "' there");
    }
    world.objects[index].X_BaseObject = world.objects[in.container].X_BaseObject * in.X_ContainerObject;
  }

  for (int i = 0; i < scene.random_layout_size(); ++i) {
    const auto& layout = scene.random_layout(i);
    const std::string field = "random_layout[" + std::to_string(i) + "]";
    // Empty ranges are errors (a uniform distribution needs min <= max).
    if (layout.x_min() > layout.x_max()) config.fail(field + ".x_max", "must be >= x_min");
    if (layout.y_min() > layout.y_max()) config.fail(field + ".y_max", "must be >= y_min");
    if (layout.yaw_min() > layout.yaw_max()) config.fail(field + ".yaw_max", "must be >= yaw_min");
    std::uniform_real_distribution<double> ux(layout.x_min(), layout.x_max());
    std::uniform_real_distribution<double> uy(layout.y_min(), layout.y_max());
    std::uniform_real_distribution<double> uyaw(layout.yaw_min(), layout.yaw_max());
    if (layout.size_tolerance() > 0 && !layout.template_object().has_box()) {
      config.fail(field + ".size_tolerance", "applies to box templates only");
    }
    // Sizes from a stream of their own, so a tolerance leaves the layout's positions as they were.
    std::mt19937_64 size_rng(seed ^ (0x73697a6500000000ull + static_cast<uint64_t>(i)));
    std::uniform_real_distribution<double> usize(-layout.size_tolerance(), layout.size_tolerance());
    const size_t first = world.objects.size();
    for (uint32_t k = 0; k < layout.count(); ++k) {
      pb::SceneObject spec = layout.template_object();
      spec.set_id(layout.template_object().id() + "_" + std::to_string(k));
      bool placed = false;
      for (int attempt = 0; attempt < 20000 && !placed; ++attempt) {
        const double x = ux(builder.rng), y = uy(builder.rng);
        bool clear = true;
        for (const auto& other : world.objects) {
          const Vector3 q = other.X_BaseObject.translation();
          if (std::hypot(q.x() - x, q.y() - y) < layout.min_spacing()) clear = false;
        }
        if (!clear) continue;
        spec.mutable_pose()->mutable_translation()->set_x(x);
        spec.mutable_pose()->mutable_translation()->set_y(y);
        spec.mutable_pose()->mutable_rpy()->set_z(uyaw(builder.rng));
        placed = true;
      }
      if (!placed) {
        config.fail(field + ".count", "cannot place " + std::to_string(layout.count()) + " objects " +
                                          std::to_string(layout.min_spacing()) + " m apart in the region");
      }
      if (layout.size_tolerance() > 0) {
        pb::Box* box = spec.mutable_box();
        box->set_size_x(box->size_x() + usize(size_rng));
        box->set_size_y(box->size_y() + usize(size_rng));
        box->set_size_z(box->size_z() + usize(size_rng));
      }
      SimObject object = builder.make_object(spec, field + ".template_object");
      builder.rest_on(object, spec, world, field + ".template_object");
      world.objects.push_back(std::move(object));
    }
    (void)first;
  }
  for (auto& object : world.objects) object.X_BaseObject_initial = object.X_BaseObject;

  // Camera.
  const auto& cam = scene.camera();
  const auto& in = cam.intrinsics();
  world.intrinsics.width = static_cast<int>(in.width());
  world.intrinsics.height = static_cast<int>(in.height());
  world.intrinsics.fx = in.fx();
  world.intrinsics.fy = in.fy();
  world.intrinsics.cx = in.cx() >= 0 ? in.cx() : 0.5 * (in.width() - 1);
  world.intrinsics.cy = in.cy() >= 0 ? in.cy() : 0.5 * (in.height() - 1);
  const Vector3 eye = cam.has_eye() ? to_eigen(cam.eye()) : Vector3(1.25, 0.0, 0.65);
  const Vector3 target = cam.has_target() ? to_eigen(cam.target()) : Vector3(0.55, 0.0, 0.0);
  if ((eye - target).norm() < 0.05) config.fail("camera.eye", "camera eye and target coincide");
  world.X_BaseCamera = look_at(eye, target);  // image up towards base +z
  world.camera_fps = cam.fps();

  // Tag: true mounting = nominal * fixed error * random error from the seed. The random part
  // has a stream of its own, so every scene with this tag block gets the same bracket for the
  // same seed (the robot does not change with the objects on its table).
  const auto& tag = scene.tag();
  world.tag.family = tag.family();
  if (world.tag.family != "tag36h11") config.fail("tag.family", "the simulator renders tag36h11 only");
  world.tag.id = static_cast<int>(tag.id());
  world.tag.size = tag.size();
  world.tag.X_WristTag_nominal = to_eigen(tag.nominal_mounting());
  Isometry3 error = to_eigen(tag.mounting_error());
  if (tag.random_translation() > 0 || tag.random_rotation_deg() > 0) {
    std::mt19937_64 bracket_rng(seed ^ 0x7a6b7261636b6574ull);  // "zbracket": any fixed salt
    std::normal_distribution<double> n(0.0, 1.0);
    Vector3 dt(n(bracket_rng), n(bracket_rng), n(bracket_rng));
    Vector3 axis(n(bracket_rng), n(bracket_rng), n(bracket_rng));
    Isometry3 random = Isometry3::Identity();
    random.translation() = tag.random_translation() * dt.normalized();
    random.linear() = Eigen::AngleAxisd(tag.random_rotation_deg() * M_PI / 180.0, axis.normalized()).toRotationMatrix();
    error = error * random;
  }
  world.tag.X_WristTag_true = world.tag.X_WristTag_nominal * error;

  // Robot.
  const auto& r = scene.robot();
  if (r.has_gripper())
    world.robot.gripper = robot::from_proto(r.gripper().geometry());
  else
    world.robot.gripper = robot::from_proto(pb::GripperGeometry());
  if (world.robot.gripper.min_width > world.robot.gripper.max_width) {
    config.fail("robot.gripper.geometry.min_width", "must be <= max_width");  // std::clamp below needs it
  }
  if (r.has_home_position()) world.robot.home_position = to_eigen(r.home_position());
  world.robot.home_yaw = r.home_yaw();
  world.robot.home_width = std::clamp(r.home_width(), world.robot.gripper.min_width, world.robot.gripper.max_width);
  world.robot.max_linear_speed = r.max_linear_speed();
  world.robot.default_linear_speed = std::min(r.default_linear_speed(), r.max_linear_speed());
  world.robot.max_angular_speed = r.max_angular_speed();
  world.robot.default_angular_speed = std::min(r.default_angular_speed(), r.max_angular_speed());
  world.robot.gripper_speed = r.gripper_speed();
  if (r.has_workspace_min()) world.robot.workspace_min = to_eigen(r.workspace_min());
  if (r.has_workspace_max()) world.robot.workspace_max = to_eigen(r.workspace_max());
  if (!(world.robot.workspace_min.array() < world.robot.workspace_max.array()).all()) {
    config.fail("robot.workspace_max", "must be above workspace_min on every axis");
  }
  world.robot.push_compression = r.push_compression();
  world.robot.grasp_stop_compression = r.grasp_stop_compression();
  world.robot.grasp_squeeze_compression = std::max(r.grasp_squeeze_compression(), r.grasp_stop_compression());
  if (world.robot.gripper.X_WristTool.isApprox(Isometry3::Identity()) && !r.gripper().geometry().has_wrist_to_tool()) {
    // Default: the palm is 0.10 m below the wrist along the fingers.
    world.robot.gripper.X_WristTool.translation() = Vector3(0, 0, 0.10);
  }

  world.finger_sensors = scene.finger_sensors();
  if (world.finger_sensors.c_max() < world.finger_sensors.c_min()) {
    config.fail("finger_sensors.c_max", "must be >= c_min");
  }
  world.depth_noise = scene.depth_noise();
  const pb::RealityGap& gap = scene.reality_gap();
  world.camera_truth = CameraTruth::draw(gap.has_camera() ? &gap.camera() : nullptr, world.intrinsics,
                                         world.depth_noise.edge_jump(), seed);
  world.arm_truth = ArmTruth::draw(gap.has_arm() ? &gap.arm() : nullptr, seed);
  world.finger_truth = FingerTruth::draw(gap.has_fingers() ? &gap.fingers() : nullptr, robot::kSensorCount, seed);
  if (scene.has_light_direction()) world.light_direction = to_eigen(scene.light_direction()).normalized();
  return world;
}

}  // namespace proxfusion::sim
