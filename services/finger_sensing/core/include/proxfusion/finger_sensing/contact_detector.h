#pragma once
// Contact from the inflection of the signal, independent of the surface's reflectivity.
//
// As a sensor approaches a surface, y - c = r a b^x grows; once the pad touches and compresses,
// it keeps growing but on a slower slope. The rate of change dy/ds (s: the sensor's travel along
// its own axis) therefore peaks at contact (paper, §III-A). Two choices make that robust:
//
// * The rate of change is taken per unit of the sensor's own travel, not per sample: behaviours
//   move the hand stop-and-go, so per sample the rate is zero at every stop and spiky in every
//   move. Samples taken at one position (a stop) merge into one "knot" whose mean is less noisy.
// * It is read in log(y - c): dy/ds = (y - c) * d log(y - c)/ds, so the peak of dy/ds is where
//   the slope of z = log(y - c) drops. That slope is -ln b before contact for every reflectivity r
//   and incidence (they only offset z), so the test needs no threshold on counts.
//
// Over a window of the last few millimetres of travel toward the surface, a continuous two-piece
// line (a hinge) is fitted to z(s) by weighted least squares (weights from the count noise model)
// at every knot; the best knee is a contact when the slope before it looks like an approach
// (min..max fraction of -ln b), the slope after it has dropped (<= ratio * before), the drop is
// significant ((before - after) / standard error), and the sensor has travelled
// post_contact_span past it. The contact's onset is the time the sensor reached the knee; the
// decision comes post_contact_span of travel later; while the sensor keeps pressing, the knee is
// re-fitted with up to refine_span of travel past it (a better onset for the event). Release: z
// falls below its level at the knee minus slope * release_margin (or the count leaves the range)
// for release_samples samples.
//
// Limits: an approach is needed (a surface that slides into a still sensor sideways is not seen
// as a contact); moving sideways by lateral_reset or backwards by retreat_reset starts a new
// approach.
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <vector>

#include "proxfusion/finger_sensing/calibration.h"

namespace proxfusion::finger_sensing {

struct ContactSettings {
  double min_approach_span_m = 0.8e-3;
  double post_contact_span_m = 0.3e-3;
  double window_span_m = 6e-3;
  size_t window_knots = 256;
  double merge_distance_m = 5e-6;
  double slope_drop_ratio = 0.6;
  double min_slope_fraction = 0.5;
  double max_slope_fraction = 2.0;
  double min_significance = 6.0;
  double release_margin_m = 0.5e-3;
  uint32_t release_samples = 2;
  double retreat_reset_m = 0.5e-3;
  double lateral_reset_m = 2e-3;
  double refine_span_m = 2e-3;
  double min_sample_snr = 5.0;  ///< samples with (y - c) / sigma below this are left out of the fit
  double min_knee_snr = 30.0;   ///< the signal at the knee must stand this far above its noise
  double noise_sigma_counts = 8.0;
  double noise_relative = 0.005;
  uint32_t saturation = kMaxCount;
};

struct ContactEvent {
  StampNs onset_stamp = 0;        ///< when the sensor reached the knee (refined while in contact)
  StampNs detected_stamp = 0;     ///< the sample that confirmed the contact
  double onset_position_m = 0.0;  ///< axial position of the knee (the detector's own origin)
  double level = 0.0;             ///< fitted log(y - c) at the knee
  double slope_before = 0.0;      ///< d log(y - c) / ds before the knee, 1/m
  double slope_after = 0.0;
  double significance = 0.0;
  bool refined = false;  ///< the knee was re-fitted with refine_span of travel past it
};

enum class ContactChange { kNone, kContact, kRelease };

class ContactDetector {
 public:
  ContactDetector(const ContactSettings& settings, const SensorCalibration& calibration);

  /// One sample: its stamp, count, the sensor's position along its own axis (m, growing toward
  /// what it looks at; any origin) and its sideways travel since the previous sample (m, >= 0).
  ContactChange update(StampNs stamp, double count, double axial_position_m, double lateral_step_m = 0.0);

  bool in_contact() const { return in_contact_; }
  /// The last contact found (valid once a contact has been reported).
  const ContactEvent& last_contact() const { return event_; }
  /// Forgets the approach and any contact (e.g. after the calibration changed).
  void reset();
  void set_calibration(const SensorCalibration& calibration);
  size_t knots() const { return window_.size(); }

 private:
  struct Knot {
    double w = 0, ws = 0, wss = 0, wz = 0, wsz = 0, wzz = 0;  // weighted sums, s relative to origin_
    uint32_t n = 0;
    StampNs first_stamp = 0;  // first and last sample at this position
    StampNs last_stamp = 0;
    double position() const { return ws / w; }
  };
  struct Hinge {
    bool found = false;
    size_t last_left = 0;  // the last knot before the knee
    double position = 0;   // of the knee, relative to origin_
    double level = 0, slope_before = 0, slope_after = 0, significance = 0;
  };
  struct HingeFit {
    bool ok = false;
    double sse = 0;
    Eigen::Vector3d theta = Eigen::Vector3d::Zero();  // level, slope before, slope after
    Eigen::Matrix3d inverse = Eigen::Matrix3d::Zero();
  };
  void clear_window();
  /// Adds a sample to the window; true when the window had to start over (retreat, sideways).
  bool add_sample(StampNs stamp, double axial_position_m, double count, double lateral_step_m);
  void add_knot(StampNs stamp, double s, double z, double w);
  void refine();
  double snr(double count) const;  // (y - c) / sigma(y)
  Hinge best_hinge() const;
  HingeFit fit_at(double h, size_t last_left) const;  // the knee at position h
  StampNs crossing_stamp(const Hinge& hinge) const;

  ContactSettings settings_;
  SensorCalibration calibration_;
  double reference_slope_ = 0.0;  // -ln b, per m
  std::deque<Knot> window_;
  double origin_ = 0.0;        // axial position the window's positions are relative to
  double max_position_ = 0.0;  // relative to origin_
  double lateral_ = 0.0;       // sideways travel since the window started
  bool in_contact_ = false;
  bool refining_ = false;
  uint32_t below_release_ = 0;
  ContactEvent event_;
  mutable std::vector<double> prefix_;  // scratch for best_hinge
};

}  // namespace proxfusion::finger_sensing
