#include "proxfusion/calibration/calibration_service.h"

#include <cmath>
#include <cstdlib>

#include "proxfusion/calibration/correction.h"
#include "proxfusion/common/durable_store.h"
#include "proxfusion/common/log.h"
#include "proxfusion/common/proto_geometry.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/transport/goal_protocol.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::calibration {

namespace ids = proxfusion_msgs::msg;
using Server =
    GoalServer<ids::CalibrationGoal, ids::CalibrationFeedback, ids::CalibrationResult, ids::CalibrationCancel>;

namespace {

bool finite(const geometry_msgs::msg::Point& p) {
  return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z());
}

uint8_t to_msg(UpdateType type) { return static_cast<uint8_t>(type); }

std::string state_folder(const pb::CalibrationConfig& config) {
  if (const char* env = std::getenv("PROXFUSION_STATE_DIR"); env && *env) return env;
  return config.state_dir();
}

}  // namespace

struct CalibrationService::Impl {
  ServiceContext& context;
  pb::CalibrationConfig config;
  DurableStore store;
  std::vector<CentroidPair> pairs;
  uint32_t revision = 0;
  bool have_raw = false;
  Isometry3 X_BaseCamera_raw = Isometry3::Identity();
  StampNs raw_stamp = 0;
  std::string camera_frame = "camera_color_optical_frame";
  Correction correction;

  Publisher<geometry_msgs::msg::TransformStamped> corrected_pub;
  Publisher<ids::CalibrationStatus> status_pub;
  Subscription raw_sub;
  std::unique_ptr<Server> server;

  Impl(ServiceContext& ctx, const pb::CalibrationConfig& cfg)
      : context(ctx), config(cfg), store(state_folder(cfg) + "/calibration.state.textproto") {}

  CorrectionOptions options() const {
    CorrectionOptions o;
    o.min_spread = config.correction().min_spread();
    o.collinear_tolerance = config.correction().collinear_tolerance();
    o.camera_scale_min_pairs = config.correction().camera_scale_min_pairs();
    o.camera_scale_sigma = config.correction().camera_scale_sigma();
    o.pair_sigma = config.correction().pair_sigma();
    o.max_camera_scale_change = config.correction().max_camera_scale_change();
    return o;
  }

  void restore() {
    pb::CalibrationState state;
    std::string why;
    switch (store.load(&state, &why)) {
      case DurableStore::LoadStatus::kMissing:
        PF_LOG(Info) << "no calibration state at " << store.path() << ": starting without a correction";
        return;
      case DurableStore::LoadStatus::kCorruptMovedAside:
        context.diagnostics.count("state/corrupt");
        PF_LOG(Error) << why << "; starting without a correction";
        return;
      case DurableStore::LoadStatus::kLoaded:
        break;
    }
    for (const auto& p : state.pair()) {
      pairs.push_back({p.object_id(), pb::to_eigen(p.vision_centroid_camera()), pb::to_eigen(p.touch_centroid_base())});
    }
    revision = state.revision();
    if (state.has_raw_extrinsics()) {
      X_BaseCamera_raw = pb::to_eigen(state.raw_extrinsics());
      raw_stamp = state.raw_extrinsics_stamp_ns();
      have_raw = true;
    }
    PF_LOG(Info) << "restored " << pairs.size() << " pairs (revision " << revision << ") from " << store.path();
  }

  void persist() {
    pb::CalibrationState state;
    for (const auto& p : pairs) {
      auto* out = state.add_pair();
      out->set_object_id(p.object_id);
      pb::to_proto(p.p_CameraObject, out->mutable_vision_centroid_camera());
      pb::to_proto(p.p_BaseObject, out->mutable_touch_centroid_base());
    }
    state.set_revision(revision);
    if (have_raw) {
      pb::to_proto(X_BaseCamera_raw, state.mutable_raw_extrinsics());
      state.set_raw_extrinsics_stamp_ns(raw_stamp);
    }
    try {
      store.save(state);
    } catch (const std::exception& error) {
      // The correction stays in effect in memory; the next change tries again.
      context.diagnostics.count("state/write_failed");
      PF_LOG_THROTTLED(Error, 5.0) << "cannot persist calibration: " << error.what();
    }
  }

  void recompute_and_publish() {
    correction = have_raw ? compute_correction(pairs, X_BaseCamera_raw, options()) : Correction{};
    if (correction.degenerate) context.diagnostics.count("degenerate_sets");
    const bool rigid =
        correction.type == UpdateType::kRigidTransformation || correction.type == UpdateType::kRigidAndCameraScale;
    if (rigid && correction.rms_residual > config.correction().max_rms_residual()) {
      context.diagnostics.set_health(Health::kWarn,
                                     "rigid fit residual " + std::to_string(correction.rms_residual) + " m");
    } else if (have_raw) {
      context.diagnostics.set_health(Health::kOk);
    }
    if (!have_raw) {
      context.diagnostics.set_health(Health::kWarn, "no raw extrinsics yet");
      return;
    }
    const Isometry3 corrected = correction.T * X_BaseCamera_raw;
    corrected_pub.publish(msgs::to_transform_stamped(corrected, raw_stamp, "base", camera_frame));
    ids::CalibrationStatus status;
    status.header(msgs::make_header(raw_stamp, "base"));
    status.update(to_msg(correction.type));
    status.pair_count(static_cast<uint32_t>(pairs.size()));
    status.degenerate(correction.degenerate);
    status.rms_residual(correction.rms_residual);
    status.residuals(correction.residuals);
    status.correction(msgs::to_transform(correction.T));
    status.raw_extrinsics(msgs::to_transform_stamped(X_BaseCamera_raw, raw_stamp, "base", camera_frame));
    status.corrected_extrinsics(msgs::to_transform_stamped(corrected, raw_stamp, "base", camera_frame));
    status.revision(revision);
    status.camera_xy_scale(correction.camera_xy_scale);
    status_pub.publish(status);
  }

  void on_raw(const geometry_msgs::msg::TransformStamped& raw) {
    // Unusable extrinsics are dropped; the last good ones stay in effect.
    if (!msgs::is_valid(raw.transform())) {
      context.diagnostics.count("malformed/" + config.topics().raw_extrinsics());
      PF_LOG_THROTTLED(Warn, 5.0) << "raw extrinsics with a non-finite or non-unit transform dropped";
      return;
    }
    X_BaseCamera_raw = msgs::to_eigen(raw.transform());
    raw_stamp = msgs::to_stamp(raw.header().stamp());
    if (!raw.child_frame_id().empty()) camera_frame = raw.child_frame_id();
    have_raw = true;
    ++revision;
    persist();
    recompute_and_publish();
  }

  // Why a goal cannot be applied (it is rejected and nothing changes), or empty.
  static std::string check(const ids::CalibrationGoal& goal) {
    switch (goal.command()) {
      case ids::CalibrationGoal_Constants::ADD_PAIRS:
        if (goal.pairs().empty()) return "ADD_PAIRS without pairs";
        for (const auto& p : goal.pairs()) {
          if (!finite(p.vision_centroid_camera()) || !finite(p.touch_centroid_base())) {
            return "pair '" + p.object_id() + "' is not finite";
          }
        }
        return "";
      case ids::CalibrationGoal_Constants::CLEAR:
      case ids::CalibrationGoal_Constants::RECOMPUTE:
        return "";
      default:
        return "unknown command " + std::to_string(goal.command());
    }
  }

  // Applies a checked goal (on the executor thread, like every other change of the state).
  ids::CalibrationResult apply(const ids::CalibrationGoal& goal) {
    if (goal.command() == ids::CalibrationGoal_Constants::ADD_PAIRS) {
      for (const auto& p : goal.pairs()) {
        CentroidPair pair{p.object_id(), msgs::to_eigen(p.vision_centroid_camera()),
                          msgs::to_eigen(p.touch_centroid_base())};
        bool replaced = false;
        for (auto& held : pairs) {
          if (!pair.object_id.empty() && held.object_id == pair.object_id) {
            held = pair;
            replaced = true;
          }
        }
        if (!replaced) pairs.push_back(pair);
      }
    } else if (goal.command() == ids::CalibrationGoal_Constants::CLEAR) {
      pairs.clear();
    }
    ++revision;
    persist();
    recompute_and_publish();
    ids::CalibrationResult result;
    result.header(msgs::make_header(raw_stamp, "base"));
    result.status(ids::GoalStatus_Constants::SUCCEEDED);
    result.update(to_msg(correction.type));
    result.pair_count(static_cast<uint32_t>(pairs.size()));
    result.degenerate(correction.degenerate);
    result.rms_residual(correction.rms_residual);
    result.correction(msgs::to_transform(correction.T));
    result.camera_xy_scale(correction.camera_xy_scale);
    if (correction.type == UpdateType::kRigidAndCameraScale) {
      PF_LOG(Info) << pairs.size() << " pairs: camera scale " << correction.camera_xy_scale << ", RMS residual "
                   << 1000.0 * correction.rms_residual << " mm";
    }
    result.message(!have_raw ? "pairs held; no raw extrinsics yet, so no correction is published"
                             : (correction.degenerate ? correction.message : std::string(to_string(correction.type))));
    return result;
  }
};

CalibrationService::CalibrationService(ServiceContext& context, const pb::CalibrationConfig& config)
    : impl_(std::make_unique<Impl>(context, config)) {
  Impl& s = *impl_;
  const auto& t = config.topics();
  s.corrected_pub =
      context.node.advertise<geometry_msgs::msg::TransformStamped>(t.corrected_extrinsics(), qos::kLatched);
  s.status_pub = context.node.advertise<ids::CalibrationStatus>(t.status(), qos::kLatched);
  s.restore();
  s.recompute_and_publish();
  s.raw_sub = context.node.subscribe<geometry_msgs::msg::TransformStamped>(
      t.raw_extrinsics(), qos::kLatched, [&s](const geometry_msgs::msg::TransformStamped& m) { s.on_raw(m); });
  // Calibration goals finish as soon as they arrive (inline, on the executor thread): there is
  // never one running to cancel, and a cancel is counted and ignored.
  Server::Handlers handlers;
  handlers.check = &Impl::check;
  handlers.execute = [&s](const ids::CalibrationGoal& goal, Server::Context&) { return s.apply(goal); };
  Server::Options options;
  options.on_worker_thread = false;
  s.server = std::make_unique<Server>(context.node, GoalTopics{t.goal(), t.feedback(), t.result(), t.cancel()},
                                      std::move(handlers), options);
}

CalibrationService::~CalibrationService() = default;

}  // namespace proxfusion::calibration
