// The JSON the commands print: plural lists, numbers as numbers, units in renamed keys, and
// read back into the report message without loss.
#include "json_print.h"

#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <cmath>

#include "artag_extrinsics.pb.h"
#include "finger_sensing.pb.h"
#include "perception.pb.h"

namespace proxfusion::cli {
namespace {

pb::SegmentReport segment_report() {
  pb::SegmentReport report;
  report.set_cloud("scene \"1\".pcd");
  report.set_width(640);
  report.set_height(480);
  report.set_finite_points(251243);
  report.set_plane_found(true);
  pb::PlaneReport* plane = report.mutable_plane();
  for (const double c : {0.0, -0.1, 0.995, 0.75}) plane->add_coefficients(c);
  plane->set_inlier_count(123456);
  pb::ObjectReport* object = report.add_object();
  object->set_index(0);
  object->set_point_count(812);
  object->mutable_centroid()->set_x(0.1);
  object->set_label("milk_carton");
  object->set_confidence(0.87);
  report.add_object()->set_label("unknown");
  report.set_milliseconds(15.25);
  return report;
}

TEST(JsonPrint, ListsArePluralCountsAreNumbersAndUnsetFieldsAreLeftOut) {
  pb::SegmentReport report = segment_report();
  report.set_finite_points(9007199254740993ull);  // > 2^53: printed exactly all the same
  const std::string json = to_json(report);
  EXPECT_NE(json.find("\"objects\": ["), std::string::npos) << json;
  EXPECT_EQ(json.find("\"object\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"finite_points\": 9007199254740993,"), std::string::npos) << json;
  EXPECT_NE(json.find("\"inlier_count\": 123456"), std::string::npos) << json;
  EXPECT_NE(json.find("\"coefficients\": [0, -0.1, 0.995, 0.75]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"elapsed_ms\": 15.25"), std::string::npos) << json;
  EXPECT_NE(json.find("\"cloud\": \"scene \\\"1\\\".pcd\""), std::string::npos) << json;
  EXPECT_EQ(json.find("\"failure\""), std::string::npos) << "not set, not printed\n" << json;
  EXPECT_EQ(json.back(), '\n');
}

TEST(JsonPrint, AnEmptyListIsPrintedAndNanIsNull) {
  pb::RecognizeReport report;
  report.set_milliseconds(std::nan(""));
  const std::string json = to_json(report);
  EXPECT_NE(json.find("\"instances\": []"), std::string::npos) << json;
  EXPECT_NE(json.find("\"elapsed_ms\": null"), std::string::npos) << json;
}

TEST(JsonPrint, KeysCarryTheirUnitsWhereTheNameDoesNot) {
  pb::DetectTagsReport report;
  report.set_tag_size(0.06);
  report.mutable_detector()->set_quad_sigma(0.8);
  pb::DetectedTagReport* tag = report.add_detections();
  tag->add_corners()->set_x(7.2);
  tag->mutable_center()->set_x(10);
  tag->mutable_pose()->set_object_space_error(1e-7);
  const std::string json = to_json(report);
  for (const char* key : {"\"tag_size_m\": 0.06", "\"quad_sigma_px\": 0.8", "\"corners_px\": [", "\"center_px\": {",
                          "\"object_space_error_m2\": 1e-07"}) {
    EXPECT_NE(json.find(key), std::string::npos) << key << "\n" << json;
  }
  pb::FingerCalibrateReport calibration;
  calibration.add_sensors()->set_noise_floor(12);
  EXPECT_NE(to_json(calibration).find("\"noise_floor_counts\": 12"), std::string::npos);
}

TEST(JsonPrint, ReadsItsOwnOutputBackWithoutLoss) {
  const pb::SegmentReport report = segment_report();
  pb::SegmentReport back;
  std::string error;
  ASSERT_TRUE(from_json(to_json(report), &back, &error)) << error;
  EXPECT_TRUE(google::protobuf::util::MessageDifferencer::Equals(report, back)) << report.DebugString() << "\n"
                                                                                << back.DebugString();
}

TEST(JsonPrint, FromJsonRejectsUnknownKeysAndNonJson) {
  pb::SegmentReport report;
  std::string error;
  EXPECT_FALSE(from_json("{\"object\": []}", &report, &error));  // protobuf's name, not the printed one
  EXPECT_NE(error.find("unknown key 'object'"), std::string::npos) << error;
  EXPECT_FALSE(from_json("[1, 2]", &report, &error));
}

}  // namespace
}  // namespace proxfusion::cli
