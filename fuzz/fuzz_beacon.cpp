// A whole monitor frame (radiotap + MPDU): decode_monitor_frame never crashes,
// counts every frame exactly once, and a decoded beacon agrees with the beacon
// decoder's invariants. The input is also fed to the beacon decoder as a bare
// MPDU, so the element walk is reached without a matching FCS.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "drivers/wifi/beacon.hpp"
#include "drivers/wifi/monitor_frame.hpp"
#include "drivers/wifi/radiotap.hpp"

using namespace seampos::drivers::wifi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> in(data, size);
    FrameCounters c;
    const auto beacon = decode_monitor_frame(in, {}, "fuzz", c);
    const std::uint64_t outcomes = c.beacons + c.not_beacon + c.bad_radiotap + c.truncated + c.bad_fcs;
    if (c.frames != 1 || outcomes != 1 || beacon.has_value() != (c.beacons == 1)) std::abort();
    // The MPDU alone (as if radiotap had said "no FCS"): the beacon decoder by itself.
    const BeaconResult b = decode_beacon(in);
    if (b.ok()) {
        if (b.beacon.t_tx_ap.has_value() != (b.beacon.tx_time_ie == TxTimeIe::Valid)) std::abort();
        if (b.beacon.ssid && b.beacon.ssid->size() > 255) std::abort();
    }
    return 0;
}
