#include "proxfusion/finger_sensing/finger_processor.h"

namespace proxfusion::finger_sensing {

FingerProcessor::FingerProcessor(const ProcessorSettings& settings, const FingerCalibration& calibration)
    : settings_(settings), calibration_(calibration) {
  detectors_.reserve(kSensors);
  for (int i = 0; i < kSensors; ++i) detectors_.emplace_back(settings.contact, calibration.sensors[i]);
}

void FingerProcessor::set_calibration(const FingerCalibration& calibration) {
  calibration_ = calibration;
  for (int i = 0; i < kSensors; ++i) detectors_[i].set_calibration(calibration.sensors[i]);
}

void FingerProcessor::process(const PairedSample& sample, FingerReading* reading) {
  reading->stamp = sample.raw.stamp;
  reading->sequence = sample.raw.sequence;
  reading->arm_stamp = sample.arm_stamp;
  reading->gripper_width = sample.width;
  reading->raw = sample.raw.counts;
  reading->X_BaseSensor = robot::sensor_poses(settings_.geometry, sample.X_BaseTool, sample.width);
  for (int i = 0; i < kSensors; ++i) {
    const Isometry3& X_BS = reading->X_BaseSensor[i];
    const Vector3 axis = X_BS.linear().col(2);
    const Vector3 position = X_BS.translation();
    // The sensor's own travel: along its axis (what contact detection differentiates by) and
    // sideways (the surface under it changes).
    double lateral = 0.0;
    if (have_previous_) {
      const Vector3 step = position - previous_position_[i];
      const double along = step.dot(axis);
      axial_position_[i] += along;
      lateral = (step - along * axis).norm();
    }
    previous_position_[i] = position;

    const double count = static_cast<double>(sample.raw.counts[i]);
    const std::optional<double> distance = distance_m(calibration_.sensors[i], count);
    ContactChange change = ContactChange::kNone;
    if (settings_.contact_enabled) change = detectors_[i].update(sample.raw.stamp, count, axial_position_[i], lateral);
    reading->change[i] = change;
    reading->contact[i] = settings_.contact_enabled && detectors_[i].in_contact();
    // In contact the surface is on the pad, whatever Equation 1 (fitted on the reference
    // surface) says about a darker or brighter one.
    reading->valid[i] = distance.has_value() || reading->contact[i];
    reading->distance_m[i] = reading->contact[i] ? 0.0 : distance.value_or(kNotInRange);
  }
  have_previous_ = true;
}

void append_proximity_points(const FingerReading& reading, std::vector<ProximityPoint>* points) {
  for (int i = 0; i < kSensors; ++i) {
    if (!reading.valid[i]) continue;
    points->push_back({robot::measured_point(reading.X_BaseSensor[i], reading.distance_m[i]), i});
  }
}

}  // namespace proxfusion::finger_sensing
