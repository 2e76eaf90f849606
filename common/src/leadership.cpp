#include "proxfusion/transport/leadership.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <iterator>

#include "proxfusion/common/log.h"
#include "proxfusion/msgs/convert.h"
#include "proxfusion/topics.h"
#include "proxfusion/transport/goal_protocol.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion {

namespace leadership_role = proxfusion_msgs::msg::LeadershipAnnouncement_Constants;

std::string replica_name() {
  char host[HOST_NAME_MAX + 1] = {};
  if (gethostname(host, sizeof(host) - 1) != 0 || host[0] == '\0') std::snprintf(host, sizeof(host), "unknown-host");
  // Host name and pid alone are not unique: containers that share a network namespace (compose's
  // network_mode "service:dds") share its host name too, and each service is pid 1 in its own pid
  // namespace. Two replicas named alike would each take the other's announcements for its own.
  return std::string(host) + "/" + std::to_string(getpid()) + "-" + random_session_id().substr(0, 8);
}

// ------------------------------------------------------------------------------ LeaderElection

LeaderElection::LeaderElection(std::string self, int64_t rank, StampNs started, ElectionOptions options)
    : self_(std::move(self)), rank_(rank), started_(started), options_(options) {}

void LeaderElection::heard(const std::string& replica, int64_t rank, bool active, bool leaving, StampNs now,
                           double lease_s) {
  if (replica == self_) return;  // a reader hears its own participant's writer too
  Peer& peer = peers_[replica];
  peer.rank = rank;
  peer.active = active && !leaving;
  peer.leaving = leaving;
  peer.heard = now;
  peer.lease = from_seconds(lease_s > 0 ? lease_s : options_.lease_s);
}

void LeaderElection::refresh(StampNs now) {
  for (auto it = peers_.begin(); it != peers_.end();) {
    const Peer& peer = it->second;
    const bool gone = peer.leaving || now - peer.heard > peer.lease;  // the lease the peer announced
    it = gone ? peers_.erase(it) : std::next(it);                     // gone; heard again, it comes back as a new peer
  }
  // Rank order: rank, then name (the same list on every replica that hears the same announcements).
  std::vector<std::pair<int64_t, std::string>> ranked{{rank_, self_}};
  for (const auto& [name, peer] : peers_) ranked.emplace_back(peer.rank, name);
  std::sort(ranked.begin(), ranked.end());
  members_.clear();
  for (size_t i = 0; i < ranked.size(); ++i) {
    members_.push_back(ranked[i].second);
    if (ranked[i].second == self_) slot_ = i;
  }
  alive_peers_ = peers_.size();
}

LeaderElection::Decision LeaderElection::decide(StampNs now) {
  refresh(now);
  // The first alive active peer in rank order (its slot, members_.size() when none).
  size_t first_active = members_.size();
  for (size_t i = 0; i < members_.size() && first_active == members_.size(); ++i) {
    if (i != slot_ && peers_.at(members_[i]).active) first_active = i;
  }
  const bool an_active_peer = first_active < members_.size();

  if (role_ == Role::kActive) {
    if (an_active_peer && first_active < slot_) {
      role_ = Role::kStandby;
      leader_ = members_[first_active];
      return Decision::kStepDown;
    }
    leader_ = self_;
    return Decision::kStayActive;
  }
  if (an_active_peer) {
    leader_ = members_[first_active];
    predecessor_ = leader_;
    return Decision::kStayStandby;
  }
  const bool waited = now - started_ >= from_seconds(options_.claim_after_s);
  if (waited && slot_ == 0) {  // no alive replica ranks before this one
    role_ = Role::kActive;
    leader_ = self_;
    return Decision::kBecomeActive;
  }
  leader_.clear();
  return Decision::kStayStandby;
}

// ---------------------------------------------------------------------------------- Leadership

struct Leadership::Impl {
  Node& node;
  Options options;
  LeaderElection election;
  Publisher<proxfusion_msgs::msg::LeadershipAnnouncement> publisher;
  Subscription subscription;
  Executor::TimerId timer = 0;
  ChangeHandler on_change;
  std::atomic<bool> active{false};
  bool left = false;
  StampNs last_tick_end = 0;

  Impl(Node& n, Options o)
      : node(n),
        options(std::move(o)),
        election(options.replica, options.rank != 0 ? options.rank : wall_now_ns(), steady_now_ns(), options.election) {
  }

  void announce(uint8_t role) {
    proxfusion_msgs::msg::LeadershipAnnouncement message;
    message.header(msgs::make_header(wall_now_ns(), ""));
    message.group(options.group);
    message.replica(options.replica);
    message.rank(election.rank());
    message.role(role);
    message.leader(election.leader());
    message.lease(options.election.lease_s);
    publisher.publish(message);
  }

  void on_announcement(const proxfusion_msgs::msg::LeadershipAnnouncement& message) {
    if (message.group() != options.group) return;  // another service's election
    // An announcement that cannot take part in the rule is dropped and counted (the sender stays
    // unknown to this replica): no replica name, a lease that is not a positive number, a rank
    // that is not a start time (<= 0 would win every election), an unknown role, or a role of
    // the other mode (a MEMBER in an election would be a standby that never claims).
    const uint8_t role = message.role();
    const bool role_fits = options.elect ? role == leadership_role::STANDBY || role == leadership_role::ACTIVE ||
                                               role == leadership_role::LEAVING
                                         : role == leadership_role::MEMBER || role == leadership_role::LEAVING;
    if (message.replica().empty() || !std::isfinite(message.lease()) || message.lease() <= 0 || message.rank() <= 0 ||
        !role_fits) {
      node.diagnostics().count(std::string("malformed/") + topics::kLeadership);
      return;
    }
    election.heard(message.replica(), message.rank(), role == leadership_role::ACTIVE, role == leadership_role::LEAVING,
                   steady_now_ns(), message.lease());
  }

  void tick() {
    if (left) return;
    const StampNs now = steady_now_ns();
    const StampNs gap = last_tick_end > 0 ? now - last_tick_end : 0;
    if (options.elect && active && gap > from_seconds(options.election.lease_s)) {
      // This replica was silent longer than its lease (stopped, paused, starved): the others
      // took it for gone, and a standby may have taken over from the persisted state. Acting on
      // would overwrite what that one saved, so it stops acting, whatever rank it has.
      active = false;
      election.resign();
      node.diagnostics().count("leadership/stepped_down");
      PF_LOG(Error) << options.group << ": " << options.replica << " was silent for " << to_seconds(gap) << " s (lease "
                    << options.election.lease_s << " s); it stops acting";
      if (on_change) on_change(false);
      return;
    }
    struct TickEnd {
      StampNs& at;
      ~TickEnd() { at = steady_now_ns(); }  // after a start the tick ran (its time is not a silence)
    } tick_end{last_tick_end};
    if (!options.elect) {
      election.refresh(steady_now_ns());  // membership only: members() and slot(), no role
      announce(leadership_role::MEMBER);
      return;
    }
    const LeaderElection::Decision decision = election.decide(steady_now_ns());
    announce(election.active() ? leadership_role::ACTIVE : leadership_role::STANDBY);
    switch (decision) {
      case LeaderElection::Decision::kBecomeActive:
        active = true;
        node.diagnostics().count("leadership/became_active");
        PF_LOG(Info) << options.group << ": " << options.replica << " is now the active replica ("
                     << election.alive_peers() << " other replica(s) alive)";
        if (on_change) on_change(true);
        break;
      case LeaderElection::Decision::kStepDown:
        active = false;
        node.diagnostics().count("leadership/stepped_down");
        PF_LOG(Warn) << options.group << ": " << election.leader() << " is active and ranks first; " << options.replica
                     << " steps down";
        if (on_change) on_change(false);
        break;
      case LeaderElection::Decision::kStayActive:
      case LeaderElection::Decision::kStayStandby:
        break;
    }
  }
};

Leadership::Leadership(Node& node, Options options) : impl_(std::make_unique<Impl>(node, std::move(options))) {
  Impl& s = *impl_;
  s.publisher = node.advertise<proxfusion_msgs::msg::LeadershipAnnouncement>(topics::kLeadership, qos::kSensor);
  s.subscription = node.subscribe<proxfusion_msgs::msg::LeadershipAnnouncement>(
      topics::kLeadership, qos::kSensor,
      [&s](const proxfusion_msgs::msg::LeadershipAnnouncement& message) { s.on_announcement(message); },
      SubscribeOptions{64});
  s.timer = node.executor().every(std::chrono::nanoseconds(from_seconds(s.options.election.announce_period_s)),
                                  [&s] { s.tick(); });
}

Leadership::~Leadership() {
  impl_->node.executor().cancel(impl_->timer);
  if (!impl_->left) leave();
}

void Leadership::on_change(ChangeHandler handler) { impl_->on_change = std::move(handler); }

void Leadership::leave() {
  impl_->left = true;
  impl_->active = false;
  // Best effort, like every announcement: three times, so that one lost sample does not make the
  // standby wait out the lease.
  for (int i = 0; i < 3; ++i) impl_->announce(leadership_role::LEAVING);
}

bool Leadership::active() const { return impl_->active; }
std::string Leadership::leader() const { return impl_->election.leader(); }
const LeaderElection& Leadership::election() const { return impl_->election; }

}  // namespace proxfusion
