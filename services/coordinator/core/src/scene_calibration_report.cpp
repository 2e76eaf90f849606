#include "proxfusion/coordinator/scene_calibration_report.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "plot.h"

namespace proxfusion::coordinator {

void match_to_truth(std::vector<VisionCube>& vision, const std::vector<TruthCube>& truth, const Isometry3& X_BaseCamera,
                    double max_distance) {
  struct Candidate {
    double distance;
    size_t vision, truth;
  };
  std::vector<Candidate> candidates;
  for (size_t v = 0; v < vision.size(); ++v) {
    vision[v].truth_index = -1;
    const Vector3 p = X_BaseCamera * vision[v].p_camera;
    for (size_t t = 0; t < truth.size(); ++t) {
      const double d = (p - truth[t].centroid).norm();
      if (d <= max_distance) candidates.push_back({d, v, t});
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
  std::vector<bool> truth_used(truth.size(), false);
  for (const auto& c : candidates) {
    if (vision[c.vision].truth_index >= 0 || truth_used[c.truth]) continue;
    vision[c.vision].truth_index = static_cast<int>(c.truth);
    truth_used[c.truth] = true;
  }
}

Offsets offsets(const std::vector<VisionCube>& vision, const std::vector<TruthCube>& truth,
                const CameraToBase& X_BaseCamera, TruthFrame frame) {
  Offsets o;
  double sum = 0.0;
  for (const auto& v : vision) {
    if (v.truth_index < 0) continue;
    const TruthCube& t = truth[static_cast<size_t>(v.truth_index)];
    const double d = (X_BaseCamera * v.p_camera - (frame == TruthFrame::kArm ? t.centroid_arm : t.centroid)).norm();
    sum += d;
    o.max = std::max(o.max, d);
    ++o.count;
  }
  o.mean = o.count ? sum / static_cast<double>(o.count) : 0.0;
  return o;
}

const std::vector<double>& paper_table1() {
  static const std::vector<double> values = {3.39, 1.48, 1.36, 0.54, 0.54, 0.49};
  return values;
}

std::string paper_update(uint32_t k) {
  if (k == 0) return "none";
  if (k == 1) return "translation";
  if (k == 2) return "averaged translation";
  return "rigid transformation";
}

std::vector<pb::TableRow> aggregate_rows(const std::vector<pb::SeedRun>& runs) {
  uint32_t max_k = 0;
  for (const auto& run : runs) {
    for (const auto& row : run.rows()) max_k = std::max(max_k, row.cubes_verified());
  }
  // Mean and sample standard deviation over seeds.
  const auto mean_sd = [](const std::vector<double>& values) {
    double mean = 0;
    for (double v : values) mean += v;
    mean /= static_cast<double>(values.size());
    double var = 0;
    for (double v : values) var += (v - mean) * (v - mean);
    const double sd = values.size() > 1 ? std::sqrt(var / static_cast<double>(values.size() - 1)) : 0.0;
    return std::pair{mean, sd};
  };
  std::vector<pb::TableRow> rows;
  for (uint32_t k = 0; k <= max_k; ++k) {
    std::vector<double> values, values_arm;
    std::string update;
    for (const auto& run : runs) {
      for (const auto& row : run.rows()) {
        if (row.cubes_verified() != k) continue;
        values.push_back(row.mean_offset_cm());
        // A report from before the arm-frame offsets: its world offset is the arm-frame one.
        values_arm.push_back(row.has_mean_offset_arm_cm() ? row.mean_offset_arm_cm() : row.mean_offset_cm());
        if (update.empty()) update = row.update();
      }
    }
    if (values.empty()) continue;
    const auto [mean, sd] = mean_sd(values);
    const auto [mean_arm, sd_arm] = mean_sd(values_arm);
    pb::TableRow row;
    row.set_cubes_verified(k);
    row.set_update(update);
    row.set_mean_offset_cm(mean);
    row.set_sd_offset_cm(sd);
    row.set_mean_offset_arm_cm(mean_arm);
    row.set_sd_offset_arm_cm(sd_arm);
    row.set_seeds(static_cast<uint32_t>(values.size()));
    if (k < paper_table1().size()) row.set_paper_offset_cm(paper_table1()[k]);
    rows.push_back(row);
  }
  return rows;
}

std::string format_table(const pb::SceneCalibrationReport& report) {
  std::ostringstream out;
  out << "Table I - scene calibration (" << report.seeds_size() << " seeds, " << report.seeds_completed()
      << " completed";
  if (report.failed_seeds_size() > 0) {
    out << "; FAILED:";
    for (uint32_t seed : report.failed_seeds()) out << " " << seed;
  }
  out << "; scene " << report.scene() << ")\n";
  // With a simulated arm error, the offsets in the arm's own frame (the paper's measure) get
  // columns of their own; without one they are the same numbers.
  double arm_error_mm = 0;
  for (const auto& run : report.runs()) arm_error_mm = std::max(arm_error_mm, run.arm_error_mm());
  const bool arm_columns = arm_error_mm > 0.05;
  out << "  cubes  update                  mean offset (cm)   sd (cm)   paper (cm)"
      << (arm_columns ? "   arm frame: mean   sd (cm)" : "") << "\n";
  for (const auto& row : report.rows()) {
    out << "  " << std::setw(5) << row.cubes_verified() << "  " << std::left << std::setw(22) << row.update()
        << std::right << std::fixed << std::setprecision(2) << std::setw(12) << row.mean_offset_cm() << std::setw(13)
        << row.sd_offset_cm() << std::setw(12);
    if (row.has_paper_offset_cm())
      out << row.paper_offset_cm();
    else
      out << "-";
    if (arm_columns) out << std::setw(18) << row.mean_offset_arm_cm() << std::setw(8) << row.sd_offset_arm_cm();
    out << "\n";
  }
  if (arm_columns) {
    out << "  arm frame: against each cube's centre where the arm measures it (the simulated arm's own error at the "
           "cubes: up to "
        << std::setprecision(1) << arm_error_mm << " mm, mean per seed)\n";
  }
  out << "  objects disturbed: " << report.objects_disturbed() << ", collisions: " << report.collisions()
      << ", wall time per seed (median): " << std::setprecision(1) << report.wall_time_per_seed_s_median() << " s\n";
  uint32_t base_failures = 0;
  for (const auto& run : report.runs()) base_failures += run.finger_base_failures();
  if (base_failures > 0) {
    out << "  finger base values not measured before " << base_failures
        << " touches (finger_sensing refused or did not answer: see the coordinator's log)\n";
  }
  return out.str();
}

void write_json(const google::protobuf::Message& message, const std::string& path) {
  std::string json;
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;  // the report's contract is snake_case (cubes_verified, ...)
  if (!google::protobuf::util::MessageToJsonString(message, &json, options).ok()) {
    throw std::runtime_error("cannot encode " + path);
  }
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << json;
}

void draw_offsets(const pb::SeedRun& run, bool corrected, const std::string& path) {
  // Top view of the table's working area: base x up the image, base y to the left.
  const int size = 640;
  const double x_min = 0.30, x_max = 0.90, y_min = -0.35, y_max = 0.35;
  const double scale = size / std::max(x_max - x_min, y_max - y_min);
  cv::Mat image = plot::canvas(size, size, cv::Scalar(245, 245, 245));
  // The corner (x_max, y_max) at the picture's top left.
  const plot::TopView view{Vector3(x_max, y_max, 0.0), scale, cv::Point(0, 0)};
  const auto pixel = [&](double x, double y) { return view(Vector3(x, y, 0.0)); };
  for (double x = 0.3; x <= 0.9 + 1e-9; x += 0.1)
    cv::line(image, pixel(x, y_min), pixel(x, y_max), cv::Scalar(220, 220, 220));
  for (double y = -0.3; y <= 0.3 + 1e-9; y += 0.1)
    cv::line(image, pixel(x_min, y), pixel(x_max, y), cv::Scalar(220, 220, 220));
  const int half_cube = static_cast<int>(0.0125 * scale);
  double sum = 0;
  int n = 0;
  for (const auto& c : run.cubes()) {
    const cv::Point truth = pixel(c.true_x(), c.true_y());
    const double vx = corrected ? c.corrected_x() : c.raw_x(), vy = corrected ? c.corrected_y() : c.raw_y();
    const double vz = corrected ? c.corrected_z() : c.raw_z();
    const cv::Point vision = pixel(vx, vy);
    cv::rectangle(image, truth - cv::Point(half_cube, half_cube), truth + cv::Point(half_cube, half_cube),
                  c.touched() ? cv::Scalar(60, 140, 60) : cv::Scalar(90, 110, 160), cv::FILLED);
    cv::line(image, truth, vision, cv::Scalar(40, 40, 200), 1, cv::LINE_AA);
    cv::circle(image, vision, 4, cv::Scalar(200, 80, 40), cv::FILLED, cv::LINE_AA);
    sum += std::sqrt(std::pow(vx - c.true_x(), 2) + std::pow(vy - c.true_y(), 2) + std::pow(vz - c.true_z(), 2));
    ++n;
  }
  std::ostringstream title;
  title << (corrected ? "after calibration" : "before calibration") << ", seed " << run.seed() << ": mean offset "
        << std::fixed << std::setprecision(2) << (n ? 100.0 * sum / n : 0.0) << " cm";
  plot::caption(image, title.str(), cv::Point(10, 22), 0.55);
  plot::caption(image, "squares: true cubes (green: touched), dots: vision centroids; grid 10 cm, base x up, y left",
                cv::Point(10, size - 12), 0.38, plot::kSoftInk);
  plot::write_png(image, path);
}

}  // namespace proxfusion::coordinator
