#include "proxfusion/finger_sensing/fit.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <set>
#include <stdexcept>

namespace proxfusion::finger_sensing {

namespace {

std::string trim(const std::string& s) {
  const auto begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return {};
  const auto end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

bool parse_double(const std::string& text, double* value) {
  if (text.empty()) return false;
  size_t used = 0;
  try {
    *value = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size() && std::isfinite(*value);
}

}  // namespace

std::vector<CalibrationSample> read_samples_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<CalibrationSample> samples;
  std::string line;
  int number = 0;
  bool header_seen = false;
  const auto fail = [&](const std::string& reason) {
    throw std::runtime_error(path + ":" + std::to_string(number) + ": " + reason);
  };
  while (std::getline(in, line)) {
    ++number;
    const std::string text = trim(line);
    if (text.empty() || text[0] == '#') continue;
    std::vector<std::string> fields;
    size_t start = 0;
    while (true) {
      const size_t comma = text.find(',', start);
      fields.push_back(trim(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (!header_seen) {
      if (fields != std::vector<std::string>{"sensor", "distance_m", "count"}) {
        fail("expected the header line 'sensor,distance_m,count'");
      }
      header_seen = true;
      continue;
    }
    if (fields.size() != 3) fail("expected 3 fields (sensor,distance_m,count), got " + std::to_string(fields.size()));
    CalibrationSample sample;
    double sensor = 0.0;
    if (!parse_double(fields[0], &sensor) || sensor != std::floor(sensor) || sensor < 0 || sensor >= kSensors) {
      fail("sensor must be an integer 0..15 (is '" + fields[0] + "')");
    }
    sample.sensor = static_cast<int>(sensor);
    if (fields[1] != "base") {
      double distance = 0.0;
      if (!parse_double(fields[1], &distance) || distance < 0.0 || distance > 1.0) {
        fail("distance_m must be 'base' or a distance in metres in [0, 1] (is '" + fields[1] + "')");
      }
      sample.distance_m = distance;
    }
    if (!parse_double(fields[2], &sample.count) || sample.count < 0.0 || sample.count > kMaxCount) {
      fail("count must be a number in [0, 65535] (is '" + fields[2] + "')");
    }
    samples.push_back(sample);
  }
  if (!header_seen) throw std::runtime_error(path + ": no header line 'sensor,distance_m,count'");
  return samples;
}

SensorFit fit_sensor(const std::vector<std::pair<double, double>>& distance_cm_count,
                     const std::vector<double>& base_counts, const FitOptions& options) {
  SensorFit fit;
  fit.base_samples = base_counts.size();
  if (!base_counts.empty()) {
    const double mean = std::accumulate(base_counts.begin(), base_counts.end(), 0.0) / base_counts.size();
    double ss = 0.0;
    for (double y : base_counts) ss += (y - mean) * (y - mean);
    fit.base_spread = base_counts.size() > 1 ? std::sqrt(ss / (base_counts.size() - 1)) : 0.0;
    fit.calibration.c = mean;
  }
  fit.c_fitted = options.fit_base || base_counts.empty();

  // Saturated readings say only "at least 65535": they are left out.
  std::vector<double> xs, ys;
  for (const auto& [x, y] : distance_cm_count) {
    if (y >= kMaxCount) {
      ++fit.excluded;
      continue;
    }
    xs.push_back(x);
    ys.push_back(y);
  }
  const size_t n = xs.size();
  const int n_params = fit.c_fitted ? 3 : 2;
  if (std::set<double>(xs.begin(), xs.end()).size() < static_cast<size_t>(n_params) ||
      n < static_cast<size_t>(n_params) + 1) {
    fit.message = "needs at least " + std::to_string(n_params) + " distinct distances and " +
                  std::to_string(n_params + 1) + " unsaturated samples (has " + std::to_string(n) + ")";
    return fit;
  }

  // Start: c from the base readings or just below the smallest reading (the farthest samples
  // are nearly at the base); then ln(y - c) = alpha + beta x by weighted least squares on the
  // samples well above it.
  double c = fit.c_fitted && base_counts.empty() ? *std::min_element(ys.begin(), ys.end()) - options.noise_sigma
                                                 : fit.calibration.c;
  std::vector<double> sigma(n);
  for (size_t i = 0; i < n; ++i) sigma[i] = options.noise_sigma + options.noise_relative * std::max(0.0, ys[i] - c);
  Eigen::Matrix2d A = Eigen::Matrix2d::Zero();
  Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
  size_t used = 0;
  for (size_t i = 0; i < n; ++i) {
    const double signal = ys[i] - c;
    if (signal <= 3.0 * sigma[i]) continue;
    const double w = (signal / sigma[i]) * (signal / sigma[i]);  // 1 / var(ln(y - c))
    const Eigen::Vector2d row(1.0, xs[i]);
    A += w * row * row.transpose();
    rhs += w * row * std::log(signal);
    ++used;
  }
  if (used < 2 || std::abs(A.determinant()) < 1e-12) {
    fit.message = "too few samples clearly above the base value to start the fit";
    return fit;
  }
  const Eigen::Vector2d start = A.ldlt().solve(rhs);
  Eigen::Vector3d p(start[0], start[1], c);  // alpha, beta, c

  const auto cost_of = [&](const Eigen::Vector3d& q) {
    double cost = 0.0;
    for (size_t i = 0; i < n; ++i) {
      const double r = (ys[i] - (q[2] + std::exp(q[0] + q[1] * xs[i]))) / sigma[i];
      cost += r * r;
    }
    return cost;
  };
  double cost = cost_of(p);
  double lambda = 1e-3;
  int iteration = 0;
  bool converged = false;
  for (; iteration < options.max_iterations && !converged; ++iteration) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < n; ++i) {
      const double e = std::exp(p[0] + p[1] * xs[i]);
      const double r = (ys[i] - (p[2] + e)) / sigma[i];
      const Eigen::Vector3d J(e / sigma[i], xs[i] * e / sigma[i], fit.c_fitted ? 1.0 / sigma[i] : 0.0);
      JtJ += J * J.transpose();
      Jtr += J * r;
    }
    if (!fit.c_fitted) JtJ(2, 2) = 1.0;  // c held: its row is inert
    bool improved = false;
    for (int attempt = 0; attempt < 20 && !improved; ++attempt) {
      Eigen::Matrix3d damped = JtJ;
      damped.diagonal() *= 1.0 + lambda;
      const Eigen::Vector3d step = damped.ldlt().solve(Jtr);
      const Eigen::Vector3d candidate = p + step;
      const double candidate_cost = cost_of(candidate);
      if (std::isfinite(candidate_cost) && candidate_cost < cost) {
        const double gain = cost - candidate_cost;
        p = candidate;
        cost = candidate_cost;
        lambda = std::max(lambda * 0.3, 1e-12);
        improved = true;
        converged = gain < 1e-12 * (1.0 + cost);
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;  // no step lowers the cost: at the minimum
  }
  fit.iterations = iteration;

  SensorCalibration& cal = fit.calibration;
  cal.a = std::exp(p[0]);
  cal.b = std::exp(p[1]);
  cal.c = p[2];
  if (!(p[1] < 0.0) || !std::isfinite(cal.a) || !(cal.c >= 0.0 && cal.c < kMaxCount)) {
    fit.message = "the fit does not describe a signal that falls with distance (b = " + std::to_string(cal.b) +
                  ", c = " + std::to_string(cal.c) + ")";
    return fit;
  }
  cal.noise_floor = base_counts.size() > 1
                        ? std::max(options.min_noise_floor, options.noise_floor_sigmas * fit.base_spread)
                        : options.default_noise_floor;

  double ss_counts = 0.0, ss_cm = 0.0;
  size_t in_range_count = 0;
  for (size_t i = 0; i < n; ++i) {
    const double r = ys[i] - count_at_cm(cal, xs[i]);
    ss_counts += r * r;
    if (!in_range(cal, ys[i])) {
      ++fit.excluded;
      continue;
    }
    const double e = equation1_cm(cal, ys[i]) - xs[i];
    ss_cm += e * e;
    fit.max_cm = std::max(fit.max_cm, std::abs(e));
    ++in_range_count;
  }
  fit.samples = n;
  fit.rms_counts = std::sqrt(ss_counts / n);
  fit.rms_cm = in_range_count ? std::sqrt(ss_cm / in_range_count) : 0.0;
  cal.fit_samples = static_cast<uint32_t>(n);
  cal.fit_rms_counts = fit.rms_counts;
  cal.fit_rms_cm = fit.rms_cm;
  cal.base_samples = static_cast<uint32_t>(fit.base_samples);
  cal.base_spread = fit.base_spread;
  fit.ok = true;
  return fit;
}

}  // namespace proxfusion::finger_sensing
