#include "support/finger_cloud.h"

#include <cmath>

namespace proxfusion::perception::testing {

FingerCloud finger_cloud(const mesh::MeshBvh& shape, const FingerCloudShape& how, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> noise(0.0, how.noise_m);
  FingerCloud cloud;
  cloud.support_z = 0.1 * unit(rng);
  cloud.X_BaseModel = make_pose_rpy(Vector3(0.45 + 0.3 * unit(rng), -0.2 + 0.4 * unit(rng), cloud.support_z), 0, 0,
                                    2 * M_PI * unit(rng));
  const Eigen::AlignedBox3f box = shape.bounds();
  const Vector3 lo = box.min().cast<double>(), hi = box.max().cast<double>();
  const double reach = (hi - lo).head<2>().norm() / 2;
  const Vector3 centre = (lo + hi) / 2;
  const int top_count = static_cast<int>(std::lround(how.count * how.top_fraction));
  const int sides = how.sides > 0 ? how.sides : (unit(rng) < 0.5 ? 1 : 2);
  double side_direction[2] = {2 * M_PI * unit(rng), 0};
  side_direction[1] = side_direction[0] + M_PI / 2 + M_PI * unit(rng);
  std::vector<Vector3> model_points;
  for (int attempt = 0; static_cast<int>(model_points.size()) < how.count && attempt < 100 * how.count; ++attempt) {
    const bool top = static_cast<int>(model_points.size()) < top_count;
    Vector3 origin, direction;
    if (top) {
      // A fingertip sensor 5 cm above the object looking down; a miss would see the support.
      origin = Vector3(lo.x() + (hi.x() - lo.x()) * unit(rng), lo.y() + (hi.y() - lo.y()) * unit(rng), hi.z() + 0.05);
      direction = -Vector3::UnitZ();
    } else {
      // An inner sensor 30 cm out, looking back horizontally across the object.
      const double a = side_direction[attempt % sides] + 0.3 * (2 * unit(rng) - 1);
      const Vector3 out(std::cos(a), std::sin(a), 0.0);
      const Vector3 across(-out.y(), out.x(), 0.0);
      origin = centre + 0.3 * out + reach * (2 * unit(rng) - 1) * across;
      origin.z() = lo.z() + 0.003 + (hi.z() - lo.z() - 0.006) * unit(rng);
      direction = -out;
    }
    const auto hit = shape.cast(origin, direction, 1.0);
    if (!hit) continue;
    model_points.push_back(origin + hit->distance * direction);
  }
  for (const Vector3& p : model_points) {
    cloud.points.push_back(cloud.X_BaseModel * p + Vector3(noise(rng), noise(rng), noise(rng)));
  }
  return cloud;
}

}  // namespace proxfusion::perception::testing
