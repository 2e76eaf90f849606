// Features and recognition. PCL: normals (pcl::NormalEstimation), keypoints (pcl::UniformSampling),
// SHOT352 descriptors (pcl::SHOTEstimation) and geometric-consistency grouping
// (pcl::GeometricConsistencyGrouping). FLANN: descriptor matching on randomized kd-trees, and an
// exact kd-tree queried in batches for ICP and verification (PCL's ICP and per-point searches cost
// ~3 us of overhead per query: ~20 ms per hypothesis on a 300-point cube). The only PCL unit of
// the recogniser, so the rest of the service compiles without PCL headers.
#include "proxfusion/perception/recognition.h"

#include <pcl/console/print.h>
#include <pcl/correspondence.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/shot.h>
#include <pcl/filters/uniform_sampling.h>
#include <pcl/point_types.h>
#include <pcl/recognition/cg/geometric_consistency.h>
#include <pcl/search/kdtree.h>
#include <flann/flann.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace proxfusion::perception {

namespace {

using PointT = pcl::PointXYZ;
using CloudT = pcl::PointCloud<PointT>;

CloudT::Ptr to_pcl(const Points& points) {
  CloudT::Ptr cloud(new CloudT);
  cloud->reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud->push_back(PointT(p.x(), p.y(), p.z()));
  return cloud;
}

// Exact nearest neighbour over 3-D points, queried in batches.
class PointIndex {
 public:
  PointIndex() = default;
  explicit PointIndex(const Points& points) { build(points); }
  PointIndex(PointIndex&&) = default;
  PointIndex& operator=(PointIndex&&) = default;

  void build(const Points& points) {
    points_ = points;
    data_.resize(points.size() * 3);
    for (size_t i = 0; i < points.size(); ++i) {
      data_[3 * i] = points[i].x();
      data_[3 * i + 1] = points[i].y();
      data_[3 * i + 2] = points[i].z();
    }
    index_.reset();
    if (points.empty()) return;
    index_ = std::make_unique<flann::Index<flann::L2_Simple<float>>>(
        flann::Matrix<float>(data_.data(), points.size(), 3), flann::KDTreeSingleIndexParams(12));
    index_->buildIndex();
  }
  size_t size() const { return points_.size(); }
  const Eigen::Vector3f& point(int i) const { return points_[static_cast<size_t>(i)]; }

  /// Squared distance from each query to its nearest point (infinity when empty).
  std::vector<float> nearest(const Points& queries, std::vector<int>* indices = nullptr) const {
    std::vector<float> distance(queries.size(), std::numeric_limits<float>::infinity());
    std::vector<int> index(queries.size(), -1);
    if (index_ && !queries.empty()) {
      std::vector<float> q(queries.size() * 3);
      for (size_t i = 0; i < queries.size(); ++i) {
        q[3 * i] = queries[i].x();
        q[3 * i + 1] = queries[i].y();
        q[3 * i + 2] = queries[i].z();
      }
      flann::Matrix<float> query_matrix(q.data(), queries.size(), 3);
      flann::Matrix<int> index_matrix(index.data(), queries.size(), 1);
      flann::Matrix<float> distance_matrix(distance.data(), queries.size(), 1);
      index_->knnSearch(query_matrix, index_matrix, distance_matrix, 1, flann::SearchParams(-1));
    }
    if (indices) *indices = std::move(index);
    return distance;
  }

 private:
  Points points_;
  std::vector<float> data_;
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index_;
};

Points transformed(const Points& points, const Eigen::Isometry3f& X) {
  Points out(points.size());
  for (size_t i = 0; i < points.size(); ++i) out[i] = X * points[i];
  return out;
}

// At most `limit` points, evenly spread over the input order.
Points every_nth(const Points& points, size_t limit) {
  const size_t step = std::max<size_t>(1, (points.size() + limit - 1) / std::max<size_t>(1, limit));
  Points out;
  out.reserve(points.size() / step + 1);
  for (size_t i = 0; i < points.size(); i += step) out.push_back(points[i]);
  return out;
}

// Adds the time since construction (ms) to a counter when destroyed.
class Stopwatch {
 public:
  explicit Stopwatch(double* total) : total_(total), start_(std::chrono::steady_clock::now()) {}
  ~Stopwatch() {
    *total_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  double* total_;
  std::chrono::steady_clock::time_point start_;
};

double fraction_within(const std::vector<float>& squared, double distance) {
  if (squared.empty()) return 0.0;
  const float limit = static_cast<float>(distance * distance);
  size_t n = 0;
  for (float d : squared) n += d <= limit ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(squared.size());
}

}  // namespace

void quiet_pcl() {
  // PCL warns on stderr per keypoint (NaN normals near holes, no local frame): expected with
  // depth data; failures show in the results instead.
  static const bool once = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ERROR);
    return true;
  }();
  (void)once;
}

Features compute_features(const Points& surface, const Eigen::Vector3f& viewpoint, double keypoint_spacing,
                          const FeatureParams& params) {
  quiet_pcl();
  Features features;
  CloudT::Ptr cloud = to_pcl(surface);
  if (cloud->size() < 10) return features;
  pcl::search::KdTree<PointT>::Ptr tree(new pcl::search::KdTree<PointT>);
  tree->setInputCloud(cloud);

  pcl::PointCloud<pcl::Normal>::Ptr normals(new pcl::PointCloud<pcl::Normal>);
  pcl::NormalEstimation<PointT, pcl::Normal> normal_estimation;
  normal_estimation.setSearchMethod(tree);
  normal_estimation.setRadiusSearch(params.normal_radius_m);
  normal_estimation.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  normal_estimation.setInputCloud(cloud);
  normal_estimation.compute(*normals);

  CloudT::Ptr sampled(new CloudT);
  pcl::UniformSampling<PointT> sampling;
  sampling.setInputCloud(cloud);
  sampling.setRadiusSearch(keypoint_spacing);
  sampling.filter(*sampled);
  // Depth noise makes a surface several voxels thick, so uniform sampling alone gives two to four
  // times more keypoints on a noisy scene than on a clean model. Keeping only candidates at least
  // the spacing apart gives both the same density (a greedy Poisson-disk thinning).
  CloudT::Ptr keypoints(new CloudT);
  {
    const double inv = 1.0 / keypoint_spacing;
    const float limit = static_cast<float>(keypoint_spacing * keypoint_spacing);
    std::unordered_map<int64_t, std::vector<Eigen::Vector3f>> grid;
    const auto key = [](int64_t x, int64_t y, int64_t z) { return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791); };
    for (const PointT& candidate : *sampled) {
      const Eigen::Vector3f p = candidate.getVector3fMap();
      const int64_t cx = static_cast<int64_t>(std::floor(p.x() * inv)),
                    cy = static_cast<int64_t>(std::floor(p.y() * inv)),
                    cz = static_cast<int64_t>(std::floor(p.z() * inv));
      bool free = true;
      for (int64_t dx = -1; dx <= 1 && free; ++dx) {
        for (int64_t dy = -1; dy <= 1 && free; ++dy) {
          for (int64_t dz = -1; dz <= 1 && free; ++dz) {
            const auto it = grid.find(key(cx + dx, cy + dy, cz + dz));
            if (it == grid.end()) continue;
            for (const Eigen::Vector3f& q : it->second) {
              if ((q - p).squaredNorm() < limit) {
                free = false;
                break;
              }
            }
          }
        }
      }
      if (!free) continue;
      grid[key(cx, cy, cz)].push_back(p);
      keypoints->push_back(candidate);
    }
  }
  if (keypoints->empty()) return features;

  pcl::PointCloud<pcl::SHOT352> descriptors;
  pcl::SHOTEstimation<PointT, pcl::Normal, pcl::SHOT352> shot;
  shot.setRadiusSearch(params.descriptor_radius_m);
  shot.setInputCloud(keypoints);
  shot.setInputNormals(normals);
  shot.setSearchSurface(cloud);
  shot.setSearchMethod(tree);
  shot.compute(descriptors);

  features.keypoints.reserve(keypoints->size());
  features.descriptors.reserve(keypoints->size() * kDescriptorSize);
  for (size_t i = 0; i < descriptors.size(); ++i) {
    const float* d = descriptors[i].descriptor;
    // No local reference frame (too few neighbours): PCL leaves NaNs; such keypoints say nothing.
    if (!std::all_of(d, d + kDescriptorSize, [](float v) { return std::isfinite(v); })) continue;
    features.keypoints.push_back((*keypoints)[i].getVector3fMap());
    features.descriptors.insert(features.descriptors.end(), d, d + kDescriptorSize);
  }
  return features;
}

struct Recognizer::Impl {
  struct ModelIndex {
    CloudT::Ptr keypoints;
    PointIndex surface;         // dense surface, model frame
    Points verify_points;       // at most kVerifyPoints of the dense surface
    double verify_spacing = 0;  // their typical spacing (m)
  };
  static constexpr size_t kVerifyPoints = 2500;
  std::vector<ModelIndex> models;
  // Every model's descriptors in one randomized kd-forest: one search per scene keypoint, whose
  // k nearest give each model its best match.
  std::vector<float> descriptors;                     // owned: FLANN keeps pointers into it
  std::vector<std::pair<int, int>> descriptor_owner;  // row -> (model, keypoint)
  std::unique_ptr<flann::Index<flann::L2<float>>> descriptor_index;
  static constexpr size_t kNeighbours = 16;

  struct Hypothesis {
    int model;
    Isometry3 X_SceneModel;
    int correspondences;
    double prescore;
  };

  // Per model, the correspondences scene keypoint -> its nearest keypoints of that model (up to
  // matches_per_model) among the scene keypoint's kNeighbours nearest descriptors, when close
  // enough in descriptor space. More than one per model lets symmetric bodies (a cylinder matches
  // anywhere around) still form one consistent group: grouping keeps the consistent ones.
  std::vector<pcl::CorrespondencesPtr> match(const Features& scene, const RecognitionParams& params) const {
    std::vector<pcl::CorrespondencesPtr> out(models.size());
    for (auto& c : out) c.reset(new pcl::Correspondences);
    if (!descriptor_index || scene.size() == 0) return out;
    const size_t k = std::min(kNeighbours, descriptor_owner.size());
    std::vector<float> query(scene.descriptors);
    flann::Matrix<float> queries(query.data(), scene.size(), kDescriptorSize);
    std::vector<int> index(scene.size() * k, -1);
    std::vector<float> distance(scene.size() * k);
    flann::Matrix<int> indices(index.data(), scene.size(), k);
    flann::Matrix<float> distances(distance.data(), scene.size(), k);
    flann::SearchParams search(-1, static_cast<float>(params.descriptor_eps));
    descriptor_index->knnSearch(queries, indices, distances, k, search);
    std::vector<int> used(models.size());
    for (size_t i = 0; i < scene.size(); ++i) {
      std::fill(used.begin(), used.end(), 0);
      for (size_t j = 0; j < k; ++j) {  // nearest first
        const int row = index[i * k + j];
        if (row < 0 || !(distance[i * k + j] < params.max_descriptor_distance)) continue;  // FLANN L2 is squared
        const auto [model, keypoint] = descriptor_owner[static_cast<size_t>(row)];
        if (used[static_cast<size_t>(model)] >= params.matches_per_model) continue;
        ++used[static_cast<size_t>(model)];
        out[static_cast<size_t>(model)]->emplace_back(keypoint, static_cast<int>(i), distance[i * k + j]);
      }
    }
    return out;
  }

  // Geometric-consistency groups of correspondences, largest first, each with its pose X_SM.
  std::vector<Hypothesis> group(int model, const CloudT::Ptr& scene_keypoints,
                                const pcl::CorrespondencesPtr& correspondences, const RecognitionParams& params) const {
    std::vector<Hypothesis> groups;
    if (correspondences->size() < static_cast<size_t>(params.min_correspondences)) return groups;
    pcl::GeometricConsistencyGrouping<PointT, PointT> grouping;
    grouping.setGCSize(params.consensus_size_m);
    grouping.setGCThreshold(params.min_correspondences);
    grouping.setInputCloud(models[static_cast<size_t>(model)].keypoints);
    grouping.setSceneCloud(scene_keypoints);
    grouping.setModelSceneCorrespondences(correspondences);
    std::vector<Eigen::Matrix4f, Eigen::aligned_allocator<Eigen::Matrix4f>> transforms;
    std::vector<pcl::Correspondences> clustered;
    grouping.recognize(transforms, clustered);
    for (size_t i = 0; i < transforms.size(); ++i) {
      if (!transforms[i].allFinite()) continue;
      Isometry3 X_SM;
      X_SM.matrix() = transforms[i].cast<double>();
      X_SM.linear() = Quaternion(X_SM.linear()).normalized().toRotationMatrix();
      groups.push_back(Hypothesis{model, X_SM, static_cast<int>(clustered[i].size()), 0.0});
    }
    std::stable_sort(groups.begin(), groups.end(),
                     [](const Hypothesis& a, const Hypothesis& b) { return a.correspondences > b.correspondences; });
    if (groups.size() > static_cast<size_t>(params.max_hypotheses_per_model)) {
      groups.resize(static_cast<size_t>(params.max_hypotheses_per_model));
    }
    return groups;
  }

  // Fraction of `scene_points` within `distance` of the model surface posed at X_SM.
  static double explained(const ModelIndex& m, const Points& scene_points, const Isometry3& X_SM, double distance) {
    return fraction_within(m.surface.nearest(transformed(scene_points, X_SM.inverse().cast<float>())), distance);
  }

  // Point-to-point ICP of the scene points onto the model surface, from X_SM: pairs farther than
  // icp_max_distance_m are ignored; stops when an update is below 0.1 mm and 0.1 mrad.
  static Isometry3 refine(const ModelIndex& m, const Points& scene_points, const Isometry3& X_SM,
                          const RecognitionParams& params) {
    Eigen::Isometry3f X_MS = X_SM.inverse().cast<float>();
    const float limit = static_cast<float>(params.icp_max_distance_m * params.icp_max_distance_m);
    for (int iteration = 0; iteration < params.icp_iterations; ++iteration) {
      const Points source = transformed(scene_points, X_MS);
      std::vector<int> nearest;
      const std::vector<float> distance = m.surface.nearest(source, &nearest);
      Eigen::Matrix3Xf from(3, static_cast<Eigen::Index>(source.size())),
          to(3, static_cast<Eigen::Index>(source.size()));
      Eigen::Index n = 0;
      for (size_t i = 0; i < source.size(); ++i) {
        if (distance[i] > limit || nearest[i] < 0) continue;
        from.col(n) = source[i];
        to.col(n) = m.surface.point(nearest[i]);
        ++n;
      }
      if (n < 6) break;
      const Eigen::Matrix4f step = Eigen::umeyama(from.leftCols(n), to.leftCols(n), false);
      if (!step.allFinite()) break;
      const Eigen::Isometry3f delta(step);
      X_MS = delta * X_MS;
      if (delta.translation().norm() < 1e-4f && Eigen::AngleAxisf(delta.linear()).angle() < 1e-4f) break;
    }
    Isometry3 X = X_MS.cast<double>().inverse();
    X.linear() = Quaternion(X.linear()).normalized().toRotationMatrix();
    return X;
  }

  // Seen fraction and mean distance of the posed model's visible points against `scene`.
  static void verify_seen(const ModelIndex& m, const Isometry3& X_SM, const PointIndex& scene,
                          const Eigen::Vector3f& viewpoint, const RecognitionParams& params, Instance* instance) {
    const Points posed = transformed(m.verify_points, X_SM.cast<float>());
    if (posed.empty()) return;
    // Visible: nearest to the sensor within its bin of viewing direction (a coarse z-buffer).
    Eigen::Vector3f centre = Eigen::Vector3f::Zero();
    for (const Eigen::Vector3f& p : posed) centre += p;
    centre /= static_cast<float>(posed.size());
    const Eigen::Vector3f axis_z = (centre - viewpoint).normalized();
    const Eigen::Vector3f axis_x = axis_z.unitOrthogonal();
    const Eigen::Vector3f axis_y = axis_z.cross(axis_x);
    const float range = (centre - viewpoint).norm();
    const float bin = static_cast<float>(1.5 * m.verify_spacing) / std::max(range, 1e-3f);
    const float tolerance = static_cast<float>(std::max(2.0 * m.verify_spacing, 0.004));
    std::vector<int64_t> keys(posed.size());
    std::vector<float> depth(posed.size());
    std::unordered_map<int64_t, float> nearest;
    nearest.reserve(posed.size());
    for (size_t i = 0; i < posed.size(); ++i) {
      const Eigen::Vector3f r = posed[i] - viewpoint;
      depth[i] = r.dot(axis_z);
      if (depth[i] <= 1e-3f) {
        keys[i] = std::numeric_limits<int64_t>::min();
        continue;
      }
      const auto a = static_cast<int64_t>(std::floor(r.dot(axis_x) / depth[i] / bin));
      const auto b = static_cast<int64_t>(std::floor(r.dot(axis_y) / depth[i] / bin));
      keys[i] = a * 2000003 + b;
      auto [it, inserted] = nearest.emplace(keys[i], depth[i]);
      if (!inserted) it->second = std::min(it->second, depth[i]);
    }
    Points visible;
    for (size_t i = 0; i < posed.size(); ++i) {
      if (keys[i] != std::numeric_limits<int64_t>::min() && depth[i] <= nearest[keys[i]] + tolerance)
        visible.push_back(posed[i]);
    }
    const std::vector<float> distance = scene.nearest(visible);
    double sum = 0;
    for (float d : distance) sum += std::sqrt(d);
    instance->seen = fraction_within(distance, params.inlier_distance_m);
    instance->mean_distance = distance.empty() ? 0.0 : sum / static_cast<double>(distance.size());
  }
};

Recognizer::Recognizer(std::shared_ptr<const ModelLibrary> library, const RecognitionParams& params)
    : library_(std::move(library)), params_(params), impl_(std::make_unique<Impl>()) {
  flann::seed_random(1);  // randomized kd-trees, reproducibly
  for (const Model& model : library_->models) {
    Impl::ModelIndex m;
    m.keypoints = to_pcl(model.keypoints);
    m.surface.build(model.dense);
    m.verify_points = every_nth(model.dense, Impl::kVerifyPoints);
    // Thinning by k spreads the points sqrt(k) times farther apart on a surface.
    m.verify_spacing = library_->dense_spacing *
                       std::sqrt(static_cast<double>(model.dense.size()) / std::max<size_t>(1, m.verify_points.size()));
    impl_->descriptors.insert(impl_->descriptors.end(), model.descriptors.begin(), model.descriptors.end());
    for (size_t k = 0; k < model.keypoints.size(); ++k) {
      impl_->descriptor_owner.emplace_back(static_cast<int>(impl_->models.size()), static_cast<int>(k));
    }
    impl_->models.push_back(std::move(m));
  }
  if (!impl_->descriptor_owner.empty()) {
    flann::Matrix<float> data(impl_->descriptors.data(), impl_->descriptor_owner.size(), kDescriptorSize);
    impl_->descriptor_index =
        std::make_unique<flann::Index<flann::L2<float>>>(data, flann::KDTreeSingleIndexParams(10));
    impl_->descriptor_index->buildIndex();
  }
}

Recognizer::~Recognizer() = default;

std::vector<Instance> Recognizer::recognize_object(const Points& object, const Eigen::Vector3f& viewpoint,
                                                   RecognitionStats* stats) const {
  std::vector<Instance> instances;
  RecognitionStats local;
  Features features;
  const double object_diameter = point_stats(object).extent().norm();
  {
    Stopwatch watch(&local.features_ms);
    const double spacing =
        std::max(params_.scene_keypoint_spacing_m, object_diameter / std::max(1, params_.scene_keypoint_divisions));
    // Normals and descriptors cost in proportion to the points: a large object close to the
    // camera is thinned to at most max_feature_points first (ICP and verification still use every
    // point). Descriptors do depend on the density: at 4000 the tests label as before, at 2000
    // the real carton and two mug views were lost.
    if (object.size() > static_cast<size_t>(params_.max_feature_points)) {
      Points surface;
      for (double cell = library_->dense_spacing;; cell *= 1.25) {
        surface = thin_to_grid(object, cell);
        if (surface.size() <= static_cast<size_t>(params_.max_feature_points)) break;
      }
      features = compute_features(surface, viewpoint, spacing, library_->features);
    } else {
      features = compute_features(object, viewpoint, spacing, library_->features);
    }
  }
  local.scene_keypoints = static_cast<int>(features.size());
  if (features.size() >= static_cast<size_t>(params_.min_correspondences)) {
    CloudT::Ptr scene_keypoints = to_pcl(features.keypoints);
    const Points probe = every_nth(object, 300);
    std::vector<Impl::Hypothesis> hypotheses;
    std::vector<pcl::CorrespondencesPtr> correspondences;
    {
      Stopwatch watch(&local.match_ms);
      correspondences = impl_->match(features, params_);
    }
    {
      Stopwatch watch(&local.group_ms);
      for (size_t mi = 0; mi < impl_->models.size(); ++mi) {
        // A view of a model is never much larger than the model (noise and a stray point aside).
        if (object_diameter > 1.25 * library_->models[mi].diameter() + 0.01) continue;
        local.correspondences += static_cast<int>(correspondences[mi]->size());
        for (Impl::Hypothesis& h : impl_->group(static_cast<int>(mi), scene_keypoints, correspondences[mi], params_)) {
          // A cheap first look with the grouped pose, looser as it is not refined yet.
          h.prescore = Impl::explained(impl_->models[mi], probe, h.X_SceneModel, 2 * params_.inlier_distance_m);
          hypotheses.push_back(h);
        }
      }
    }
    std::stable_sort(hypotheses.begin(), hypotheses.end(),
                     [](const Impl::Hypothesis& a, const Impl::Hypothesis& b) { return a.prescore > b.prescore; });
    if (hypotheses.size() > static_cast<size_t>(params_.max_refined_hypotheses)) {
      hypotheses.resize(static_cast<size_t>(params_.max_refined_hypotheses));
    }
    if (!hypotheses.empty()) {
      const PointIndex object_index(object);
      const Points icp_source = every_nth(object, 300);
      for (const Impl::Hypothesis& h : hypotheses) {
        if (h.prescore < params_.min_confidence) continue;  // confidence <= explained, hopeless
        ++local.hypotheses;
        const Impl::ModelIndex& m = impl_->models[static_cast<size_t>(h.model)];
        Instance instance;
        instance.model = h.model;
        instance.label = library_->models[static_cast<size_t>(h.model)].name;
        instance.correspondences = h.correspondences;
        {
          Stopwatch watch(&local.refine_ms);
          instance.X_SceneModel = Impl::refine(m, icp_source, h.X_SceneModel, params_);
        }
        Stopwatch watch(&local.verify_ms);
        instance.explained = Impl::explained(m, probe, instance.X_SceneModel, params_.inlier_distance_m);
        if (instance.explained < params_.min_confidence) continue;
        Impl::verify_seen(m, instance.X_SceneModel, object_index, viewpoint, params_, &instance);
        instance.confidence = instance.explained * instance.seen;
        if (instance.confidence >= params_.min_confidence) instances.push_back(instance);
        if (instance.confidence >= params_.accept_confidence) break;  // clear enough: skip the rest
      }
    }
  }
  std::stable_sort(instances.begin(), instances.end(),
                   [](const Instance& a, const Instance& b) { return a.confidence > b.confidence; });
  if (stats) *stats = local;
  return instances;
}

std::vector<Instance> Recognizer::find_instances(const Points& scene, const Eigen::Vector3f& viewpoint,
                                                 RecognitionStats* stats) const {
  std::vector<Instance> instances;
  RecognitionStats local;
  const Features features = compute_features(scene, viewpoint, params_.scene_keypoint_spacing_m, library_->features);
  local.scene_keypoints = static_cast<int>(features.size());
  const PointIndex scene_index(scene);
  CloudT::Ptr scene_keypoints = to_pcl(features.keypoints);
  const std::vector<pcl::CorrespondencesPtr> correspondences = impl_->match(features, params_);
  for (size_t mi = 0; mi < impl_->models.size() && features.size() > 0; ++mi) {
    const Model& model = library_->models[mi];
    const Impl::ModelIndex& m = impl_->models[mi];
    local.correspondences += static_cast<int>(correspondences[mi]->size());
    const Eigen::Vector3f model_centre = ((model.min_corner + model.max_corner) / 2).cast<float>();
    const float reach = static_cast<float>(model.diameter() / 2 + params_.icp_max_distance_m);
    for (const Impl::Hypothesis& h :
         impl_->group(static_cast<int>(mi), scene_keypoints, correspondences[mi], params_)) {
      ++local.hypotheses;
      // ICP may use the scene around the hypothesis only.
      const Eigen::Vector3f centre = h.X_SceneModel.cast<float>() * model_centre;
      Points near;
      for (const Eigen::Vector3f& p : scene) {
        if ((p - centre).squaredNorm() <= reach * reach) near.push_back(p);
      }
      Instance instance;
      instance.model = static_cast<int>(mi);
      instance.label = model.name;
      instance.correspondences = h.correspondences;
      instance.X_SceneModel = Impl::refine(m, every_nth(near, 3000), h.X_SceneModel, params_);
      Impl::verify_seen(m, instance.X_SceneModel, scene_index, viewpoint, params_, &instance);
      // In clutter a wrong pose still finds scene points near its visible side (a carton lying on
      // the table has its face on it), but not as close as the right pose: the mean distance
      // counts too.
      instance.confidence = instance.seen * std::max(0.0, 1.0 - instance.mean_distance / params_.inlier_distance_m);
      if (instance.confidence < params_.min_scene_confidence) continue;
      // One instance per place: a second group of the same model landing on it is the same object
      // (compared where the model's centre lands: a model's origin may lie far from its points).
      bool merged = false;
      const Vector3 centre_here = instance.X_SceneModel * model_centre.cast<double>();
      for (Instance& other : instances) {
        if (other.model != instance.model) continue;
        const double apart = (other.X_SceneModel * model_centre.cast<double>() - centre_here).norm();
        if (apart < 0.5 * model.diameter()) {
          if (instance.confidence > other.confidence) other = instance;
          merged = true;
          break;
        }
      }
      if (!merged) instances.push_back(instance);
    }
  }
  std::stable_sort(instances.begin(), instances.end(),
                   [](const Instance& a, const Instance& b) { return a.confidence > b.confidence; });
  if (stats) *stats = local;
  return instances;
}

}  // namespace proxfusion::perception
