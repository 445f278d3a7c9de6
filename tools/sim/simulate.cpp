// The orchestrator of `seampos sim`: one World, one simulator per source, each
// device's files, then truth.csv, aps.csv, the scenario copy and the manifest
// (written last, so a folder with a manifest is a finished recording).
#include "tools/sim/simulate.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include <toml++/toml.h>

#include "drivers/replay/recording.hpp"
#include "tools/sim/bt_sim.hpp"
#include "tools/sim/gnss_sim.hpp"
#include "tools/sim/imu_sim.hpp"
#include "tools/sim/wifi_sim.hpp"

namespace seampos::sim {

namespace {

namespace fs = std::filesystem;
namespace replay = drivers::replay;

void draw_progress(bool on, double done) {
    if (!on) return;
    constexpr int kWidth = 40;
    const int filled = static_cast<int>(done * kWidth + 0.5);
    std::fprintf(stderr, "\r[%-*s] %3d%%", kWidth, std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 static_cast<int>(done * 100.0 + 0.5));
    if (done >= 1.0) std::fputc('\n', stderr);
    std::fflush(stderr);
}

void write_text(const fs::path& file, const std::string& text) {
    std::ofstream f(file, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw replay::RecordingError(file.string() + ": cannot write");
}

// One row per device every 1/truth_rate_hz of true time, ordered by time then device.
std::uint64_t write_truth(const World& w, const fs::path& file) {
    std::string text = std::string(replay::kTruthHeader) + ",zone\n";
    const auto step_ns = static_cast<std::int64_t>(std::llround(1e9 / w.scenario().truth_rate_hz));
    std::uint64_t rows = 0;
    for (std::int64_t t = 0; t <= w.duration_ns(); t += step_ns) {
        for (std::size_t i = 0; i < w.device_count(); ++i) {
            const DeviceState s = w.state(i, t);
            char buf[256];
            std::snprintf(buf, sizeof buf, "%lld,%s,%.3f,%.3f,%.3f,%s\n", static_cast<long long>(w.utc_ns(t)),
                          w.device(i).id.c_str(), s.position_m.x(), s.position_m.y(), s.position_m.z(),
                          s.zone.c_str());
            text += buf;
            ++rows;
        }
    }
    write_text(file, text);
    return rows;
}

// The merged scenario with the seed and error model this recording used, so
// `seampos sim --scenario DIR/scenario.toml` makes the same recording again.
std::string scenario_copy(const Scenario& s, std::uint64_t seed, ErrorModel model) {
    toml::table t = toml::parse(s.toml_text, s.file.string());
    t.insert_or_assign("name", s.name);
    t.insert_or_assign("seed", static_cast<std::int64_t>(seed));
    t.insert_or_assign("error_model", std::string(to_string(model)));
    std::ostringstream out;
    out << "# Written by seampos sim from " << (s.file.empty() ? s.name : s.file.string()) << "\n" << t << "\n";
    return out.str();
}

std::uint64_t size_of(const fs::path& p) {
    if (fs::is_regular_file(p)) return fs::file_size(p);
    std::uint64_t total = 0;
    if (fs::is_directory(p)) {
        for (const auto& e : fs::recursive_directory_iterator(p)) {
            if (e.is_regular_file()) total += e.file_size();
        }
    }
    return total;
}

replay::DeviceEntry device_entry(const World& w, std::size_t i, const std::vector<StreamWritten>& streams) {
    replay::DeviceEntry d;
    d.id = w.device(i).id;
    d.bd_addr = hal::BdAddr::parse(w.device(i).bd_addr);  // the scenario checked it; empty: none
    d.wifi_mac = hal::MacAddress::parse(w.device(i).wifi_mac);
    for (const auto& s : streams) d.streams.push_back(s.stream);
    using namespace std::chrono;
    const auto day = floor<days>(sys_time<nanoseconds>(nanoseconds(w.scenario().utc_start_ns)));
    if (d.has_stream(replay::kNmeaFile)) d.nmea_initial_date = year_month_day{day};
    return d;
}

void prepare_out_dir(const fs::path& out) {
    if (fs::exists(out) && (!fs::is_directory(out) || !fs::is_empty(out))) {
        throw replay::RecordingError(out.string() + ": exists and is not an empty folder");
    }
    fs::create_directories(out);
}

}  // namespace

SimSummary simulate(const Scenario& scenario, const SimOptions& options, const fs::path& out_dir) {
    const auto started = std::chrono::steady_clock::now();
    prepare_out_dir(out_dir);
    SimSummary summary;
    summary.scenario = scenario.name;
    summary.seed = options.seed.value_or(scenario.seed);
    const World world(scenario, summary.seed);
    GnssSimulator gnss(world, options.error_model);
    WifiSimulator wifi(world, options.error_model);
    BtSimulator bt(world, options.error_model);
    ImuSimulator imu(world, options.error_model);
    replay::Manifest manifest;
    manifest.created_by = "seampos sim";
    manifest.origin = scenario.origin;
    std::map<std::string, std::uint64_t> records;  // relative path -> records
    const std::size_t n = world.device_count();
    for (std::size_t i = 0; i < n; ++i) {
        const DeviceSpec& d = world.device(i);
        const fs::path dir = out_dir / d.id;
        fs::create_directories(dir);
        std::vector<StreamWritten> streams;
        const auto add = [&](std::vector<StreamWritten> written) {
            for (auto& s : written) streams.push_back(std::move(s));
        };
        if (scenario.gnss.enabled && d.has_gnss) add(gnss.write_device(i, dir));
        if (scenario.wifi.enabled && d.has_wifi) add(wifi.write_device(i, dir));
        if (scenario.bt.enabled && d.has_bt) add(bt.write_device(i, dir));
        if (scenario.imu.enabled && d.has_imu) add(imu.write_device(i, dir));
        for (const auto& s : streams) records[d.id + "/" + s.stream] = s.records;
        manifest.devices.push_back(device_entry(world, i, streams));
        draw_progress(options.progress, static_cast<double>(i + 1) / static_cast<double>(n + 1));
    }
    records["truth.csv"] = write_truth(world, out_dir / "truth.csv");
    manifest.truth = "truth.csv";
    if (!scenario.aps.empty()) {
        const auto written = wifi.write_aps_csv(out_dir / "aps.csv");
        if (fs::exists(out_dir / "aps.csv")) {  // named only once the wifi simulator wrote it
            records["aps.csv"] = written.records;
            manifest.aps = "aps.csv";
        }
    }
    write_text(out_dir / kScenarioCopy, scenario_copy(scenario, summary.seed, options.error_model));
    records[kScenarioCopy] = 1;
    replay::write_manifest(out_dir, manifest);
    records[std::string(replay::kManifestFile)] = 1;
    draw_progress(options.progress, 1.0);
    for (const auto& [path, count] : records) {
        const std::uint64_t bytes = size_of(out_dir / path);
        summary.files.push_back({path, count, bytes});
        summary.total_bytes += bytes;
    }
    summary.device_seconds = static_cast<double>(n) * scenario.duration_s;
    summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    return summary;
}

}  // namespace seampos::sim
