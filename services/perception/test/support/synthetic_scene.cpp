#include "synthetic_scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>

#include "proxfusion/mesh/ray_cast.h"

namespace proxfusion::perception::testing {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Nearest mesh hit along o + t d (d need not be unit: t is in its units), t in (0, t_max); or
// infinity.
double ray_cast(const mesh::MeshBvh& bvh, const Vector3& o, const Vector3& d, double t_max) {
  const auto hit = bvh.cast(o, d, t_max, 1e-9);
  return hit && hit->distance < t_max ? hit->distance : kInf;
}

// Slab test against an axis-aligned box in its own frame; nearest entry t (> 0).
double hit_box(const Vector3& lo, const Vector3& hi, const Vector3& o, const Vector3& d) {
  double t0 = 0, t1 = kInf;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (o[a] < lo[a] || o[a] > hi[a]) return kInf;
      continue;
    }
    double near = (lo[a] - o[a]) / d[a], far = (hi[a] - o[a]) / d[a];
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return kInf;
  }
  return t0 > 1e-9 ? t0 : kInf;
}

}  // namespace

Isometry3 camera_looking_at(const Vector3& target, double distance, double elevation_deg, double azimuth_deg) {
  const double e = elevation_deg * M_PI / 180, a = azimuth_deg * M_PI / 180;
  const Vector3 eye = target + distance * Vector3(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  return look_at(eye, target, Vector3::UnitZ());
}

SyntheticScene tabletop_scene(uint32_t seed) {
  SyntheticScene scene;
  scene.X_WorldCamera = camera_looking_at(kTableTarget, 1.0, 40.0, 0.0);
  scene.table_center = kTableTarget.head<2>();
  scene.seed = seed;
  return scene;
}

std::vector<Vector3> add_cubes(SyntheticScene* scene, int count, uint32_t seed, double size, double spread) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> along(-spread, spread), yaw(-M_PI, M_PI);
  std::vector<Vector3> centres;
  int attempts = 0;
  while (static_cast<int>(centres.size()) < count && ++attempts < 10000) {
    const Vector3 c = kTableTarget + Vector3(along(rng), along(rng), size / 2);
    bool clear = true;
    for (const Vector3& other : centres) clear = clear && (other - c).norm() > 0.07;
    const double angle = yaw(rng);
    if (!clear) continue;
    centres.push_back(c);
    SceneObject cube;
    cube.name = "cube";
    cube.box_size = Vector3::Constant(size);
    cube.X_WorldObject = make_pose_rpy(c - Vector3(0, 0, size / 2), 0, 0, angle);
    scene->objects.push_back(cube);
  }
  return centres;
}

RenderedScene render(const SyntheticScene& scene) {
  const mesh::PinholeCamera& cam = scene.camera;
  RenderedScene out;
  out.cloud.width = static_cast<uint32_t>(cam.width);
  out.cloud.height = static_cast<uint32_t>(cam.height);
  const size_t n = static_cast<size_t>(cam.width) * static_cast<size_t>(cam.height);
  out.cloud.points.assign(n, CloudPoint{NAN, NAN, NAN, 0});
  out.object_of_pixel.assign(n, -1);
  out.hit_in_object.assign(n, Eigen::Vector3f::Constant(NAN));

  std::map<const mesh::TriangleMesh*, std::unique_ptr<mesh::MeshBvh>> bvhs;
  struct Prepared {
    Isometry3 X_ObjectWorld;
    const mesh::MeshBvh* bvh = nullptr;
    Vector3 centre_world;
    double radius = 0;
  };
  std::vector<Prepared> prepared;
  for (const SceneObject& object : scene.objects) {
    Prepared p;
    p.X_ObjectWorld = object.X_WorldObject.inverse();
    Eigen::AlignedBox3d box;
    if (object.mesh) {
      auto& bvh = bvhs[object.mesh];
      // The scene does not own its meshes: a shared_ptr that does not delete.
      if (!bvh)
        bvh = std::make_unique<mesh::MeshBvh>(
            std::shared_ptr<const mesh::TriangleMesh>(std::shared_ptr<void>(), object.mesh));
      p.bvh = bvh.get();
      box = bvh->bounds().cast<double>();
    } else {
      box = Eigen::AlignedBox3d(Vector3(-object.box_size.x() / 2, -object.box_size.y() / 2, 0),
                                Vector3(object.box_size.x() / 2, object.box_size.y() / 2, object.box_size.z()));
    }
    p.centre_world = object.X_WorldObject * box.center();
    p.radius = box.sizes().norm() / 2;
    prepared.push_back(p);
  }

  std::mt19937 rng(scene.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vector3 eye = scene.X_WorldCamera.translation();
  const Eigen::Matrix3d R = scene.X_WorldCamera.linear();
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Vector3 ray_camera((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);  // z = 1: t is depth
      const Vector3 d = R * ray_camera;
      double best = kInf;
      int hit_object = -1;
      uint32_t rgb = 0;
      // Table top: a rectangle at table_height; the floor below it.
      if (std::abs(d.z()) > 1e-12) {
        const double t = (scene.table_height - eye.z()) / d.z();
        const Vector3 p = eye + t * d;
        if (t > 0 && std::abs(p.x() - scene.table_center.x()) <= scene.table_size.x() / 2 &&
            std::abs(p.y() - scene.table_center.y()) <= scene.table_size.y() / 2) {
          best = t;
          rgb = 0xC8B48C;
        }
        if (scene.floor) {
          const double tf = (scene.floor_height - eye.z()) / d.z();
          if (tf > 0 && tf < best) {
            best = tf;
            rgb = 0x707070;
          }
        }
      }
      for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Prepared& p = prepared[i];
        // Quick reject by the bounding sphere.
        const Vector3 oc = p.centre_world - eye;
        const double along = oc.dot(d) / d.squaredNorm();
        if ((oc - along * d).squaredNorm() > p.radius * p.radius) continue;
        const Vector3 o_local = p.X_ObjectWorld * eye;
        const Vector3 d_local = p.X_ObjectWorld.linear() * d;
        const SceneObject& object = scene.objects[i];
        const double t = p.bvh ? ray_cast(*p.bvh, o_local, d_local, best)
                               : hit_box(Vector3(-object.box_size.x() / 2, -object.box_size.y() / 2, 0),
                                         Vector3(object.box_size.x() / 2, object.box_size.y() / 2, object.box_size.z()),
                                         o_local, d_local);
        if (t < best) {
          best = t;
          hit_object = static_cast<int>(i);
          rgb = object.rgb;
        }
      }
      if (!std::isfinite(best)) continue;
      const size_t index = static_cast<size_t>(v) * static_cast<size_t>(cam.width) + static_cast<size_t>(u);
      if (hit_object >= 0) {
        out.object_of_pixel[index] = hit_object;
        out.hit_in_object[index] =
            (prepared[static_cast<size_t>(hit_object)].X_ObjectWorld * (eye + best * d)).cast<float>();
      }
      double z = best;  // depth along the optical axis
      const double sigma = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
      z += scene.noise_scale * sigma * gauss(rng);
      if (scene.quantize_mm) z = std::round(z * 1000.0) / 1000.0;
      const Vector3 p = ray_camera * z;
      out.cloud.points[index] =
          CloudPoint{static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), rgb};
    }
  }
  return out;
}

}  // namespace proxfusion::perception::testing
