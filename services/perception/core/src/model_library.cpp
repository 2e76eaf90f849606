// Building, saving and loading the model library (no PCL here: features come from
// compute_features, PCD files from pcd_io).
#include "proxfusion/perception/model_library.h"

#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include "perception.pb.h"
#include "proxfusion/common/config.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/perception/pcd_io.h"

namespace proxfusion::perception {

namespace {

constexpr uint32_t kFormatVersion = 1;

void set_bounds(const std::vector<Eigen::Vector3f>& points, Model* model) {
  if (points.empty()) return;
  Eigen::Vector3f lo = points.front(), hi = points.front();
  for (const Eigen::Vector3f& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  model->min_corner = lo.cast<double>();
  model->max_corner = hi.cast<double>();
}

void append(const Features& features, Model* model) {
  model->keypoints.insert(model->keypoints.end(), features.keypoints.begin(), features.keypoints.end());
  model->descriptors.insert(model->descriptors.end(), features.descriptors.begin(), features.descriptors.end());
}

// Circle through three points; false when they are (nearly) collinear.
bool circle_through(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    Eigen::Vector2d* centre, double* radius) {
  const double d = 2 * (a.x() * (b.y() - c.y()) + b.x() * (c.y() - a.y()) + c.x() * (a.y() - b.y()));
  if (std::abs(d) < 1e-12) return false;
  const double a2 = a.squaredNorm(), b2 = b.squaredNorm(), c2 = c.squaredNorm();
  *centre = Eigen::Vector2d((a2 * (b.y() - c.y()) + b2 * (c.y() - a.y()) + c2 * (a.y() - b.y())) / d,
                            (a2 * (c.x() - b.x()) + b2 * (a.x() - c.x()) + c2 * (b.x() - a.x())) / d);
  *radius = (a - *centre).norm();
  return true;
}

void put_points(const Points& points, google::protobuf::RepeatedField<float>* out) {
  out->Reserve(static_cast<int>(points.size() * 3));
  for (const Eigen::Vector3f& p : points) {
    out->Add(p.x());
    out->Add(p.y());
    out->Add(p.z());
  }
}

Points get_points(const google::protobuf::RepeatedField<float>& in) {
  Points points;
  points.reserve(static_cast<size_t>(in.size() / 3));
  for (int i = 0; i + 2 < in.size(); i += 3) points.emplace_back(in.Get(i), in.Get(i + 1), in.Get(i + 2));
  return points;
}

}  // namespace

int ModelLibrary::find(const std::string& name) const {
  for (size_t i = 0; i < models.size(); ++i) {
    if (models[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Model build_mesh_model(const std::string& name, const mesh::TriangleMesh& mesh, const ViewOptions& views,
                       const ModelLibrary& params, bool has_handle, double keypoint_spacing) {
  const double spacing = keypoint_spacing > 0 ? keypoint_spacing : params.keypoint_spacing;
  Model model;
  model.name = name;
  set_bounds(mesh.vertices, &model);
  const Vector3 centre = (model.min_corner + model.max_corner) / 2;
  Points seen;
  for (double elevation_deg : views.elevations_deg) {
    for (int a = 0; a < views.azimuths; ++a) {
      const double elevation = elevation_deg * M_PI / 180.0;
      const double azimuth = 2 * M_PI * a / views.azimuths;
      const Vector3 eye =
          centre + views.distance_m * Vector3(std::cos(elevation) * std::cos(azimuth),
                                              std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
      const Points view = mesh::render_visible_points(mesh, look_at(eye, centre), views.camera);
      append(compute_features(view, eye.cast<float>(), spacing, params.features), &model);
      seen.insert(seen.end(), view.begin(), view.end());
      ++model.views;
    }
  }
  model.dense = thin_to_grid(seen, params.dense_spacing);
  model.has_handle = has_handle;
  if (has_handle) measure_body(&model);
  return model;
}

Model build_view_model(const std::string& name, const Points& view, const Eigen::Vector3f& viewpoint,
                       const ModelLibrary& params, double keypoint_spacing) {
  Model model;
  model.name = name;
  const double spacing = keypoint_spacing > 0 ? keypoint_spacing : params.keypoint_spacing;
  append(compute_features(view, viewpoint, spacing, params.features), &model);
  model.dense = thin_to_grid(view, params.dense_spacing);
  set_bounds(view, &model);
  model.views = 1;
  return model;
}

void measure_body(Model* model) {
  // The handle is along +x: the half away from it (x below the box centre) at mid height is body.
  const double x_mid = (model->min_corner.x() + model->max_corner.x()) / 2;
  const double z0 = model->min_corner.z(), z1 = model->max_corner.z();
  std::vector<Eigen::Vector2d> ring;
  for (const Eigen::Vector3f& p : model->dense) {
    if (p.x() < x_mid && p.z() > z0 + 0.3 * (z1 - z0) && p.z() < z0 + 0.7 * (z1 - z0)) ring.emplace_back(p.x(), p.y());
  }
  if (ring.size() < 20) throw LibraryError("model '" + model->name + "': too few body points to measure its radius");
  // RANSAC over three-point circles (outer wall against inner wall and handle), then the mean radius.
  std::mt19937 rng(7);
  std::uniform_int_distribution<size_t> pick(0, ring.size() - 1);
  const double band = 0.002;
  size_t best_inliers = 0;
  Eigen::Vector2d best_centre = Eigen::Vector2d::Zero();
  double best_radius = 0;
  for (int iteration = 0; iteration < 500; ++iteration) {
    Eigen::Vector2d centre;
    double radius;
    if (!circle_through(ring[pick(rng)], ring[pick(rng)], ring[pick(rng)], &centre, &radius)) continue;
    if (radius > model->diameter()) continue;
    size_t inliers = 0;
    for (const Eigen::Vector2d& q : ring) inliers += std::abs((q - centre).norm() - radius) < band ? 1 : 0;
    // Ties go to the larger circle: the outer wall, not the inner one.
    if (inliers > best_inliers || (inliers == best_inliers && radius > best_radius)) {
      best_inliers = inliers;
      best_centre = centre;
      best_radius = radius;
    }
  }
  if (best_inliers < 10) throw LibraryError("model '" + model->name + "': no circular body found");
  // Least squares (Gauss-Newton) on the inliers for centre and radius.
  Eigen::Vector2d centre = best_centre;
  double radius = best_radius;
  for (int iteration = 0; iteration < 10; ++iteration) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const Eigen::Vector2d& q : ring) {
      const Eigen::Vector2d d = q - centre;
      const double r = d.norm();
      if (std::abs(r - best_radius) >= band || r < 1e-9) continue;
      const Eigen::Vector3d J(-d.x() / r, -d.y() / r, -1.0);
      JtJ += J * J.transpose();
      Jtr += J * (r - radius);
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    centre += step.head<2>();
    radius += step.z();
  }
  model->body_radius = radius;
  model->body_axis_point = Vector3(centre.x(), centre.y(), z0);
}

ModelLibrary build_library(const pb::ModelLibrarySpec& spec, const std::string& spec_dir,
                           const std::string& shared_data_dir) {
  const auto locate = [&](const std::string& raw) {
    static const std::string token = "${PROXFUSION_SHARED_DATA}";
    if (raw.rfind(token, 0) == 0) return shared_data_dir + raw.substr(token.size());
    return resolve_path(spec_dir, raw);
  };
  ModelLibrary library;
  library.features.normal_radius_m = spec.normal_radius_m();
  library.features.descriptor_radius_m = spec.descriptor_radius_m();
  library.keypoint_spacing = spec.model_keypoint_spacing_m();
  library.dense_spacing = spec.dense_spacing_m();
  ViewOptions views;
  views.azimuths = static_cast<int>(spec.view_azimuths());
  if (spec.view_elevations_deg_size() > 0)
    views.elevations_deg.assign(spec.view_elevations_deg().begin(), spec.view_elevations_deg().end());
  views.distance_m = spec.view_distance_m();
  views.camera.width = static_cast<int>(spec.camera().width());
  views.camera.height = static_cast<int>(spec.camera().height());
  views.camera.fx = spec.camera().fx();
  views.camera.fy = spec.camera().fy();
  views.camera.cx = spec.camera().cx();
  views.camera.cy = spec.camera().cy();
  std::set<std::string> names;
  for (const pb::ModelSource& source : spec.model()) {
    if (!names.insert(source.name()).second) throw LibraryError("model '" + source.name() + "' is listed twice");
    Model model;
    try {
      switch (source.shape_case()) {
        case pb::ModelSource::kMeshFile: {
          const std::string path = locate(source.mesh_file());
          model = build_mesh_model(source.name(), mesh::load_obj(path, source.scale()), views, library,
                                   source.has_handle(), source.keypoint_spacing_m());
          model.source = path;
          break;
        }
        case pb::ModelSource::kBox: {
          const Vector3 size(source.box().x(), source.box().y(), source.box().z());
          model = build_mesh_model(source.name(), mesh::make_box(size * source.scale()), views, library,
                                   source.has_handle(), source.keypoint_spacing_m());
          model.source = "box " + std::to_string(size.x()) + " x " + std::to_string(size.y()) + " x " +
                         std::to_string(size.z()) + " m";
          break;
        }
        case pb::ModelSource::kCylinder: {
          const pb::CylinderShape& c = source.cylinder();
          const mesh::TriangleMesh cylinder = mesh::make_cylinder(
              c.radius() * source.scale(), c.height() * source.scale(), static_cast<int>(c.segments()));
          model = build_mesh_model(source.name(), cylinder, views, library, source.has_handle(),
                                   source.keypoint_spacing_m());
          model.source =
              "cylinder radius " + std::to_string(c.radius()) + " m, height " + std::to_string(c.height()) + " m";
          break;
        }
        case pb::ModelSource::kPcdFile: {
          const std::string path = locate(source.pcd_file());
          Eigen::Vector3f origin = Eigen::Vector3f::Zero();
          const Cloud cloud = load_pcd(path, &origin);
          Points view;
          for (const CloudPoint& p : cloud.points) {
            if (is_finite(p)) view.push_back(position(p) * static_cast<float>(source.scale()));
          }
          model = build_view_model(source.name(), view, origin * static_cast<float>(source.scale()), library,
                                   source.keypoint_spacing_m());
          model.source = path;
          if (source.has_handle()) measure_body(&model);
          model.has_handle = source.has_handle();
          break;
        }
        case pb::ModelSource::SHAPE_NOT_SET:
          throw LibraryError("has no mesh_file, pcd_file, box or cylinder");
      }
      // A recorded view has no back: free space behind it is unknown, so touch leaves it out.
      model.touch = source.has_touch() ? source.touch() : source.shape_case() != pb::ModelSource::kPcdFile;
    } catch (const std::exception& error) {
      throw LibraryError("model '" + source.name() + "': " + error.what());
    }
    if (model.keypoints.empty()) throw LibraryError("model '" + source.name() + "' gave no keypoints");
    library.models.push_back(std::move(model));
  }
  return library;
}

void save_library(const ModelLibrary& library, const std::string& path) {
  pb::ModelLibrary file;
  file.set_format_version(kFormatVersion);
  file.set_model_keypoint_spacing_m(library.keypoint_spacing);
  file.set_normal_radius_m(library.features.normal_radius_m);
  file.set_descriptor_radius_m(library.features.descriptor_radius_m);
  file.set_dense_spacing_m(library.dense_spacing);
  for (const Model& model : library.models) {
    pb::LibraryModel* out = file.add_model();
    out->set_name(model.name);
    out->set_source(model.source);
    put_points(model.dense, out->mutable_dense_xyz());
    put_points(model.keypoints, out->mutable_keypoint_xyz());
    out->mutable_shot()->Add(model.descriptors.begin(), model.descriptors.end());
    out->set_views(static_cast<uint32_t>(model.views));
    to_proto(model.min_corner, out->mutable_min_corner());
    to_proto(model.max_corner, out->mutable_max_corner());
    out->set_has_handle(model.has_handle);
    out->set_body_radius_m(model.body_radius);
    to_proto(model.body_axis_point, out->mutable_body_axis_point());
    out->set_touch(model.touch);
  }
  std::ofstream stream(path, std::ios::binary | std::ios::trunc);
  if (!stream || !file.SerializeToOstream(&stream) || !stream.flush()) {
    throw LibraryError("cannot write model library '" + path + "'");
  }
}

ModelLibrary load_library(const std::string& path) {
  std::ifstream stream(path, std::ios::binary);
  if (!stream) throw LibraryError("no model library at '" + path + "' (make it with `proxfusion build-models`)");
  pb::ModelLibrary file;
  if (!file.ParseFromIstream(&stream)) throw LibraryError("'" + path + "' is not a model library");
  if (file.format_version() != kFormatVersion) {
    throw LibraryError("'" + path + "' has format " + std::to_string(file.format_version()) + ", this build reads " +
                       std::to_string(kFormatVersion) + " (rebuild it with `proxfusion build-models`)");
  }
  ModelLibrary library;
  library.keypoint_spacing = file.model_keypoint_spacing_m();
  library.features.normal_radius_m = file.normal_radius_m();
  library.features.descriptor_radius_m = file.descriptor_radius_m();
  library.dense_spacing = file.dense_spacing_m();
  if (!(library.features.normal_radius_m > 0) || !(library.features.descriptor_radius_m > 0) ||
      !(library.dense_spacing > 0)) {
    throw LibraryError("'" + path + "' has no feature parameters");
  }
  std::set<std::string> names;
  for (const pb::LibraryModel& in : file.model()) {
    const auto bad = [&](const std::string& why) {
      throw LibraryError("'" + path + "', model '" + in.name() + "': " + why);
    };
    if (in.name().empty() || !names.insert(in.name()).second) bad("missing or repeated name");
    if (in.dense_xyz_size() % 3 || in.keypoint_xyz_size() % 3) bad("coordinates are not triples");
    const size_t keypoints = static_cast<size_t>(in.keypoint_xyz_size() / 3);
    if (keypoints == 0 || static_cast<size_t>(in.shot_size()) != keypoints * kDescriptorSize) {
      bad("descriptors do not match keypoints");
    }
    if (in.dense_xyz_size() == 0) bad("no surface points");
    if (in.has_handle() && !(in.body_radius_m() > 0)) bad("has a handle but no body radius");
    Model model;
    model.name = in.name();
    model.source = in.source();
    model.dense = get_points(in.dense_xyz());
    model.keypoints = get_points(in.keypoint_xyz());
    model.descriptors.assign(in.shot().begin(), in.shot().end());
    model.views = static_cast<int>(in.views());
    model.min_corner = to_eigen(in.min_corner());
    model.max_corner = to_eigen(in.max_corner());
    model.has_handle = in.has_handle();
    model.body_radius = in.body_radius_m();
    model.body_axis_point = to_eigen(in.body_axis_point());
    model.touch = in.touch();
    library.models.push_back(std::move(model));
  }
  if (library.models.empty()) throw LibraryError("'" + path + "' holds no model");
  return library;
}

}  // namespace proxfusion::perception
