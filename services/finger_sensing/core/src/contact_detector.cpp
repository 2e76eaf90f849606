#include "proxfusion/finger_sensing/contact_detector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace proxfusion::finger_sensing {

namespace {
// Prefix sums kept per knot in best_hinge(): w, ws, wss, wz, wsz, wzz, n.
constexpr size_t kSums = 7;
}  // namespace

ContactDetector::ContactDetector(const ContactSettings& settings, const SensorCalibration& calibration)
    : settings_(settings) {
  set_calibration(calibration);
}

void ContactDetector::set_calibration(const SensorCalibration& calibration) {
  calibration_ = calibration;
  // Equation 1's slope, -ln b per cm, as a slope per metre of travel.
  reference_slope_ = -std::log(calibration.b) / to_metres(1.0);
  reset();
}

void ContactDetector::reset() {
  clear_window();
  in_contact_ = false;
  refining_ = false;
  below_release_ = 0;
}

double ContactDetector::snr(double count) const {
  const double signal = count - calibration_.c;
  return signal / (settings_.noise_sigma_counts + settings_.noise_relative * std::max(0.0, signal));
}

void ContactDetector::clear_window() {
  window_.clear();
  lateral_ = 0.0;
}

ContactChange ContactDetector::update(StampNs stamp, double count, double axial_position_m, double lateral_step_m) {
  const bool in_range_now = in_range(calibration_, count);
  if (in_contact_) {
    // Release: the signal is back below what it was shortly before the knee, or gone.
    const double release_level = event_.level - event_.slope_before * settings_.release_margin_m;
    const bool below = !in_range_now || std::log(count - calibration_.c) < release_level;
    below_release_ = below ? below_release_ + 1 : 0;
    if (below_release_ >= settings_.release_samples || !in_range_now) {
      in_contact_ = false;
      refining_ = false;
      below_release_ = 0;
      clear_window();
      return ContactChange::kRelease;
    }
    if (refining_ && count < settings_.saturation) {
      if (add_sample(stamp, axial_position_m, count, lateral_step_m)) {
        // Backed off or slid before the refinement finished: the estimate stands.
        refining_ = false;
        clear_window();
      } else {
        refine();
      }
    }
    return ContactChange::kNone;
  }

  // Out of range: no approach to follow. Saturated: says only "at least", left out.
  if (!in_range_now) {
    clear_window();
    return ContactChange::kNone;
  }
  if (count >= settings_.saturation) return ContactChange::kNone;
  // Barely above the floor, log(y - c) is too noisy (and skewed) to help the fit.
  if (snr(count) < settings_.min_sample_snr) return ContactChange::kNone;
  add_sample(stamp, axial_position_m, count, lateral_step_m);

  const Hinge hinge = best_hinge();
  if (!hinge.found) return ContactChange::kNone;
  const bool approach = hinge.slope_before >= settings_.min_slope_fraction * reference_slope_ &&
                        hinge.slope_before <= settings_.max_slope_fraction * reference_slope_;
  const bool dropped = hinge.slope_after <= settings_.slope_drop_ratio * hinge.slope_before;
  // A pad touches a surface where the signal is strong for any reflectivity (r a >> noise); a
  // "knee" in the faint tail of the range is noise.
  const bool strong = snr(std::exp(hinge.level) + calibration_.c) >= settings_.min_knee_snr;
  if (!approach || !dropped || !strong || hinge.significance < settings_.min_significance) {
    return ContactChange::kNone;
  }

  event_ = ContactEvent{};
  event_.onset_stamp = crossing_stamp(hinge);
  event_.detected_stamp = stamp;
  event_.onset_position_m = origin_ + hinge.position;
  event_.level = hinge.level;
  event_.slope_before = hinge.slope_before;
  event_.slope_after = hinge.slope_after;
  event_.significance = hinge.significance;
  in_contact_ = true;
  refining_ = settings_.refine_span_m > 0.0;
  below_release_ = 0;
  if (!refining_) clear_window();
  return ContactChange::kContact;
}

bool ContactDetector::add_sample(StampNs stamp, double axial_position_m, double count, double lateral_step_m) {
  lateral_ += std::max(0.0, lateral_step_m);
  bool restarted = false;
  if (!window_.empty()) {
    const double s = axial_position_m - origin_;
    // Backed off, or moved over another part of the surface: a new approach begins.
    if (s < max_position_ - settings_.retreat_reset_m || lateral_ > settings_.lateral_reset_m) {
      clear_window();
      restarted = true;
    }
  }
  if (window_.empty()) {
    origin_ = axial_position_m;
    max_position_ = 0.0;
    lateral_ = 0.0;
  }
  const double s = axial_position_m - origin_;
  max_position_ = std::max(max_position_, s);

  // z = log(y - c) and its weight 1/var(z) from the count noise model.
  const double signal = count - calibration_.c;
  const double sigma_z = (settings_.noise_sigma_counts + settings_.noise_relative * signal) / signal;
  add_knot(stamp, s, std::log(signal), 1.0 / (sigma_z * sigma_z));
  while (window_.size() > settings_.window_knots ||
         (window_.size() > 1 && max_position_ - window_.front().position() > settings_.window_span_m)) {
    window_.pop_front();
  }
  return restarted;
}

void ContactDetector::refine() {
  const Hinge hinge = best_hinge();
  if (hinge.found && hinge.slope_after <= settings_.slope_drop_ratio * hinge.slope_before &&
      hinge.significance >= settings_.min_significance) {
    event_.onset_stamp = crossing_stamp(hinge);
    event_.onset_position_m = origin_ + hinge.position;
    event_.level = hinge.level;
    event_.slope_before = hinge.slope_before;
    event_.slope_after = hinge.slope_after;
    event_.significance = hinge.significance;
  }
  if (max_position_ - (event_.onset_position_m - origin_) >= settings_.refine_span_m) {
    event_.refined = true;
    refining_ = false;
    clear_window();
  }
}

void ContactDetector::add_knot(StampNs stamp, double s, double z, double w) {
  // Keep knots ordered by position; a sample within merge distance of a knot joins it (a stop).
  size_t index = window_.size();
  while (index > 0 && window_[index - 1].position() > s) --index;
  Knot* knot = nullptr;
  if (index > 0 && s - window_[index - 1].position() <= settings_.merge_distance_m) {
    knot = &window_[index - 1];
  } else if (index < window_.size() && window_[index].position() - s <= settings_.merge_distance_m) {
    knot = &window_[index];
  } else {
    knot = &*window_.insert(window_.begin() + static_cast<std::ptrdiff_t>(index), Knot{});
    knot->first_stamp = stamp;
  }
  knot->last_stamp = std::max(knot->last_stamp, stamp);
  knot->w += w;
  knot->ws += w * s;
  knot->wss += w * s * s;
  knot->wz += w * z;
  knot->wsz += w * s * z;
  knot->wzz += w * z * z;
  knot->n += 1;
}

ContactDetector::HingeFit ContactDetector::fit_at(double h, size_t last_left) const {
  // Weighted least squares of z = level + before * min(u, 0) + after * max(u, 0), u = s - h, with
  // knots 0..last_left on the left of the knee; from prefix sums, O(1).
  HingeFit fit;
  const size_t k = window_.size();
  const double* total = &prefix_[k * kSums];
  const double* left = &prefix_[(last_left + 1) * kSums];
  double right[kSums];
  for (size_t m = 0; m < kSums; ++m) right[m] = total[m] - left[m];
  const auto moments = [h](const double* q, double* su, double* suu, double* suz) {
    *su = q[1] - h * q[0];
    *suu = q[2] - 2.0 * h * q[1] + h * h * q[0];
    *suz = q[4] - h * q[3];
  };
  double su_l, suu_l, suz_l, su_r, suu_r, suz_r;
  moments(left, &su_l, &suu_l, &suz_l);
  moments(right, &su_r, &suu_r, &suz_r);
  Eigen::Matrix3d M;
  M << total[0], su_l, su_r, su_l, suu_l, 0.0, su_r, 0.0, suu_r;
  const Eigen::Vector3d v(total[3], suz_l, suz_r);
  fit.inverse = M.inverse();
  if (!fit.inverse.allFinite()) return fit;
  fit.theta = fit.inverse * v;
  fit.sse = std::max(0.0, total[5] - fit.theta.dot(v));
  fit.ok = std::isfinite(fit.sse);
  return fit;
}

ContactDetector::Hinge ContactDetector::best_hinge() const {
  Hinge best;
  const size_t k = window_.size();
  if (k < 3) return best;
  const double first = window_.front().position();
  const double last = window_.back().position();
  if (last - first < settings_.min_approach_span_m + settings_.post_contact_span_m) return best;

  // prefix_[(i + 1) * kSums + m]: sum m over knots 0..i.
  prefix_.assign((k + 1) * kSums, 0.0);
  for (size_t i = 0; i < k; ++i) {
    const Knot& q = window_[i];
    const double values[kSums] = {q.w, q.ws, q.wss, q.wz, q.wsz, q.wzz, static_cast<double>(q.n)};
    for (size_t m = 0; m < kSums; ++m) prefix_[(i + 1) * kSums + m] = prefix_[i * kSums + m] + values[m];
  }
  const double n_total = prefix_[k * kSums + 6];
  if (n_total < 6) return best;

  // Coarse: the knee at each knot. Knees further back than post_contact_span + refine_span from
  // the newest knot were tried (and rejected or refined) by earlier updates.
  const double oldest_knee = last - settings_.post_contact_span_m - settings_.refine_span_m;
  const auto admissible = [&](double h) {
    return h >= oldest_knee && h - first >= settings_.min_approach_span_m && last - h >= settings_.post_contact_span_m;
  };
  HingeFit fit;
  for (size_t j = 1; j + 1 < k; ++j) {
    const double h = window_[j].position();
    if (!admissible(h)) continue;
    const HingeFit candidate = fit_at(h, j);
    if (candidate.ok && (!best.found || candidate.sse < fit.sse)) {
      best.found = true;
      best.last_left = j;
      best.position = h;
      fit = candidate;
    }
  }
  if (!best.found) return best;

  // Fine: between the neighbouring knots, where the knee truly is (a stop puts a heavy knot on
  // one side of it). The partition is fixed inside each interval.
  const size_t j = best.last_left;
  constexpr int kSteps = 16;
  for (int side = 0; side < 2; ++side) {
    const size_t lo = side == 0 ? j - 1 : j;  // interval (p_lo, p_lo+1), left = 0..lo
    if (lo + 1 >= k) continue;
    const double a = window_[lo].position();
    const double b = window_[lo + 1].position();
    for (int step = 1; step < kSteps; ++step) {
      const double h = a + (b - a) * step / kSteps;
      if (!admissible(h)) continue;
      const HingeFit candidate = fit_at(h, lo);
      if (candidate.ok && candidate.sse < fit.sse) {
        best.last_left = lo;
        best.position = h;
        fit = candidate;
      }
    }
  }
  best.level = fit.theta[0];
  best.slope_before = fit.theta[1];
  best.slope_after = fit.theta[2];
  // Residual variance per unit weight: 1 when the noise model is right. It is never taken below
  // 1: a window that happens to look quiet must not make a small drop look significant.
  const double scale = std::max(fit.sse / (n_total - 3.0), 1.0);
  const double var = scale * (fit.inverse(1, 1) + fit.inverse(2, 2) - 2.0 * fit.inverse(1, 2));
  best.significance = var > 0.0 ? (best.slope_before - best.slope_after) / std::sqrt(var) : 0.0;
  return best;
}

StampNs ContactDetector::crossing_stamp(const Hinge& hinge) const {
  // When the sensor reached the knee: between leaving the last knot before it and arriving at
  // the next one (in a stop-and-go approach, not when it arrived at the stop before the knee).
  const Knot& left = window_[hinge.last_left];
  if (hinge.position <= left.position() || hinge.last_left + 1 >= window_.size()) return left.first_stamp;
  const Knot& right = window_[hinge.last_left + 1];
  const double t = (hinge.position - left.position()) / (right.position() - left.position());
  return left.last_stamp + static_cast<StampNs>(t * static_cast<double>(right.first_stamp - left.last_stamp));
}

}  // namespace proxfusion::finger_sensing
