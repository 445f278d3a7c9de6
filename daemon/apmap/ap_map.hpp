// The AP map: what seampos knows about each access point it has located or
// clock-synchronised (thesis §3.4-3.5, §4.4). Plain data with no engine
// dependency, so the store (ap_map_store.hpp), the socket encoder below and,
// later, the peer link share one type; a separate step maps engine/waploc and
// engine/sync results into it. Layouts and units: docs/ap-map.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "hal/wifi.hpp"

namespace seampos::daemon {

using Matrix3 = std::array<std::array<double, 3>, 3>;
using Matrix2 = std::array<std::array<double, 2>, 2>;

// Where the AP is: ENU in the engine's local frame and the same point in WGS84.
struct ApPosition {
    double east_m = 0.0;
    double north_m = 0.0;
    double up_m = 0.0;
    double lat_deg = 0.0;
    double lon_deg = 0.0;
    double h_m = 0.0;                 // above the WGS84 ellipsoid
    Matrix3 cov_enu_m2{};             // symmetric; the store keeps the upper triangle

    friend bool operator==(const ApPosition&, const ApPosition&) = default;
};

// The AP clock against UTC, as engine/sync defines it: offset = UTC − AP clock
// at ref_utc_ns, rate = d(offset)/dt (1 ppb = 1 ns per s).
struct ApClock {
    std::int64_t ref_utc_ns = 0;
    std::int64_t offset_ns = 0;       // whole ns
    double offset_frac_ns = 0.0;      // sub-ns remainder, in [-1, 1)
    double drift_ppb = 0.0;
    Matrix2 cov_ns_ppb{};             // [offset, drift]: ns², ns·ppb, ppb²; symmetric
    bool includes_propagation = false;  // offset also holds d/c (range unknown when synced)

    friend bool operator==(const ApClock&, const ApClock&) = default;
};

struct ApMapEntry {
    hal::MacAddress bssid{};          // the key
    std::string ssid;                 // raw bytes as broadcast (may be non-UTF-8)
    std::optional<ApPosition> position;
    std::optional<ApClock> clock;
    double hdop = 0.0;                // 0 while not located
    std::uint32_t reference_count = 0;  // reference positions used in the last solve
    std::uint32_t outlier_count = 0;    // pseudoranges the robust loss rejected
    std::int64_t updated_utc_ns = 0;
    std::uint64_t revision = 0;       // assigned by the store on commit (store-wide, increasing)
    std::vector<std::string> devices;  // device ids whose measurements contributed, sorted

    friend bool operator==(const ApMapEntry&, const ApMapEntry&) = default;
};

// Why an entry cannot be stored or sent (non-finite numbers: SQLite would turn
// NaN into NULL; a device id that is empty); empty when it is fine.
std::optional<std::string> validate_entry(const ApMapEntry& entry);

// One AP as an object of the APMAP class (docs/ap-map.md).
nlohmann::ordered_json encode_ap(const ApMapEntry& entry);
// The seampos APMAP class for the socket: {"class":"APMAP","aps":[...]}, APs in
// bssid order (same map, same bytes).
nlohmann::ordered_json encode_apmap(const std::vector<ApMapEntry>& entries);

}  // namespace seampos::daemon
