// Cubes and the YCB mug on a table, rendered by the synthetic camera (test/support) from 1 m,
// looking down at 40 degrees, with Kinect-like depth noise; results compared with the scene's
// ground truth. These stand in for simulator scenes until robot_sim renders them.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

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

const mesh::TriangleMesh& mug_mesh() {
  static const mesh::TriangleMesh mesh =
      mesh::load_obj(std::string(PROXFUSION_SHARED_DATA_DIR) + "/ycb/025_mug/mug_visual.obj");
  return mesh;
}

const ObjectResult* nearest_object(const FrameResult& frame, const Vector3& p_World) {
  const ObjectResult* best = nullptr;
  for (const ObjectResult& o : frame.objects) {
    if (!best || (o.centroid - p_World).norm() < (best->centroid - p_World).norm()) best = &o;
  }
  return best;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? NAN : s / static_cast<double>(v.size());
}

TEST(SyntheticScenes, EveryCubeIsFoundAndItsCentroidErrorIsMeasured) {
  const double size = 0.025;
  std::vector<double> errors, model_errors, along_view, up;
  int labelled = 0, total = 0;
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    SyntheticScene scene = testing::tabletop_scene(seed);
    const std::vector<Vector3> centres = testing::add_cubes(&scene, 5, seed, size);
    Pipeline pipeline(testing::every_object_params(), library());  // every object recognised, one frame
    const FrameResult frame = pipeline.process(testing::render(scene).cloud, 0, scene.X_WorldCamera);
    ASSERT_TRUE(frame.ok) << frame.failure;
    EXPECT_EQ(frame.objects.size(), centres.size()) << "seed " << seed;
    const Vector3 toward_camera = (scene.X_WorldCamera.translation() - testing::kTableTarget).normalized();
    for (const Vector3& truth : centres) {
      const ObjectResult* cube = nearest_object(frame, truth);
      ASSERT_NE(cube, nullptr);
      const Vector3 error = cube->centroid - truth;
      ++total;
      EXPECT_LT(error.norm(), 0.02) << "seed " << seed << ", cube at " << truth.transpose();
      errors.push_back(error.norm());
      along_view.push_back(Vector3(toward_camera.x(), toward_camera.y(), 0).normalized().dot(error));
      up.push_back(error.z());
      if (cube->label == "wooden_cube") {
        ++labelled;
        // The recognised pose knows the hidden sides: the model's centre is the cube's.
        model_errors.push_back((cube->pose * Vector3(0, 0, size / 2) - truth).norm());
      }
    }
  }
  std::printf(
      "cubes: %d found of %d, %d labelled wooden_cube in one frame; centroid of the visible points vs true centre: "
      "mean %.1f mm (%.1f mm towards the camera, %.1f mm up); recognised model centre vs true centre: mean %.1f mm\n",
      total, total, labelled, mean(errors) * 1e3, mean(along_view) * 1e3, mean(up) * 1e3, mean(model_errors) * 1e3);
  // The visible sides (top, two faces towards the camera; the bottom 6 mm cut with the table)
  // pull the centroid towards the camera and up by about a third of the cube.
  EXPECT_GT(mean(along_view), 0.002);
  EXPECT_GT(mean(up), 0.004);
  EXPECT_LT(mean(errors), 0.015);
  EXPECT_GE(labelled, total * 3 / 4);
  EXPECT_LT(mean(model_errors), 0.003);
}

TEST(SyntheticScenes, TheMugIsLabelledAndItsHandleFoundWhenVisibleAndNotWhenHidden) {
  const Model& mug = library()->models[static_cast<size_t>(library()->find("025_mug"))];
  const double handle_from = mug.body_axis_point.x() + mug.body_radius + 0.005;  // mesh frame
  int labelled = 0, runs = 0, visible_checked = 0, hidden_checked = 0;
  std::vector<double> angle_errors, position_errors;
  for (int position = 0; position < 2; ++position) {
    for (int step = 0; step < 8; ++step) {
      const double yaw = step * M_PI / 4;  // the camera is at +x: yaw 0 turns the handle to it
      SyntheticScene scene = testing::tabletop_scene(static_cast<uint32_t>(10 + step + 8 * position));
      SceneObject object;
      object.mesh = &mug_mesh();
      const Vector3 base = testing::kTableTarget + Vector3(position ? -0.08 : 0.05, position ? 0.1 : -0.05, 0);
      object.X_WorldObject = make_pose_rpy(base, 0, 0, yaw);
      scene.objects.push_back(object);
      const testing::RenderedScene rendered = testing::render(scene);
      // Ground truth: the pixels that see the handle, and where they are.
      Vector3 truth_sum = Vector3::Zero();
      int handle_pixels = 0;
      for (size_t i = 0; i < rendered.hit_in_object.size(); ++i) {
        if (rendered.object_of_pixel[i] == 0 && rendered.hit_in_object[i].x() > handle_from) {
          ++handle_pixels;
          truth_sum += object.X_WorldObject * rendered.hit_in_object[i].cast<double>();
        }
      }
      Pipeline pipeline(testing::every_object_params(), library());
      const FrameResult frame = pipeline.process(rendered.cloud, 0, scene.X_WorldCamera);
      ASSERT_TRUE(frame.ok) << frame.failure;
      ASSERT_EQ(frame.objects.size(), 1u) << "yaw " << yaw << ": the mug, its handle merged";
      const ObjectResult& o = frame.objects[0];
      ++runs;
      if (o.label != "025_mug") {
        std::printf("position %d yaw %3.0f: not labelled\n", position, yaw * 180 / M_PI);
        continue;
      }
      ++labelled;
      ASSERT_TRUE(o.handle_checked);
      const char* seen = o.handle.visible ? "visible" : "not visible";
      if (handle_pixels >= 50) {  // clearly in view
        ++visible_checked;
        EXPECT_TRUE(o.handle.visible) << "yaw " << yaw * 180 / M_PI << ", " << handle_pixels << " handle pixels";
        if (o.handle.visible) {
          angle_errors.push_back(std::abs(wrap_angle(o.handle_angle - yaw)));
          position_errors.push_back((o.handle_position - truth_sum / handle_pixels).norm());
          EXPECT_LT(angle_errors.back(), 15 * M_PI / 180) << "yaw " << yaw * 180 / M_PI;
          EXPECT_LT(position_errors.back(), 0.015) << "yaw " << yaw * 180 / M_PI;
        }
      } else if (handle_pixels == 0) {  // the mug hides it
        ++hidden_checked;
        EXPECT_FALSE(o.handle.visible) << "yaw " << yaw * 180 / M_PI;
      }
      std::printf("position %d yaw %3.0f: %zu points, %s %.2f, %d handle pixels in view, handle %s (%d points)\n",
                  position, yaw * 180 / M_PI, o.point_count, o.label.c_str(), o.confidence, handle_pixels, seen,
                  o.handle.points);
    }
  }
  std::printf(
      "mug: labelled %d of %d views; handle in view %d times: angle error mean %.1f deg, position error mean %.1f mm; "
      "hidden %d times\n",
      labelled, runs, visible_checked, mean(angle_errors) * 180 / M_PI, mean(position_errors) * 1e3, hidden_checked);
  EXPECT_GE(labelled, runs - 2);
  EXPECT_GE(visible_checked, 8);
  EXPECT_GE(hidden_checked, 2);
}

TEST(SyntheticScenes, ACubeHiddenByTheArmKeepsItsTrackAndLabel) {
  SyntheticScene scene = testing::tabletop_scene(21);
  const std::vector<Vector3> cubes = testing::add_cubes(&scene, 3, 21);
  PipelineParams params;
  params.max_recognitions_per_frame = 2;  // as the service runs: labels carried between tries
  Pipeline pipeline(params, library());
  const StampNs dt = kNsPerSecond / 10;
  StampNs t = 100 * kNsPerSecond;
  const testing::RenderedScene clear = testing::render(scene);
  FrameResult before;
  for (int i = 0; i < 6; ++i) before = pipeline.process(clear.cloud, t += dt, scene.X_WorldCamera);
  ASSERT_EQ(before.objects.size(), 3u);
  const ObjectResult* hidden_before = nearest_object(before, cubes[0]);
  ASSERT_EQ(hidden_before->label, "wooden_cube") << "labelled within the first frames";
  const uint32_t track = hidden_before->track_id;

  // The arm hangs between the camera and cube 0, off the table.
  SyntheticScene occluded = scene;
  const Vector3 toward_camera = (scene.X_WorldCamera.translation() - cubes[0]).normalized();
  SceneObject arm;
  arm.box_size = Vector3(0.07, 0.07, 0.25);
  arm.X_WorldObject = make_pose_rpy(cubes[0] + 0.25 * toward_camera - Vector3(0, 0, 0.125), 0, 0, 0);
  occluded.objects.push_back(arm);
  const testing::RenderedScene with_arm = testing::render(occluded);
  ASSERT_EQ(testing::count_pixels(with_arm, 0, [](const Eigen::Vector3f&) { return true; }), 0) << "cube 0 is in view";
  for (int i = 0; i < 7; ++i) {
    const FrameResult frame = pipeline.process(with_arm.cloud, t += dt, scene.X_WorldCamera);
    ASSERT_TRUE(frame.ok);
    for (const ObjectResult& o : frame.objects) EXPECT_NE(o.track_id, track) << "the hidden cube is not reported";
  }

  const FrameResult after = pipeline.process(clear.cloud, t += dt, scene.X_WorldCamera);
  const ObjectResult* back = nearest_object(after, cubes[0]);
  ASSERT_NE(back, nullptr);
  EXPECT_EQ(back->track_id, track);
  EXPECT_EQ(back->label, "wooden_cube");

  // Long unseen (in message time), tracks expire: the same cubes get new ids.
  const FrameResult much_later = pipeline.process(clear.cloud, t + 10 * kNsPerSecond, scene.X_WorldCamera);
  EXPECT_NE(nearest_object(much_later, cubes[0])->track_id, track);
}

TEST(SyntheticScenes, WithARecognitionBudgetEveryObjectIsLabelledWithinAFewFrames) {
  SyntheticScene scene = testing::tabletop_scene(31);
  const std::vector<Vector3> cubes = testing::add_cubes(&scene, 5, 31);
  PipelineParams params;
  params.max_recognitions_per_frame = 2;
  Pipeline pipeline(params, library());
  const Cloud cloud = testing::render(scene).cloud;
  int frames = 0;
  size_t labelled = 0;
  for (StampNs t = 0; frames < 30 && labelled < cubes.size(); t += kNsPerSecond / 30, ++frames) {
    const FrameResult frame = pipeline.process(cloud, t, scene.X_WorldCamera);
    EXPECT_LE(frame.timings.recognitions, 2);
    labelled = static_cast<size_t>(std::count_if(frame.objects.begin(), frame.objects.end(),
                                                 [](const ObjectResult& o) { return o.label == "wooden_cube"; }));
  }
  std::printf("budget of 2 recognitions a frame: %zu of %zu cubes labelled after %d frames\n", labelled, cubes.size(),
              frames);
  // Three frames to try every cube once; one that failed is tried again 0.2 s later (6 frames).
  EXPECT_EQ(labelled, cubes.size());
  EXPECT_LE(frames, 12);
}

// In the background, objects without a label are tried inside the frame as inline, and the
// rechecks of labelled ones (every second) run beside the frames: those frames do not wait.
// Between frames the test waits for the background thread (as a 30 Hz camera leaves it time);
// the labels, poses and track ids must be those of the inline pipeline.
TEST(SyntheticScenes, InTheBackgroundRechecksDoNotHoldTheFramesAndTheResultsAreThoseInline) {
  SyntheticScene scene = testing::tabletop_scene(31);
  const std::vector<Vector3> cubes = testing::add_cubes(&scene, 5, 31);
  PipelineParams params;
  params.max_recognitions_per_frame = 2;
  Pipeline inline_pipeline(params, library());
  params.recognize_in_background = true;
  Pipeline background(params, library());
  const Cloud cloud = testing::render(scene).cloud;
  const auto labelled = [](const FrameResult& frame) {
    return std::count_if(frame.objects.begin(), frame.objects.end(),
                         [](const ObjectResult& o) { return o.label == "wooden_cube"; });
  };
  FrameResult last_inline, last_background;
  int handed_over = 0, results = 0, frames_with_inline_rechecks = 0;
  double slowest_recheck_frame_ms = 0;
  // 2.5 s at 30 Hz: labelled within the first frames, then rechecked at 1 s and 2 s.
  for (int frame = 0; frame < 75; ++frame) {
    const StampNs t = frame * kNsPerSecond / 30;
    last_inline = inline_pipeline.process(cloud, t, scene.X_WorldCamera);
    const bool all_labelled_before = frame > 0 && labelled(last_background) == static_cast<long>(cubes.size());
    last_background = background.process(cloud, t, scene.X_WorldCamera);
    ASSERT_TRUE(last_background.ok);
    EXPECT_EQ(last_background.timings.background_errors, 0);
    if (all_labelled_before) {
      // Every try now is a recheck: handed over, never run in the frame.
      EXPECT_EQ(last_background.timings.recognitions, last_background.timings.handed_over) << frame;
      handed_over += last_background.timings.handed_over;
      slowest_recheck_frame_ms = std::max(slowest_recheck_frame_ms, last_background.timings.recognition_ms);
      if (last_inline.timings.recognitions > 0) ++frames_with_inline_rechecks;
    }
    results += last_background.timings.background_results;
    for (int wait = 0; wait < 2000 && background.background_busy(); ++wait) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  std::printf(
      "background: %d rechecks handed over, %d results given; frames that rechecked inline: %d; recognition "
      "in a frame with every cube labelled at most %.2f ms\n",
      handed_over, results, frames_with_inline_rechecks, slowest_recheck_frame_ms);
  EXPECT_EQ(static_cast<size_t>(labelled(last_background)), cubes.size());
  EXPECT_EQ(labelled(last_background), labelled(last_inline));
  EXPECT_GE(handed_over, 2 * static_cast<int>(cubes.size()));  // every cube, at 1 s and 2 s
  EXPECT_GE(results, 2 * static_cast<int>(cubes.size()));
  EXPECT_GT(frames_with_inline_rechecks, 0);
  ASSERT_EQ(last_background.objects.size(), last_inline.objects.size());
  for (size_t i = 0; i < last_inline.objects.size(); ++i) {
    const ObjectResult& a = last_inline.objects[i];
    const ObjectResult& b = last_background.objects[i];
    EXPECT_EQ(a.track_id, b.track_id) << i;
    EXPECT_EQ(a.label, b.label) << i;
    // The same points recognised: the same pose (to rounding).
    EXPECT_LT((a.pose.translation() - b.pose.translation()).norm(), 1e-6) << i;
  }
}

// Cubes on the table, and from `slab_from_frame` on a slab beside them that looks like no model in
// the library: never labelled, so tried again every 0.2 s. Recognition in the background, with the
// thread held (as a thread starved of the cores would be: a batch handed over waits).
struct HeldThreadScene {
  SyntheticScene scene;
  std::vector<Vector3> cubes;
  Vector3 slab_centre = testing::kTableTarget + Vector3(0.0, 0.3, 0.015);
  Cloud cubes_only, with_slab;
};
HeldThreadScene held_thread_scene(int cubes) {
  HeldThreadScene out;
  out.scene = testing::tabletop_scene(41);
  out.cubes = testing::add_cubes(&out.scene, cubes, 41);
  SyntheticScene with_slab = out.scene;
  SceneObject slab;
  slab.name = "slab";
  slab.box_size = Vector3(0.12, 0.05, 0.03);
  slab.X_WorldObject = make_pose_rpy(out.slab_centre - Vector3(0, 0, 0.015), 0, 0, 0.3);
  with_slab.objects.push_back(slab);
  out.cubes_only = testing::render(out.scene).cloud;
  out.with_slab = testing::render(with_slab).cloud;
  return out;
}
PipelineParams held_thread_params() {
  PipelineParams params;
  params.max_recognitions_per_frame = 2;
  params.recognize_in_background = true;
  return params;
}
int count_labelled(const FrameResult& frame, const std::vector<Vector3>& cubes) {
  return static_cast<int>(std::count_if(
      cubes.begin(), cubes.end(), [&](const Vector3& c) { return nearest_object(frame, c)->label == "wooden_cube"; }));
}

// Rechecks waiting for a busy thread do not take the budget of the objects without a label. Four
// cubes, a budget of 2: the first two rechecks are handed over (1 s) and wait; the other two are
// due from 1.2 s, their last try older than the slab's. Before 2026-12-22 they filled the budget in
// every frame and the slab was never tried again (7 real cubes, scene_calibration_test: 3 labelled).
TEST(SyntheticScenes, InTheBackgroundRechecksWaitingForABusyThreadLeaveTheBudgetToUnlabelledObjects) {
  const HeldThreadScene s = held_thread_scene(4);
  Pipeline pipeline(held_thread_params(), library());
  pipeline.hold_background_for_test(true);
  int slab_tries = 0, labelled_at_1s = 0;
  for (int frame = 0; frame < 45; ++frame) {  // 10 Hz stamps, to 4.4 s (before any label's 5 s hold ends)
    const StampNs t = frame * kNsPerSecond / 10;
    const FrameResult result = pipeline.process(frame < 5 ? s.cubes_only : s.with_slab, t, s.scene.X_WorldCamera);
    ASSERT_TRUE(result.ok) << result.failure;
    if (frame == 10) labelled_at_1s = count_labelled(result, s.cubes);
    if (t > 3 * kNsPerSecond / 2) slab_tries += result.timings.recognitions - result.timings.handed_over;
  }
  std::printf("thread held: 4 cubes labelled by 1 s: %d; the slab tried %d times in 1.5-4.4 s (every 0.2 s: 15)\n",
              labelled_at_1s, slab_tries);
  EXPECT_EQ(labelled_at_1s, 4);
  EXPECT_GE(slab_tries, 13);
}

// An object whose recheck is running keeps its label past the tracker's 5 s hold, until the
// result comes, and is not tried again inside the frames meanwhile. Before 2026-12-22 the labels
// went at 5 s, and then the cubes were recognised inside the frames.
TEST(SyntheticScenes, InTheBackgroundAnObjectWhoseRecheckIsRunningKeepsItsLabel) {
  const HeldThreadScene s = held_thread_scene(2);
  Pipeline pipeline(held_thread_params(), library());
  pipeline.hold_background_for_test(true);
  // Both cubes are labelled inside the first frame (the slab comes at 0.3 s); their first recheck
  // (at 1 s) is handed over and waits.
  const FrameResult first = pipeline.process(s.cubes_only, 0, s.scene.X_WorldCamera);
  ASSERT_EQ(count_labelled(first, s.cubes), 2);
  int frames_with_cubes_labelled = 0, frames = 0, max_pending = 0;
  for (int frame = 1; frame < 80; ++frame, ++frames) {  // 10 Hz stamps, to 7.9 s
    const StampNs t = frame * kNsPerSecond / 10;
    const FrameResult result = pipeline.process(frame < 3 ? s.cubes_only : s.with_slab, t, s.scene.X_WorldCamera);
    ASSERT_TRUE(result.ok) << result.failure;
    ASSERT_EQ(result.objects.size(), frame < 3 ? 2u : 3u) << frame;
    if (frame >= 3) {
      EXPECT_EQ(nearest_object(result, s.slab_centre)->label, "unknown") << frame;
      EXPECT_LE(result.timings.recognitions - result.timings.handed_over, 1)
          << "only the slab is tried inside a frame, at " << to_seconds(t) << " s";
    }
    max_pending = std::max(max_pending, result.timings.rechecks_pending);
    const int labelled = count_labelled(result, s.cubes);
    EXPECT_EQ(labelled, 2) << "at " << to_seconds(t) << " s";
    frames_with_cubes_labelled += labelled == 2 ? 1 : 0;
  }
  EXPECT_TRUE(pipeline.background_busy());
  std::printf("thread held for 7.9 s of stamps: both cubes labelled in %d of %d frames; at most %d rechecks pending\n",
              frames_with_cubes_labelled, frames, max_pending);
  EXPECT_EQ(max_pending, 2);

  // Released: the held rechecks run, and their results reach the next frame.
  pipeline.hold_background_for_test(false);
  for (int wait = 0; wait < 5000 && pipeline.background_busy(); ++wait) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const FrameResult after = pipeline.process(s.with_slab, 8 * kNsPerSecond, s.scene.X_WorldCamera);
  EXPECT_EQ(after.timings.background_results, 2);
  EXPECT_EQ(after.timings.rechecks_pending, 0);
  EXPECT_EQ(count_labelled(after, s.cubes), 2);
}

// A recheck still out holds the label of the track it was handed over for, and nothing else: after
// the source restarts (time goes back: the simulator reset the scene), the same cubes at the
// same places are new objects and are recognised inside the frame at once. Before 2026-12-22 any
// object near a recheck still out was skipped until the (starved) thread came back.
TEST(SyntheticScenes, InTheBackgroundARecheckStillOutDoesNotKeepANewObjectAtItsPlaceFromBeingRecognised) {
  const HeldThreadScene s = held_thread_scene(2);
  Pipeline pipeline(held_thread_params(), library());
  pipeline.hold_background_for_test(true);
  const StampNs start = 100 * kNsPerSecond;
  for (int frame = 0; frame <= 12; ++frame) {  // labelled at once, rechecks handed over at 1 s
    pipeline.process(s.cubes_only, start + frame * kNsPerSecond / 10, s.scene.X_WorldCamera);
  }
  ASSERT_TRUE(pipeline.background_busy());
  const FrameResult before = pipeline.process(s.cubes_only, start + 13 * kNsPerSecond / 10, s.scene.X_WorldCamera);
  ASSERT_EQ(before.timings.rechecks_pending, 2);
  // The source restarts 50 s back: tracking starts again.
  const FrameResult after = pipeline.process(s.cubes_only, start - 50 * kNsPerSecond, s.scene.X_WorldCamera);
  EXPECT_EQ(pipeline.tracker().restarts(), 1u);
  EXPECT_EQ(after.timings.rechecks_pending, 0);
  EXPECT_EQ(after.timings.recognitions - after.timings.handed_over, 2) << "both new cubes tried inside the frame";
  EXPECT_EQ(count_labelled(after, s.cubes), 2);
  pipeline.hold_background_for_test(false);
}

// A pipeline destroyed while its background thread is rechecking waits for that batch, and
// nothing is left running.
TEST(SyntheticScenes, APipelineDestroyedMidRecheckStopsCleanly) {
  SyntheticScene scene = testing::tabletop_scene(7);
  testing::add_cubes(&scene, 2, 7);
  PipelineParams params;
  params.recognize_in_background = true;
  const Cloud cloud = testing::render(scene).cloud;
  for (int i = 0; i < 3; ++i) {
    auto pipeline = std::make_unique<Pipeline>(params, library());
    const FrameResult first = pipeline->process(cloud, 0, scene.X_WorldCamera);  // both new: inline
    ASSERT_EQ(first.objects.size(), 2u);
    ASSERT_EQ(first.objects[0].label, "wooden_cube");
    ASSERT_EQ(first.objects[1].label, "wooden_cube");
    const FrameResult later = pipeline->process(cloud, kNsPerSecond + 1, scene.X_WorldCamera);  // rechecks
    EXPECT_EQ(later.timings.handed_over, 2);
    EXPECT_TRUE(pipeline->background_busy());
    pipeline.reset();
  }
}

}  // namespace
}  // namespace proxfusion::perception
