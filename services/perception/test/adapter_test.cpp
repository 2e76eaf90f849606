// The adapter on the in-process transport: clouds in, objects out in the base frame through the
// extrinsics (corrected over raw over none), bad input counted, debug clouds only on demand.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "perception.pb.h"
#include "proxfusion/msgs/plain_frame.h"
#include "proxfusion/perception/adapter.h"
#include "proxfusion/perception/model_library.h"
#include "proxfusion/transport/fake_node.h"
#include "proxfusion/transport/qos.h"
#include "support/cloud_msg.h"
#include "support/synthetic_scene.h"

namespace proxfusion::perception {
namespace {

using namespace std::chrono_literals;
using proxfusion_msgs::msg::DetectedObjectArray;
namespace Constants = proxfusion_msgs::msg::DetectedObjectArray_Constants;

std::shared_ptr<const ModelLibrary> library() {
  static const auto lib = std::make_shared<const ModelLibrary>(load_library(PERCEPTION_MODELS_FILE));
  return lib;
}

struct CubeFrame {
  testing::SyntheticScene scene;
  std::vector<Vector3> centres;
  Cloud cloud;
};

const CubeFrame& cube_frame() {
  static const CubeFrame frame = [] {
    CubeFrame f;
    f.scene = testing::tabletop_scene(3);
    f.centres = testing::add_cubes(&f.scene, 4, 3);
    f.cloud = testing::render(f.scene).cloud;
    return f;
  }();
  return frame;
}

class AdapterTest : public ::testing::Test {
 protected:
  AdapterTest() : service_node_(bus_, executor_, service_diagnostics_), test_node_(bus_, executor_, test_diagnostics_) {
    config_.mutable_recognition()->set_max_per_frame(0);     // every object, every frame
    config_.set_camera_input(pb::PerceptionConfig::POINTS);  // these tests feed clouds
    adapter_ = std::make_unique<PerceptionAdapter>(service_node_, config_, library());
    cloud_pub_ = test_node_.advertise<sensor_msgs::msg::PointCloud2>("rt/camera/points", qos::kSensorLarge);
    raw_pub_ = test_node_.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
    corrected_pub_ =
        test_node_.advertise<geometry_msgs::msg::TransformStamped>("rt/calibration/extrinsics", qos::kLatched);
    status_pub_ = test_node_.advertise<proxfusion_msgs::msg::CalibrationStatus>("rt/calibration/status", qos::kLatched);
    objects_sub_ = test_node_.subscribe<DetectedObjectArray>(
        "rt/perception/objects", qos::kState, [this](const DetectedObjectArray& m) { objects_.push_back(m); });
  }

  // Publishes a cloud and waits until the adapter has dealt with it.
  void send(const sensor_msgs::msg::PointCloud2& cloud) {
    const uint64_t before = handled();
    const uint64_t processed = service_diagnostics_.value("frames/processed");
    const size_t received = objects_.size();
    cloud_pub_.publish(cloud);
    // Handled, and when processed, its objects have reached our subscription too.
    ASSERT_TRUE(executor_.spin_until(
        [&] {
          return handled() > before &&
                 (service_diagnostics_.value("frames/processed") == processed || objects_.size() > received);
        },
        20s));
  }
  uint64_t handled() const {
    return service_diagnostics_.value("frames/processed") + service_diagnostics_.value("frames/no_table") +
           service_diagnostics_.value("malformed/rt/camera/points");
  }
  void send_extrinsics(const Isometry3& X_BaseCamera, bool corrected,
                       const std::string& child = "camera_color_optical_frame") {
    (corrected ? corrected_pub_ : raw_pub_)
        .publish(msgs::to_transform_stamped(X_BaseCamera, 5 * kNsPerSecond, "base", child));
    executor_.spin_until([] { return false; }, 50ms);  // let the latched sample through the mailbox
  }

  FakeBus bus_;
  Executor executor_;
  Diagnostics service_diagnostics_, test_diagnostics_;
  FakeNode service_node_, test_node_;
  pb::PerceptionConfig config_;
  std::unique_ptr<PerceptionAdapter> adapter_;
  Publisher<sensor_msgs::msg::PointCloud2> cloud_pub_;
  Publisher<geometry_msgs::msg::TransformStamped> raw_pub_, corrected_pub_;
  Publisher<proxfusion_msgs::msg::CalibrationStatus> status_pub_;
  Subscription objects_sub_;
  std::vector<DetectedObjectArray> objects_;
};

// Every cube's reported centroid in the base frame is near its true centre (visible-side bias < 2 cm).
void expect_cubes_in_base(const DetectedObjectArray& msg, const std::vector<Vector3>& centres, const Vector3& shift) {
  ASSERT_EQ(msg.objects().size(), centres.size());
  for (const Vector3& truth : centres) {
    double best = 1e9;
    for (const auto& o : msg.objects()) best = std::min(best, (msgs::to_eigen(o.centroid()) - shift - truth).norm());
    EXPECT_LT(best, 0.02) << truth.transpose();
  }
}

TEST_F(AdapterTest, ObjectsArriveInTheBaseFrameThroughTheRawExtrinsics) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  send(testing::to_point_cloud2(f.cloud, 7 * kNsPerSecond));
  ASSERT_EQ(objects_.size(), 1u);
  const DetectedObjectArray& msg = objects_.back();
  EXPECT_EQ(msg.header().frame_id(), "base");
  EXPECT_EQ(msgs::to_stamp(msg.header().stamp()), 7 * kNsPerSecond);
  EXPECT_EQ(msg.extrinsics_source(), Constants::EXTRINSICS_RAW);
  EXPECT_EQ(msgs::to_stamp(msg.extrinsics_stamp()), 5 * kNsPerSecond);
  expect_cubes_in_base(msg, f.centres, Vector3::Zero());
  for (const auto& o : msg.objects()) {
    // The centroid in the camera frame is the same point.
    const Vector3 back = f.scene.X_WorldCamera * msgs::to_eigen(o.centroid_camera());
    EXPECT_LT((back - msgs::to_eigen(o.centroid())).norm(), 1e-6);
    EXPECT_GT(o.track_id(), 0u);
    EXPECT_GT(o.point_count(), 100u);
    EXPECT_GT(o.extent().x(), 0.015);
    EXPECT_LT(o.extent().x(), 0.05);
    // A cube's box centre is within its half size of its visible points' centroid.
    EXPECT_LT((msgs::to_eigen(o.box_center()) - msgs::to_eigen(o.centroid())).norm(), 0.0125 * std::sqrt(3.0));
    EXPECT_TRUE(msgs::is_valid(o.pose()));
    if (o.label() == "wooden_cube") {
      EXPECT_TRUE(o.recognized_this_frame());
      EXPECT_GT(o.confidence(), 0.3);
    }
    EXPECT_FALSE(o.handle_visible());
  }
}

TEST_F(AdapterTest, CorrectedExtrinsicsWinOverRawOnes) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  Isometry3 corrected = f.scene.X_WorldCamera;
  corrected.translation() += Vector3(0.03, 0, 0);  // the calibration moved the camera 3 cm
  send_extrinsics(corrected, true);
  send(testing::to_point_cloud2(f.cloud, 8 * kNsPerSecond));
  ASSERT_EQ(objects_.size(), 1u);
  EXPECT_EQ(objects_.back().extrinsics_source(), Constants::EXTRINSICS_CORRECTED);
  EXPECT_EQ(objects_.back().header().frame_id(), "base");
  expect_cubes_in_base(objects_.back(), f.centres, Vector3(0.03, 0, 0));
}

TEST_F(AdapterTest, TheCalibrationsCameraScaleIsAppliedOnlyWithTheExtrinsicsItWasFittedWith) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  Isometry3 corrected = f.scene.X_WorldCamera;
  corrected.translation() += Vector3(0.01, 0, 0);
  send_extrinsics(corrected, true);
  const auto send_status = [&](const Isometry3& X, double scale) {
    proxfusion_msgs::msg::CalibrationStatus status;
    status.corrected_extrinsics(msgs::to_transform_stamped(X, 5 * kNsPerSecond, "base", "camera_color_optical_frame"));
    status.camera_xy_scale(scale);
    status_pub_.publish(status);
    executor_.spin_until([] { return false; }, 50ms);
  };
  const auto centroids = [&](StampNs stamp) {
    send(testing::to_point_cloud2(f.cloud, stamp));
    std::map<uint32_t, Vector3> by_track;
    for (const auto& o : objects_.back().objects()) by_track[o.track_id()] = msgs::to_eigen(o.centroid_camera());
    return by_track;
  };
  const auto plain = centroids(10 * kNsPerSecond);
  ASSERT_EQ(plain.size(), f.centres.size());

  // The scale fitted with the extrinsics in use: the camera-frame x and y grow by it, z stays.
  send_status(corrected, 1.03);
  const auto scaled = centroids(11 * kNsPerSecond);
  EXPECT_EQ(service_diagnostics_.value("frames/camera_scaled"), 1u);
  ASSERT_EQ(scaled.size(), plain.size());
  for (const auto& [track, p] : plain) {
    ASSERT_TRUE(scaled.count(track)) << track;
    const Vector3& q = scaled.at(track);
    EXPECT_NEAR(q.x(), 1.03 * p.x(), 0.001) << track;
    EXPECT_NEAR(q.y(), 1.03 * p.y(), 0.001) << track;
    EXPECT_NEAR(q.z(), p.z(), 0.001) << track;
  }

  // A scale that came with other extrinsics (the status of another revision) is not applied.
  Isometry3 other = corrected;
  other.translation() += Vector3(0.0, 0.02, 0.0);
  send_status(other, 1.03);
  const auto mismatched = centroids(12 * kNsPerSecond);
  EXPECT_EQ(service_diagnostics_.value("frames/camera_scaled"), 1u);
  for (const auto& [track, p] : plain) EXPECT_NEAR(mismatched.at(track).x(), p.x(), 1e-6) << track;

  // Nor with the raw extrinsics, when the corrected ones are not for this camera.
  send_status(corrected, 1.03);
  send_extrinsics(corrected, true, "some_other_camera");
  centroids(13 * kNsPerSecond);
  EXPECT_EQ(objects_.back().extrinsics_source(), Constants::EXTRINSICS_RAW);
  EXPECT_EQ(service_diagnostics_.value("frames/camera_scaled"), 1u);

  // A scale that is no focal correction, or a broken transform: dropped and counted, the held one stays.
  send_extrinsics(corrected, true);
  send_status(corrected, 3.0);
  send_status(corrected, std::nan(""));
  EXPECT_EQ(service_diagnostics_.value("malformed/rt/calibration/status"), 2u);
  centroids(14 * kNsPerSecond);
  EXPECT_EQ(service_diagnostics_.value("frames/camera_scaled"), 2u);
  // 0 is a publisher that does not fill the field: no scale.
  send_status(corrected, 0.0);
  centroids(15 * kNsPerSecond);
  EXPECT_EQ(service_diagnostics_.value("frames/camera_scaled"), 2u);
  EXPECT_EQ(service_diagnostics_.value("malformed/rt/calibration/status"), 2u);
}

TEST_F(AdapterTest, WithoutExtrinsicsObjectsStayInTheCameraFrame) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, true, "some_other_camera");  // not this cloud's frame: unused
  send(testing::to_point_cloud2(f.cloud, 9 * kNsPerSecond));
  ASSERT_EQ(objects_.size(), 1u);
  EXPECT_EQ(objects_.back().extrinsics_source(), Constants::EXTRINSICS_NONE);
  EXPECT_EQ(objects_.back().header().frame_id(), "camera_color_optical_frame");
  EXPECT_GE(service_diagnostics_.value("extrinsics/frame_mismatch"), 1u);
  for (const auto& o : objects_.back().objects()) {
    EXPECT_LT((msgs::to_eigen(o.centroid()) - msgs::to_eigen(o.centroid_camera())).norm(), 1e-9);
  }
}

TEST_F(AdapterTest, MalformedCloudsAreRejectedCountedAndTheServiceCarriesOn) {
  const CubeFrame& f = cube_frame();
  const sensor_msgs::msg::PointCloud2 good = testing::to_point_cloud2(f.cloud, 10 * kNsPerSecond);

  sensor_msgs::msg::PointCloud2 empty = good;
  empty.width(0);
  empty.height(0);
  empty.row_step(0);
  empty.data().clear();
  send(empty);

  Cloud nan_cloud = f.cloud;
  for (CloudPoint& p : nan_cloud.points) p.x = p.y = p.z = NAN;
  send(testing::to_point_cloud2(nan_cloud, 11 * kNsPerSecond));

  sensor_msgs::msg::PointCloud2 short_data = good;
  short_data.data().resize(good.data().size() - 16);  // one point missing
  send(short_data);

  sensor_msgs::msg::PointCloud2 billion = good;
  billion.width(1000000000u);
  billion.height(1);
  billion.row_step(16u * 1000000u);  // consistent with nothing
  send(billion);
  sensor_msgs::msg::PointCloud2 billion_consistent = good;  // consistent sizes, absurd payload
  billion_consistent.width(1u << 27);
  billion_consistent.height(8);
  billion_consistent.row_step(16u << 27);
  send(billion_consistent);

  sensor_msgs::msg::PointCloud2 no_z = good;
  no_z.fields().resize(2);  // x and y only
  send(no_z);

  EXPECT_EQ(service_diagnostics_.value("malformed/rt/camera/points"), 6u);
  EXPECT_TRUE(objects_.empty());
  send(good);
  ASSERT_EQ(objects_.size(), 1u);
  EXPECT_EQ(objects_.back().header().frame_id(), "camera_color_optical_frame");  // no extrinsics yet
  EXPECT_EQ(objects_.back().objects().size(), f.centres.size());
}

TEST_F(AdapterTest, BadTransformsAreRejectedAndCounted) {
  geometry_msgs::msg::TransformStamped bad =
      msgs::to_transform_stamped(Isometry3::Identity(), 1, "base", "camera_color_optical_frame");
  bad.transform().rotation().w(2.0);  // not a unit quaternion
  raw_pub_.publish(bad);
  executor_.spin_until([&] { return service_diagnostics_.value("malformed/rt/artag/extrinsics") > 0; }, 2s);
  EXPECT_EQ(service_diagnostics_.value("malformed/rt/artag/extrinsics"), 1u);
  send(testing::to_point_cloud2(cube_frame().cloud, kNsPerSecond));
  ASSERT_EQ(objects_.size(), 1u);
  EXPECT_EQ(objects_.back().extrinsics_source(), Constants::EXTRINSICS_NONE);
}

TEST_F(AdapterTest, TheTablePlaneIsInTheBaseFrameAndLatchedForLateJoiners) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  send(testing::to_point_cloud2(f.cloud, 12 * kNsPerSecond));
  std::vector<proxfusion_msgs::msg::TablePlane> planes;
  auto late = test_node_.subscribe<proxfusion_msgs::msg::TablePlane>(
      "rt/perception/table", qos::kLatched, [&](const proxfusion_msgs::msg::TablePlane& p) { planes.push_back(p); });
  ASSERT_TRUE(executor_.spin_until([&] { return !planes.empty(); }, 2s));
  const auto& c = planes.back().coefficients();
  EXPECT_EQ(planes.back().header().frame_id(), "base");
  EXPECT_NEAR(c[2], 1.0, 0.002);  // normal up
  EXPECT_NEAR(c[3], 0.0, 0.003);  // table top at z = 0
  EXPECT_GT(planes.back().inlier_count(), 50000u);
}

TEST_F(AdapterTest, ClusterCloudsArePublishedOnlyWhileSomeoneSubscribes) {
  const CubeFrame& f = cube_frame();
  send(testing::to_point_cloud2(f.cloud, 13 * kNsPerSecond));
  EXPECT_EQ(bus_.published_count("rt/perception/clusters"), 0u);
  std::vector<sensor_msgs::msg::PointCloud2> clusters;
  auto sub = test_node_.subscribe<sensor_msgs::msg::PointCloud2>(
      "rt/perception/clusters", qos::kSensorLarge,
      [&](const sensor_msgs::msg::PointCloud2& c) { clusters.push_back(c); });
  send(testing::to_point_cloud2(f.cloud, 14 * kNsPerSecond));
  ASSERT_TRUE(executor_.spin_until([&] { return !clusters.empty(); }, 2s));
  uint32_t points = 0;
  for (const auto& o : objects_.back().objects()) points += o.point_count();
  EXPECT_EQ(clusters.back().width() * clusters.back().height(), points);
  EXPECT_EQ(clusters.back().point_step(), 20u);
}

TEST_F(AdapterTest, TrackIdsPersistAcrossFrames) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  send(testing::to_point_cloud2(f.cloud, 20 * kNsPerSecond));
  send(testing::to_point_cloud2(f.cloud, 20 * kNsPerSecond + kNsPerSecond / 30));
  ASSERT_EQ(objects_.size(), 2u);
  std::vector<uint32_t> first, second;
  for (const auto& o : objects_[0].objects()) first.push_back(o.track_id());
  for (const auto& o : objects_[1].objects()) second.push_back(o.track_id());
  std::sort(first.begin(), first.end());
  std::sort(second.begin(), second.end());
  EXPECT_EQ(first, second);
}

// What subscribe_in_place's check says of a frame handed to on_frame() directly.
class FixedCheck : public SampleCheck {
 public:
  explicit FixedCheck(bool intact) : intact_(intact) {}
  bool intact() const override { return intact_; }

 private:
  bool intact_;
};
const FixedCheck kIntact(true);

// The plain frame of a rendered scene: its depth in whole millimetres, its colour, its camera.
std::unique_ptr<proxfusion_msgs::msg::PlainRgbdFrame> plain_frame_of(const testing::SyntheticScene& scene,
                                                                     const Cloud& cloud, StampNs stamp) {
  auto frame = std::make_unique<proxfusion_msgs::msg::PlainRgbdFrame>();
  frame->width(cloud.width);
  frame->height(cloud.height);
  frame->fx(static_cast<float>(scene.camera.fx));
  frame->fy(static_cast<float>(scene.camera.fy));
  frame->cx(static_cast<float>(scene.camera.cx));
  frame->cy(static_cast<float>(scene.camera.cy));
  frame->depth_scale_m(0.001f);
  msgs::set_stamp(*frame, stamp);
  msgs::set_text(frame->frame_id(), "camera_color_optical_frame");
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const CloudPoint& p = cloud.points[i];
    frame->depth()[i] = std::isfinite(p.z) ? static_cast<uint16_t>(std::lround(p.z * 1000.0f)) : 0;
    frame->color()[3 * i] = static_cast<uint8_t>(p.rgb >> 16);
    frame->color()[3 * i + 1] = static_cast<uint8_t>(p.rgb >> 8);
    frame->color()[3 * i + 2] = static_cast<uint8_t>(p.rgb);
  }
  return frame;
}

TEST_F(AdapterTest, APlainFrameGivesTheObjectsItsCloudGives) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  send(testing::to_point_cloud2(f.cloud, 7 * kNsPerSecond));
  ASSERT_EQ(objects_.size(), 1u);
  const DetectedObjectArray from_cloud = objects_.back();

  auto frame = plain_frame_of(f.scene, f.cloud, 8 * kNsPerSecond);
  Cloud back;
  ASSERT_EQ(from_plain_frame(*frame, &back), "");
  ASSERT_EQ(back.points.size(), f.cloud.points.size());
  EXPECT_TRUE(back.organized());
  adapter_->on_frame(*frame, kIntact);
  ASSERT_TRUE(executor_.spin_until([&] { return objects_.size() == 2; }, 5s));
  const DetectedObjectArray& from_frame = objects_.back();
  EXPECT_EQ(msgs::to_stamp(from_frame.header().stamp()), 8 * kNsPerSecond);
  EXPECT_EQ(from_frame.header().frame_id(), "base");
  ASSERT_EQ(from_frame.objects().size(), from_cloud.objects().size());
  for (size_t i = 0; i < from_frame.objects().size(); ++i) {
    const Vector3 a = msgs::to_eigen(from_frame.objects()[i].centroid());
    const Vector3 b = msgs::to_eigen(from_cloud.objects()[i].centroid());
    EXPECT_LT((a - b).norm(), 1e-3) << i;  // the same pixels, depth in whole millimetres either way
    EXPECT_EQ(from_frame.objects()[i].track_id(), from_cloud.objects()[i].track_id());
  }
  expect_cubes_in_base(from_frame, f.centres, Vector3::Zero());
}

TEST_F(AdapterTest, MalformedPlainFramesAreRejectedWithAReason) {
  const CubeFrame& f = cube_frame();
  auto frame = plain_frame_of(f.scene, f.cloud, 1);
  Cloud cloud;
  ASSERT_EQ(from_plain_frame(*frame, &cloud), "");
  auto expect_rejected = [&](auto&& spoil, const std::string& reason) {
    auto bad = plain_frame_of(f.scene, f.cloud, 1);
    spoil(*bad);
    EXPECT_NE(from_plain_frame(*bad, &cloud).find(reason), std::string::npos) << reason;
  };
  expect_rejected([](auto& m) { m.width(0); }, "empty");
  expect_rejected([](auto& m) { m.width(641); }, "larger");
  expect_rejected([](auto& m) { m.fx(0.0f); }, "focal");
  expect_rejected([](auto& m) { m.cy(std::nanf("")); }, "principal");
  expect_rejected([](auto& m) { m.depth_scale_m(-1.0f); }, "depth scale");
  expect_rejected([](auto& m) { m.frame_id().fill('x'); }, "NUL");
  expect_rejected([](auto& m) { m.extrinsics_source(7); }, "extrinsics source");
  expect_rejected(
      [](auto& m) {
        m.extrinsics_source(1);
        m.extrinsics_rotation_xyzw({0.0f, 0.0f, 0.0f, 2.0f});
      },
      "unit quaternion");
  // Through the adapter: dropped, counted on the frames topic, nothing published.
  auto bad = plain_frame_of(f.scene, f.cloud, 1);
  bad->height(0);
  const size_t before = objects_.size();
  adapter_->on_frame(*bad, kIntact);
  EXPECT_EQ(service_diagnostics_.value("malformed/rt/camera/frame"), 1u);
  EXPECT_EQ(objects_.size(), before);
}

// A frame that camera_capture overwrote while it waited (read in place, the writer's pool went
// round): dropped and counted as torn, not as malformed; the next intact frame goes through.
TEST_F(AdapterTest, AFrameOverwrittenBeforeItWasReadIsDroppedAndCounted) {
  const CubeFrame& f = cube_frame();
  send_extrinsics(f.scene.X_WorldCamera, false);
  const size_t before = objects_.size();
  adapter_->on_frame(*plain_frame_of(f.scene, f.cloud, 3 * kNsPerSecond), FixedCheck(false));
  EXPECT_EQ(service_diagnostics_.value("frames/torn"), 1u);
  EXPECT_EQ(service_diagnostics_.value("frames/processed"), 0u);
  EXPECT_EQ(service_diagnostics_.value("malformed/rt/camera/frame"), 0u);
  executor_.spin_until([] { return false; }, 50ms);
  EXPECT_EQ(objects_.size(), before);
  adapter_->on_frame(*plain_frame_of(f.scene, f.cloud, 4 * kNsPerSecond), kIntact);
  ASSERT_TRUE(executor_.spin_until([&] { return objects_.size() == before + 1; }, 5s));
  EXPECT_EQ(service_diagnostics_.value("frames/torn"), 1u);
}

// Two replicas sharing the frames (SHARED_STREAM): each frame's objects come once, from the
// replica whose share it is, and the two keep one set of track ids.
TEST(AdapterSharing, TwoReplicasSplitTheFramesPublishEachOnceAndKeepOneSetOfTrackIds) {
  FakeBus bus;
  Executor executor;
  Diagnostics diagnostics_a, diagnostics_b, diagnostics_test;
  FakeNode node_a(bus, executor, diagnostics_a), node_b(bus, executor, diagnostics_b),
      test_node(bus, executor, diagnostics_test);
  pb::PerceptionConfig config;
  config.mutable_recognition()->set_max_per_frame(0);
  config.set_camera_input(pb::PerceptionConfig::POINTS);
  PerceptionAdapter a(node_a, config, library(), [] { return ReplicaShare{0, 2}; });
  PerceptionAdapter b(node_b, config, library(), [] { return ReplicaShare{1, 2}; });
  auto cloud_pub = test_node.advertise<sensor_msgs::msg::PointCloud2>("rt/camera/points", qos::kSensorLarge);
  auto raw_pub = test_node.advertise<geometry_msgs::msg::TransformStamped>("rt/artag/extrinsics", qos::kLatched);
  std::vector<DetectedObjectArray> objects;
  auto objects_sub = test_node.subscribe<DetectedObjectArray>(
      "rt/perception/objects", qos::kState, [&](const DetectedObjectArray& m) { objects.push_back(m); });
  const CubeFrame& f = cube_frame();
  raw_pub.publish(
      msgs::to_transform_stamped(f.scene.X_WorldCamera, 5 * kNsPerSecond, "base", "camera_color_optical_frame"));
  executor.spin_until([] { return false; }, 50ms);

  const auto handled = [](const Diagnostics& d) {
    return d.value("frames/processed") + d.value("frames/no_table") + d.value("frames/other_replicas");
  };
  constexpr int kFrames = 12;
  for (int k = 0; k < kFrames; ++k) {
    const uint64_t a_before = handled(diagnostics_a), b_before = handled(diagnostics_b);
    const size_t received = objects.size();
    cloud_pub.publish(testing::to_point_cloud2(f.cloud, 20 * kNsPerSecond + k * kNsPerSecond / 30));
    ASSERT_TRUE(executor.spin_until(
        [&] {
          return handled(diagnostics_a) > a_before && handled(diagnostics_b) > b_before && objects.size() > received;
        },
        20s))
        << "frame " << k;
    executor.spin_until([] { return false; }, 20ms);  // the other replica hears the result
  }
  // Every frame once, from one replica, and both had a share.
  ASSERT_EQ(objects.size(), static_cast<size_t>(kFrames));
  std::set<StampNs> stamps;
  for (const auto& m : objects) stamps.insert(msgs::to_stamp(m.header().stamp()));
  EXPECT_EQ(stamps.size(), static_cast<size_t>(kFrames));
  const uint64_t by_a = diagnostics_a.value("frames/processed"), by_b = diagnostics_b.value("frames/processed");
  EXPECT_EQ(by_a + by_b, static_cast<uint64_t>(kFrames));
  EXPECT_GT(by_a, 0u);
  EXPECT_GT(by_b, 0u);
  EXPECT_EQ(diagnostics_a.value("frames/other_replicas"), by_b);
  // One set of ids, whichever replica published: the same in every frame after the first of each.
  const auto ids_of = [](const DetectedObjectArray& m) {
    std::set<uint32_t> ids;
    for (const auto& o : m.objects()) ids.insert(o.track_id());
    return ids;
  };
  const std::set<uint32_t> last = ids_of(objects.back());
  EXPECT_EQ(last.size(), f.centres.size());
  for (size_t i = 4; i < objects.size(); ++i) EXPECT_EQ(ids_of(objects[i]), last) << "frame " << i;
}

}  // namespace
// Replicas sharing the frames choose by the frame's stamp: a torn frame's stamp may be another
// frame's, so every replica counts it torn, none as another replica's.
TEST(AdapterSharing, ATornFrameIsCountedTornByEveryReplicaNotAsAnotherReplicasFrame) {
  FakeBus bus;
  Executor executor;
  Diagnostics diagnostics_a, diagnostics_b;
  FakeNode node_a(bus, executor, diagnostics_a), node_b(bus, executor, diagnostics_b);
  pb::PerceptionConfig config;
  config.set_camera_input(pb::PerceptionConfig::FRAMES);
  PerceptionAdapter a(node_a, config, library(), [] { return ReplicaShare{0, 2}; });
  PerceptionAdapter b(node_b, config, library(), [] { return ReplicaShare{1, 2}; });
  const CubeFrame& f = cube_frame();
  const auto frame = plain_frame_of(f.scene, f.cloud, 20 * kNsPerSecond);
  a.on_frame(*frame, FixedCheck(false));
  b.on_frame(*frame, FixedCheck(false));
  EXPECT_EQ(diagnostics_a.value("frames/torn"), 1u);
  EXPECT_EQ(diagnostics_b.value("frames/torn"), 1u);
  EXPECT_EQ(diagnostics_a.value("frames/other_replicas") + diagnostics_b.value("frames/other_replicas"), 0u);
  EXPECT_EQ(diagnostics_a.value("frames/processed") + diagnostics_b.value("frames/processed"), 0u);
}

}  // namespace proxfusion::perception
