#pragma once
// Recognition from the fingers alone (issue 13; paper §V.C and its future work): the sparse
// proximity cloud an exploration gathered on one object, in the robot base frame (z up, m), is
// fitted against perception's model library. Each candidate model stands upright on the known
// support height, so its pose has three unknowns: x, y and yaw about base +z.
//
// Per candidate: a coarse search over (x, y, yaw) on a truncated distance field of the model's
// dense surface (yaw skipped for a model found to be rotationally symmetric), then robust
// Gauss-Newton (point-to-plane with a little point-to-point) from the best few starts, then a
// score: capped squared residuals, plus penalties for points inside the model's solid, for a
// model top above or below the measured top, and for model footprint the points do not reach.
// Confidence is a softmax of the scores over the candidates (see TouchRecognitionSettings).
//
// No PCL here nor in touch_recognition.cpp: the search structures are uniform grids.
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/common/geometry.h"
#include "proxfusion/perception/model_library.h"

namespace proxfusion::perception {

struct TouchRecognitionSettings {
  /// Standard deviation of a proximity point about the true surface (m).
  double noise_m = 0.002;
  /// A point's squared residual (in noise_m units) is capped at outlier_sigmas^2: a point farther
  /// than outlier_sigmas * noise_m from the model costs the same however far it is.
  double outlier_sigmas = 3.0;

  /// A point lower than the model's top surface above it by more than this, and farther than this
  /// from the model's surface, lies inside the solid: the fingers cannot have sensed it (m).
  double inside_margin_m = 0.006;
  /// Extra cost of such a point, in capped-outlier units (outlier_sigmas^2).
  double inside_weight = 1.0;
  /// The measured top: median height of the points within this of the highest point (m).
  double top_band_m = 0.006;
  /// A model top this close to the measured top costs nothing (m).
  double top_tolerance_m = 0.003;
  /// Cost of the height difference beyond the tolerance, ((|dz| - tol) / noise_m)^2 x this,
  /// capped at this x outlier_sigmas^2.
  double height_weight = 1.0;
  /// A cell of the posed model's footprint is covered when a point lies within this in x-y (m):
  /// about the spacing of the fingers' descents.
  double coverage_radius_m = 0.012;
  /// Cost of the uncovered fraction of the footprint, in capped-outlier units: a larger model
  /// that explains the points as well as a smaller one, but sticks out where nothing was
  /// sensed, scores worse.
  double coverage_weight = 0.25;

  /// The model's axis is searched within this distance (in x and in y) of the centre of the
  /// points' x-y bounding box (m).
  double search_radius_m = 0.04;
  double coarse_step_m = 0.005;  ///< x-y step of the coarse search (m)
  int yaw_steps = 24;            ///< yaw samples over a turn (asymmetric models)
  int coarse_points = 48;        ///< points scored in the coarse search (evenly picked)
  int refine_starts = 4;         ///< best distinct coarse poses refined per model
  int refine_iterations = 30;
  double refine_max_distance_m = 0.015;  ///< a point farther than this from the model is ignored by refinement
  /// A model whose surface, turned about its vertical axis, lands on itself within this (all but
  /// 1 % of its points) is rotationally symmetric: its yaw is not searched and is reported 0.
  double symmetry_tolerance_m = 0.004;
  /// Clouds larger than this are thinned (every k-th point) before fitting.
  int max_points = 300;
  /// Fewer points than this: std::invalid_argument.
  int min_points = 10;

  /// Confidence of candidate i: exp(-(cost_i - cost_best) / T) normalised over the candidates,
  /// with T = temperature x max(1, cost_best / good_fit_cost). A right fit costs about 1-2
  /// (mean squared residual in noise units), so T is then `temperature`; when even the best fit
  /// is poor (an object not in the library), T grows with its cost and the confidences spread.
  double temperature = 0.5;
  double good_fit_cost = 2.0;

  /// Throws std::invalid_argument naming the first bad field and its value.
  void validate() const;
};

struct TouchMatch {
  std::string label;
  /// Softmax over the candidates (they sum to 1); see TouchRecognitionSettings::temperature.
  double confidence = 0.0;
  /// The model frame (bottom centre, z up) in the base frame: z = support_z, rotation about +z.
  Isometry3 X_BaseModel = Isometry3::Identity();
  /// Rotationally symmetric model: the yaw of X_BaseModel is 0 and says nothing.
  bool symmetric = false;
  /// The score, lower is better (the terms are in the header comment and the settings). A right
  /// fit with noise as in noise_m costs about 1-2; a best cost above 2 x good_fit_cost means no
  /// candidate fits (an object outside the library: a 6 cm box costs 15 or more), whatever the
  /// confidences say (with one candidate its confidence is always 1).
  double cost = 0.0;
  double rms_m = 0.0;  ///< RMS distance of the points to the posed surface, each capped at the outlier distance
  double inlier_fraction = 0.0;  ///< points within the outlier distance of the posed surface
  double inside_fraction = 0.0;  ///< points inside the posed model's solid
  double coverage = 0.0;         ///< fraction of the posed model's footprint with a point near it (x-y)
  double top_error_m = 0.0;      ///< model top minus measured top (m): > 0, the model is taller
  int points = 0;                ///< points fitted (after thinning to max_points)
};

/// Fits proximity clouds against a library, its search structures prepared once (a few ms per
/// model). Thread-compatible: recognize() is const and keeps no state.
class TouchRecognizer {
 public:
  /// Prepares every model of `library`. Throws std::invalid_argument on bad settings.
  explicit TouchRecognizer(std::shared_ptr<const ModelLibrary> library, const TouchRecognitionSettings& settings = {});
  ~TouchRecognizer();
  TouchRecognizer(const TouchRecognizer&) = delete;
  TouchRecognizer& operator=(const TouchRecognizer&) = delete;

  /// Scores every candidate (model names of the library; empty: every model with Model::touch)
  /// against `points` (base frame, m) of one object standing on the plane z = support_z (base
  /// frame, m). Returns one match per candidate, best first; confidences sum to 1.
  /// Throws std::invalid_argument on: fewer than settings.min_points points (default 10), a
  /// non-finite point or support_z, an unknown or repeated candidate name, or no candidate at all.
  std::vector<TouchMatch> recognize(const std::vector<std::string>& candidates, const std::vector<Vector3>& points,
                                    double support_z) const;

  const ModelLibrary& library() const { return *library_; }
  const TouchRecognitionSettings& settings() const { return settings_; }

 private:
  struct Impl;
  std::shared_ptr<const ModelLibrary> library_;
  TouchRecognitionSettings settings_;
  std::unique_ptr<Impl> impl_;
};

/// One-shot form of TouchRecognizer::recognize: prepares only the candidates' models (same
/// arguments, results and errors).
std::vector<TouchMatch> recognize_from_touch(const ModelLibrary& library, const std::vector<std::string>& candidates,
                                             const std::vector<Vector3>& points, double support_z,
                                             const TouchRecognitionSettings& settings = {});

}  // namespace proxfusion::perception
