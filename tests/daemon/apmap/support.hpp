// Shared by the AP map tests: entries whose every field follows from one number
// (so a reader can tell an intact entry from a torn one), temp folders.
#pragma once

#include "support/temp_dir.hpp"

#include <filesystem>
#include <random>
#include <string>

#include "daemon/apmap/ap_map.hpp"

namespace seampos::test {

// The AP with index `ap` as written at `revision`: every field depends on both.
inline daemon::ApMapEntry make_entry(std::uint32_t ap, std::uint64_t revision) {
    daemon::ApMapEntry e;
    e.bssid = {0x02, 0x5e, 0x00, 0x00, static_cast<std::uint8_t>(ap >> 8), static_cast<std::uint8_t>(ap)};
    e.ssid = "ap-" + std::to_string(ap) + "-r" + std::to_string(revision);
    const double r = static_cast<double>(revision);
    daemon::ApPosition p;
    p.east_m = 10.0 * ap + r * 0.125;
    p.north_m = -3.5 * ap - r / 7.0;
    p.up_m = 1.0 / (1.0 + r);
    p.lat_deg = 48.0 + r * 1e-9;
    p.lon_deg = 11.0 - ap * 1e-7;
    p.h_m = 520.25 + r * 1e-3;
    p.cov_enu_m2 = {{{4.0 + r, 0.5, -0.25}, {0.5, 9.0 + ap, 0.125}, {-0.25, 0.125, 16.0}}};
    e.position = p;
    if ((ap + revision) % 3 != 0) {  // some entries have no clock: exercises the NULL columns
        daemon::ApClock c;
        c.ref_utc_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(revision) * 1'000'000'007;
        c.offset_ns = -1'234'567'890'123'456'789 + static_cast<std::int64_t>(revision);
        c.offset_frac_ns = 0.3125;
        c.drift_ppb = 3000.0 * ap - r * 1e-3;
        c.cov_ns_ppb = {{{25.0 + r, -0.75}, {-0.75, 0.01}}};
        c.includes_propagation = (revision % 2) == 0;
        e.clock = c;
    }
    e.hdop = 1.0 + 0.01 * static_cast<double>(revision % 100);
    e.reference_count = static_cast<std::uint32_t>(revision % 17 + 3);
    e.outlier_count = static_cast<std::uint32_t>(revision % 5);
    e.updated_utc_ns = 1'700'000'000'000'000'000 + static_cast<std::int64_t>(revision);
    e.revision = revision;
    e.devices = {"phone-a"};
    if (revision % 2) e.devices.push_back("phone-b");
    return e;
}

using ApMapTempDir = TempDir;

}  // namespace seampos::test
