// Config loading: every key of the shipped default, and errors that name file, line and key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "daemon/core/cli.hpp"
#include "daemon/config/config.hpp"

using seampos::daemon::Config;
using seampos::daemon::ConfigError;
using seampos::daemon::parse_config;

namespace {

ConfigError expect_error(const std::string& text) {
    try {
        (void)parse_config(text, "test.toml");
    } catch (const ConfigError& e) {
        return e;
    }
    ADD_FAILURE() << "no ConfigError for:\n" << text;
    return ConfigError("", 0, "", "");
}

}  // namespace

TEST(Config, ShippedDefaultFileParsesAndMatchesBuiltInDefaults) {
    const auto path = std::filesystem::path(SEAMPOS_SOURCE_DIR) / "config" / "seampos.toml";
    const Config c = seampos::daemon::load_config(path);
    const Config d;
    EXPECT_EQ(c.daemon.socket, d.daemon.socket);
    EXPECT_EQ(c.daemon.socket_mode, 0660u);
    EXPECT_EQ(c.daemon.log_level, d.daemon.log_level);
    EXPECT_EQ(c.daemon.tcp, "");
    EXPECT_DOUBLE_EQ(c.engine.gnss.uere_m, d.engine.gnss.uere_m);
    EXPECT_DOUBLE_EQ(c.engine.gnss.vdop_over_hdop, d.engine.gnss.vdop_over_hdop);
    EXPECT_DOUBLE_EQ(c.daemon.client_stall_timeout_s, d.daemon.client_stall_timeout_s);
    EXPECT_NO_THROW(seampos::daemon::validate(c));
    // The shipped file documents this release's keys, none of the old ones.
    EXPECT_TRUE(c.warnings.empty()) << c.warnings.front().message();
}

TEST(Config, ReadsEverySection) {
    const Config c = parse_config(R"(
[daemon]
socket = "/tmp/x.sock"
socket_group = "dialout"
socket_mode = 0o640
tcp = "127.0.0.1:2947"
log_level = "debug"
client_stall_timeout_s = 2.5
[engine]
origin = { lat_deg = 52.0, lon_deg = -0.9, h_m = 100 }
[engine.gnss]
uere_m = 3.0
uere_dgps_m = 1
[[source]]
driver = "nmea-tty"
device = "gps0"
path = "/dev/ttyACM0"
baud = 9600
[replay]
dir = "/rec"
fast = true
[record]
dir = "/out"
flush_interval_s = 0.5
)", "t.toml");
    EXPECT_EQ(c.daemon.socket, "/tmp/x.sock");
    EXPECT_EQ(c.daemon.socket_group, "dialout");
    EXPECT_EQ(c.daemon.socket_mode, 0640u);
    EXPECT_EQ(c.daemon.log_level, "debug");
    EXPECT_DOUBLE_EQ(c.daemon.client_stall_timeout_s, 2.5);
    ASSERT_TRUE(c.engine.origin.has_value());
    EXPECT_DOUBLE_EQ(c.engine.origin->lat_deg, 52.0);
    EXPECT_DOUBLE_EQ(c.engine.origin->h_m, 100.0);
    EXPECT_DOUBLE_EQ(c.engine.gnss.uere_m, 3.0);
    EXPECT_DOUBLE_EQ(c.engine.gnss.uere_dgps_m, 1.0);
    ASSERT_EQ(c.sources.size(), 1u);
    EXPECT_EQ(c.sources[0].spec.device, "gps0");
    EXPECT_EQ(c.sources[0].spec.options.at("path"), "/dev/ttyACM0");
    EXPECT_EQ(c.sources[0].spec.options.at("baud"), "9600");
    EXPECT_EQ(c.sources[0].key_lines.at("baud"), 18u);
    EXPECT_TRUE(c.replay.fast);
    EXPECT_EQ(c.record.dir, "/out");
}

TEST(ConfigErrors, UnknownKeyNamesFileLineAndKey) {
    const auto e = expect_error("[daemon]\nsocket = \"/x\"\n\nlog_levle = \"info\"\n");
    EXPECT_EQ(e.file, "test.toml");
    EXPECT_EQ(e.line, 4u);
    EXPECT_EQ(e.key, "daemon.log_levle");
    EXPECT_NE(std::string(e.what()).find("test.toml:4"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos);
}

TEST(ConfigErrors, WrongTypesAndRanges) {
    auto e = expect_error("[engine.gnss]\nuere_m = \"four\"\n");
    EXPECT_EQ(e.key, "engine.gnss.uere_m");
    EXPECT_EQ(e.line, 2u);
    e = expect_error("[engine.gnss]\n\nuere_m = -1.0\n");
    EXPECT_EQ(e.line, 3u);
    EXPECT_NE(std::string(e.what()).find("out of range"), std::string::npos);
    e = expect_error("[daemon]\nlog_level = \"loud\"\n");
    EXPECT_EQ(e.key, "daemon.log_level");
    e = expect_error("[daemon]\nsocket_mode = 0o1777\n");
    EXPECT_EQ(e.key, "daemon.socket_mode");
    e = expect_error("[engine]\norigin = { lat_deg = 95.0, lon_deg = 0.0, h_m = 0.0 }\n");
    EXPECT_EQ(e.key, "engine.origin.lat_deg");
    e = expect_error("[engine]\norigin = { lat_deg = 5.0 }\n");
    EXPECT_EQ(e.key, "engine.origin");
    e = expect_error("daemon = 3\n");
    EXPECT_EQ(e.key, "daemon");
    e = expect_error("[mystery]\n");
    EXPECT_EQ(e.key, "mystery");
}

TEST(ConfigErrors, SourceOptionsAreValidatedAgainstTheDriver) {
    auto e = expect_error("[[source]]\ndriver = \"nmea-tty\"\npath = \"/dev/x\"\nparity = \"odd\"\n");
    EXPECT_EQ(e.key, "source[0].parity");
    EXPECT_EQ(e.line, 4u);
    e = expect_error("[[source]]\ndriver = \"nmea-tty\"\n[[source]]\ndriver = \"warp-drive\"\n");
    EXPECT_EQ(e.key, "source[1].driver");
    EXPECT_EQ(e.line, 4u);
    e = expect_error("[[source]]\npath = \"/dev/x\"\n");
    EXPECT_EQ(e.key, "source[0].driver");
}

TEST(ConfigErrors, TomlSyntaxErrorHasLine) {
    const auto e = expect_error("[daemon]\nsocket = \"/x\"\nlog_level = \n");
    EXPECT_EQ(e.line, 3u);
    EXPECT_EQ(e.file, "test.toml");
}

TEST(ConfigErrors, MissingFile) {
    EXPECT_THROW(seampos::daemon::load_config("/nonexistent/seampos.toml"), ConfigError);
}

TEST(Cli, CommandLineOverridesTheFile) {
    const auto dir = std::filesystem::temp_directory_path() / ("seampos-cli-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const auto file = dir / "c.toml";
    std::ofstream(file) << "[daemon]\nsocket = \"/from/file.sock\"\nlog_level = \"warn\"\n"
                           "[[source]]\ndriver = \"nmea-tty\"\npath = \"/dev/ttyS9\"\n";
    const char* argv[] = {"seamposd", "--config", file.c_str(), "--socket", "/cli.sock",
                          "--nmea-tty", "/dev/ttyUSB0:115200", "--log-level", "debug"};
    const auto parsed = seampos::daemon::parse_cli(9, argv);
    ASSERT_TRUE(std::holds_alternative<seampos::daemon::CliOptions>(parsed));
    const Config c = seampos::daemon::build_config(std::get<seampos::daemon::CliOptions>(parsed));
    EXPECT_EQ(c.daemon.socket, "/cli.sock");
    EXPECT_EQ(c.daemon.log_level, "debug");
    ASSERT_EQ(c.sources.size(), 2u);
    EXPECT_EQ(c.sources[1].spec.options.at("path"), "/dev/ttyUSB0");
    EXPECT_EQ(c.sources[1].spec.options.at("baud"), "115200");
    EXPECT_NE(c.sources[0].spec.device, c.sources[1].spec.device);
    std::filesystem::remove_all(dir);
}

TEST(Cli, UsageErrorsExitNonZero) {
    const char* rate_and_fast[] = {"seamposd", "--replay", "/r", "--rate", "2", "--fast"};
    const auto a = seampos::daemon::parse_cli(6, rate_and_fast);
    ASSERT_TRUE(std::holds_alternative<int>(a));
    EXPECT_NE(std::get<int>(a), 0);
    const char* wait_without_replay[] = {"seamposd", "--wait-client"};
    const auto b = seampos::daemon::parse_cli(2, wait_without_replay);
    ASSERT_TRUE(std::holds_alternative<int>(b));
    EXPECT_NE(std::get<int>(b), 0);
}

namespace {

// The same settings in this release's keys and in the previous release's flat ones.
constexpr const char* kWifiNewKeys = R"(
[daemon]
ap_map = "/tmp/somewhere/apmap.sqlite"
[engine.wifi]
enabled = false
rx_clock = "monotonic"
max_locating_sigma_ns = 500.0
max_reference_sigma_m = 5
max_ap_sigma_m = 12.5
min_position_aps = 4
position_interval_s = 2.0
gnss_fresh_s = 3.0
share_observations = false
[engine.wifi.sync]
resync_interval_s = 30.0
[engine.wifi.locator]
max_references = 5
policy = "keep-first"
clock_window_s = 20.0
carry_clock = true
fix_error_correlation_s = 45.0
loss = "huber"
[engine.wifi.ftm]
enabled = false
[engine.wifi.ftm.locator]
fix_error_correlation_s = 45.0
[engine.wifi.synced_aps]
offset_sigma_ns = 20.0
correlation_s = 60.0
rate_sigma_ppb = 0.5
shared_reference = true
reference_sigma_ns = 4.5
copy_interval_s = 10.0
bssids = ["02:5E:A0:01:00:02", "aa-bb-cc-dd-ee-ff"]
)";

constexpr const char* kWifiOldKeys = R"(
[daemon]
ap_map = "/tmp/somewhere/apmap.sqlite"
[engine.wifi]
enabled = false
rx_clock = "monotonic"
max_locating_sigma_ns = 500.0
max_reference_sigma_m = 5
max_ap_sigma_m = 12.5
min_position_aps = 4
position_interval_s = 2.0
gnss_fresh_s = 3.0
share_observations = false
ftm = false
max_references = 5
policy = "keep-first"
clock_window_s = 20.0
carry_clock = true
fix_error_correlation_s = 45.0
resync_interval_s = 30.0
loss = "huber"
synced_ap_sigma_ns = 20.0
synced_ap_correlation_s = 60.0
synced_ap_rate_sigma_ppb = 0.5
synced_ap_shared_reference = true
synced_ap_reference_sigma_ns = 4.5
synced_ap_copy_interval_s = 10.0
synced_aps = ["02:5E:A0:01:00:02", "aa-bb-cc-dd-ee-ff"]
)";

void expect_wifi_keys_read(const Config& c) {
    const auto& w = c.engine.wifi;
    EXPECT_EQ(c.daemon.ap_map, "/tmp/somewhere/apmap.sqlite");
    EXPECT_TRUE(c.daemon.ap_map_given);
    EXPECT_FALSE(w.enabled);
    EXPECT_EQ(w.rx_clock, seampos::engine::RxTimestampClock::Monotonic);
    EXPECT_DOUBLE_EQ(w.max_locating_sigma_ns, 500.0);
    EXPECT_DOUBLE_EQ(w.max_reference_sigma_m, 5.0);
    EXPECT_DOUBLE_EQ(w.max_ap_sigma_m, 12.5);
    EXPECT_EQ(w.min_position_aps, 4u);
    EXPECT_DOUBLE_EQ(w.position_interval_s, 2.0);
    EXPECT_DOUBLE_EQ(w.gnss_fresh_s, 3.0);
    EXPECT_FALSE(w.share_observations);
    EXPECT_FALSE(w.ftm.enabled);
    EXPECT_EQ(w.locator.max_references, 5u);
    EXPECT_EQ(w.locator.policy, seampos::engine::ReferencePolicy::KeepFirst);
    EXPECT_DOUBLE_EQ(w.locator.clock_window_s, 20.0);
    EXPECT_TRUE(w.locator.carry_clock);
    EXPECT_DOUBLE_EQ(w.locator.fix_error_correlation_s, 45.0);
    EXPECT_DOUBLE_EQ(w.ftm.locator.fix_error_correlation_s, 45.0);  // one receiver, one τ for both locators
    EXPECT_DOUBLE_EQ(w.sync.resync_interval_s, 30.0);
    EXPECT_EQ(w.locator.loss, seampos::engine::RobustLoss::Huber);
    EXPECT_DOUBLE_EQ(w.synced_aps.offset_sigma_ns, 20.0);
    EXPECT_DOUBLE_EQ(w.synced_aps.correlation_s, 60.0);
    EXPECT_DOUBLE_EQ(w.synced_aps.rate_sigma_ppb, 0.5);
    EXPECT_TRUE(w.synced_aps.shared_reference);
    EXPECT_DOUBLE_EQ(w.synced_aps.reference_sigma_ns, 4.5);
    EXPECT_DOUBLE_EQ(w.synced_aps.copy_interval_s, 10.0);
    const std::vector<seampos::hal::MacAddress> bssids{{0x02, 0x5e, 0xa0, 0x01, 0x00, 0x02},
                                                       {0xaa, 0xbb, 0xcc, 0xdd, 0xee, 0xff}};
    EXPECT_EQ(w.synced_aps.bssids, bssids);
}

const seampos::daemon::ConfigWarning* warning_for(const Config& c, const std::string& old_key) {
    for (const auto& w : c.warnings) {
        if (w.key == old_key) return &w;
    }
    return nullptr;
}

}  // namespace

TEST(ConfigWifi, ReadsEveryKeyOfEngineWifi) {
    const Config c = parse_config(kWifiNewKeys, "test.toml");
    expect_wifi_keys_read(c);
    EXPECT_TRUE(c.warnings.empty()) << c.warnings.front().message();
    for (const char* bad : {"[engine.wifi.synced_aps]\nbssids = [\"02:5E:A0:01:00\"]",
                            "[engine.wifi.synced_aps]\nbssids = \"02:5E:A0:01:00:02\"",
                            "[engine.wifi.synced_aps]\nbssids = [7]", "[engine.wifi.synced_aps]\noffset_sigma_ns = -1",
                            "[engine.wifi.synced_aps]\nshared_reference = 1",
                            "[engine.wifi.synced_aps]\nreference_sigma_ns = -2",
                            "[engine.wifi.synced_aps]\ncopy_interval_s = -1", "[engine.wifi]\nsynced_aps = [7]",
                            "[engine.wifi]\nsynced_ap_sigma_ns = -1", "[engine.wifi]\nftm = 1",
                            "[engine.wifi.locator]\nmax_refrences = 3", "[engine.wifi.ftm]\nenable = true"}) {
        EXPECT_THROW(parse_config(std::string(bad) + "\n", "t.toml"), ConfigError) << bad;
    }
}

TEST(ConfigRenamed, OldWifiKeysStillSetTheSameFieldsAndWarnNamingTheNewKey) {
    const Config c = parse_config(kWifiOldKeys, "test.toml");
    expect_wifi_keys_read(c);
    EXPECT_EQ(c.engine, parse_config(kWifiNewKeys, "test.toml").engine);
    const struct {
        const char* old_key;
        const char* new_key;
    } renames[] = {{"engine.wifi.ftm", "engine.wifi.ftm.enabled"},
                   {"engine.wifi.policy", "engine.wifi.locator.policy"},
                   {"engine.wifi.max_references", "engine.wifi.locator.max_references"},
                   {"engine.wifi.resync_interval_s", "engine.wifi.sync.resync_interval_s"},
                   {"engine.wifi.synced_ap_sigma_ns", "engine.wifi.synced_aps.offset_sigma_ns"},
                   {"engine.wifi.synced_aps", "engine.wifi.synced_aps.bssids"}};
    for (const auto& r : renames) {
        const auto* w = warning_for(c, r.old_key);
        ASSERT_NE(w, nullptr) << r.old_key;
        ASSERT_EQ(w->new_keys.size(), 1u) << r.old_key;
        EXPECT_EQ(w->new_keys[0], r.new_key);
        EXPECT_EQ(w->file, "test.toml");
        EXPECT_GT(w->line, 0u);
        EXPECT_NE(w->message().find(std::string("'") + r.new_key + "'"), std::string::npos) << w->message();
    }
    // One old key set both locators' τ: its warning names both new keys.
    const auto* tau = warning_for(c, "engine.wifi.fix_error_correlation_s");
    ASSERT_NE(tau, nullptr);
    EXPECT_EQ(tau->new_keys, (std::vector<std::string>{"engine.wifi.locator.fix_error_correlation_s",
                                                       "engine.wifi.ftm.locator.fix_error_correlation_s"}));
    EXPECT_EQ(c.warnings.size(), 15u);  // every renamed key of the old block, once
}

TEST(ConfigRenamed, OneSettingUnderItsOldAndNewKeyIsAnError) {
    auto e = expect_error("[engine.wifi]\npolicy = \"keep-first\"\n[engine.wifi.locator]\npolicy = \"keep-first\"\n");
    EXPECT_EQ(e.key, "engine.wifi.locator.policy");
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
    e = expect_error("[engine.wifi]\nsynced_ap_sigma_ns = 5\n[engine.wifi.synced_aps]\noffset_sigma_ns = 5\n");
    EXPECT_EQ(e.key, "engine.wifi.synced_aps.offset_sigma_ns");
    e = expect_error("[engine.wifi]\nfix_error_correlation_s = 5\n[engine.wifi.ftm.locator]\nfix_error_correlation_s = 5\n");
    EXPECT_EQ(e.key, "engine.wifi.ftm.locator.fix_error_correlation_s");
}

TEST(ConfigEngine, TheEngineRefusesTwoCorrelationTimesForOneReceiver) {
    seampos::engine::EngineConfig e;
    EXPECT_FALSE(e.validate().has_value());
    e.wifi.locator.fix_error_correlation_s = 10.0;
    const auto problem = e.validate();
    ASSERT_TRUE(problem.has_value());
    EXPECT_EQ(problem->field, "wifi.ftm.locator.fix_error_correlation_s");
    EXPECT_NE(problem->why.find("locator.fix_error_correlation_s is 10 s"), std::string::npos) << problem->why;
    // Loading calls it, and names the key and its line.
    const auto err = expect_error("[engine.wifi.ftm.locator]\n\nfix_error_correlation_s = 10\n");
    EXPECT_EQ(err.key, "engine.wifi.ftm.locator.fix_error_correlation_s");
    EXPECT_EQ(err.line, 3u);
    EXPECT_NO_THROW(parse_config("[engine.wifi.locator]\nfix_error_correlation_s = 10\n"
                                 "[engine.wifi.ftm.locator]\nfix_error_correlation_s = 10\n",
                                 "t.toml"));
}

TEST(ConfigWifi, DefaultsAndTheShippedFileAgree) {
    const Config d;
    EXPECT_EQ(d.daemon.ap_map, seampos::daemon::kDefaultApMapFile);
    EXPECT_FALSE(d.daemon.ap_map_given);
    const auto path = std::filesystem::path(SEAMPOS_SOURCE_DIR) / "config" / "seampos.toml";
    const Config c = seampos::daemon::load_config(path);
    const seampos::engine::WifiChainConfig w;
    EXPECT_EQ(c.daemon.ap_map, d.daemon.ap_map);
    EXPECT_EQ(c.engine.wifi.enabled, w.enabled);
    EXPECT_EQ(c.engine.wifi.rx_clock, w.rx_clock);
    EXPECT_DOUBLE_EQ(c.engine.wifi.max_locating_sigma_ns, w.max_locating_sigma_ns);
    EXPECT_DOUBLE_EQ(c.engine.wifi.max_ap_sigma_m, w.max_ap_sigma_m);
    EXPECT_EQ(c.engine.wifi.min_position_aps, w.min_position_aps);
    EXPECT_EQ(c.engine.wifi.locator.max_references, w.locator.max_references);
    EXPECT_EQ(c.engine.wifi.locator.policy, w.locator.policy);
    EXPECT_EQ(c.engine.wifi.locator.loss, w.locator.loss);
    EXPECT_DOUBLE_EQ(c.engine.wifi.locator.clock_window_s, w.locator.clock_window_s);
    EXPECT_DOUBLE_EQ(c.engine.wifi.locator.fix_error_correlation_s, w.locator.fix_error_correlation_s);
    EXPECT_DOUBLE_EQ(c.engine.wifi.sync.resync_interval_s, w.sync.resync_interval_s);
    EXPECT_DOUBLE_EQ(c.engine.wifi.gnss_fresh_s, w.gnss_fresh_s);
    EXPECT_EQ(c.engine.wifi.synced_aps, w.synced_aps);
    EXPECT_EQ(c.engine.wifi.ftm.enabled, w.ftm.enabled);
    EXPECT_DOUBLE_EQ(c.engine.wifi.ftm.locator.fix_error_correlation_s, w.ftm.locator.fix_error_correlation_s);
}

TEST(ConfigWifi, ThesisTestIsAPresetTheOtherKeysRefine) {
    for (int t = 1; t <= 4; ++t) {
        const Config c = parse_config("[engine.wifi]\nthesis_test = " + std::to_string(t) + "\n", "t.toml");
        const auto want = seampos::engine::waploc_thesis_test(t);
        EXPECT_EQ(c.engine.wifi.locator.max_references, want.locator.max_references) << t;
        EXPECT_EQ(c.engine.wifi.locator.policy, want.locator.policy) << t;
        EXPECT_DOUBLE_EQ(c.engine.wifi.sync.resync_interval_s, want.sync.resync_interval_s) << t;
        EXPECT_DOUBLE_EQ(c.engine.wifi.locator.clock_window_s, want.locator.clock_window_s) << t;
    }
    // Written before the preset in the file, max_references still wins over it.
    const Config c = parse_config("[engine.wifi]\nlocator.max_references = 9\nthesis_test = 4\n", "t.toml");
    EXPECT_EQ(c.engine.wifi.locator.max_references, 9u);
    EXPECT_DOUBLE_EQ(c.engine.wifi.sync.resync_interval_s, 10.0);
}

TEST(ConfigWifi, ErrorsNameFileLineAndKey) {
    auto e = expect_error("[engine.wifi]\nthesis_test = 5\n");
    EXPECT_EQ(e.line, 2u);
    EXPECT_EQ(e.key, "engine.wifi.thesis_test");
    e = expect_error("[engine.wifi]\n\nrx_clock = \"gps\"\n");
    EXPECT_EQ(e.line, 3u);
    EXPECT_EQ(e.key, "engine.wifi.rx_clock");
    EXPECT_NE(std::string(e.what()).find("\"monotonic\""), std::string::npos) << e.what();
    e = expect_error("[engine.wifi.locator]\npolicy = \"best\"\n");
    EXPECT_EQ(e.key, "engine.wifi.locator.policy");
    e = expect_error("[engine.wifi.locator]\nloss = 3\n");
    EXPECT_EQ(e.key, "engine.wifi.locator.loss");
    e = expect_error("[engine.wifi]\npolicy = \"best\"\n");  // an old key's error names it as written
    EXPECT_EQ(e.key, "engine.wifi.policy");
    e = expect_error("[engine.wifi]\nmin_position_aps = 2\n");
    EXPECT_EQ(e.key, "engine.wifi.min_position_aps");
    e = expect_error("[engine.wifi]\nmax_refrences = 3\n");
    EXPECT_EQ(e.key, "engine.wifi.max_refrences");
    EXPECT_NE(std::string(e.what()).find("test.toml:2"), std::string::npos) << e.what();
    e = expect_error("[daemon]\nap_map = 3\n");
    EXPECT_EQ(e.key, "daemon.ap_map");
}

TEST(ConfigWifi, ApMapOnTheCommandLine) {
    const char* argv[] = {"seamposd", "--ap-map", "", "--socket", "/tmp/s.sock"};
    const auto parsed = seampos::daemon::parse_cli(5, argv);
    ASSERT_TRUE(std::holds_alternative<seampos::daemon::CliOptions>(parsed));
    Config c;
    seampos::daemon::apply_cli(c, std::get<seampos::daemon::CliOptions>(parsed));
    EXPECT_EQ(c.daemon.ap_map, "");
    EXPECT_TRUE(c.daemon.ap_map_given);
}

// The deployment files under config/deploy/ parse, set what they say, and
// leave every other key at the shipped default.
TEST(ConfigDeploy, DeploymentFilesParseAndChangeOnlyTheSyncedAps) {
    const auto dir = std::filesystem::path(SEAMPOS_SOURCE_DIR) / "config" / "deploy";
    int files = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
        if (entry.path().extension() != ".toml") continue;
        ++files;
        const Config c = seampos::daemon::load_config(entry.path());
        EXPECT_TRUE(c.warnings.empty()) << entry.path();
        EXPECT_GT(c.engine.wifi.synced_aps.offset_sigma_ns, 0.0) << entry.path();
        EXPECT_EQ(c.engine.wifi.locator.fix_error_correlation_s, Config{}.engine.wifi.locator.fix_error_correlation_s)
            << entry.path();
        EXPECT_EQ(c.daemon.socket, Config{}.daemon.socket) << entry.path();
    }
    EXPECT_GE(files, 2);
}
