#include <gtest/gtest.h>

#include "drivers/replay/recording.hpp"
#include "support.hpp"

namespace seampos {
namespace {

using drivers::replay::Manifest;
using drivers::replay::parse_manifest;
using drivers::replay::RecordingError;
using test::TempDir;
using test::write_file;

constexpr const char* kGood = R"({
  "format": "seampos-recording", "version": 1, "created_by": "test",
  "origin": {"lat_deg": 51.5, "lon_deg": -0.25, "h_m": 12.5},
  "future_key": {"anything": [1, 2, 3]},
  "devices": [
    {"id": "dev0", "bd_addr": "00:11:22:AA:bb:55", "wifi_mac": null,
     "streams": ["gnss.nmea", "pps.csv"], "nmea": {"initial_date": "2015-04-13"}, "extra": 1},
    {"id": "dev1", "streams": []}
  ],
  "truth": "truth.csv"
})";

std::string error_of(std::string_view text) {
    try {
        parse_manifest(text, "recording.json");
    } catch (const RecordingError& e) {
        return e.what();
    }
    return "";
}

TEST(Manifest, ParsesEveryFieldAndIgnoresUnknownKeys) {
    const Manifest m = parse_manifest(kGood, "x");
    EXPECT_EQ(m.created_by, "test");
    ASSERT_TRUE(m.origin.has_value());
    EXPECT_DOUBLE_EQ(m.origin->lat_deg, 51.5);
    EXPECT_DOUBLE_EQ(m.origin->lon_deg, -0.25);
    EXPECT_DOUBLE_EQ(m.origin->h_m, 12.5);
    ASSERT_EQ(m.devices.size(), 2u);
    const auto& d = m.devices[0];
    EXPECT_EQ(d.id, "dev0");
    EXPECT_EQ(d.bd_addr, (hal::BdAddr{0x00, 0x11, 0x22, 0xaa, 0xbb, 0x55}));
    EXPECT_FALSE(d.wifi_mac.has_value());
    EXPECT_TRUE(d.has_stream("gnss.nmea"));
    EXPECT_TRUE(d.has_stream("pps.csv"));
    EXPECT_FALSE(d.has_stream("wifi.pcap"));
    ASSERT_TRUE(d.nmea_initial_date.has_value());
    EXPECT_EQ(drivers::replay::format_iso_date(*d.nmea_initial_date), "2015-04-13");
    EXPECT_FALSE(m.devices[1].nmea_initial_date.has_value());
    EXPECT_EQ(m.truth.value_or(""), "truth.csv");
    EXPECT_FALSE(m.aps.has_value());
    EXPECT_EQ(m.find_device("dev1"), &m.devices[1]);
    EXPECT_EQ(m.find_device("dev2"), nullptr);
}

TEST(Manifest, WrittenTextReadsBackTheSame) {
    const Manifest m = parse_manifest(kGood, "x");
    const std::string text = drivers::replay::manifest_to_json(m);
    const Manifest again = parse_manifest(text, "y");
    EXPECT_EQ(drivers::replay::manifest_to_json(again), text);
    EXPECT_EQ(again.devices[0].streams, m.devices[0].streams);
    EXPECT_EQ(text.find("future_key"), std::string::npos);
    EXPECT_NE(text.find(R"("bd_addr": "00:11:22:aa:bb:55")"), std::string::npos) << text;  // lower case
}

TEST(Manifest, AddressesReadEitherCaseAndRefuseOtherText) {
    const std::string head = R"({"format":"seampos-recording","version":1,"devices":[{"id":"a",)";
    const Manifest m = parse_manifest(head + R"("wifi_mac":"02:5E:A0:02:00:0A","bd_addr":""}]})", "x");
    EXPECT_EQ(m.devices[0].wifi_mac, (hal::MacAddress{0x02, 0x5e, 0xa0, 0x02, 0x00, 0x0a}));
    EXPECT_FALSE(m.devices[0].bd_addr.has_value());  // an empty string, as older simulators wrote
    EXPECT_NE(error_of(head + R"("wifi_mac":"02:5E:A0:02:00"}]})").find("\"wifi_mac\" must be an address"),
              std::string::npos);
    EXPECT_NE(error_of(head + R"("bd_addr":"zz:11:22:33:44:55"}]})").find("\"bd_addr\""), std::string::npos);
}

TEST(Manifest, RejectsOtherFormatsWithAClearMessage) {
    EXPECT_NE(error_of(R"({"format":"gpsd-log","version":1,"devices":[]})").find("not a seampos recording"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"version":1,"devices":[]})").find("missing"), std::string::npos);
    EXPECT_NE(error_of("[1,2]").find("JSON object"), std::string::npos);
    EXPECT_NE(error_of("{not json").find("invalid JSON"), std::string::npos);
    EXPECT_EQ(error_of("{not json").rfind("recording.json:", 0), 0u);  // names the file
}

TEST(Manifest, RejectsANewerMajorVersion) {
    const std::string e = error_of(R"({"format":"seampos-recording","version":2,"devices":[]})");
    EXPECT_NE(e.find("version 2 is newer"), std::string::npos) << e;
    EXPECT_NE(error_of(R"({"format":"seampos-recording","version":0,"devices":[]})").find("invalid"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"format":"seampos-recording","version":"1","devices":[]})").find("integer"),
              std::string::npos);
}

TEST(Manifest, RejectsMissingOrBadFields) {
    const std::string head = R"({"format":"seampos-recording","version":1,)";
    EXPECT_NE(error_of(head + R"("x":1})").find("\"devices\""), std::string::npos);
    EXPECT_NE(error_of(head + R"("devices":[{"streams":[]}]})").find("devices[0]"), std::string::npos);
    EXPECT_NE(error_of(head + R"("devices":[{"id":"../etc"}]})").find("\"id\""), std::string::npos);
    EXPECT_NE(error_of(head + R"("devices":[{"id":"a"},{"id":"a"}]})").find("twice"), std::string::npos);
    EXPECT_NE(error_of(head + R"("devices":[{"id":"a","nmea":{"initial_date":"2015-02-30"}}]})")
                  .find("initial_date"),
              std::string::npos);
    EXPECT_NE(error_of(head + R"("origin":{"lat_deg":1},"devices":[]})").find("lon_deg"), std::string::npos);
    EXPECT_NE(error_of(head + R"("devices":[{"id":"a","streams":"gnss.nmea"}]})").find("streams"),
              std::string::npos);
}

TEST(Manifest, ReadManifestNamesTheMissingFile) {
    TempDir dir;
    try {
        drivers::replay::read_manifest(dir.path());
        FAIL() << "expected RecordingError";
    } catch (const RecordingError& e) {
        EXPECT_NE(std::string(e.what()).find((dir.path() / "recording.json").string()), std::string::npos);
    }
}

TEST(RecordFiles, BadNmeaLinesAreCountedWithTheirLineNumbers) {
    TempDir dir;
    const auto file = dir / "gnss.nmea";
    write_file(file,
               "100 $GPGGA,1*00\n"   // 1 ok
               "abc $GPGGA\n"        // 2 bad time
               "\n"                  // 3 empty
               "200\n"               // 4 no space
               "+300 x\n"            // 5 sign not allowed
               "99999999999999999999 x\n"  // 6 overflows int64
               "400 \r\x01\xff odd\n"      // 7 ok, odd bytes kept
               "500 trunc");               // 8 no LF
    const auto f = drivers::replay::read_nmea_file(file);
    ASSERT_EQ(f.records.size(), 2u);
    EXPECT_EQ(hal::to_ns(f.records[0].t_rx), 100);
    EXPECT_EQ(f.records[0].line, "$GPGGA,1*00");
    EXPECT_EQ(f.records[1].line, "\r\x01\xff odd");
    EXPECT_EQ(f.report.records, 2u);
    EXPECT_EQ(f.report.bad, 6u);
    std::vector<std::size_t> lines;
    for (const auto& b : f.report.bad_lines) lines.push_back(b.line);
    EXPECT_EQ(lines, (std::vector<std::size_t>{2, 3, 4, 5, 6, 8}));
    EXPECT_EQ(f.report.bad_lines[0].to_string().rfind(file.string() + ":2: ", 0), 0u);
}

TEST(RecordFiles, PpsCsvRowsAndBadRows) {
    TempDir dir;
    const auto file = dir / "pps.csv";
    write_file(file, "t_assert_ns,sequence\n1000,1\n2000,2\nx,3\n3000\n4000,4\n");
    drivers::replay::ReadReport report;
    const auto edges = drivers::replay::read_pps_csv(file, "dev0", report);
    ASSERT_EQ(edges.size(), 3u);
    EXPECT_EQ(hal::to_ns(edges[2].t_assert), 4000);
    EXPECT_EQ(edges[2].sequence, 4u);
    EXPECT_EQ(edges[0].device, "dev0");
    EXPECT_EQ(report.bad, 2u);
    EXPECT_EQ(report.bad_lines.at(0).line, 4u);
    write_file(file, "time,sequence\n1,1\n");
    EXPECT_THROW(drivers::replay::read_pps_csv(file, "dev0", report), RecordingError);
}

TEST(RecordFiles, TruthColumnsAreFoundByNameAndExtrasIgnored) {
    TempDir dir;
    const auto file = dir / "truth.csv";
    write_file(file,
               "device,zone,t_ns,up_m,east_m,north_m\n"
               "dev0,outdoors,1700000000000000000,0.5,1.25,-2.5\n"
               "dev1,1 wall,1700000000100000000,0,3,4\n"
               "dev1,1 wall,notanumber,0,3,4\n");
    drivers::replay::ReadReport report;
    const auto rows = drivers::replay::read_truth_csv(file, report);
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0].device, "dev0");
    EXPECT_EQ(hal::to_ns(rows[0].t), 1700000000000000000);
    EXPECT_DOUBLE_EQ(rows[0].east_m, 1.25);
    EXPECT_DOUBLE_EQ(rows[0].north_m, -2.5);
    EXPECT_DOUBLE_EQ(rows[0].up_m, 0.5);
    EXPECT_EQ(rows[1].device, "dev1");
    EXPECT_EQ(report.bad, 1u);
    EXPECT_EQ(report.bad_lines.at(0).line, 4u);
}

TEST(RecordFiles, NmeaRecordFormatRefusesAnLf) {
    EXPECT_EQ(drivers::replay::format_nmea_record(hal::mono_from_ns(42), "a b\r").value_or(""), "42 a b\r\n");
    EXPECT_FALSE(drivers::replay::format_nmea_record(hal::mono_from_ns(42), "a\nb").has_value());
}

}  // namespace
}  // namespace seampos
