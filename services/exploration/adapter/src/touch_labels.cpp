#include "touch_labels.h"

#include <exception>
#include <limits>
#include <memory>

#include "exploration.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/diagnostics.h"
#include "proxfusion/common/log.h"
#include "proxfusion/perception/model_library.h"
#include "proxfusion/perception/touch_recognition.h"

namespace proxfusion::exploration {

TouchRecogniser make_touch_recogniser(const pb::ExplorationConfig& config, const std::string& config_dir,
                                      Diagnostics& diagnostics) {
  const std::string path = resolve_path(config_dir, config.touch_models_file());
  std::shared_ptr<const perception::TouchRecognizer> recognizer;
  try {
    auto library = std::make_shared<const perception::ModelLibrary>(perception::load_library(path));
    recognizer = std::make_shared<const perception::TouchRecognizer>(library);
  } catch (const std::exception& error) {
    PF_LOG(Error) << "touch recognition is off (found objects stay unknown): " << error.what();
    diagnostics.count("touch/library_unavailable");
    return [](const std::vector<Vector3>&, double) { return TouchLabel{}; };
  }
  const std::vector<std::string> candidates(config.touch_candidates().begin(), config.touch_candidates().end());
  // A best fit costing more than this explains the points with none of the candidates (the
  // recogniser's scale: a right fit costs 1-2; an object outside the library 15 or more).
  const double fits_nothing = 2.0 * recognizer->settings().good_fit_cost;
  return [recognizer, candidates, fits_nothing, &diagnostics](const std::vector<Vector3>& points, double support_z) {
    TouchLabel label;
    try {
      // The floor the object stands on is known to a few millimetres only: learnt from the tips,
      // it reads long by the floor's reflectivity (Equation 1 is calibrated on the reference
      // surface: a 0.6 basket floor reads ~4 mm low); from the camera's table plane, by the
      // plane's error. The support is searched within +-kSupportRange in kSupportStep steps,
      // the best fit's kept.
      constexpr double kSupportRange = 0.012, kSupportStep = 0.003;
      std::vector<perception::TouchMatch> matches;
      for (double dz = -kSupportRange; dz <= kSupportRange + 1e-9; dz += kSupportStep) {
        auto these = recognizer->recognize(candidates, points, support_z + dz);
        if (matches.empty() || (!these.empty() && these.front().cost < matches.front().cost))
          matches = std::move(these);
      }
      if (!matches.empty()) {
        const auto& m = matches.front();
        PF_LOG(Info) << "touch recognition: " << points.size() << " points: " << m.label << " (confidence "
                     << m.confidence << ", cost " << m.cost << ", rms " << m.rms_m * 1000 << " mm, coverage "
                     << m.coverage << ", top error " << m.top_error_m * 1000 << " mm)"
                     << (matches.size() > 1 ? ", next " + matches[1].label + " cost " + std::to_string(matches[1].cost)
                                            : std::string());
      }
      if (matches.empty() || matches.front().cost > fits_nothing) {
        diagnostics.count("touch/unrecognised");
        return label;
      }
      const auto& best = matches.front();
      label.label = best.label;
      label.confidence = best.confidence;
      label.X_BaseModel = best.X_BaseModel;
      const auto& model = recognizer->library().models[static_cast<size_t>(recognizer->library().find(best.label))];
      const Vector3 lo = model.min_corner, hi = model.max_corner;
      label.centre = best.X_BaseModel * Vector3(0.0, 0.0, 0.5 * hi.z());
      // The model's box turned by the fit's yaw, axis-aligned in base.
      Vector3 min_base = Vector3::Constant(std::numeric_limits<double>::infinity()), max_base = -min_base;
      for (int corner = 0; corner < 8; ++corner) {
        const Vector3 c((corner & 1) ? hi.x() : lo.x(), (corner & 2) ? hi.y() : lo.y(), (corner & 4) ? hi.z() : lo.z());
        const Vector3 p = best.X_BaseModel * c;
        min_base = min_base.cwiseMin(p);
        max_base = max_base.cwiseMax(p);
      }
      label.extent = max_base - min_base;
    } catch (const std::invalid_argument& error) {
      // Too few points, a non-finite one, or a candidate the library lacks: unlabelled.
      PF_LOG_THROTTLED(Warn, 5.0) << "touch recognition: " << error.what();
      diagnostics.count("touch/unrecognised");
    }
    return label;
  };
}

}  // namespace proxfusion::exploration
