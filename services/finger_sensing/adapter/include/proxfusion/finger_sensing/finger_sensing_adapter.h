#pragma once
// finger_sensing as a service: the link (sim or serial), pairing with the arm and gripper state at
// each sample's stamp, the processor, and the DDS side:
//
//   in   rt/sim/finger/counts           FingerRawCounts       state    (link: SIM)
//        rt/robot/arm/state             ArmState              state
//        rt/robot/gripper/state         GripperState          state
//        rt/finger/scan/request         ProximityScanRequest  command
//        rt/finger/calibration/request  FingerCalibrationRequest command
//   out  rt/finger/state                FingerState           state    every paired sample
//        rt/finger/proximity_points     PointCloud2           sensor   every paired sample, when subscribed
//        rt/finger/scan/reply           ProximityScanReply    latched_large
//        rt/finger/calibration/reply    FingerCalibrationReply command
//
// Bad input is dropped and counted (never thrown): "malformed/<topic>", "unpaired/<reason>",
// "out_of_order/samples|states", the link's own counters ("sim/...", "serial/...").
#include <memory>
#include <string>

#include "finger_sensing.pb.h"
#include "proxfusion/finger_sensing/base_measurement.h"
#include "proxfusion/finger_sensing/finger_processor.h"
#include "proxfusion/finger_sensing/link.h"
#include "proxfusion/finger_sensing/pairing.h"
#include "proxfusion/finger_sensing/scan.h"
#include "proxfusion/transport/node.h"

namespace proxfusion {
struct ServiceContext;
}

namespace proxfusion::finger_sensing {

class FingerSensingAdapter {
 public:
  /// `calibration_state_path`: where measured base values are persisted (empty: not persisted).
  /// Throws std::invalid_argument for serial settings the link cannot use.
  FingerSensingAdapter(Node& node, const pb::FingerSensingConfig& config, const FingerCalibration& calibration,
                       std::string calibration_state_path = {});
  ~FingerSensingAdapter();
  FingerSensingAdapter(const FingerSensingAdapter&) = delete;
  FingerSensingAdapter& operator=(const FingerSensingAdapter&) = delete;

  /// A frame from the link (on the executor thread).
  void on_raw_sample(const RawSample& sample);

  const FingerProcessor& processor() const { return processor_; }
  const PairingStats& pairing_stats() const { return pairer_.stats(); }
  const CountLink& link() const { return *link_; }

 private:
  void on_arm(const proxfusion_msgs::msg::ArmState& msg);
  void on_gripper(const proxfusion_msgs::msg::GripperState& msg);
  void on_paired(const PairedSample& sample);
  void on_scan_request(const proxfusion_msgs::msg::ProximityScanRequest& request);
  void on_calibration_request(const proxfusion_msgs::msg::FingerCalibrationRequest& request);
  void finish_base_measurement(const BaseResult& result);
  void reply_calibration(const std::string& request_id, bool ok, const std::string& message,
                         const std::array<double, kSensors>& spread = {});
  void sync_pairing_counters();

  Node& node_;
  pb::FingerSensingConfig config_;
  std::string calibration_state_path_;
  StatePairer pairer_;
  FingerProcessor processor_;
  ScanAccumulator scan_;
  BaseMeasurement base_;
  std::string base_request_id_;
  uint64_t base_generation_ = 0;  // tells a stale timeout from the current measurement's
  Executor::TimerId base_timer_ = 0;
  PairingStats synced_;
  FingerReading reading_;
  std::vector<ProximityPoint> points_;
  StampNs last_stamp_ = 0;

  Publisher<proxfusion_msgs::msg::FingerState> state_pub_;
  Publisher<sensor_msgs::msg::PointCloud2> points_pub_;
  Publisher<proxfusion_msgs::msg::ProximityScanReply> scan_reply_pub_;
  Publisher<proxfusion_msgs::msg::FingerCalibrationReply> calibration_reply_pub_;
  Subscription arm_sub_, gripper_sub_, scan_sub_, calibration_sub_;
  std::unique_ptr<CountLink> link_;  // last: it may deliver as soon as it exists
};

/// The service from its config: resolves paths against the config's folder, loads the
/// calibration (the persisted state file when it exists, else calibration_file), checks the
/// settings that the schema cannot (throws ConfigError naming the field).
std::shared_ptr<FingerSensingAdapter> make_finger_sensing(ServiceContext& context,
                                                          const pb::FingerSensingConfig& config);

}  // namespace proxfusion::finger_sensing
