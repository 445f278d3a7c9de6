// Request parsing/framing and the encoding of what seamposd sends.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <Eigen/LU>

#include <cmath>

#include "daemon/socket/protocol.hpp"

namespace proto = seampos::daemon::protocol;
using nlohmann::json;

namespace {

proto::Request ok(std::string_view text) {
    const auto r = proto::parse_request(text);
    EXPECT_TRUE(std::holds_alternative<proto::Request>(r)) << text;
    if (const auto* req = std::get_if<proto::Request>(&r)) return *req;
    return {};
}

std::string err(std::string_view text) {
    const auto r = proto::parse_request(text);
    EXPECT_TRUE(std::holds_alternative<proto::RequestError>(r)) << text;
    if (const auto* e = std::get_if<proto::RequestError>(&r)) return e->message;
    return {};
}

json parse_line(const std::string& line) {
    EXPECT_GE(line.size(), 2u);
    EXPECT_EQ(line.substr(line.size() - 2), "\r\n");
    return json::parse(line);
}

seampos::engine::Fix sample_fix() {
    seampos::engine::Fix f;
    f.device = "gnss0";
    f.t_utc = seampos::hal::utc_from_ns(1714564800'250'000'000);  // 2024-05-01T12:00:00.250Z
    f.mode = seampos::hal::FixMode::Fix3D;
    f.status = 1;
    f.lat_deg = 51.5;
    f.lon_deg = -0.125;
    f.alt_hae_m = 60.0;
    f.alt_msl_m = 14.0;
    f.enu_m = {3.0, -4.0, 1.5};
    f.cov_enu_m2 << 9.0, 0.0, 0.0,  //
        0.0, 4.0, 0.0,              //
        0.0, 0.0, 16.0;
    f.speed_mps = 1.25;
    f.track_deg = 270.0;
    return f;
}

}  // namespace

TEST(ParseRequest, WatchWithJsonArguments) {
    const auto r = ok(R"(?WATCH={"enable":true,"json":true};)");
    EXPECT_EQ(r.command, proto::Command::Watch);
    EXPECT_EQ(r.watch.enable, true);
    EXPECT_EQ(r.watch.json, true);
    EXPECT_FALSE(r.watch.nmea.has_value());
}

TEST(ParseRequest, BareCommandsAndOptionalSemicolon) {
    EXPECT_EQ(ok("?POLL;").command, proto::Command::Poll);
    EXPECT_EQ(ok("?DEVICES").command, proto::Command::Devices);
    EXPECT_EQ(ok("  ?VERSION;\r\n").command, proto::Command::Version);
    EXPECT_EQ(ok("?STATUS;").command, proto::Command::Status);
    const auto w = ok("?WATCH;");
    EXPECT_EQ(w.command, proto::Command::Watch);
    EXPECT_FALSE(w.watch.enable.has_value());
}

TEST(ParseRequest, WatchRawAcceptsIntegerAndBooleanAndDevice) {
    EXPECT_EQ(ok(R"(?WATCH={"raw":2})").watch.raw, 2);
    EXPECT_EQ(ok(R"(?WATCH={"raw":true})").watch.raw, 1);
    EXPECT_EQ(ok(R"(?WATCH={"device":"/dev/tty;S0"})").watch.device, "/dev/tty;S0");
    // Keys gpsd may add later are ignored, not refused.
    EXPECT_EQ(ok(R"(?WATCH={"enable":true,"future":1})").watch.enable, true);
}

TEST(ParseRequest, Rejections) {
    EXPECT_NE(err("WATCH").find("Missing '?'"), std::string::npos);
    EXPECT_NE(err("?FOO;").find("Unrecognized request 'FOO'"), std::string::npos);
    EXPECT_NE(err(R"(?WATCH={"enable":tru})").find("not a JSON object"), std::string::npos);
    EXPECT_NE(err(R"(?WATCH=[1,2])").find("not a JSON object"), std::string::npos);
    EXPECT_NE(err(R"(?WATCH={"enable":"yes"})").find("'enable'"), std::string::npos);
    EXPECT_NE(err(R"(?WATCH={"raw":7})").find("'raw'"), std::string::npos);
    EXPECT_NE(err("?POLL=1;").find("no arguments"), std::string::npos);
    // Control bytes never reach the error text.
    const std::string m = err(std::string("?\x01\x02\xff", 4));
    for (char c : m) EXPECT_GE(static_cast<unsigned char>(c), 0x20);
}

TEST(RequestFramer, SplitsOnSemicolonAndNewlineButNotInsideStrings) {
    proto::RequestFramer f;
    auto a = f.push("?WATCH={\"device\":\"a;b\"};?PO");
    ASSERT_EQ(a.size(), 1u);
    EXPECT_EQ(a[0], R"(?WATCH={"device":"a;b"};)");
    auto b = f.push("LL;\r\n\n?VERSION\n");
    ASSERT_EQ(b.size(), 2u);
    EXPECT_EQ(b[0], "?POLL;");
    EXPECT_EQ(b[1], "?VERSION");
    EXPECT_EQ(f.pending_bytes(), 0u);
}

TEST(RequestFramer, OverflowIsStickyAndBounded) {
    proto::RequestFramer f(16);
    EXPECT_TRUE(f.push(std::string(16, 'x')).empty());
    EXPECT_FALSE(f.overflowed());
    EXPECT_TRUE(f.push("y;?POLL;").empty());
    EXPECT_TRUE(f.overflowed());
    EXPECT_LE(f.pending_bytes(), 16u);
}

TEST(ApplyWatch, EnableImpliesJsonUnlessAnotherFormatIsChosen) {
    proto::WatchState s;
    proto::apply_watch(s, ok(R"(?WATCH={"enable":true})").watch);
    EXPECT_TRUE(s.enable);
    EXPECT_TRUE(s.json);
    proto::apply_watch(s, ok(R"(?WATCH={"enable":false})").watch);
    EXPECT_FALSE(s.enable);
    EXPECT_TRUE(s.json);  // unchanged when not named
}

TEST(Encode, VersionHasGpsdFields) {
    const json j = parse_line(proto::encode_version());
    EXPECT_EQ(j["class"], "VERSION");
    EXPECT_EQ(j["release"], "seampos 0.1.0");
    EXPECT_TRUE(j["rev"].is_string());
    EXPECT_EQ(j["proto_major"], proto::kProtoMajor);
    EXPECT_TRUE(j["proto_minor"].is_number_integer());
}

TEST(Encode, TpvCarriesGpsdAndSeamposFields) {
    const auto f = sample_fix();
    const json j = parse_line(proto::encode_tpv(f));
    EXPECT_EQ(j["class"], "TPV");
    EXPECT_EQ(j["device"], "gnss0");
    EXPECT_EQ(j["mode"], 3);
    EXPECT_EQ(j["status"], 1);
    EXPECT_EQ(j["time"], "2024-05-01T12:00:00.250Z");
    EXPECT_DOUBLE_EQ(j["lat"].get<double>(), 51.5);
    EXPECT_DOUBLE_EQ(j["lon"].get<double>(), -0.125);
    EXPECT_DOUBLE_EQ(j["altHAE"].get<double>(), 60.0);
    EXPECT_DOUBLE_EQ(j["altMSL"].get<double>(), 14.0);
    EXPECT_DOUBLE_EQ(j["alt"].get<double>(), 14.0);
    EXPECT_DOUBLE_EQ(j["speed"].get<double>(), 1.25);
    EXPECT_DOUBLE_EQ(j["track"].get<double>(), 270.0);
    EXPECT_FALSE(j.contains("climb"));
    EXPECT_EQ(j["source"], "gnss");
    EXPECT_DOUBLE_EQ(j["east_m"].get<double>(), 3.0);
    EXPECT_DOUBLE_EQ(j["north_m"].get<double>(), -4.0);
    EXPECT_DOUBLE_EQ(j["up_m"].get<double>(), 1.5);
    ASSERT_EQ(j["cov_enu_m2"].size(), 9u);
    EXPECT_DOUBLE_EQ(j["cov_enu_m2"][0].get<double>(), 9.0);
    EXPECT_DOUBLE_EQ(j["cov_enu_m2"][4].get<double>(), 4.0);
    EXPECT_DOUBLE_EQ(j["cov_enu_m2"][8].get<double>(), 16.0);
}

TEST(Encode, TpvErrorFiguresFollowTheCovariance) {
    auto f = sample_fix();
    // Off-diagonal terms must survive the row-major layout.
    f.cov_enu_m2 << 9.0, 1.5, 0.0, 1.5, 4.0, 0.5, 0.0, 0.5, 16.0;
    const json j = parse_line(proto::encode_tpv(f));
    EXPECT_DOUBLE_EQ(j["cov_enu_m2"][1].get<double>(), 1.5);
    EXPECT_DOUBLE_EQ(j["cov_enu_m2"][5].get<double>(), 0.5);
    // 95% two-sided per axis: 1.96 sigma. sigma_e = 3, sigma_n = 2, sigma_u = 4.
    EXPECT_NEAR(j["epx"].get<double>(), 1.96 * 3.0, 0.02);
    EXPECT_NEAR(j["epy"].get<double>(), 1.96 * 2.0, 0.02);
    EXPECT_NEAR(j["epv"].get<double>(), 1.96 * 4.0, 0.02);
    // Horizontal 95% radius lies between the 95% radius of the smaller and larger axis.
    const double eph = j["eph"].get<double>();
    EXPECT_GT(eph, j["epx"].get<double>());
    EXPECT_LT(eph, std::sqrt(-2.0 * std::log(0.05)) * std::sqrt(9.0 + 4.0));
    const auto e = seampos::engine::error_figures(f.cov_enu_m2);
    EXPECT_DOUBLE_EQ(eph, e.eph_m);
    // And it is the 95% radius of that 2D Gaussian: integrate the density over the disc.
    const Eigen::Matrix2d c = f.cov_enu_m2.topLeftCorner<2, 2>();
    const Eigen::Matrix2d inv = c.inverse();
    const double norm = 1.0 / (2.0 * M_PI * std::sqrt(c.determinant()));
    const double step = 0.01;
    double p = 0.0;
    for (double x = -eph; x <= eph; x += step) {
        for (double y = -eph; y <= eph; y += step) {
            if (x * x + y * y > eph * eph) continue;
            const Eigen::Vector2d v(x, y);
            p += norm * std::exp(-0.5 * v.dot(inv * v)) * step * step;
        }
    }
    EXPECT_NEAR(p, 0.95, 0.005);
}

TEST(Encode, TpvWithoutFixOmitsPosition) {
    seampos::engine::Fix f;
    f.device = "gnss0";
    f.mode = seampos::hal::FixMode::NoFix;
    const json j = parse_line(proto::encode_tpv(f));
    EXPECT_EQ(j["mode"], 1);
    EXPECT_FALSE(j.contains("lat"));
    EXPECT_FALSE(j.contains("eph"));
    EXPECT_FALSE(j.contains("time"));
    EXPECT_FALSE(j.contains("cov_enu_m2"));
}

TEST(Encode, TwoDimensionalFixHasNoAltitudeOrEpv) {
    auto f = sample_fix();
    f.mode = seampos::hal::FixMode::Fix2D;
    const json j = parse_line(proto::encode_tpv(f));
    EXPECT_TRUE(j.contains("lat"));
    EXPECT_FALSE(j.contains("altHAE"));
    EXPECT_FALSE(j.contains("epv"));
    EXPECT_TRUE(j.contains("eph"));
}

TEST(Encode, PollDevicesWatchStatusError) {
    const json poll = parse_line(proto::encode_poll(seampos::hal::utc_from_ns(0), {{sample_fix(), std::nullopt}}, {}, 1));
    EXPECT_EQ(poll["class"], "POLL");
    EXPECT_EQ(poll["time"], "1970-01-01T00:00:00.000Z");
    EXPECT_EQ(poll["active"], 1);
    ASSERT_EQ(poll["tpv"].size(), 1u);
    EXPECT_EQ(poll["tpv"][0]["class"], "TPV");

    const json dev = parse_line(proto::encode_devices({{"gnss0", "nmea-tty", std::nullopt}}));
    EXPECT_EQ(dev["devices"][0]["path"], "gnss0");
    EXPECT_EQ(dev["devices"][0]["driver"], "nmea-tty");

    proto::WatchState w;
    w.enable = true;
    w.json = true;
    const json watch = parse_line(proto::encode_watch(w));
    EXPECT_EQ(watch["enable"], true);
    EXPECT_EQ(watch["nmea"], false);

    proto::StatusSnapshot s;
    s.uptime_s = 2.5;
    s.sources.push_back({"tty:gnss0", true, false, {{"lines", 42, "complete lines read"}}});
    s.engine = {{"fixes", 7}};
    s.clients.dropped_stalled = 3;
    const json st = parse_line(proto::encode_status(s));
    EXPECT_EQ(st["sources"][0]["counters"]["lines"], 42);
    EXPECT_EQ(st["engine"]["fixes"], 7);
    EXPECT_EQ(st["clients"]["dropped_stalled"], 3);

    const json e = parse_line(proto::encode_error("bad \"thing\"\n"));
    EXPECT_EQ(e["class"], "ERROR");
    EXPECT_EQ(e["message"], "bad \"thing\"\n");
}

TEST(FormatUtc, MillisecondsAndNegativeTimes) {
    EXPECT_EQ(proto::format_utc(seampos::hal::utc_from_ns(1'999'999'999)), "1970-01-01T00:00:01.999Z");
    EXPECT_EQ(proto::format_utc(seampos::hal::utc_from_ns(-1'000'000)), "1969-12-31T23:59:59.999Z");
}

TEST(ApMapProtocol, ApMapRequestAndItsErrors) {
    EXPECT_EQ(ok("?APMAP;").command, proto::Command::ApMap);
    EXPECT_EQ(ok("?APMAP").command, proto::Command::ApMap);
    EXPECT_NE(err(R"(?APMAP={"bssid":"x"};)").find("takes no arguments"), std::string::npos);
    EXPECT_NE(err("?APMAPS;").find("Unrecognized"), std::string::npos);
}

TEST(ApMapProtocol, WatchApMapIsReadAppliedAndEchoedOnlyWhenOn) {
    const auto r = ok(R"(?WATCH={"enable":true,"apmap":true};)");
    EXPECT_EQ(r.watch.apmap, true);
    EXPECT_NE(err(R"(?WATCH={"apmap":1};)").find("apmap"), std::string::npos);
    proto::WatchState s;
    EXPECT_FALSE(parse_line(proto::encode_watch(s)).contains("apmap"));  // gpsd's WATCH unchanged
    proto::apply_watch(s, r.watch);
    EXPECT_TRUE(s.apmap);
    EXPECT_TRUE(s.json);
    EXPECT_EQ(parse_line(proto::encode_watch(s))["apmap"], true);
    proto::apply_watch(s, ok(R"(?WATCH={"apmap":false})").watch);
    EXPECT_FALSE(s.apmap);
}

TEST(ApMapProtocol, StatusCarriesWifiAndStoreCounters) {
    proto::StatusSnapshot s;
    s.wifi = {{"beacons", 12}, {"positions", 3}};
    proto::ApMapStatus m;
    m.file = "/tmp/a.sqlite";
    m.state = "open";
    m.entries = 4;
    m.last_revision = 17;
    m.counters = {{"commits", 2}};
    s.ap_map = m;
    const json st = parse_line(proto::encode_status(s));
    EXPECT_EQ(st["wifi"]["beacons"], 12);
    EXPECT_EQ(st["wifi"]["positions"], 3);
    EXPECT_EQ(st["ap_map"]["file"], "/tmp/a.sqlite");
    EXPECT_EQ(st["ap_map"]["state"], "open");
    EXPECT_EQ(st["ap_map"]["entries"], 4);
    EXPECT_EQ(st["ap_map"]["last_revision"], 17);
    EXPECT_EQ(st["ap_map"]["counters"]["commits"], 2);
    EXPECT_FALSE(st["ap_map"].contains("last_error"));
    s.ap_map.reset();
    EXPECT_FALSE(parse_line(proto::encode_status(s)).contains("ap_map"));
}

TEST(ApMapProtocol, WifiFixIsATpvMarkedWifi) {
    auto f = sample_fix();
    f.source = seampos::engine::FixSource::Wifi;
    f.mode = seampos::hal::FixMode::Fix2D;
    const json j = parse_line(proto::encode_tpv(f));
    EXPECT_EQ(j["class"], "TPV");
    EXPECT_EQ(j["source"], "wifi");
    EXPECT_EQ(j["mode"], 2);
    EXPECT_DOUBLE_EQ(j["lat"].get<double>(), 51.5);
    EXPECT_FALSE(j.contains("altHAE"));
}
