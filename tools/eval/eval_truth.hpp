// Ground truth of a recording for scoring: each device's true track from
// truth.csv (interpolated in time), its zone, the epoch grid availability is
// counted on, and the access points of aps.csv.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "drivers/replay/recording.hpp"

namespace seampos::eval {

// Zone name for truth rows that carry none (a truth.csv without a zone column).
inline constexpr const char* kUnknownZone = "unknown";

// One truth.csv row with its zone (kUnknownZone when the file has none).
struct TruthSample {
    drivers::replay::TruthRow row;
    std::string zone;
};

class DeviceTruth {
public:
    explicit DeviceTruth(std::vector<TruthSample> rows);  // any order
    // East/north at t (linear between the rows around it); empty outside the track.
    std::optional<Eigen::Vector2d> at(std::int64_t t_ns) const;
    // Up of the last row at or before t (the first row's before the track).
    double up_at(std::int64_t t_ns) const;
    // The zone of the last row at or before t (the first row's before the track).
    const std::string& zone_at(std::int64_t t_ns) const;
    std::int64_t first_ns() const;
    std::int64_t last_ns() const;
    const std::vector<TruthSample>& rows() const { return rows_; }

private:
    std::size_t index_at_or_before(std::int64_t t_ns) const;
    std::vector<TruthSample> rows_;
};

// Truth by device id. Throws RecordingError when the file is missing or empty.
std::map<std::string, DeviceTruth> read_truth(const std::filesystem::path& file);

// One epoch of a device at the GNSS rate, where availability is counted.
struct GridEpoch {
    std::string device;
    std::int64_t t_ns = 0;
    std::string zone;
};
// t = first + k·period for every k with t <= last, per device (in id order).
std::vector<GridEpoch> epoch_grid(const std::map<std::string, DeviceTruth>& truth,
                                  std::int64_t period_ns);

struct ApTruth {
    std::string bssid;
    Eigen::Vector3d enu_m = Eigen::Vector3d::Zero();
};
// aps.csv: columns found by name, "bssid", "east_m", "north_m", "up_m" (missing: 0).
std::vector<ApTruth> read_aps(const std::filesystem::path& file);

}  // namespace seampos::eval
