// Time objects on the socket (TOFF, PPS, CLOCK, TPV "ept", POLL/STATUS clock
// state), the [time] config table, PPS [[source]] tables and --gpsd.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "daemon/core/cli.hpp"
#include "daemon/config/config.hpp"
#include "daemon/socket/protocol.hpp"
#include "engine/engine.hpp"

using namespace seampos;
namespace proto = seampos::daemon::protocol;
using daemon::ConfigError;
using daemon::parse_config;
using nlohmann::json;

namespace {

json parse_line(const std::string& s) {
    EXPECT_GE(s.size(), 2u);
    EXPECT_EQ(s.substr(s.size() - 2), "\r\n");
    return json::parse(s);
}

// A real mapping from the engine: 30 PPS-labelled epochs of a 20 ppm fast clock.
engine::ClockMapping sample_mapping() {
    engine::Engine e({});
    const std::int64_t utc0 = 1'700'000'000'000'000'000;
    const std::int64_t mono0 = 777'000'000'000;
    for (int k = 0; k < 30; ++k) {
        const std::int64_t dt = k * hal::kNsPerSecond;
        const std::int64_t mono = mono0 + dt + dt / 50'000;
        e.on_measurement(hal::PpsEdge{"dev0", hal::mono_from_ns(mono), static_cast<std::uint64_t>(k + 1)});
        hal::GnssFix g;
        g.device = "dev0";
        g.t_rx = hal::mono_from_ns(mono + 150'000'000);
        g.t_utc = hal::utc_from_ns(utc0 + dt);
        e.on_measurement(g);
    }
    return *e.clock_mapping("dev0");
}

ConfigError config_error(const std::string& text) {
    try {
        daemon::validate(parse_config(text, "t.toml"));
    } catch (const ConfigError& e) {
        return e;
    }
    ADD_FAILURE() << "no ConfigError for:\n" << text;
    return ConfigError("", 0, "", "");
}

}  // namespace

TEST(TimeProtocol, ToffAndPpsSplitSecondsAndNanosecondsLikeGpsd) {
    const proto::TimePair p{"gnss0", hal::utc_from_ns(1'710'496'801'000'000'000),
                            hal::mono_from_ns(12'346'678'921'234), -20};
    const json pps = parse_line(proto::encode_pps(p));
    EXPECT_EQ(pps["class"], "PPS");
    EXPECT_EQ(pps["device"], "gnss0");
    EXPECT_EQ(pps["real_sec"], 1'710'496'801);
    EXPECT_EQ(pps["real_nsec"], 0);
    EXPECT_EQ(pps["clock_sec"], 12'346);
    EXPECT_EQ(pps["clock_nsec"], 678'921'234);
    EXPECT_EQ(pps["precision"], -20);
    const json toff = parse_line(proto::encode_toff({"gnss0", hal::utc_from_ns(-1), hal::mono_from_ns(999), -5}));
    EXPECT_EQ(toff["class"], "TOFF");
    // Before the epoch the nanoseconds stay in [0, 1e9): -1 ns is (-1 s, 999999999 ns).
    EXPECT_EQ(toff["real_sec"], -1);
    EXPECT_EQ(toff["real_nsec"], 999'999'999);
    EXPECT_EQ(toff["clock_sec"], 0);
    EXPECT_EQ(toff["clock_nsec"], 999);
}

TEST(TimeProtocol, NtpPrecisionIsCeilLog2OfSigmaSeconds) {
    EXPECT_EQ(proto::ntp_precision(1e-6), -19);   // 2^-20 < 1 µs <= 2^-19
    EXPECT_EQ(proto::ntp_precision(0.030), -5);   // 30 ms
    EXPECT_EQ(proto::ntp_precision(0.5), -1);
    EXPECT_EQ(proto::ntp_precision(10.0), 0);     // clamped
    EXPECT_EQ(proto::ntp_precision(1e-12), -30);  // clamped
    EXPECT_EQ(proto::ntp_precision(0.0), -30);
    EXPECT_EQ(proto::ntp_precision(std::nan("")), -30);
}

TEST(TimeProtocol, ClockObjectCarriesTheMapping) {
    const engine::ClockMapping m = sample_mapping();
    ASSERT_EQ(m.quality, engine::TimeQuality::Pps);
    const json j = parse_line(proto::encode_clock("dev0", m));
    EXPECT_EQ(j["class"], "CLOCK");
    EXPECT_EQ(j["device"], "dev0");
    EXPECT_EQ(j["quality"], "pps");
    EXPECT_EQ(j["offset_ns"].get<std::int64_t>(), m.offset_ns);
    EXPECT_DOUBLE_EQ(j["frac_ns"].get<double>(), m.frac_ns);
    EXPECT_DOUBLE_EQ(j["rate_ppb"].get<double>(), m.rate_ppb);
    EXPECT_DOUBLE_EQ(j["sigma_ns"].get<double>(), m.sigma_ns);
    EXPECT_DOUBLE_EQ(j["sigma_rate_ppb"].get<double>(), m.sigma_rate_ppb);
    EXPECT_EQ(j["t_ref_mono_ns"].get<std::int64_t>(), hal::to_ns(m.t_ref));
    EXPECT_EQ(j["t_ref_utc"], proto::format_utc(m.to_utc(m.t_ref)));
    // The mapping it describes: dt/50000 is 20 ppm fast, so UTC loses ~20000 ppb on it.
    EXPECT_NEAR(m.rate_ppb, -19999.6, 20.0);
}

TEST(TimeProtocol, TpvEptIsTheMappingSigmaAt95PercentInSeconds) {
    const engine::ClockMapping m = sample_mapping();
    const double ept = proto::ept_seconds(m, m.t_ref);
    EXPECT_NEAR(ept, 1.959964 * m.sigma_ns * 1e-9, 1e-6 * ept);
    // Further from the last event the mapping knows less.
    EXPECT_GT(proto::ept_seconds(m, m.t_ref + std::chrono::seconds(600)), ept);
    engine::Fix f;
    f.device = "dev0";
    f.mode = hal::FixMode::Fix3D;
    f.t_utc = hal::utc_from_ns(0);
    EXPECT_DOUBLE_EQ(parse_line(proto::encode_tpv(f, ept))["ept"].get<double>(), ept);
    EXPECT_FALSE(parse_line(proto::encode_tpv(f))["ept"].is_number());
    EXPECT_FALSE(parse_line(proto::encode_tpv(f, std::nan(""))).contains("ept"));
}

TEST(TimeProtocol, PollAndStatusListClocks) {
    const engine::ClockMapping m = sample_mapping();
    engine::ClockCounters counters;
    counters.edges = 30;
    counters.gated = 2;
    const std::vector<proto::ClockStatus> clocks{{"dev0", m, counters}, {"dev1", std::nullopt, {}}};
    engine::Fix f;
    f.device = "dev0";
    f.mode = hal::FixMode::Fix2D;
    const json poll = parse_line(proto::encode_poll(hal::utc_from_ns(0), {{f, 2e-7}}, clocks, 2));
    ASSERT_EQ(poll["clock"].size(), 1u);  // only mapped devices
    EXPECT_EQ(poll["clock"][0]["class"], "CLOCK");
    EXPECT_EQ(poll["clock"][0]["device"], "dev0");
    EXPECT_DOUBLE_EQ(poll["tpv"][0]["ept"].get<double>(), 2e-7);
    proto::StatusSnapshot s;
    s.clocks = clocks;
    const json st = parse_line(proto::encode_status(s));
    ASSERT_EQ(st["clocks"].size(), 2u);
    EXPECT_EQ(st["clocks"][0]["quality"], "pps");
    EXPECT_FALSE(st["clocks"][0].contains("class"));
    EXPECT_EQ(st["clocks"][0]["counters"]["edges"], 30);
    EXPECT_EQ(st["clocks"][0]["counters"]["gated"], 2);
    EXPECT_EQ(st["clocks"][1]["quality"], "none");
}

TEST(TimeConfig, EngineTimeTableSetsTheClockMapper) {
    const auto c = parse_config(
        "[engine.time]\nlabelling = \"nmea_before_edge\"\npps_sigma_ns = 50.0\nnmea_latency_mean_ns = -600000000\n"
        "nmea_latency_bias_sigma_ns = 20e6\nnmea_latency_jitter_sigma_ns = 5.5e6\ngate_chi2 = 25\n"
        "[engine.time.noise]\nh0 = 1e-20\nh_m2 = 1e-22\n",
        "t.toml");
    EXPECT_TRUE(c.warnings.empty());
    const auto& t = c.engine.time;
    EXPECT_EQ(t.labelling, engine::PpsLabelling::NmeaNamesFollowingEdge);
    EXPECT_DOUBLE_EQ(t.pps_sigma_ns, 50.0);
    EXPECT_EQ(t.nmea_latency_mean_ns, -600'000'000);
    EXPECT_DOUBLE_EQ(t.nmea_latency_bias_sigma_ns, 20e6);
    EXPECT_DOUBLE_EQ(t.nmea_latency_jitter_sigma_ns, 5.5e6);
    EXPECT_DOUBLE_EQ(t.gate_chi2, 25.0);
    EXPECT_DOUBLE_EQ(t.noise.h0, 1e-20);
    EXPECT_DOUBLE_EQ(t.noise.h_m2, 1e-22);
    // Omitted keys keep the mapper's defaults.
    const engine::ClockMapperConfig d;
    const auto e = parse_config("[engine.time]\npps_sigma_ns = 20\n", "t.toml").engine.time;
    EXPECT_EQ(e.labelling, d.labelling);
    EXPECT_EQ(e.nmea_latency_mean_ns, d.nmea_latency_mean_ns);
    EXPECT_DOUBLE_EQ(e.gate_chi2, d.gate_chi2);
    EXPECT_DOUBLE_EQ(e.nmea_latency_jitter_sigma_ns, d.nmea_latency_jitter_sigma_ns);
}

// The previous release's [time] table, in ms and sigmas: read as before, each
// key with a warning naming its [engine.time] key.
TEST(TimeConfig, OldTimeTableStillSetsTheClockMapperAndWarns) {
    const auto c = parse_config(
        "[time]\nlabelling = \"nmea_before_edge\"\npps_sigma_ns = 50.0\nnmea_latency_mean_ms = -600\n"
        "nmea_latency_bias_sigma_ms = 20\nnmea_latency_jitter_sigma_ms = 5.5\ngate_sigma = 5\n"
        "oscillator_h0 = 1e-20\noscillator_h_m2 = 1e-22\n",
        "t.toml");
    const auto& t = c.engine.time;
    EXPECT_EQ(t.labelling, engine::PpsLabelling::NmeaNamesFollowingEdge);
    EXPECT_DOUBLE_EQ(t.pps_sigma_ns, 50.0);
    EXPECT_EQ(t.nmea_latency_mean_ns, -600'000'000);
    EXPECT_DOUBLE_EQ(t.nmea_latency_bias_sigma_ns, 20e6);
    EXPECT_DOUBLE_EQ(t.nmea_latency_jitter_sigma_ns, 5.5e6);
    EXPECT_DOUBLE_EQ(t.gate_chi2, 25.0);
    EXPECT_DOUBLE_EQ(t.noise.h0, 1e-20);
    EXPECT_DOUBLE_EQ(t.noise.h_m2, 1e-22);
    ASSERT_EQ(c.warnings.size(), 8u);
    EXPECT_EQ(c.warnings[2].key, "time.nmea_latency_mean_ms");
    EXPECT_EQ(c.warnings[2].line, 4u);
    EXPECT_EQ(c.warnings[2].new_keys, std::vector<std::string>{"engine.time.nmea_latency_mean_ns"});
    EXPECT_EQ(c.warnings[5].new_keys, std::vector<std::string>{"engine.time.gate_chi2"});
    EXPECT_EQ(c.warnings[7].new_keys, std::vector<std::string>{"engine.time.noise.h_m2"});
    EXPECT_NE(c.warnings[7].message().find("'engine.time.noise.h_m2'"), std::string::npos) << c.warnings[7].message();
    // Both tables setting one field: an error, not a silent choice.
    const auto e = config_error("[engine.time]\ngate_chi2 = 25\n[time]\ngate_sigma = 5\n");
    EXPECT_EQ(e.key, "time.gate_sigma");
}

TEST(TimeConfig, ShippedDefaultTimeTableMatchesTheMapperDefaults) {
    const auto path = std::filesystem::path(SEAMPOS_SOURCE_DIR) / "config" / "seampos.toml";
    const auto t = daemon::load_config(path).engine.time;
    const engine::ClockMapperConfig d;
    EXPECT_EQ(t.labelling, d.labelling);
    EXPECT_DOUBLE_EQ(t.pps_sigma_ns, d.pps_sigma_ns);
    EXPECT_EQ(t.nmea_latency_mean_ns, d.nmea_latency_mean_ns);
    EXPECT_DOUBLE_EQ(t.nmea_latency_bias_sigma_ns, d.nmea_latency_bias_sigma_ns);
    EXPECT_DOUBLE_EQ(t.nmea_latency_jitter_sigma_ns, d.nmea_latency_jitter_sigma_ns);
    EXPECT_NEAR(t.gate_chi2, d.gate_chi2, 1e-12);
    EXPECT_DOUBLE_EQ(t.noise.h0, d.noise.h0);
    EXPECT_DOUBLE_EQ(t.noise.h_m2, d.noise.h_m2);
}

TEST(TimeConfig, BadTimeValuesNameLineAndKey) {
    auto e = config_error("[engine.time]\n\nlabelling = \"sometimes\"\n");
    EXPECT_EQ(e.line, 3u);
    EXPECT_EQ(e.key, "engine.time.labelling");
    e = config_error("[engine.time]\npps_sigma_ns = -1\n");
    EXPECT_EQ(e.key, "engine.time.pps_sigma_ns");
    EXPECT_EQ(e.line, 2u);
    e = config_error("[engine.time]\ngate_chi2 = 1\n");
    EXPECT_EQ(e.key, "engine.time.gate_chi2");
    e = config_error("[engine.time.noise]\nh0 = 1\n");
    EXPECT_EQ(e.key, "engine.time.noise.h0");
    e = config_error("[time]\ngate_sigma = 1\n");  // an old key's error names it as written
    EXPECT_EQ(e.key, "time.gate_sigma");
    e = config_error("[engine.time]\nnmea_latency_ms = 100\n");
    EXPECT_EQ(e.key, "engine.time.nmea_latency_ms");
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos);
}

TEST(PpsSources, TablesForKernelAndGpioPpsJoinTheReceiversDevice) {
    const auto c = parse_config(
        "[[source]]\ndriver = \"nmea-tty\"\npath = \"/dev/ttyACM0\"\n"
        "[[source]]\ndriver = \"pps-kernel\"\npath = \"/dev/pps0\"\n"
        "[[source]]\ndriver = \"gpsd\"\ndevice = \"roof\"\nhost = \"localhost\"\n"
        "[[source]]\ndriver = \"pps-gpio\"\ndevice = \"roof\"\nchip = \"gpiochip0\"\nline = 18\n",
        "t.toml");
    ASSERT_EQ(c.sources.size(), 4u);
    EXPECT_EQ(c.sources[0].spec.device, "gnss0");
    EXPECT_EQ(c.sources[1].spec.device, "gnss0") << "a PPS source defaults to the first receiver";
    EXPECT_EQ(c.sources[1].spec.options.at("path"), "/dev/pps0");
    EXPECT_EQ(c.sources[2].spec.device, "roof");
    EXPECT_EQ(c.sources[3].spec.device, "roof");
    EXPECT_EQ(c.sources[3].spec.options.at("line"), "18");
    EXPECT_EQ(c.sources[3].key_lines.at("line"), 15u);
    EXPECT_NO_THROW(daemon::validate(c));
}

TEST(PpsSources, UnknownOptionsAndDuplicateDevicesAreErrorsWithLines) {
    auto e = config_error("[[source]]\ndriver = \"pps-kernel\"\ndevice_path = \"/dev/pps0\"\n");
    EXPECT_EQ(e.line, 3u);
    EXPECT_EQ(e.key, "source[0].device_path");
    e = config_error("[[source]]\ndriver = \"pps-gpio\"\nchip = \"gpiochip0\"\nline = 4\nbaud = 9600\n");
    EXPECT_EQ(e.line, 5u);
    EXPECT_EQ(e.key, "source[0].baud");
    e = config_error(
        "[[source]]\ndriver = \"pps-kernel\"\npath = \"/dev/pps0\"\n"
        "[[source]]\ndriver = \"pps-gpio\"\nchip = \"0\"\nline = 4\n");
    EXPECT_EQ(e.line, 4u);
    EXPECT_EQ(e.key, "source[1].device");
    EXPECT_NE(std::string(e.what()).find("at most one PPS source"), std::string::npos) << e.what();
    e = config_error(
        "[[source]]\ndriver = \"nmea-tty\"\npath = \"/dev/ttyS0\"\ndevice = \"a\"\n"
        "[[source]]\ndriver = \"gpsd\"\ndevice = \"a\"\n");
    EXPECT_EQ(e.line, 5u);
    EXPECT_NE(std::string(e.what()).find("line 1"), std::string::npos) << e.what();
}

TEST(GpsdShortcut, HostAndPortBecomeAGpsdSource) {
    auto spec = daemon::gpsd_spec("127.0.0.1:2948");
    EXPECT_EQ(spec.driver, "gpsd");
    EXPECT_EQ(spec.options.at("host"), "127.0.0.1");
    EXPECT_EQ(spec.options.at("port"), "2948");
    spec = daemon::gpsd_spec("gpshost");
    EXPECT_EQ(spec.options.at("host"), "gpshost");
    EXPECT_FALSE(spec.options.count("port"));
    spec = daemon::gpsd_spec("[::1]:3000");
    EXPECT_EQ(spec.options.at("host"), "::1");
    EXPECT_EQ(spec.options.at("port"), "3000");
    EXPECT_THROW(daemon::gpsd_spec(":2947"), ConfigError);
    EXPECT_THROW(daemon::gpsd_spec("host:"), ConfigError);
    EXPECT_THROW(daemon::gpsd_spec("host:70000"), ConfigError);
    EXPECT_THROW(daemon::gpsd_spec("host:29a7"), ConfigError);
    EXPECT_THROW(daemon::gpsd_spec("::1:2947"), ConfigError);
    EXPECT_THROW(daemon::gpsd_spec("[::1"), ConfigError);
}

TEST(GpsdShortcut, CommandLineAddsItAfterTheFilesReceiversAndPpsFollowsIt) {
    const char* argv[] = {"seamposd", "--gpsd", "localhost:2947", "--socket", "/tmp/x.sock"};
    const auto parsed = daemon::parse_cli(5, argv);
    ASSERT_TRUE(std::holds_alternative<daemon::CliOptions>(parsed));
    // A file with only a PPS source: --gpsd becomes gnss0 and the PPS joins it.
    auto c = parse_config("[[source]]\ndriver = \"pps-kernel\"\npath = \"/dev/pps0\"\n", "t.toml");
    daemon::apply_cli(c, std::get<daemon::CliOptions>(parsed));
    ASSERT_EQ(c.sources.size(), 2u);
    EXPECT_EQ(c.sources[1].spec.driver, "gpsd");
    EXPECT_EQ(c.sources[1].spec.device, "gnss0");
    EXPECT_EQ(c.sources[0].spec.device, "gnss0");
    EXPECT_EQ(c.sources[1].spec.options.at("port"), "2947");
    EXPECT_NO_THROW(daemon::validate(c));
}
