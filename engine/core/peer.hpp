// The peer link between cooperating devices (docs/architecture.md "The peer link"): what one
// device's engine tells the others. The engine returns the messages to send in
// its output (engine/core/output.hpp) and takes a peer's through PeerReceiver;
// it never calls a transport itself. The evaluator links engines in process
// (tools/eval/eval_peer_bus.hpp); the daemon's UDP multicast link will do the
// same. Plain data here: transports own framing, authentication and timeouts.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <variant>

#include "hal/address.hpp"
#include "hal/time.hpp"

namespace seampos::engine {

inline constexpr std::uint16_t kPeerMessageVersion = 1;

// A peer's own GNSS fix: where it was (WGS84, frame-independent, so peers with
// different local frames agree) and how sure it was. Peers are metres to tens
// of metres apart, so its local-level ENU covariance holds in the receiver's frame.
struct PeerGnssFix {
    hal::UtcTime t_utc;        // the fix's epoch time
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double h_m = 0.0;          // above the WGS84 ellipsoid
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Zero();
};

// One beacon a peer heard while it had a GNSS fix: a pseudorange for every
// engine locating that AP (thesis §4.4 multi-device: peers' reference positions).
// The position is the peer's fix interpolated to the receive time, in WGS84.
struct PeerApObservation {
    hal::MacAddress bssid{};
    hal::UtcTime t_rx_utc;            // receive time in UTC
    double t_rx_sigma_ns = 0.0;
    hal::ApTsfTime t_tx_ap;           // transmit time in the AP clock
    double tx_sigma_ns = 0.0;
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double h_m = 0.0;                 // above the WGS84 ellipsoid
    Eigen::Matrix3d cov_enu_m2 = Eigen::Matrix3d::Zero();
    hal::UtcTime reference_utc;       // the fix epoch this observation belongs to
    Eigen::Vector3d offset_enu_m = Eigen::Vector3d::Zero();  // receive position − fix position
};

// One message on the link. Later kinds (time offsets, ranges, AP map entries)
// join the variant; a receiver ignores kinds it does not know.
struct PeerMessage {
    std::uint16_t version = kPeerMessageVersion;
    std::string sender;          // the sending device's id
    std::uint64_t sequence = 0;  // per sender, from 1, strictly increasing (replay guard)
    std::variant<PeerGnssFix, PeerApObservation> body;
};

// The receiving end: the link delivers every other device's messages here.
class PeerReceiver {
public:
    virtual ~PeerReceiver() = default;
    virtual void on_peer_message(const PeerMessage& message) = 0;
};

}  // namespace seampos::engine
