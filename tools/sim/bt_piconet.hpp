// One piconet's Bluetooth traffic over a scenario: ACL links that come and go
// with the link budget, POLL/NULL ranging by the current master, SMSR role
// rotation (thesis §5.4.1.2) and the host's periodic clock and RSSI reads.
// Works against an abstract environment so it is testable without a World.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "tools/sim/bt_hci.hpp"
#include "tools/sim/bt_spec.hpp"
#include "tools/sim/error_model.hpp"

namespace seampos::sim::bt {

// What the piconet needs to know about the world (World implements it via bt_sim.cpp).
class BtEnvironment {
public:
    virtual ~BtEnvironment() = default;
    virtual std::int64_t duration_ns() const = 0;
    virtual Eigen::Vector3d position_m(std::size_t device, std::int64_t t_ns) const = 0;
    virtual double path_loss_db(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m,
                                double freq_mhz) const = 0;
    virtual int walls_between(const Eigen::Vector3d& a_m, const Eigen::Vector3d& b_m) const = 0;
    virtual std::int64_t utc_ns(std::int64_t t_ns) const = 0;
};

struct PiconetMember {
    std::size_t device = 0;  // scenario device index (names the random streams)
    BdAddr addr;
};

struct PiconetConfig {
    std::vector<PiconetMember> members;  // [0] is the indoor phone / initial master
    BtSpec spec;
    ErrorModel model = ErrorModel::Thesis;
    std::uint64_t seed = 1;
    double ref_loss_1m_db = 40.2;  // for RSSI-only ranges: free-space loss at 1 m, 2441 MHz
};

// One H4 packet in a member's controller log, at a true time.
struct TimedPacket {
    std::int64_t t_ns = 0;  // true time since scenario start
    Bytes h4;
};

// Ground truth of one ranging report, for tests and the docs' statistics.
struct RangeTruth {
    std::size_t reporter = 0;  // member indices
    std::size_t peer = 0;
    std::int64_t t_ns = 0;
    double true_range_m = 0.0;
    double measured_range_m = 0.0;
    double sigma_m = 0.0;
    int walls = 0;
};

struct PiconetTrace {
    std::vector<std::vector<TimedPacket>> packets;  // per member, in time order
    std::vector<RangeTruth> ranges;
    std::uint64_t role_changes = 0;  // links switched (each gives two Role Change events)
    std::uint64_t disconnections = 0;
};

PiconetTrace simulate_piconet(const PiconetConfig& config, const BtEnvironment& env);

// The native Bluetooth clock (CLKN) of a device: 28 bits of 312.5 us ticks from a
// per-device random offset, running at a per-device rate error (+-20 ppm).
std::uint32_t native_clock(std::uint64_t seed, std::size_t device, std::int64_t t_ns);

}  // namespace seampos::sim::bt
