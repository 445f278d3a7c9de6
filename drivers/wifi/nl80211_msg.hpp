// nl80211 messages as pure functions on libnl `nl_msg` buffers: the requests the
// monitor source and the FTM ranging send (wiphy/interface dumps, monitor
// interface create/delete, channel set, peer-measurement start) and the parsers
// for what the kernel sends back (phy and interface descriptions, peer
// measurement results). No sockets here (see nl80211_socket.hpp), so every
// message is tested as a byte round trip and fuzzed.
//
// Attribute numbers and nesting come from the system's <linux/nl80211.h>
// (linux-libc-dev); the result layout follows net/wireless/pmsr.c
// (nl80211_pmsr_send_result / nl80211_pmsr_send_ftm_res). docs/nl80211.md has
// the exact trees.
#pragma once

#include <linux/genetlink.h>
#include <linux/nl80211.h>
#include <netlink/msg.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "hal/time.hpp"
#include "hal/units.hpp"
#include "hal/wifi.hpp"

namespace seampos::drivers::wifi::nl80211 {

struct NlMsgDeleter {
    void operator()(nl_msg* m) const;
};
using NlMsg = std::unique_ptr<nl_msg, NlMsgDeleter>;

// The payload bytes of a message (nlmsghdr included), e.g. for a recording.
std::span<const std::uint8_t> message_bytes(nl_msg* msg);
// A copy of raw bytes as an nl_msg; nothing when they do not hold one whole,
// consistent netlink message header (the attributes are checked by the parsers).
NlMsg message_from_bytes(std::span<const std::uint8_t> bytes);

// ---- generic-netlink framing ----
// What libnl-genl's genlmsg_put / genlmsg_valid_hdr / genlmsg_parse do, on
// libnl-3's nlmsg_* alone, so decoding needs no libnl-genl (only the sockets do).

// Appends the netlink and genl headers (no family-specific header). False when
// the message has no room left.
bool put_genl_header(nl_msg* msg, std::uint32_t port, std::uint32_t seq, int family, int flags,
                     std::uint8_t cmd, std::uint8_t version);
// The genl header of a message long enough to hold one, else nullptr.
const genlmsghdr* genl_header(nlmsghdr* nlh);
// The attributes after the genl header into tb[0..max_type]: 0, or a negative libnl error.
int parse_genl_attrs(nlmsghdr* nlh, nlattr** tb, int max_type, const nla_policy* policy);

// ---- channels ----

// A channel as nl80211 describes it (NL80211_ATTR_WIPHY_FREQ, CHANNEL_WIDTH,
// CENTER_FREQ1). center_freq1_mhz 0 means "the control frequency" (20 MHz).
struct Channel {
    int freq_mhz = 0;
    nl80211_chan_width width = NL80211_CHAN_WIDTH_20_NOHT;
    int center_freq1_mhz = 0;
};

// IEEE 802.11 channel numbering: 2.4 GHz 1-14, 5 GHz 32-177 (the 6 GHz band is
// not used by seampos). Nothing for a number outside those.
std::optional<int> channel_to_freq_mhz(int channel);
std::optional<int> freq_to_channel(int freq_mhz);

// ---- phys and interfaces ----

struct Phy {
    std::uint32_t index = 0;
    std::string name;                 // "phy0"
    std::vector<int> freqs_mhz;       // enabled (not disabled) channels of all bands
    bool supports_monitor = false;    // NL80211_IFTYPE_MONITOR in SUPPORTED_IFTYPES
    bool ftm_initiator = false;       // NL80211_ATTR_PEER_MEASUREMENTS capability with FTM
};

struct Interface {
    std::uint32_t ifindex = 0;
    std::string name;
    std::uint32_t phy = 0;
    std::uint32_t iftype = 0;         // enum nl80211_iftype
    std::optional<std::uint64_t> wdev;
    std::optional<hal::MacAddress> mac;
    std::optional<int> freq_mhz;      // the channel it is on, when the kernel says
};

// Which frames a monitor interface passes (enum nl80211_mntr_flags).
struct MonitorFlags {
    bool fcs_fail = false;
    bool plcp_fail = false;
    bool control = false;
    bool other_bss = true;  // beacons of every AP, not only "our" BSS
    bool active = false;    // ACK unicast frames (the monitor is otherwise passive)
};

NlMsg build_get_wiphy_dump(int family);
NlMsg build_get_interface_dump(int family);
NlMsg build_new_monitor_interface(int family, std::uint32_t phy, const std::string& name,
                                  const MonitorFlags& flags);
NlMsg build_del_interface(int family, std::uint32_t ifindex);
// NL80211_CMD_SET_WIPHY addressed by interface, as `iw dev X set freq` sends it
// (a monitor interface's channel).
NlMsg build_set_channel(int family, std::uint32_t ifindex, const Channel& channel);

// One NEW_WIPHY message of a (split) dump. Split dumps send a phy in several
// messages; merge_phy folds each into the list by index. False when the message
// is not a wiphy description.
bool merge_phy(nl_msg* msg, std::vector<Phy>& phys);
// One NEW_INTERFACE message (dump entry or the reply to NEW_INTERFACE).
std::optional<Interface> parse_interface(nl_msg* msg);

// ---- Fine Timing Measurement (peer measurement, NL80211_PMSR_TYPE_FTM) ----

struct FtmParams {
    bool asap = true;
    std::optional<nl80211_preamble> preamble;   // kernel default when absent
    std::uint8_t num_bursts_exp = 0;            // 2^0 = one burst
    std::uint16_t burst_period_100ms = 0;
    std::uint8_t burst_duration = 15;           // 15 = no preference
    std::uint8_t ftms_per_burst = 0;            // 0 = no preference
    std::uint8_t num_ftmr_retries = 3;
    bool request_lci = false;
    bool request_civicloc = false;
};

struct FtmPeer {
    hal::MacAddress addr{};
    Channel channel;
    FtmParams ftm;
    bool get_ap_tsf = false;
};

struct FtmRequest {
    std::uint32_t ifindex = 0;
    std::vector<FtmPeer> peers;
    std::optional<std::uint32_t> timeout_ms;  // NL80211_ATTR_TIMEOUT
};

NlMsg build_pmsr_start(int family, const FtmRequest& request);

// NL80211_PMSR_FTM_RESP_ATTR_*: what the driver reported (absent = not given).
struct FtmResult {
    std::optional<std::uint32_t> fail_reason;        // nl80211_peer_measurement_ftm_failure_reasons
    std::optional<std::uint32_t> burst_index;
    std::optional<std::uint32_t> num_ftmr_attempts;
    std::optional<std::uint32_t> num_ftmr_successes;
    std::optional<std::uint32_t> busy_retry_time_s;
    std::optional<std::uint8_t> num_bursts_exp;
    std::optional<std::uint8_t> burst_duration;
    std::optional<std::uint8_t> ftms_per_burst;
    std::optional<std::int32_t> rssi_avg_half_dbm;
    std::optional<std::int32_t> rssi_spread_half_dbm;
    std::optional<std::int64_t> rtt_avg_ps;
    std::optional<std::uint64_t> rtt_variance_ps2;
    std::optional<std::uint64_t> rtt_spread_ps;
    std::optional<std::int64_t> dist_avg_mm;
    std::optional<std::uint64_t> dist_variance_mm2;
    std::optional<std::uint64_t> dist_spread_mm;
};

struct PmsrPeerResult {
    hal::MacAddress addr{};
    std::uint32_t status = NL80211_PMSR_STATUS_SUCCESS;  // nl80211_peer_measurement_status
    std::optional<std::uint64_t> host_time_boottime_ns;   // CLOCK_BOOTTIME, "not accurate to more than 20 ms"
    std::optional<std::uint64_t> ap_tsf_us;
    bool final = true;
    std::optional<FtmResult> ftm;
};

// One NL80211_CMD_PEER_MEASUREMENT_RESULT message (the kernel sends one per peer result).
struct PmsrResult {
    std::optional<std::uint32_t> wiphy;
    std::optional<std::uint64_t> wdev;
    std::optional<std::uint64_t> cookie;
    std::vector<PmsrPeerResult> peers;
};

// A result message exactly as the kernel builds it (x86: no 64-bit pad attributes),
// for tests, the simulator and recordings made from other tools' data.
NlMsg build_pmsr_result(int family, const PmsrResult& result);

// Parses a PEER_MEASUREMENT_RESULT. `family` is the nl80211 id the message must
// carry. Nothing for another family or command, a missing or malformed
// PEER_MEASUREMENTS tree, or a peer without an address.
std::optional<PmsrResult> parse_pmsr_result(nl_msg* msg, int family);
// The same from raw bytes (the fuzz target and the ftm.pcap reader).
std::optional<PmsrResult> parse_pmsr_result(std::span<const std::uint8_t> bytes, int family);

// The cookie the kernel answers PEER_MEASUREMENT_START with.
std::optional<std::uint64_t> parse_pmsr_cookie(nl_msg* msg);

using hal::kSpeedOfLightMps;  // hal/units.hpp: the one definition

// A successful FTM peer result as a range: distance_mm when the driver gives it,
// else RTT·c/2 (iwlwifi reports RTT only). Variance from dist_variance (mm²) or
// rtt_variance (ps², scaled by (c/2)²); with neither, (spread/2)² when a spread is
// given, else NaN (unknown). Nothing for a failed/refused/timed-out peer or one
// with neither distance nor RTT.
std::optional<hal::WifiRange> to_wifi_range(const PmsrPeerResult& peer, const std::string& device,
                                            hal::MonoTime t_rx);

}  // namespace seampos::drivers::wifi::nl80211
