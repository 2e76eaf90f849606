#pragma once
// Active/standby replicas of a stateful service (calibration, exploration, coordinator): of the
// replicas of one group that are alive, exactly one is active; the others wait, ready to take
// over. No DDS type here: LeaderElection is the rule alone (fed with what was heard, asked what
// to do); Leadership runs it over a Node.
//
// The rule (every replica applies it to the same announcements, so they agree):
//  - a replica is alive while its announcements keep coming: none for `lease_s` and it is gone;
//    one that announces LEAVING (a clean stop) is gone at once;
//  - an alive ACTIVE replica stays active; when two are active (a split brain: two replicas that
//    had not heard each other yet), the one with the lower rank (started first) stays and the
//    other steps down;
//  - when no alive replica is active, the alive standby with the lowest rank (rank, then replica
//    name) becomes active, but only once it has run `claim_after_s`: long enough to have heard an
//    active replica that discovery had not yet shown it.
// A restarted replica is the youngest, so it rejoins as a standby and never preempts the one that
// took over. Ownership (DDS EXCLUSIVE) would pick the writer, not tell a replica whether to act;
// the election keeps the services' topics SHARED, so every outside subscriber still matches.
//
//   Leadership leadership(node, {"calibration/default", replica_name(), options});
//   leadership.on_change([&](bool active) { ... });   // on the executor thread
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "proxfusion/common/time.h"
#include "proxfusion/transport/node.h"

namespace proxfusion {

struct ElectionOptions {
  double lease_s = 1.0;            ///< without an announcement for this long, a replica is gone
  double claim_after_s = 4.0;      ///< a new replica waits this long before it may become active
  double announce_period_s = 0.1;  ///< how often each replica announces itself
};

/// "<hostname>/<pid>-<8 random hex digits>": unique per process, also among containers that share
/// a host name and pid numbers.
std::string replica_name();

class LeaderElection {
 public:
  enum class Role { kStandby, kActive };
  /// What the replica must do after decide().
  enum class Decision {
    kStayStandby,
    kBecomeActive,
    kStayActive,
    kStepDown,  ///< another active replica ranks first: this one must stop acting
  };

  /// `rank`: lower wins (the replica's start time, ns since the epoch); `started` on the clock
  /// decide() is given.
  LeaderElection(std::string self, int64_t rank, StampNs started, ElectionOptions options);

  /// An announcement from another replica of the group (its own are ignored), heard at `now`;
  /// `lease_s` is the lease it announced (<= 0: this replica's own).
  void heard(const std::string& replica, int64_t rank, bool active, bool leaving, StampNs now, double lease_s = 0);
  /// Forgets the peers that are gone at `now` and orders the rest: members(), slot(),
  /// alive_peers() (what a group without an election needs; decide() does it first).
  void refresh(StampNs now);
  /// Applies the rule at `now` and updates this replica's role.
  Decision decide(StampNs now);
  /// Stops being active without a decision (this replica cannot trust that it still is).
  void resign() { role_ = Role::kStandby; }

  Role role() const { return role_; }
  bool active() const { return role_ == Role::kActive; }
  /// The replica taken for the active one at the last decide(): this one, an alive peer, or "".
  const std::string& leader() const { return leader_; }
  /// The last peer this replica heard as active while it was a standby ("" when it never heard
  /// one). Once this replica is active, a non-empty predecessor means it took over that peer's
  /// work; an empty one means no active replica was heard before it claimed (the group's first,
  /// or one that came back after the others had gone).
  const std::string& predecessor() const { return predecessor_; }
  /// Alive peers at the last refresh() (not this replica).
  size_t alive_peers() const { return alive_peers_; }
  /// This replica and the alive peers at the last refresh(), in rank order.
  const std::vector<std::string>& members() const { return members_; }
  /// This replica's place in members().
  size_t slot() const { return slot_; }
  const std::string& self() const { return self_; }
  int64_t rank() const { return rank_; }

 private:
  struct Peer {
    int64_t rank = 0;
    bool active = false;
    bool leaving = false;
    StampNs heard = 0;
    StampNs lease = 0;
  };

  std::string self_;
  int64_t rank_;
  StampNs started_;
  ElectionOptions options_;
  Role role_ = Role::kStandby;
  std::string leader_;
  std::string predecessor_;
  size_t alive_peers_ = 0;
  std::vector<std::string> members_;
  size_t slot_ = 0;
  std::map<std::string, Peer> peers_;
};

/// LeaderElection over a Node: announces this replica on topics::kLeadership every announce
/// period, hears the group's other replicas, and decides on every announcement period (on the
/// node's executor thread). An active replica whose executor was silent for longer than its lease
/// (stopped, paused, starved: the others took it for gone) steps down on its next tick, so that it
/// never acts on over a successor. Counters: leadership/became_active, leadership/stepped_down,
/// malformed/<topic> (announcements without a replica name, with a lease that is not positive, a
/// rank <= 0, or a role unknown or of the other mode: dropped; another group's are ignored).
class Leadership {
 public:
  struct Options {
    std::string group;    ///< "<service>/<instance>"
    std::string replica;  ///< replica_name() unless a test names it
    ElectionOptions election;
    int64_t rank = 0;  ///< 0: now, ns since the epoch
    /// False: no election, only the group's membership (SHARED_STREAM): every replica announces
    /// MEMBER and none ever becomes active; members() and slot() say who shares the stream.
    bool elect = true;
  };
  /// Called with true when this replica becomes active, false when it must step down.
  using ChangeHandler = std::function<void(bool active)>;

  Leadership(Node& node, Options options);
  ~Leadership();
  Leadership(const Leadership&) = delete;
  Leadership& operator=(const Leadership&) = delete;

  void on_change(ChangeHandler handler);
  /// Announces LEAVING now (a clean stop): a standby takes over without waiting out the lease.
  void leave();

  bool active() const;
  /// Executor thread only, like election().
  std::string leader() const;
  const LeaderElection& election() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proxfusion
