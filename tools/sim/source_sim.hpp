// What every per-source simulator gives the orchestrator (simulate.cpp): the
// files it wrote for one device and how big they are, for the manifest and the
// summary. Each source simulator is constructed once per recording (state shared
// by all devices, e.g. AP clocks or piconet schedules) and then writes each device.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tools/sim/error_model.hpp"
#include "tools/sim/world.hpp"

namespace seampos::sim {

struct StreamWritten {
    std::string stream;  // manifest stream name, e.g. "wifi.pcap" or "iio"
    std::uint64_t records = 0;
    std::uint64_t bytes = 0;
};

// Called with the share of the work done (0..1) so a TTY progress bar can move.
using Progress = void (*)(void* ctx, double done);

}  // namespace seampos::sim
