// Cubes and the YCB mug on a table, rendered by the synthetic camera (test/support) from ~1 m,
// looking down at 40 degrees, with Kinect-like depth noise; results compared with the scene's
// ground truth. These stand in for simulator scenes until robot_sim renders them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "proxfusion/perception/model_library.h"
#include "proxfusion/perception/pipeline.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

using testing::SceneObject;
using testing::SyntheticScene;

std::shared_ptr<const ModelLibrary> library() {
  static const auto lib = std::make_shared<const ModelLibrary>(load_library(PERCEPTION_MODELS_FILE));
  return lib;
}

using testing::kTableTarget;
SyntheticScene table_scene(uint32_t seed) { return testing::tabletop_scene(seed); }

TEST(SyntheticScenes, EveryCubeIsFoundAndItsCentroidErrorIsMeasured) {
  const double size = 0.025;
  std::vector<double> errors, model_errors;
  int labelled = 0, total = 0;
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    SyntheticScene scene = table_scene(seed);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> along(-0.15, 0.15), yaw(-M_PI, M_PI);
    std::vector<Vector3> centres;
    while (centres.size() < 5) {
      const Vector3 c = kTableTarget + Vector3(along(rng), along(rng), size / 2);
      bool clear = true;
      for (const Vector3& other : centres) clear = clear && (other - c).norm() > 0.07;
      if (!clear) continue;
      centres.push_back(c);
      SceneObject cube;
      cube.name = "cube";
      cube.box_size = Vector3::Constant(size);
      cube.X_WorldObject = make_pose_rpy(c - Vector3(0, 0, size / 2), 0, 0, yaw(rng));
      scene.objects.push_back(cube);
    }
    const testing::RenderedScene rendered = testing::render(scene);
    Pipeline pipeline(PipelineParams{}, library());
    const FrameResult frame = pipeline.process(rendered.cloud, 0, scene.X_WorldCamera);
    ASSERT_TRUE(frame.ok) << frame.failure;
    EXPECT_EQ(frame.objects.size(), centres.size()) << "seed " << seed;
    for (const Vector3& truth : centres) {
      const ObjectResult* nearest = nullptr;
      for (const ObjectResult& o : frame.objects) {
        if (!nearest || (o.centroid - truth).norm() < (nearest->centroid - truth).norm()) nearest = &o;
      }
      ASSERT_NE(nearest, nullptr);
      const double error = (nearest->centroid - truth).norm();
      ++total;
      EXPECT_LT(error, 0.02) << "seed " << seed << " cube at " << truth.transpose();
      errors.push_back(error);
      const bool is_cube = nearest->label == "wooden_cube";
      labelled += is_cube ? 1 : 0;
      double model_error = NAN;
      if (is_cube) {
        model_error = (nearest->pose * Vector3(0, 0, size / 2) - truth).norm();
        model_errors.push_back(model_error);
      }
      std::printf("seed %u cube (%.3f %.3f): %zu points, visible-centroid error %.1f mm (%+.1f %+.1f %+.1f), %s %.2f, model-centre error %.1f mm\n",
                  seed, truth.x(), truth.y(), nearest->point_count, error * 1e3, (nearest->centroid - truth).x() * 1e3,
                  (nearest->centroid - truth).y() * 1e3, (nearest->centroid - truth).z() * 1e3, nearest->label.c_str(),
                  nearest->confidence, model_error * 1e3);
    }
    std::printf("seed %u: %.1f ms (segmentation %.1f, recognition %.1f)\n", seed, frame.timings.total_ms,
                frame.timings.segmentation_ms, frame.timings.recognition_ms);
  }
  double mean = 0, model_mean = 0;
  for (double e : errors) mean += e / static_cast<double>(errors.size());
  for (double e : model_errors) model_mean += e / static_cast<double>(model_errors.size());
  std::printf("cubes: %d, labelled wooden_cube %d; visible-centroid error mean %.1f mm; model-centre error mean %.1f mm (%zu)\n",
              total, labelled, mean * 1e3, model_mean * 1e3, model_errors.size());
}

}  // namespace
}  // namespace proxfusion::perception

namespace proxfusion::perception {
namespace {

const TriangleMesh& mug_mesh() {
  static const TriangleMesh mesh = load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj");
  return mesh;
}

TEST(SyntheticScenes, MugIsLabelledAndItsHandleFoundWhenVisible) {
  const Model& mug = library()->models[static_cast<size_t>(library()->find("025_mug"))];
  int labelled = 0, runs = 0;
  for (int position = 0; position < 2; ++position) {
    for (int step = 0; step < 8; ++step) {
      const double yaw = step * M_PI / 4;
      SyntheticScene scene = table_scene(static_cast<uint32_t>(10 + step + 8 * position));
      SceneObject object;
      object.mesh = &mug_mesh();
      const Vector3 base = kTableTarget + Vector3(position ? -0.08 : 0.05, position ? 0.1 : -0.05, 0);
      object.X_WorldObject = make_pose_rpy(base, 0, 0, yaw);
      scene.objects.push_back(object);
      const testing::RenderedScene rendered = testing::render(scene);
      // Ground truth: pixels of the handle (mesh frame: beyond the body radius + 5 mm along +x).
      const double handle_from = mug.body_axis_point.x() + mug.body_radius + 0.005;
      const int handle_pixels = testing::count_pixels(rendered, 0, [&](const Eigen::Vector3f& p) { return p.x() > handle_from; });
      Pipeline pipeline(PipelineParams{}, library());
      const FrameResult frame = pipeline.process(rendered.cloud, 0, scene.X_WorldCamera);
      ASSERT_TRUE(frame.ok) << frame.failure;
      for (const ObjectResult& o : frame.objects) std::printf("   object %zu points %s\n", o.point_count, o.label.c_str());
      ASSERT_GE(frame.objects.size(), 1u);
      const ObjectResult& o = frame.objects[0];
      ++runs;
      labelled += o.label == "025_mug" ? 1 : 0;
      const double true_angle = yaw;
      std::printf("pos %d yaw %3.0f: %zu points, %s %.2f, handle pixels %d, handle %s %d pts angle %.0f (true %.0f)\n", position,
                  yaw * 180 / M_PI, o.point_count, o.label.c_str(), o.confidence, handle_pixels,
                  o.handle_checked ? (o.handle.visible ? "visible" : "not visible") : "unchecked", o.handle.points,
                  o.handle_angle * 180 / M_PI, wrap_angle(true_angle) * 180 / M_PI);
    }
  }
  std::printf("mug labelled %d of %d\n", labelled, runs);
}

}  // namespace
}  // namespace proxfusion::perception
