// Contact from the inflection of the signal: at the true contact time for dark to bright
// surfaces, in continuous and stop-and-go approaches, where a threshold on the raw count fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>

#include "proxfusion/finger_sensing/contact_detector.h"
#include "synthetic.h"

namespace proxfusion::finger_sensing {
namespace {

using testing::kSamplePeriodNs;
using testing::Motion;

struct Trial {
  bool detected = false;
  bool early = false;                 // declared before the pad touched
  double onset_error = 0.0;           // onset time - true contact time, in samples (refined)
  double decision_onset_error = 0.0;  // the same, as estimated when contact was declared
  double position_error = 0.0;        // onset position - surface, m
  double decision_travel = 0.0;       // travel past the surface when contact was declared, m
  size_t releases = 0;
};

// True contact time in samples, interpolated between the last sample before the surface and the
// first at or past it.
double true_contact_time(const Motion& motion, double surface) {
  const size_t k = *testing::true_contact_index(motion, surface);
  if (k == 0) return 0.0;
  const double a = motion.positions[k - 1], b = motion.positions[k];
  return static_cast<double>(k - 1) + (surface - a) / (b - a);
}

Trial run(const SensorModel& model, const Motion& motion, double surface, double reflectivity, double cos_incidence,
          std::mt19937_64& rng, const ContactSettings& settings = {}) {
  const auto counts = testing::counts_along(model, motion, surface, reflectivity, cos_incidence, rng);
  ContactDetector detector(settings, calibration_of(model));
  Trial trial;
  for (size_t k = 0; k < counts.size(); ++k) {
    const ContactChange change =
        detector.update(static_cast<StampNs>(k) * kSamplePeriodNs, counts[k], motion.positions[k]);
    if (change == ContactChange::kContact && !trial.detected) {
      trial.detected = true;
      trial.early = motion.positions[k] < surface;
      trial.decision_travel = motion.positions[k] - surface;
      trial.decision_onset_error = static_cast<double>(detector.last_contact().onset_stamp) / kSamplePeriodNs -
                                   true_contact_time(motion, surface);
    }
    if (change == ContactChange::kRelease) ++trial.releases;
  }
  if (trial.detected) {
    const ContactEvent& event = detector.last_contact();
    trial.onset_error = static_cast<double>(event.onset_stamp) / kSamplePeriodNs - true_contact_time(motion, surface);
    trial.position_error = event.onset_position_m - surface;
  }
  return trial;
}

double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<size_t>(p * (values.size() - 1) + 0.5))];
}

// Dark to bright, as the simulator draws surfaces (r in [0.1, 1]), at normal and 37 deg incidence.
const double kReflectivities[] = {0.1, 0.2, 0.35, 0.6, 1.0};
constexpr int kTrials = 60;

TEST(ContactDetector, FindsTheTrueContactTimeForDarkToBrightSurfaces) {
  const auto models = draw_sensor_models(11);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> offset(0.0, 0.002);
  std::cout << "continuous approach at 10 mm/s, pressing 2 mm; onset error in samples (10 ms)\n";
  for (double cos_incidence : {1.0, 0.8}) {
    for (double r : kReflectivities) {
      std::vector<double> errors, decision_errors, travel;
      for (int t = 0; t < kTrials; ++t) {
        const double surface = 0.05 + offset(rng);
        const Motion motion = testing::continuous_motion(0.0, 0.01, static_cast<size_t>((surface + 0.002) / 1e-4));
        const Trial trial = run(models[t % kSensors], motion, surface, r, cos_incidence, rng);
        ASSERT_TRUE(trial.detected) << "r " << r << " trial " << t;
        ASSERT_FALSE(trial.early) << "r " << r << " trial " << t;
        errors.push_back(std::abs(trial.onset_error));
        decision_errors.push_back(std::abs(trial.decision_onset_error));
        travel.push_back(trial.decision_travel);
      }
      const double within_two = std::count_if(errors.begin(), errors.end(), [](double e) { return e <= 2.0; }) /
                                static_cast<double>(errors.size());
      std::cout << "  r " << std::setw(4) << r << " cos " << cos_incidence << ": |error| median "
                << percentile(errors, 0.5) << ", p95 " << percentile(errors, 0.95) << ", max "
                << percentile(errors, 1.0) << "; within 2 samples " << 100 * within_two << " %; decided after "
                << 1000 * percentile(travel, 0.5) << " mm (max " << 1000 * percentile(travel, 1.0)
                << " mm), onset as estimated then: median " << percentile(decision_errors, 0.5) << ", p95 "
                << percentile(decision_errors, 0.95) << "\n";
      EXPECT_LE(percentile(errors, 0.5), 1.0) << "r " << r;
      EXPECT_GE(within_two, 0.95) << "r " << r;
      EXPECT_LE(percentile(errors, 1.0), 4.0) << "r " << r;
      EXPECT_LE(percentile(travel, 1.0), 0.0012) << "r " << r;
      // Before the refinement (a behaviour that stops at the first SAI gets this one).
      EXPECT_LE(percentile(decision_errors, 0.95), 3.0) << "r " << r;
    }
  }
}

TEST(ContactDetector, FindsTheContactInStopAndGoApproaches) {
  // Behaviours move the hand in small steps, each waiting for completion: per sample the rate of
  // change is zero at every stop and large in every step. Per unit of travel it is not.
  const auto models = draw_sensor_models(21);
  std::mt19937_64 rng(22);
  std::uniform_real_distribution<double> offset(0.0, 0.002);
  struct Pattern {
    double step_m, speed_m_s;
    size_t dwell;
  };
  for (const Pattern& p : {Pattern{0.001, 0.01, 20}, Pattern{0.0005, 0.01, 30}, Pattern{0.002, 0.02, 15}}) {
    const double per_sample = p.speed_m_s * 1e-2;
    for (double r : kReflectivities) {
      std::vector<double> errors;
      for (int t = 0; t < kTrials; ++t) {
        const double surface = 0.05 + offset(rng);
        const Motion motion = testing::stop_and_go_motion(0.0, surface + 0.002, p.step_m, p.speed_m_s, p.dwell);
        const Trial trial = run(models[t % kSensors], motion, surface, r, 1.0, rng);
        ASSERT_TRUE(trial.detected) << "step " << p.step_m << " r " << r << " trial " << t;
        ASSERT_FALSE(trial.early) << "step " << p.step_m << " r " << r << " trial " << t;
        // In a stop, time says nothing about where the surface is: the error is in samples of travel.
        errors.push_back(std::abs(trial.position_error) / per_sample);
      }
      const double within_two = std::count_if(errors.begin(), errors.end(), [](double e) { return e <= 2.0; }) /
                                static_cast<double>(errors.size());
      std::cout << "  stop-and-go " << 1000 * p.step_m << " mm steps at " << 1000 * p.speed_m_s << " mm/s, " << p.dwell
                << " samples still, r " << r << ": |error| median " << percentile(errors, 0.5) << ", max "
                << percentile(errors, 1.0) << " samples of travel; within 2: " << 100 * within_two << " %\n";
      EXPECT_LE(percentile(errors, 0.5), 1.0);
      EXPECT_GE(within_two, 0.95);
    }
  }
}

TEST(ContactDetector, ARawCountThresholdCannotFindTheContactTime) {
  // The best a threshold can do: set it at the contact count of a mid-grey surface (r = 0.35).
  // It then fires a centimetre early on a bright surface and never on a dark one; the inflection
  // finds both (previous tests).
  SensorModel model;
  const double threshold = model.c + 0.35 * model.a;
  std::mt19937_64 rng(31);
  const double surface = 0.05;
  const Motion motion = testing::continuous_motion(0.0, 0.01, 520);
  const double truth = true_contact_time(motion, surface);
  for (double r : {0.1, 0.35, 1.0}) {
    const auto counts = testing::counts_along(model, motion, surface, r, 1.0, rng);
    std::optional<double> fired;
    for (size_t k = 0; k < counts.size() && !fired; ++k) {
      if (counts[k] >= threshold) fired = static_cast<double>(k);
    }
    if (r == 0.35) {
      ASSERT_TRUE(fired.has_value());
      EXPECT_LE(std::abs(*fired - truth), 2.0);  // right only for the surface it was tuned on
    } else if (r == 1.0) {
      ASSERT_TRUE(fired.has_value());
      EXPECT_LT(*fired - truth, -50.0) << "a bright surface crosses the threshold ~1 cm before contact";
    } else {
      EXPECT_FALSE(fired.has_value()) << "a dark surface never reaches it, even pressed 2 mm";
    }
    const Trial trial = run(model, motion, surface, r, 1.0, rng);
    ASSERT_TRUE(trial.detected);
    EXPECT_LE(std::abs(trial.onset_error), 2.0) << "r " << r;
  }
}

TEST(ContactDetector, NoContactWhenTheApproachStopsShortOfTheSurface) {
  const auto models = draw_sensor_models(41);
  std::mt19937_64 rng(42);
  for (double r : kReflectivities) {
    for (int t = 0; t < 20; ++t) {
      // In to 0.3 mm from the surface, a long stop, out again; then a stop-and-go one to 0.5 mm.
      Motion motion = testing::continuous_motion(0.0, 0.01, 497);
      for (int k = 0; k < 300; ++k) motion.positions.push_back(motion.positions.back());
      for (int k = 0; k < 200; ++k) motion.positions.push_back(motion.positions.back() - 1e-4);
      const Motion steps = testing::stop_and_go_motion(0.0, 0.0495, 0.001, 0.01, 25);
      motion.positions.insert(motion.positions.end(), steps.positions.begin(), steps.positions.end());
      const Trial trial = run(models[t % kSensors], motion, 0.05, r, 1.0, rng);
      EXPECT_FALSE(trial.detected) << "r " << r << " trial " << t;
    }
  }
}

TEST(ContactDetector, NoContactFromASensorThatDoesNotMoveAlongItsAxis) {
  // Sliding sideways over a step in the surface: the count jumps but the sensor did not approach.
  SensorModel model;
  ContactDetector detector({}, calibration_of(model));
  std::mt19937_64 rng(5);
  for (int k = 0; k < 600; ++k) {
    const double distance_cm = k < 300 ? 2.0 : 0.5;
    const uint32_t count = draw_count(model, SurfaceView{distance_cm}, rng);
    EXPECT_EQ(detector.update(k * kSamplePeriodNs, count, 0.01, 1e-4), ContactChange::kNone) << k;
  }
}

TEST(ContactDetector, ReleasesWhenTheSensorBacksOffTheSurface) {
  const auto models = draw_sensor_models(51);
  std::mt19937_64 rng(52);
  for (double r : kReflectivities) {
    for (int t = 0; t < 20; ++t) {
      const double surface = 0.05;
      Motion motion = testing::continuous_motion(0.0, 0.01, 516);  // presses 1.5 mm
      for (int k = 0; k < 50; ++k) motion.positions.push_back(motion.positions.back());
      for (int k = 0; k < 80; ++k) motion.positions.push_back(motion.positions.back() - 1e-4);
      const auto counts = testing::counts_along(models[t % kSensors], motion, surface, r, 1.0, rng);
      ContactDetector detector({}, calibration_of(models[t % kSensors]));
      std::optional<double> contact_at, release_at;
      for (size_t k = 0; k < counts.size(); ++k) {
        const ContactChange change = detector.update(k * kSamplePeriodNs, counts[k], motion.positions[k]);
        if (change == ContactChange::kContact) contact_at = motion.positions[k];
        if (change == ContactChange::kRelease && !release_at) release_at = motion.positions[k];
        if (contact_at && !release_at) {
          EXPECT_TRUE(detector.in_contact());
        }
      }
      ASSERT_TRUE(contact_at.has_value()) << "r " << r << " trial " << t;
      ASSERT_TRUE(release_at.has_value()) << "r " << r;
      // Released once the signal is back to its level release_margin (0.5 mm) before the knee,
      // confirmed by a second sample (0.1 mm more): the pad is off the surface, not far from it.
      EXPECT_LT(*release_at, surface - 0.0002) << "r " << r;
      EXPECT_GT(*release_at, surface - 0.0011) << "r " << r;
      EXPECT_FALSE(detector.in_contact());
    }
  }
}

TEST(ContactDetector, ASecondTouchAfterAReleaseIsASecondContact) {
  SensorModel model;
  std::mt19937_64 rng(61);
  Motion motion = testing::continuous_motion(0.0, 0.01, 520);
  for (int k = 0; k < 100; ++k) motion.positions.push_back(motion.positions.back() - 1e-4);
  for (int k = 0; k < 100; ++k) motion.positions.push_back(motion.positions.back() + 1e-4);
  const Trial trial = run(model, motion, 0.05, 0.5, 1.0, rng);
  EXPECT_TRUE(trial.detected);
  EXPECT_EQ(trial.releases, 1u);
  ContactDetector detector({}, calibration_of(model));
  size_t contacts = 0;
  std::mt19937_64 rng2(61);
  const auto counts = testing::counts_along(model, motion, 0.05, 0.5, 1.0, rng2);
  for (size_t k = 0; k < counts.size(); ++k) {
    contacts += detector.update(k * kSamplePeriodNs, counts[k], motion.positions[k]) == ContactChange::kContact;
  }
  EXPECT_EQ(contacts, 2u);
}

TEST(ContactDetector, ANewCalibrationStartsOver) {
  SensorModel model;
  std::mt19937_64 rng(71);
  const Motion motion = testing::continuous_motion(0.0, 0.01, 520);
  const auto counts = testing::counts_along(model, motion, 0.05, 1.0, 1.0, rng);
  ContactDetector detector({}, calibration_of(model));
  for (size_t k = 0; k < counts.size(); ++k) detector.update(k * kSamplePeriodNs, counts[k], motion.positions[k]);
  ASSERT_TRUE(detector.in_contact());
  detector.set_calibration(calibration_of(model));
  EXPECT_FALSE(detector.in_contact());
  EXPECT_EQ(detector.knots(), 0u);
}

}  // namespace
}  // namespace proxfusion::finger_sensing
