#include "proxfusion/msgs/validate.h"

#include <gtest/gtest.h>

#include <memory>

#include "proxfusion/msgs/plain_frame.h"

namespace proxfusion::msgs {
namespace {

sensor_msgs::msg::Image rgb_image(uint32_t width, uint32_t height) {
  sensor_msgs::msg::Image image;
  image.width(width);
  image.height(height);
  image.encoding("rgb8");
  image.step(width * 3);
  image.data().resize(static_cast<size_t>(width) * height * 3);
  return image;
}

sensor_msgs::msg::PointCloud2 xyz_cloud(uint32_t width, uint32_t height) {
  sensor_msgs::msg::PointCloud2 cloud;
  for (const char* name : {"x", "y", "z"}) {
    sensor_msgs::msg::PointField field;
    field.name(name);
    field.offset(static_cast<uint32_t>(cloud.fields().size() * 4));
    field.datatype(sensor_msgs::msg::PointField_Constants::FLOAT32);
    field.count(1);
    cloud.fields().push_back(field);
  }
  cloud.width(width);
  cloud.height(height);
  cloud.point_step(16);
  cloud.row_step(width * 16);
  cloud.data().resize(static_cast<size_t>(width) * height * 16);
  return cloud;
}

const char* const kXyz[] = {"x", "y", "z", nullptr};

TEST(ValidateImage, AcceptsAConsistentImage) { EXPECT_EQ(validate_image(rgb_image(4, 3)), ""); }

TEST(ValidateImage, RejectsDataSizeOtherThanStepTimesHeight) {
  auto image = rgb_image(4, 3);
  image.data().pop_back();
  EXPECT_NE(validate_image(image).find("step * height"), std::string::npos);
}

TEST(ValidateImage, RejectsUnknownEncodingAndShortStep) {
  auto image = rgb_image(4, 3);
  image.encoding("yuv422_fancy");
  EXPECT_NE(validate_image(image), "");
  image = rgb_image(4, 3);
  image.step(5);
  EXPECT_NE(validate_image(image).find("shorter"), std::string::npos);
}

TEST(ValidatePointCloud, AcceptsAConsistentCloud) { EXPECT_EQ(validate_point_cloud(xyz_cloud(5, 2), kXyz), ""); }

TEST(ValidatePointCloud, RejectsSizesThatDoNotMatchTheData) {
  auto cloud = xyz_cloud(5, 2);
  cloud.data().resize(10);
  EXPECT_NE(validate_point_cloud(cloud, kXyz), "");
  cloud = xyz_cloud(5, 2);
  cloud.row_step(7);
  EXPECT_NE(validate_point_cloud(cloud, kXyz).find("row_step"), std::string::npos);
}

TEST(ValidatePointCloud, RejectsAHeaderClaimingABillionPointsWithoutAllocating) {
  auto cloud = xyz_cloud(1, 1);
  cloud.width(1'000'000'000);
  cloud.row_step(cloud.width() * 16u);  // wraps in 32 bits; either check must catch it
  EXPECT_NE(validate_point_cloud(cloud, kXyz), "");
}

TEST(ValidatePointCloud, RejectsMissingOrMistypedFields) {
  auto cloud = xyz_cloud(2, 1);
  cloud.fields().pop_back();
  EXPECT_NE(validate_point_cloud(cloud, kXyz).find("missing field 'z'"), std::string::npos);
  cloud = xyz_cloud(2, 1);
  cloud.fields()[0].datatype(sensor_msgs::msg::PointField_Constants::FLOAT64);
  EXPECT_NE(validate_point_cloud(cloud, kXyz), "");
  cloud = xyz_cloud(2, 1);
  cloud.fields()[2].offset(14);
  EXPECT_NE(validate_point_cloud(cloud, kXyz).find("outside"), std::string::npos);
}

TEST(ValidateCameraInfo, RequiresPositiveFocalLengths) {
  sensor_msgs::msg::CameraInfo info;
  info.width(640);
  info.height(480);
  EXPECT_NE(validate_camera_info(info), "");
  info.k()[0] = 570;
  info.k()[4] = 570;
  EXPECT_EQ(validate_camera_info(info), "");
}

TEST(PlainFrame, TheCppLayoutIsTheCdrLayout) {
  // Fast DDS hands a plain type's memory over as its CDR bytes: every member must sit where CDR
  // puts it, with no padding on either side.
  using proxfusion_msgs::msg::PlainRgbdFrame;
  EXPECT_EQ(sizeof(PlainRgbdFrame), PlainRgbdFrame::getMaxCdrSerializedSize());
  EXPECT_EQ(alignof(PlainRgbdFrame), 4u);  // lent at 4 bytes past an aligned payload start
  auto frame = std::make_unique<PlainRgbdFrame>();
  const auto offset = [&](const void* member) {
    return static_cast<size_t>(static_cast<const char*>(member) - reinterpret_cast<const char*>(frame.get()));
  };
  EXPECT_EQ(offset(&frame->fx()), 0u);
  EXPECT_EQ(offset(frame->frame_id().data()), 18u * 4u);
  EXPECT_EQ(offset(frame->depth().data()), 18u * 4u + 128u);
  EXPECT_EQ(offset(frame->color().data()), 18u * 4u + 128u + 640u * 480u * 2u);
  EXPECT_EQ(frame->depth().size(), size_t{kPlainFrameMaxWidth} * kPlainFrameMaxHeight);
}

TEST(PlainFrame, TextFieldsHoldTheirTextAndANul) {
  std::array<char, 8> field;
  EXPECT_TRUE(set_text(field, "camera"));
  EXPECT_EQ(text_of(field), "camera");
  EXPECT_TRUE(set_text(field, "1234567"));  // 7 characters and the NUL fill 8
  EXPECT_EQ(text_of(field), "1234567");
  EXPECT_FALSE(set_text(field, "12345678"));
  EXPECT_EQ(text_of(field), "");
  field.fill('x');  // no NUL at all: the whole field, and validate_plain_frame rejects it
  EXPECT_EQ(text_of(field), "xxxxxxxx");
}

}  // namespace
}  // namespace proxfusion::msgs
