// Decodes every gpsd regression log through NmeaStreamDecoder and compares our
// fixes with the TPV reports in gpsd's .chk file, epoch by epoch.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "drivers/gnss/nmea_stream.hpp"
#include "support/shared_data.hpp"

namespace seampos::drivers::gnss {
namespace {

using json = nlohmann::json;

class FixSink final : public hal::MeasurementSink {
public:
    void on_measurement(const hal::Measurement& m) override {
        if (const auto* f = std::get_if<hal::GnssFix>(&m)) fixes.push_back(*f);
    }
    std::vector<hal::GnssFix> fixes;
};

// gpsd's TPV time format: milliseconds, 'Z'.
std::string iso_ms(hal::UtcTime t) {
    using namespace std::chrono;
    const sys_time<milliseconds> ms{
        floor<milliseconds>(nanoseconds{hal::to_ns(t)} + nanoseconds{500'000})};
    const sys_days day = floor<days>(ms);
    const year_month_day ymd{day};
    const hh_mm_ss hms{ms - day};
    char buf[40];
    std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02ld:%02ld:%02ld.%03ldZ",
                  static_cast<int>(ymd.year()), static_cast<unsigned>(ymd.month()),
                  static_cast<unsigned>(ymd.day()), static_cast<long>(hms.hours().count()),
                  static_cast<long>(hms.minutes().count()),
                  static_cast<long>(hms.seconds().count()),
                  static_cast<long>(hms.subseconds().count()));
    return buf;
}

// gpsd's time plus one GPS week rollover (1024 weeks), in the same format.
std::string shift_rollover(const std::string& iso) {
    int y = 0, mo = 0, d = 0, h = 0, mi = 0, sec = 0, ms = 0;
    if (std::sscanf(iso.c_str(), "%d-%d-%dT%d:%d:%d.%dZ", &y, &mo, &d, &h, &mi, &sec, &ms) != 7) {
        return {};
    }
    using namespace std::chrono;
    const sys_days day{year{y} / month{static_cast<unsigned>(mo)} / static_cast<unsigned>(d)};
    const nanoseconds ns = (day + weeks{1024}).time_since_epoch() + hours{h} + minutes{mi} +
                           seconds{sec} + milliseconds{ms};
    return iso_ms(hal::UtcTime{ns});
}

struct Field {
    const char* name;
    double tol;
    std::optional<double> (*ours)(const hal::GnssFix&);
    const char* gpsd_key;
};

std::optional<double> alt_hae(const hal::GnssFix& f) {
    if (f.alt_msl_m && f.geoid_sep_m) return *f.alt_msl_m + *f.geoid_sep_m;
    return std::nullopt;
}

const std::vector<Field>& fields() {
    static const std::vector<Field> kFields{
        {"mode", 0.0, [](const hal::GnssFix& f) -> std::optional<double> {
             return static_cast<double>(f.mode); }, "mode"},
        {"lat", 1e-9, [](const hal::GnssFix& f) { return f.lat_deg; }, "lat"},
        {"lon", 1e-9, [](const hal::GnssFix& f) { return f.lon_deg; }, "lon"},
        {"altHAE", 1e-3, alt_hae, "altHAE"},
        {"altMSL", 1e-3, [](const hal::GnssFix& f) { return f.alt_msl_m; }, "altMSL"},
        {"speed", 1e-3, [](const hal::GnssFix& f) { return f.speed_mps; }, "speed"},
        {"track", 1e-3, [](const hal::GnssFix& f) { return f.track_deg; }, "track"},
    };
    return kFields;
}

struct LogResult {
    std::string name;
    std::size_t gpsd_epochs = 0;
    std::size_t matched = 0;
    std::size_t rollover_shifted = 0;  // matched only after adding 1024 weeks to gpsd's time
    std::size_t our_fixes = 0;
    std::size_t our_position_fixes = 0;  // mode 2D or 3D
    std::size_t gpsd_tpvs = 0;           // every TPV, timed or not
    std::vector<std::size_t> agree, compared;  // per field
    std::size_t total_agree() const { std::size_t n = 0; for (auto a : agree) n += a; return n; }
    std::size_t total_compared() const { std::size_t n = 0; for (auto c : compared) n += c; return n; }
};

bool diff_wanted() { return std::getenv("SEAMPOS_NMEA_DIFF") != nullptr; }

std::vector<hal::GnssFix> decode_log(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<std::string> lines;
    NmeaStreamOptions opts;
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line[0] == '#') {
            constexpr std::string_view kDate = "# Date:";
            if (line.starts_with(kDate)) {
                std::string_view v = std::string_view(line).substr(kDate.size());
                while (!v.empty() && v.front() == ' ') v.remove_prefix(1);
                while (!v.empty() && (v.back() == '\r' || v.back() == ' ')) v.remove_suffix(1);
                opts.epoch.initial_date = parse_iso_date(v);
            }
            continue;
        }
        lines.push_back(line + "\n");
    }
    FixSink sink;
    NmeaStreamDecoder dec("regress", sink, opts);
    for (const std::string& l : lines) {
        dec.push_bytes(std::span<const char>(l.data(), l.size()), hal::MonoTime{}, nullptr);
    }
    dec.flush(hal::MonoTime{});
    return std::move(sink.fixes);
}

void compare_epoch(const json& tpv, const hal::GnssFix& ours, LogResult& r) {
    const auto& fs = fields();
    for (std::size_t i = 0; i < fs.size(); ++i) {
        std::optional<double> theirs;
        if (tpv.contains(fs[i].gpsd_key)) theirs = tpv[fs[i].gpsd_key].get<double>();
        const std::optional<double> mine = fs[i].ours(ours);
        if (!theirs && !mine) continue;
        ++r.compared[i];
        const bool ok = theirs && mine && std::abs(*theirs - *mine) <= fs[i].tol * 1.0001;
        if (ok) {
            ++r.agree[i];
        } else if (diff_wanted()) {
            std::printf("  %s %s %s: gpsd %s ours %s\n", r.name.c_str(),
                        tpv["time"].get<std::string>().c_str(), fs[i].name,
                        theirs ? std::to_string(*theirs).c_str() : "-",
                        mine ? std::to_string(*mine).c_str() : "-");
        }
    }
}

LogResult compare_log(const std::filesystem::path& log) {
    LogResult r;
    r.name = log.filename().string();
    r.agree.assign(fields().size(), 0);
    r.compared.assign(fields().size(), 0);
    const std::vector<hal::GnssFix> fixes = decode_log(log);
    r.our_fixes = fixes.size();
    for (const hal::GnssFix& f : fixes) {
        if (f.mode >= hal::FixMode::Fix2D) ++r.our_position_fixes;
    }
    const char* dump = std::getenv("SEAMPOS_NMEA_DUMP");
    for (const hal::GnssFix& f : fixes) {
        if (dump == nullptr || r.name != dump) continue;
        std::printf("  ours %s mode %d lat %s alt %s\n",
                    f.t_utc ? iso_ms(*f.t_utc).c_str() : "-", static_cast<int>(f.mode),
                    f.lat_deg ? std::to_string(*f.lat_deg).c_str() : "-",
                    f.alt_msl_m ? std::to_string(*f.alt_msl_m).c_str() : "-");
    }
    std::map<std::string, const hal::GnssFix*> ours;  // last fix per time
    for (const hal::GnssFix& f : fixes) {
        if (f.t_utc) ours[iso_ms(*f.t_utc)] = &f;
    }
    std::map<std::string, json> theirs;  // gpsd's last (most complete) TPV per time
    std::ifstream chk(log.string() + ".chk");
    for (std::string line; std::getline(chk, line);) {
        if (line.empty() || line[0] != '{') continue;
        json j = json::parse(line, nullptr, false);
        if (j.is_discarded() || j.value("class", "") != "TPV") continue;
        ++r.gpsd_tpvs;
        if (!j.contains("time")) continue;
        const std::string time = j["time"].get<std::string>();
        theirs[time] = std::move(j);
    }
    r.gpsd_epochs = theirs.size();
    for (const auto& [time, tpv] : theirs) {
        auto it = ours.find(time);
        if (it == ours.end()) {
            // gpsd does not repair GPS week rollovers; we do (docs/nmea.md).
            it = ours.find(shift_rollover(time));
            if (it != ours.end()) ++r.rollover_shifted;
        }
        if (it == ours.end()) {
            if (diff_wanted()) std::printf("  %s %s: no fix of ours\n", r.name.c_str(), time.c_str());
            continue;
        }
        ++r.matched;
        compare_epoch(tpv, *it->second, r);
    }
    return r;
}

std::string pct(std::size_t a, std::size_t n) {
    if (n == 0) return "-";
    char buf[16];
    std::snprintf(buf, sizeof buf, "%.1f", 100.0 * static_cast<double>(a) / static_cast<double>(n));
    return buf;
}

void print_table(const std::vector<LogResult>& results) {
    std::printf("| log | gpsd epochs | matched (rollover) |");
    for (const Field& f : fields()) std::printf(" %s |", f.name);
    std::printf(" all |\n|---|---|---|---|");
    for (std::size_t i = 0; i < fields().size(); ++i) std::printf("---|");
    std::printf("\n");
    for (const LogResult& r : results) {
        std::printf("| %s | %zu | %zu (%zu) |", r.name.c_str(), r.gpsd_epochs, r.matched,
                    r.rollover_shifted);
        for (std::size_t i = 0; i < fields().size(); ++i) {
            std::printf(" %s |", pct(r.agree[i], r.compared[i]).c_str());
        }
        std::printf(" %s |\n", pct(r.total_agree(), r.total_compared()).c_str());
    }
}

// Per log: the least share of gpsd's epochs we must match, and the least share
// of compared fields that must agree (percent). Set just below what we achieve;
// every shortfall is explained in docs/nmea.md.
struct Expectation {
    double matched_pct;
    double fields_pct;
};

const std::map<std::string, Expectation>& expectations() {
    // Achieved: every gpsd epoch matched in every log; all fields agree except
    // gp-320fw 53.3%, mr-350p 84.4%, tomtom-mkII 75.0%, triton400 93.8%.
    static const std::map<std::string, Expectation> kMin{
        {"april6_2019.log", {99.0, 99.0}},       {"beidou-bd.log", {99.0, 99.0}},
        {"bu353-glonass.log", {99.0, 99.0}},     {"ericsson-gru04.log", {99.0, 99.0}},
        {"et-332.log", {99.0, 99.0}},            {"firefly-II.log", {99.0, 99.0}},
        {"foretrex-201.log", {99.0, 99.0}},      {"garmin17n.log", {99.0, 99.0}},
        {"gp-320fw-2019-04-07-coldboot.log", {99.0, 50.0}},
        {"gr8013-w.log", {99.0, 99.0}},          {"isync.log", {99.0, 99.0}},
        {"mr-350p.log", {99.0, 82.0}},           {"mt3339.log", {99.0, 99.0}},
        {"mtk-3329.log", {99.0, 99.0}},          {"nmea-fuzzy-cases.log", {99.0, 99.0}},
        {"polarx2.log", {99.0, 99.0}},           {"quectel-L70.log", {99.0, 99.0}},
        {"quectel-eg25-g-2.log", {99.0, 99.0}},  {"skytraq-fixB.log", {99.0, 99.0}},
        {"telit-pls83-w.log", {99.0, 99.0}},     {"tomtom-mkII.log", {99.0, 72.0}},
        {"triton400.log", {99.0, 90.0}},         {"ublox-8.log", {99.0, 99.0}},
        {"ublox-f9p-hpnmea.log", {99.0, 99.0}},  {"ublox-lea-4s.log", {99.0, 99.0}},
        {"venus634lp.log", {99.0, 99.0}},
    };
    return kMin;
}

TEST(GpsdRegress, FixesAgreeWithGpsd) {
    SEAMPOS_REQUIRE_SHARED(dir, "data/gpsd-regress");
    std::vector<std::filesystem::path> logs;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().extension() == ".log") logs.push_back(e.path());
    }
    std::sort(logs.begin(), logs.end());
    ASSERT_FALSE(logs.empty());
    std::vector<LogResult> results;
    for (const auto& log : logs) results.push_back(compare_log(log));
    print_table(results);
    for (const LogResult& r : results) {
        SCOPED_TRACE(r.name);
        if (r.gpsd_tpvs == 0) {
            // gpsd accepted nothing (hp58534a: no checksums): neither may we.
            EXPECT_EQ(r.our_fixes, 0U);
            continue;
        }
        if (r.gpsd_epochs == 0) {
            // gpsd reported only time-less no-fix TPVs: we may report the
            // receiver's time, but never a position.
            EXPECT_EQ(r.our_position_fixes, 0U);
            EXPECT_GT(r.our_fixes, 0U);
            continue;
        }
        const auto it = expectations().find(r.name);
        ASSERT_NE(it, expectations().end()) << "no expectation for " << r.name;
        const double matched = 100.0 * static_cast<double>(r.matched) / static_cast<double>(r.gpsd_epochs);
        EXPECT_GE(matched, it->second.matched_pct);
        const double agree = r.total_compared() == 0 ? 100.0
            : 100.0 * static_cast<double>(r.total_agree()) / static_cast<double>(r.total_compared());
        EXPECT_GE(agree, it->second.fields_pct);
    }
}

}  // namespace
}  // namespace seampos::drivers::gnss
