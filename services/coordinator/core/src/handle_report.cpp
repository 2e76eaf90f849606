#include "proxfusion/coordinator/handle_report.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "plot.h"
#include "proxfusion/mesh/surface_distance.h"
#include "proxfusion/mesh/triangle_mesh.h"

namespace proxfusion::coordinator {

namespace {

struct Stats {
  double mean = 0.0, p95 = 0.0;
};

Stats stats_mm(std::vector<double> metres) {
  Stats s;
  if (metres.empty()) return s;
  double sum = 0;
  for (double d : metres) sum += d;
  s.mean = 1000.0 * sum / static_cast<double>(metres.size());
  std::sort(metres.begin(), metres.end());
  s.p95 = 1000.0 * metres[std::min(metres.size() - 1, static_cast<size_t>(0.95 * static_cast<double>(metres.size())))];
  return s;
}

// Colours (BGR for OpenCV, RGB for the PCD) of the figure's three sources.
const cv::Scalar kCameraBgr(150, 150, 150), kLeftBgr(180, 105, 255), kRightBgr(230, 200, 0);
const uint8_t kRgb[3][3] = {{150, 150, 150}, {255, 105, 180}, {0, 200, 230}};

}  // namespace

pb::MergedCloudFigures measure_merged_cloud(const MergedCloud& cloud, const std::vector<Vector3>& camera_raw,
                                            const CupGeometry& cup) {
  const mesh::TriangleMesh in_base = mesh::transformed(mesh::load_obj(cup.mesh_path), cup.X_BaseCup);
  const mesh::SurfaceDistance surface(in_base, 0.008);
  const Isometry3 X_CupBase = cup.X_BaseCup.inverse();
  pb::MergedCloudFigures f;
  std::vector<double> finger, after, before;
  uint32_t on_handle = 0;
  for (const auto* side : {&cloud.left, &cloud.right}) {
    for (const auto& p : *side) {
      const double d = surface.distance(p);
      finger.push_back(d);
      // On the handle: beyond the body's radius, where the mesh is (within 5 mm of its surface).
      const Vector3 q = X_CupBase * p;
      if (q.head<2>().norm() > cup.body_radius + 0.003 && d < 0.005 && q.z() < cup.height - 0.005) ++on_handle;
    }
  }
  for (const auto& p : cloud.camera) after.push_back(surface.distance(p));
  for (const auto& p : camera_raw) before.push_back(surface.distance(p));
  f.set_left_points(static_cast<uint32_t>(cloud.left.size()));
  f.set_right_points(static_cast<uint32_t>(cloud.right.size()));
  f.set_finger_points(static_cast<uint32_t>(finger.size()));
  f.set_finger_points_on_handle(on_handle);
  f.set_camera_points(static_cast<uint32_t>(cloud.camera.size()));
  const Stats fs = stats_mm(finger), as = stats_mm(after), bs = stats_mm(before);
  f.set_finger_distance_mean_mm(fs.mean);
  f.set_finger_distance_p95_mm(fs.p95);
  f.set_camera_distance_mean_after_mm(as.mean);
  f.set_camera_distance_p95_after_mm(as.p95);
  f.set_camera_distance_mean_before_mm(bs.mean);
  f.set_camera_distance_p95_before_mm(bs.p95);
  return f;
}

void write_merged_cloud_pcd(const MergedCloud& cloud, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  const size_t n = cloud.camera.size() + cloud.left.size() + cloud.right.size();
  out << "# .PCD v0.7 - proxfusion merged 360 degree cloud (base frame, m); source 0 camera, 1 left, 2 right\n"
      << "VERSION 0.7\nFIELDS x y z rgb source\nSIZE 4 4 4 4 1\nTYPE F F F F U\nCOUNT 1 1 1 1 1\n"
      << "WIDTH " << n << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << n << "\nDATA ascii\n";
  out << std::setprecision(7);
  int source = 0;
  for (const auto* points : {&cloud.camera, &cloud.left, &cloud.right}) {
    // PCL's packed rgb: the bytes 0x00RRGGBB of a uint32 read as a float.
    const uint32_t packed = (uint32_t{kRgb[source][0]} << 16) | (uint32_t{kRgb[source][1]} << 8) | kRgb[source][2];
    float rgb;
    std::memcpy(&rgb, &packed, sizeof rgb);
    for (const auto& p : *points) {
      out << static_cast<float>(p.x()) << " " << static_cast<float>(p.y()) << " " << static_cast<float>(p.z()) << " "
          << rgb << " " << source << "\n";
    }
    ++source;
  }
  if (!out) throw std::runtime_error("cannot write " + path);
}

void draw_merged_cloud(const MergedCloud& cloud, const CupGeometry& cup, const std::string& path) {
  // Each panel 0.2 m across at 2.5 px/mm, centred on the cup's true axis.
  const int panel = 500;
  const double span = 0.2, scale = panel / span;
  const Vector3 centre = cup.X_BaseCup.translation();
  cv::Mat image = plot::canvas(2 * panel, panel + 60);
  // Top view as every report's; side view: base x to the right, z up.
  const plot::TopView top{centre, scale, cv::Point(panel / 2, panel / 2 + 30)};
  const auto side = [&](const Vector3& p) {
    return cv::Point(static_cast<int>(panel + panel / 2 + (p.x() - centre.x()) * scale),
                     static_cast<int>(panel + 30 - 60 - (p.z() - centre.z()) * scale));
  };
  // The true mesh's vertices, faint, for the outline.
  try {
    const mesh::TriangleMesh m = mesh::transformed(mesh::load_obj(cup.mesh_path), cup.X_BaseCup);
    for (const auto& v : m.vertices) {
      const Vector3 p = v.cast<double>();
      cv::circle(image, top(p), 0, cv::Scalar(215, 225, 215), cv::FILLED);
      cv::circle(image, side(p), 0, cv::Scalar(215, 225, 215), cv::FILLED);
    }
  } catch (const std::runtime_error&) {
    // The outline is decoration: the points are drawn without it.
  }
  const auto draw = [&](const std::vector<Vector3>& points, const cv::Scalar& colour, int radius) {
    for (const auto& p : points) {
      cv::circle(image, top(p), radius, colour, cv::FILLED, cv::LINE_AA);
      cv::circle(image, side(p), radius, colour, cv::FILLED, cv::LINE_AA);
    }
  };
  draw(cloud.camera, kCameraBgr, 1);
  draw(cloud.left, kLeftBgr, 2);
  draw(cloud.right, kRightBgr, 2);
  cv::line(image, cv::Point(panel, 30), cv::Point(panel, panel + 30), cv::Scalar(200, 200, 200));
  plot::caption(image, "from above (base x up, y left)", cv::Point(10, 22));
  plot::caption(image, "from the side (base x right, z up)", cv::Point(panel + 10, 22));
  std::ostringstream legend;
  legend << "grey: camera (" << cloud.camera.size() << "), pink: left finger (" << cloud.left.size()
         << "), cyan: right finger (" << cloud.right.size() << "); green: true mesh; 20 cm across";
  plot::caption(image, legend.str(), cv::Point(10, panel + 50), 0.45, plot::kSoftInk);
  plot::write_png(image, path);
}

std::string format_handle_table(const pb::HandleSearchReport& report) {
  std::ostringstream out;
  out << "Table II - handle search (" << report.trials() << " trials, seeds";
  for (uint32_t seed : report.seeds()) out << " " << seed;
  out << "; scene " << report.scene();
  if (report.failed_trials() > 0) out << "; " << report.failed_trials() << " FAILED, counted as not found";
  out << ")\n";
  out << "  sensor data                              found   trials   found (%)   paper (%)\n";
  std::vector<const pb::HandleSearchRow*> rows;
  for (const auto& row : report.rows()) rows.push_back(&row);
  for (const auto& row : report.more_rows()) rows.push_back(&row);
  for (const pb::HandleSearchRow* r : rows) {
    const pb::HandleSearchRow& row = *r;
    out << "  " << std::left << std::setw(38) << row.sensor_data() << std::right << std::setw(7) << row.found()
        << std::setw(9) << row.trials() << std::fixed << std::setprecision(2) << std::setw(12) << row.found_percent()
        << std::setw(12);
    if (row.has_paper_percent())
      out << row.paper_percent();
    else
      out << "-";
    out << "\n";
  }
  out << "  grasp by the proximity handle: " << report.grasps_succeeded() << " of " << report.grasps_attempted() << " ("
      << std::setprecision(1) << report.grasp_success_percent()
      << " %), cups disturbed by a scan: " << report.objects_disturbed()
      << ", handle in the camera's view: " << report.handle_in_view_percent()
      << " %, time per trial (median): " << report.trial_time_median_s() << " s\n";
  for (const auto& c : report.calibrations()) {
    out << "  calibration before seed " << c.seed() << ": ";
    if (!c.failure().empty())
      out << "FAILED (" << c.failure() << "): raw extrinsics\n";
    else
      out << std::setprecision(2) << c.offset_before_cm() << " -> " << c.offset_after_cm() << " cm\n";
  }
  if (report.has_merged_cloud()) {
    const auto& m = report.merged_cloud();
    if (!m.failure().empty()) {
      out << "  merged cloud: FAILED (" << m.failure() << ")\n";
    } else {
      out << "  merged cloud (seed " << m.seed() << "): " << m.finger_points() << " finger points, "
          << std::setprecision(1) << m.finger_distance_mean_mm() << " mm mean (p95 " << m.finger_distance_p95_mm()
          << ") from the true surface, " << m.finger_points_on_handle() << " on the handle; " << m.camera_points()
          << " camera points " << m.camera_distance_mean_before_mm() << " mm before calibration, "
          << m.camera_distance_mean_after_mm() << " mm after\n";
    }
  }
  return out.str();
}

void draw_bearings(const pb::HandleSearchReport& report, const std::string& path) {
  const int size = 600, margin = 50;
  const double scale = (size - 2 * margin) / 360.0;  // px per degree
  cv::Mat image = plot::canvas(size, size);
  const auto pixel = [&](double true_deg, double estimate_deg) {
    return cv::Point(static_cast<int>(margin + (true_deg + 180.0) * scale),
                     static_cast<int>(size - margin - (estimate_deg + 180.0) * scale));
  };
  for (int d = -180; d <= 180; d += 45) {
    cv::line(image, pixel(d, -180), pixel(d, 180), plot::kGrid);
    cv::line(image, pixel(-180, d), pixel(180, d), plot::kGrid);
    plot::caption(image, std::to_string(d), pixel(d, -180) + cv::Point(-10, 16), 0.35, cv::Scalar(90, 90, 90));
    plot::caption(image, std::to_string(d), pixel(-180, d) + cv::Point(-38, 4), 0.35, cv::Scalar(90, 90, 90));
  }
  cv::line(image, pixel(-180, -180), pixel(180, 180), cv::Scalar(170, 200, 170));
  const cv::Scalar vision_colour(200, 90, 30), proximity_colour(150, 60, 230), wrong(30, 30, 220);
  for (const auto& t : report.records()) {
    if (!t.failure().empty()) {
      cv::drawMarker(image, pixel(t.true_bearing_deg(), -180) + cv::Point(0, 8), wrong, cv::MARKER_TILTED_CROSS, 8);
      continue;
    }
    const auto plot = [&](const pb::HandleEstimate& e, const cv::Scalar& colour, int offset) {
      if (!e.claimed()) {
        cv::drawMarker(image, pixel(t.true_bearing_deg(), -180) + cv::Point(0, -6 - offset), colour,
                       cv::MARKER_TILTED_CROSS, 7);
        return;
      }
      // An estimate a whole turn away from the truth is drawn next to the diagonal it belongs to.
      double estimate = e.bearing_deg();
      if (estimate - t.true_bearing_deg() > 180) estimate -= 360;
      if (estimate - t.true_bearing_deg() < -180) estimate += 360;
      estimate = std::clamp(estimate, -180.0, 180.0);
      cv::circle(image, pixel(t.true_bearing_deg(), estimate), 4, colour, cv::FILLED, cv::LINE_AA);
      if (!e.found()) cv::circle(image, pixel(t.true_bearing_deg(), estimate), 8, wrong, 1, cv::LINE_AA);
    };
    plot(t.vision(), vision_colour, 0);
    plot(t.proximity(), proximity_colour, 8);
  }
  plot::caption(image, "Table II: true handle bearing (x) vs estimate (y), degrees", cv::Point(10, 22));
  plot::caption(image, "blue: RGB-D, pink: proximity; x at the bottom: not found, red ring: wrong", cv::Point(10, 40),
                0.4, plot::kSoftInk);
  plot::write_png(image, path);
}

}  // namespace proxfusion::coordinator
