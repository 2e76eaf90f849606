#include "proxfusion/coordinator/occluded_report.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "plot.h"
#include "proxfusion/common/proto_geometry.h"

namespace proxfusion::coordinator {

namespace {

// Descent marks by search_region's kind (BGR).
struct DescentStyle {
  cv::Scalar colour;
  int marker;
  const char* name;
};
const DescentStyle kDescentStyles[] = {
    {cv::Scalar(60, 160, 60), cv::MARKER_CROSS, "bottom"},
    {cv::Scalar(40, 40, 220), cv::MARKER_TRIANGLE_UP, "false bottom"},
    {cv::Scalar(0, 140, 255), cv::MARKER_DIAMOND, "inner detection"},
    {cv::Scalar(200, 120, 30), cv::MARKER_SQUARE, "outline probe"},
};
const cv::Scalar kWalls(150, 150, 150), kRegion(200, 150, 60), kFingers(220, 180, 220), kTruth(60, 150, 60),
    kFinding(150, 40, 150), kFalse(40, 40, 220);

// A box's outline from above (axis-aligned in base).
void outline(cv::Mat& image, const plot::TopView& view, const Vector3& min, const Vector3& max,
             const cv::Scalar& colour, int thickness = 1) {
  cv::rectangle(image, view(Vector3(max.x(), max.y(), 0)), view(Vector3(min.x(), min.y(), 0)), colour, thickness,
                cv::LINE_AA);
}

}  // namespace

std::string format_occluded_table(const pb::OccludedSearchReport& report) {
  std::ostringstream out;
  out << "Occluded search - objects in a basket found by the fingers (" << report.searches() << " searches";
  if (report.failed_searches() > 0)
    out << "; " << report.failed_searches() << " FAILED, their objects counted as not found";
  out << ")\n";
  out << "  scene                searches objects found found(%)  error mean/median (cm)  extent (cm)  false det."
         "  disturbed    recognised  descents  time (s)\n";
  for (const auto& row : report.rows()) {
    std::ostringstream recognised;
    recognised << row.recognised() << "/" << row.recognition_candidates();
    if (row.recognition_candidates() > 0)
      recognised << " (" << std::fixed << std::setprecision(0) << row.recognition_percent() << " %)";
    std::ostringstream found, error;
    if (row.objects() > 0)
      found << std::fixed << std::setprecision(1) << row.found_percent();
    else
      found << "-";  // nothing to find: read the false detections
    if (row.matched() > 0)
      error << std::fixed << std::setprecision(2) << row.position_error_mean_cm() << " / "
            << row.position_error_median_cm();
    else
      error << "-";
    out << "  " << std::left << std::setw(20) << row.scene() << std::right << std::setw(9) << row.searches()
        << std::setw(8) << row.objects() << std::setw(6) << row.found() << std::setw(9) << found.str() << std::setw(24)
        << error.str() << std::fixed << std::setprecision(2) << std::setw(13) << row.extent_error_mean_cm()
        << std::setw(12) << row.false_detections() << std::setw(11) << row.objects_disturbed() << std::setw(14)
        << recognised.str() << std::setprecision(1) << std::setw(10) << row.descents_mean() << std::setw(10)
        << row.search_time_mean_s() << "\n";
  }
  out << "  found: centre within " << std::setprecision(1) << report.found_distance_cm()
      << " cm of the truth's; errors over the objects a report was matched to; recognised: of the found "
         "candidates; time: mean per completed search\n";
  out << "  targets (issue 13): found >= 95 %, mean error <= 1 cm, 0 false detections in the empty basket, "
         "0 disturbed, recognition >= 80 %\n";
  if (report.has_calibration()) {
    const auto& c = report.calibration();
    out << "  calibration on the cubes before the first search (seed " << c.seed() << "): ";
    if (!c.failure().empty())
      out << "FAILED (" << c.failure() << "): raw extrinsics\n";
    else
      out << std::setprecision(2) << c.offset_before_cm() << " -> " << c.offset_after_cm() << " cm\n";
  }
  for (const auto& r : report.records()) {
    if (!r.failure().empty())
      out << "  FAILED: " << r.scene() << " seed " << r.seed() << " after " << r.attempts() << " tries: " << r.failure()
          << "\n";
  }
  return out.str();
}

void draw_occluded_search(const pb::OccludedSearchRecord& record, const std::vector<Vector3>& finger_points,
                          const std::string& path) {
  // Centred on the region searched, 8 cm beyond the larger of it and the true container.
  Vector3 low = pb::to_eigen(record.region_min()), high = pb::to_eigen(record.region_max());
  if (record.has_true_inner_min()) {
    low = low.cwiseMin(pb::to_eigen(record.true_inner_min()));
    high = high.cwiseMax(pb::to_eigen(record.true_inner_max()));
  }
  const int size = 600, width = 760;
  const double span = std::max({high.x() - low.x(), high.y() - low.y(), 0.05}) + 0.08;
  cv::Mat image = plot::canvas(width, size + 100);
  const plot::TopView view{0.5 * (low + high), size / span, cv::Point(width / 2, size / 2 + 30)};

  if (record.has_true_inner_min())
    outline(image, view, pb::to_eigen(record.true_inner_min()), pb::to_eigen(record.true_inner_max()), kWalls, 2);
  outline(image, view, pb::to_eigen(record.region_min()), pb::to_eigen(record.region_max()), kRegion);
  for (const auto& p : finger_points) cv::circle(image, view(p), 1, kFingers, cv::FILLED, cv::LINE_AA);
  for (const auto& t : record.targets()) {
    const Vector3 centre = pb::to_eigen(t.true_centre()), extent = pb::to_eigen(t.true_extent());
    if (std::abs(extent.x() - extent.y()) <= 0.001) {  // round in plan
      cv::circle(image, view(centre), view.pixels(0.5 * extent.x()), kTruth, 2, cv::LINE_AA);
    } else {
      outline(image, view, centre - 0.5 * extent, centre + 0.5 * extent, kTruth, 2);
    }
    // True labels above the object, reported ones below it (base x is up the picture).
    plot::caption(image, t.label(),
                  view(centre) + cv::Point(-view.pixels(0.5 * extent.y()), -view.pixels(0.5 * extent.x()) - 10), 0.4,
                  kTruth);
  }
  for (const auto& d : record.descent_points()) {
    const DescentStyle& style = kDescentStyles[std::min<uint32_t>(d.kind(), 3)];
    cv::drawMarker(image, view(Vector3(d.x(), d.y(), 0)), style.colour, style.marker, 9, 2, cv::LINE_AA);
  }
  for (const auto& f : record.findings()) {
    const Vector3 centre = pb::to_eigen(f.centre()), extent = pb::to_eigen(f.extent());
    const cv::Scalar colour = f.false_detection() ? kFalse : kFinding;
    outline(image, view, centre - 0.5 * extent, centre + 0.5 * extent, colour);
    cv::drawMarker(image, view(centre), colour, cv::MARKER_TILTED_CROSS, 8, 1, cv::LINE_AA);
    std::ostringstream label;
    label << f.label() << " " << std::fixed << std::setprecision(2) << f.confidence();
    plot::caption(image, label.str(),
                  view(centre) + cv::Point(-view.pixels(0.5 * extent.y()), view.pixels(0.5 * extent.x()) + 14), 0.4,
                  colour);
  }

  uint32_t found = 0;
  for (const auto& t : record.targets()) found += t.found() ? 1 : 0;
  std::ostringstream title;
  title << record.scene() << ", seed " << record.seed() << ": found " << found << " of " << record.targets_size()
        << ", " << record.false_detections() << " false, " << record.descents() << " descents ("
        << record.false_bottoms() << " false bottoms)";
  if (!record.failure().empty()) title << ": FAILED";
  plot::caption(image, title.str(), cv::Point(10, 22));
  plot::caption(image,
                "grey: true inner walls, blue: region searched (" + record.region_source() + "), lilac: finger points",
                cv::Point(10, size + 45), 0.38, plot::kSoftInk);
  plot::caption(image, "green: true objects, purple: reported (red: a false detection); descents by kind:",
                cv::Point(10, size + 63), 0.38, plot::kSoftInk);
  int x = 10;
  for (const auto& style : kDescentStyles) {
    cv::drawMarker(image, cv::Point(x + 5, size + 80), style.colour, style.marker, 9, 2, cv::LINE_AA);
    plot::caption(image, style.name, cv::Point(x + 14, size + 84), 0.38, plot::kSoftInk);
    x += 30 + 8 * static_cast<int>(std::string(style.name).size());
  }
  plot::caption(image, "base x up, y left; " + std::to_string(static_cast<int>(std::lround(100 * span))) + " cm across",
                cv::Point(x + 10, size + 84), 0.38, plot::kSoftInk);
  plot::write_png(image, path);
}

}  // namespace proxfusion::coordinator
