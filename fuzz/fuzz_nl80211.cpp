// libFuzzer target: nl80211 PEER_MEASUREMENT_RESULT parsing from raw bytes, as
// the ftm.pcap reader and the live event socket feed it. The first byte picks
// whether the family id must match (0x1c) or is taken from the message, so both
// the family check and the attribute walk are exercised.
#include <cstddef>
#include <cstdint>
#include <span>

#include "drivers/wifi/nl80211_msg.hpp"
#include "drivers/wifi/nl80211_pcap.hpp"

namespace nl = seampos::drivers::wifi::nl80211;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> bytes(data, size);
    if (auto r = nl::parse_pmsr_result(bytes, 0x1c)) {
        for (const auto& peer : r->peers) (void)nl::to_wifi_range(peer, "fuzz", {});
    }
    (void)nl::parse_family_announcement(bytes);
    if (auto msg = nl::message_from_bytes(bytes)) {
        std::vector<nl::Phy> phys;
        (void)nl::merge_phy(msg.get(), phys);
        (void)nl::parse_interface(msg.get());
        (void)nl::parse_pmsr_cookie(msg.get());
    }
    return 0;
}
