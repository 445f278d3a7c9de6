// NMEA decode throughput: lines through NmeaStreamDecoder (framing, checksum,
// field decoding, epoch assembly) over the gpsd regression logs.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "drivers/gnss/nmea.hpp"
#include "drivers/gnss/nmea_stream.hpp"

namespace {

using seampos::drivers::gnss::NmeaStreamDecoder;

class NullSink final : public seampos::hal::MeasurementSink {
public:
    void on_measurement(const seampos::hal::Measurement&) override { ++count; }
    std::size_t count = 0;
};

std::vector<std::string> load_lines() {
    std::vector<std::string> lines;
    const std::filesystem::path dir =
        std::filesystem::path(SEAMPOS_SHARED_DIR) / "data" / "gpsd-regress";
    std::error_code ec;
    for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
        if (entry.path().extension() != ".log") continue;
        std::ifstream in(entry.path(), std::ios::binary);
        for (std::string line; std::getline(in, line);) {
            if (!line.empty() && line[0] != '#') lines.push_back(line);
        }
    }
    if (!lines.empty()) return lines;
    // Shared data missing: a generated 1 Hz cycle with valid checksums.
    // Each body is split where the time of day goes ("" = no time field).
    const std::pair<const char*, const char*> bodies[] = {
        {"GPRMC,", ",A,5213.1439,N,02100.6511,E,000.0,226.0,160305,004.2,E,D"},
        {"GPGGA,", ",5213.1439,N,02100.6511,E,2,10,0.9,137.2,M,36.2,M,,"},
        {"GPGSA,A,3,03,06,15,16,18,19,21,22,,27,29,,1.6,0.9,1.3", ""},
        {"GPGSV,1,1,04,18,50,135,50,19,15,291,46,21,59,069,51,22,30,169,49", ""},
    };
    for (int t = 0; t < 600; ++t) {
        char hhmmss[16];
        std::snprintf(hhmmss, sizeof hhmmss, "%02d%02d%02d.00", t / 3600, (t / 60) % 60, t % 60);
        for (const auto& [head, tail] : bodies) {
            const std::string body = *tail ? std::string(head) + hhmmss + tail : std::string(head);
            char cs[8];
            std::snprintf(cs, sizeof cs, "*%02X", seampos::drivers::gnss::nmea::checksum(body));
            lines.push_back("$" + body + cs);
        }
    }
    return lines;
}

void BM_NmeaStreamDecode(benchmark::State& state) {
    const std::vector<std::string> lines = load_lines();
    NullSink sink;
    std::int64_t sentences = 0;
    for (auto _ : state) {
        NmeaStreamDecoder dec("bench", sink);
        for (const std::string& l : lines) dec.push_line(l, seampos::hal::MonoTime{});
        dec.flush(seampos::hal::MonoTime{});
        sentences += static_cast<std::int64_t>(lines.size());
        benchmark::DoNotOptimize(sink.count);
    }
    state.counters["sentences_per_s"] =
        benchmark::Counter(static_cast<double>(sentences), benchmark::Counter::kIsRate);
    state.counters["lines_per_pass"] = static_cast<double>(lines.size());
}
BENCHMARK(BM_NmeaStreamDecode)->Unit(benchmark::kMillisecond);

void BM_DecodeSentence(benchmark::State& state) {
    const std::string s =
        "$GNGGA,000941.00,4404.13387,N,12118.85628,W,1,12,1.01,1144.8,M,-21.4,M,,*4D";
    std::int64_t n = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(seampos::drivers::gnss::nmea::decode_sentence(s));
        ++n;
    }
    state.counters["sentences_per_s"] =
        benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeSentence);

}  // namespace

BENCHMARK_MAIN();
