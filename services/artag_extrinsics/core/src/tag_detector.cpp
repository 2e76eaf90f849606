#include "proxfusion/artag_extrinsics/tag_detector.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <stdexcept>

namespace proxfusion::artag_extrinsics {

namespace {

struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};

const FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy},
    {"tag25h9", tag25h9_create, tag25h9_destroy},
    {"tag16h5", tag16h5_create, tag16h5_destroy},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy},
};

const FamilyEntry& find_family(const std::string& name) {
  for (const FamilyEntry& entry : kFamilies) {
    if (name == entry.name) return entry;
  }
  std::string known;
  for (const FamilyEntry& entry : kFamilies) known += std::string(known.empty() ? "" : ", ") + entry.name;
  throw std::invalid_argument("unknown tag family '" + name + "' (known: " + known + ")");
}

// A family instance freed with its own destroy function.
struct FamilyHandle {
  explicit FamilyHandle(const std::string& name) : entry(find_family(name)), family(entry.create()) {}
  ~FamilyHandle() { entry.destroy(family); }
  FamilyHandle(const FamilyHandle&) = delete;
  FamilyHandle& operator=(const FamilyHandle&) = delete;
  const FamilyEntry& entry;
  apriltag_family_t* family;
};

}  // namespace

struct TagDetector::Impl {
  explicit Impl(const std::string& family_name) : family(family_name), detector(apriltag_detector_create()) {}
  ~Impl() { apriltag_detector_destroy(detector); }
  FamilyHandle family;
  apriltag_detector_t* detector;
};

TagDetector::TagDetector(const DetectorSettings& settings) : settings_(settings) {
  if (!(settings.quad_decimate >= 1.0)) throw std::invalid_argument("quad_decimate must be >= 1");
  if (settings.max_hamming < 0 || settings.max_hamming > 3) throw std::invalid_argument("max_hamming must be 0..3");
  if (settings.threads < 1) throw std::invalid_argument("threads must be >= 1");
  impl_ = std::make_unique<Impl>(settings.family);
  apriltag_detector_add_family_bits(impl_->detector, impl_->family.family, settings.max_hamming);
  impl_->detector->quad_decimate = static_cast<float>(settings.quad_decimate);
  impl_->detector->quad_sigma = static_cast<float>(settings.quad_sigma);
  impl_->detector->refine_edges = settings.refine_edges;
  impl_->detector->decode_sharpening = settings.decode_sharpening;
  impl_->detector->nthreads = settings.threads;
}

TagDetector::~TagDetector() = default;

std::vector<TagDetection> TagDetector::detect(const cv::Mat& gray) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument("TagDetector::detect needs a CV_8UC1 image");
  // The library reads the image in place: no copy.
  image_u8_t image{gray.cols, gray.rows, static_cast<int32_t>(gray.step[0]), const_cast<uint8_t*>(gray.data)};
  zarray_t* found = apriltag_detector_detect(impl_->detector, &image);
  std::vector<TagDetection> detections;
  detections.reserve(static_cast<size_t>(zarray_size(found)));
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* det = nullptr;
    zarray_get(found, i, &det);
    TagDetection d;
    d.id = det->id;
    d.family = det->family->name;
    for (int c = 0; c < 4; ++c) d.corners[static_cast<size_t>(c)] = Eigen::Vector2d(det->p[c][0], det->p[c][1]);
    d.center = Eigen::Vector2d(det->c[0], det->c[1]);
    d.decision_margin = det->decision_margin;
    d.hamming = det->hamming;
    detections.push_back(d);
  }
  apriltag_detections_destroy(found);
  return detections;
}

std::vector<std::string> tag_families() {
  std::vector<std::string> names;
  for (const FamilyEntry& entry : kFamilies) names.emplace_back(entry.name);
  return names;
}

TagLayout tag_layout(const std::string& family) {
  FamilyHandle handle(family);
  return {handle.family->total_width, handle.family->width_at_border, handle.family->reversed_border};
}

cv::Mat tag_bitmap(const std::string& family, int id) {
  FamilyHandle handle(family);
  if (id < 0 || static_cast<uint32_t>(id) >= handle.family->ncodes) {
    throw std::invalid_argument("family " + family + " has no id " + std::to_string(id));
  }
  image_u8_t* image = apriltag_to_image(handle.family, id);
  cv::Mat bitmap(image->height, image->width, CV_8UC1);
  for (int y = 0; y < image->height; ++y) {
    for (int x = 0; x < image->width; ++x) bitmap.at<uint8_t>(y, x) = image->buf[y * image->stride + x];
  }
  image_u8_destroy(image);
  return bitmap;
}

}  // namespace proxfusion::artag_extrinsics
