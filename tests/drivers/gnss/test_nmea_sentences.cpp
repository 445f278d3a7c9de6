// Sentence-level decoding: checksums, framing of garbage, each sentence type and talker.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "framed.hpp"
#include "drivers/gnss/nmea.hpp"

namespace seampos::drivers::gnss::nmea {
namespace {

using gnss::test::framed;

template <class T>
T decode_as(const std::string& s) {
    const DecodeResult r = decode_sentence(s);
    EXPECT_EQ(r.error, DecodeError::None) << s << ": " << to_string(r.error);
    if (!r.sentence || !std::holds_alternative<T>(*r.sentence)) {
        ADD_FAILURE() << "wrong type for " << s;
        return T{};
    }
    return std::get<T>(*r.sentence);
}

constexpr std::int64_t kNsPerS = 1'000'000'000;

TEST(NmeaChecksum, RealSentenceVerifies) {
    // From a Garmin 17N log, checksum as the receiver sent it.
    const std::string s = "$GPRMC,093802,A,5213.1439,N,02100.6511,E,000.0,226.0,160305,004.2,E,D*15";
    EXPECT_EQ(decode_sentence(s).error, DecodeError::None);
    EXPECT_EQ(checksum(s.substr(1, s.size() - 4)), 0x15);
}

TEST(NmeaChecksum, MissingWrongAndLowercase) {
    const std::string good = framed("GPGGA,093802,5213.1439,N,02100.6511,E,2,10,0.9,137.2,M,36.2,M,,");
    EXPECT_EQ(decode_sentence(good.substr(0, good.size() - 3)).error, DecodeError::NoChecksum);
    std::string bad = good;
    bad[bad.size() - 1] = bad[bad.size() - 1] == '0' ? '1' : '0';
    EXPECT_EQ(decode_sentence(bad).error, DecodeError::BadChecksum);
    std::string lower = good;
    for (std::size_t i = lower.size() - 2; i < lower.size(); ++i) {
        lower[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(lower[i])));
    }
    EXPECT_EQ(decode_sentence(lower).error, DecodeError::None);
    EXPECT_EQ(decode_sentence("$GPGGA*").error, DecodeError::NoChecksum);
    EXPECT_EQ(decode_sentence("").error, DecodeError::Malformed);
}

TEST(NmeaChecksum, TooLongIsRejected) {
    const std::string s = framed("GPTXT," + std::string(kMaxSentenceChars, 'A'));
    EXPECT_EQ(decode_sentence(s).error, DecodeError::TooLong);
}

TEST(NmeaSplit, GarbagePrefixAndRunTogetherSentences) {
    const std::string rmc = framed("GPRMC,175737,A,5125.8701,N,00524.2297,E,2.5,244.6,200610,,");
    const std::string gsa = framed("GPGSA,A,1,,,,,,,,,,,,,,,");
    std::vector<LinePiece> pieces;
    const std::string prefixed = "r" + rmc;
    ASSERT_TRUE(split_line(prefixed, pieces));
    ASSERT_EQ(pieces.size(), 1U);
    EXPECT_EQ(pieces[0].kind, LinePiece::Kind::Sentence);
    EXPECT_EQ(pieces[0].text, rmc);

    const std::string glued = "\x01\xff$$junk" + gsa + rmc + "\r";
    ASSERT_TRUE(split_line(glued, pieces));
    ASSERT_EQ(pieces.size(), 4U);  // "$", "$junk", gsa, rmc
    EXPECT_EQ(pieces[0].kind, LinePiece::Kind::NoChecksum);
    EXPECT_EQ(pieces[1].kind, LinePiece::Kind::NoChecksum);
    EXPECT_EQ(pieces[2].text, gsa);
    EXPECT_EQ(pieces[3].text, rmc);
}

TEST(NmeaSplit, TruncatedSentenceBeforeCompleteOne) {
    const std::string gll = framed("GPGLL,2638.1728,N,08011.3893,W,030131.000,A,A");
    std::vector<LinePiece> pieces;
    const std::string collided = "$GPGGA,030130" + gll;
    ASSERT_TRUE(split_line(collided, pieces));
    ASSERT_EQ(pieces.size(), 2U);
    EXPECT_EQ(pieces[0].kind, LinePiece::Kind::NoChecksum);
    EXPECT_EQ(pieces[1].text, gll);
    std::string bad = gll;
    bad[10] = '9';
    ASSERT_TRUE(split_line(bad, pieces));
    ASSERT_EQ(pieces.size(), 1U);
    EXPECT_EQ(pieces[0].kind, LinePiece::Kind::BadChecksum);
    EXPECT_FALSE(split_line("+ 6: 28 (.....)", pieces));
}

TEST(NmeaGga, FullHighPrecisionAndEmpty) {
    const Gga g = decode_as<Gga>(framed(
        "GNGGA,014500.00,4404.13060238,N,12118.84467772,W,2,12,0.58,1129.913,M,-21.350,M,,0000"));
    EXPECT_EQ(g.talker, "GN");
    ASSERT_TRUE(g.time);
    EXPECT_EQ(g.time->count(), (1 * 3600 + 45 * 60) * kNsPerS);
    EXPECT_NEAR(*g.lat_deg, 44.0 + 4.13060238 / 60.0, 1e-12);
    EXPECT_NEAR(*g.lon_deg, -(121.0 + 18.84467772 / 60.0), 1e-12);
    EXPECT_EQ(*g.quality, hal::GnssQuality::Differential);
    EXPECT_EQ(*g.sats_used, 12);
    EXPECT_DOUBLE_EQ(*g.alt_msl_m, 1129.913);
    EXPECT_DOUBLE_EQ(*g.geoid_sep_m, -21.35);

    const Gga e = decode_as<Gga>(framed("GPGGA,,,,,,0,00,99.99,,,,,,"));
    EXPECT_FALSE(e.time);
    EXPECT_FALSE(e.lat_deg);
    EXPECT_FALSE(e.alt_msl_m);
    EXPECT_EQ(*e.quality, hal::GnssQuality::Invalid);
}

TEST(NmeaGga, BadFieldsAreMalformed) {
    EXPECT_EQ(decode_sentence(framed("GPGGA,0930xx,5213.1,N,02100.6,E,1,10,0.9,1,M,1,M,,")).error,
              DecodeError::Malformed);
    EXPECT_EQ(decode_sentence(framed("GPGGA,093000,5213.1,Q,02100.6,E,1,10,0.9,1,M,1,M,,")).error,
              DecodeError::Malformed);
    EXPECT_EQ(decode_sentence(framed("GPGGA,093000,5261.0,N,02100.6,E,1,10,0.9,1,M,1,M,,")).error,
              DecodeError::Malformed);  // 61 minutes
    EXPECT_EQ(decode_sentence(framed("GPGGA,250000,5213.1,N,02100.6,E,1,10,0.9,1,M,1,M,,")).error,
              DecodeError::Malformed);
    EXPECT_EQ(decode_sentence(framed("GPGGA,093000,5213.1,N,02100.6,E,9,10,0.9,1,M,1,M,,")).error,
              DecodeError::Malformed);
    EXPECT_EQ(decode_sentence(framed("GPGGA,093000,nan,N,02100.6,E,1,10,0.9,1,M,1,M,,")).error,
              DecodeError::Malformed);
}

TEST(NmeaRmc, SpeedDateMagvarAndFraction) {
    const Rmc r = decode_as<Rmc>(
        framed("GPRMC,000231.42,A,4829.0005,N,00022.0016,E,0.16,212.28,220899,0.3,W,A"));
    EXPECT_TRUE(r.valid);
    EXPECT_EQ(r.mode_indicator, 'A');
    EXPECT_EQ(r.time->count(), 151 * kNsPerS + 420'000'000);
    EXPECT_NEAR(*r.speed_mps, 0.16 * 1852.0 / 3600.0, 1e-12);
    EXPECT_DOUBLE_EQ(*r.track_deg, 212.28);
    EXPECT_DOUBLE_EQ(*r.magvar_deg, -0.3);
    ASSERT_TRUE(r.date.date);
    EXPECT_EQ(*r.date.date, std::chrono::year{1999} / 8 / 22);

    const Rmc bad_year = decode_as<Rmc>(
        framed("GPRMC,000231.099,A,4829.0005,N,00022.0015,E,0.15,212.28,2208-1,,,A"));
    EXPECT_TRUE(bad_year.date.malformed);
    EXPECT_FALSE(bad_year.date.date);
    EXPECT_TRUE(bad_year.lat_deg);

    const Rmc v = decode_as<Rmc>(framed("GPRMC,,V,,,,,,,,,,N"));
    EXPECT_FALSE(v.valid);
    EXPECT_FALSE(v.time);
    EXPECT_FALSE(v.date.date);
    EXPECT_FALSE(v.date.malformed);
    const Rmc y2k = decode_as<Rmc>(framed("GPRMC,120000,A,0000.0,S,00000.0,W,,,010100,,"));
    EXPECT_EQ(*y2k.date.date, std::chrono::year{2000} / 1 / 1);
}

TEST(NmeaGsa, PrnsDopsAndSystemId) {
    const Gsa g = decode_as<Gsa>(framed("GNGSA,A,3,80,70,73,79,69,71,,,,,,,1.71,1.01,1.38,2"));
    EXPECT_EQ(*g.fix_type, 3);
    EXPECT_EQ(g.prns, (std::vector<int>{80, 70, 73, 79, 69, 71}));
    EXPECT_DOUBLE_EQ(*g.pdop, 1.71);
    EXPECT_DOUBLE_EQ(*g.hdop, 1.01);
    EXPECT_DOUBLE_EQ(*g.vdop, 1.38);
    EXPECT_EQ(*g.system_id, 2);
    const Gsa old = decode_as<Gsa>(framed("GPGSA,A,1,,,,,,,,,,,,,,,"));
    EXPECT_EQ(*old.fix_type, 1);
    EXPECT_TRUE(old.prns.empty());
    EXPECT_FALSE(old.system_id);
}

TEST(NmeaGsv, SatellitesTalkersAndSignalId) {
    const Gsv g = decode_as<Gsv>(framed("GPGSV,4,4,16,30,12,249,17,46,31,150,,48,38,197,,51,37,160,"));
    EXPECT_EQ(g.total, 4);
    EXPECT_EQ(g.index, 4);
    EXPECT_EQ(*g.in_view, 16);
    ASSERT_EQ(g.satellites.size(), 4U);
    EXPECT_EQ(g.satellites[0].prn, 30);
    EXPECT_EQ(g.satellites[0].gnss, "GP");
    EXPECT_DOUBLE_EQ(*g.satellites[0].snr_dbhz, 17.0);
    EXPECT_FALSE(g.satellites[1].snr_dbhz);
    const Gsv s = decode_as<Gsv>(framed("GLGSV,3,3,10,67,23,143,22,88,00,084,,1"));
    EXPECT_EQ(*s.signal_id, 1);
    ASSERT_EQ(s.satellites.size(), 2U);
    EXPECT_EQ(s.satellites[1].gnss, "GL");
    const Gsv bd = decode_as<Gsv>(framed("BDGSV,1,1,01,08,09,030,39"));
    EXPECT_EQ(bd.satellites[0].gnss, "GB");
    const Gsv none = decode_as<Gsv>(framed("GPGSV,1,1,00"));
    EXPECT_TRUE(none.satellites.empty());
    EXPECT_EQ(decode_sentence(framed("GPGSV,1,2,00")).error, DecodeError::Malformed);
}

TEST(NmeaTalkers, EveryTalkerDecodes) {
    for (const char* t : {"GP", "GL", "GA", "GB", "BD", "GQ", "GN", "GI"}) {
        const Gga g = decode_as<Gga>(framed(std::string(t) + "GGA,120000,0100.0,N,00100.0,E,1,5,1,1,M,1,M,,"));
        EXPECT_EQ(g.talker, t);
    }
    EXPECT_EQ(gnss_of_talker("BD"), "GB");
    EXPECT_EQ(gnss_of_talker("PQ"), "GQ");
    EXPECT_EQ(gnss_of_talker("GI"), "GI");
    EXPECT_EQ(decode_sentence(framed("PGRME,1.7,M,2.4,M,3.0,M")).error, DecodeError::Unsupported);
    EXPECT_EQ(decode_sentence(framed("GPTXT,01,01,02,ANTSTATUS=OK")).error, DecodeError::Unsupported);
    EXPECT_EQ(decode_sentence(framed("gpgga,1")).error, DecodeError::Malformed);
}

TEST(NmeaGst, ErrorStats) {
    const Gst g = decode_as<Gst>(framed("GPGST,112257.00,0.387,317.719,3.872,1.791,317.563,10.659,180.746"));
    EXPECT_EQ(g.time->count(), (11 * 3600 + 22 * 60 + 57) * kNsPerS);
    EXPECT_DOUBLE_EQ(*g.errors.rms_range_m, 0.387);
    EXPECT_DOUBLE_EQ(*g.errors.major_orientation_deg, 1.791);
    EXPECT_DOUBLE_EQ(*g.errors.std_alt_m, 180.746);
}

TEST(NmeaZda, DateAndTime) {
    const Zda z = decode_as<Zda>(framed("GPZDA,112257.00,22,03,2012,,"));
    EXPECT_EQ(*z.date.date, std::chrono::year{2012} / 3 / 22);
    EXPECT_EQ(z.time->count(), (11 * 3600 + 22 * 60 + 57) * kNsPerS);
    EXPECT_TRUE(decode_as<Zda>(framed("GPZDA,112257.00,31,02,2012,,")).date.malformed);
    EXPECT_FALSE(decode_as<Zda>(framed("GPZDA,,,,,,")).date.date);
}

TEST(NmeaVtg, KmhPreferredAndOldFormat) {
    const Vtg v = decode_as<Vtg>(framed("GPVTG,339.1,T,333.5,M,0.1,N,3.6,K,A"));
    EXPECT_DOUBLE_EQ(*v.track_deg, 339.1);
    EXPECT_NEAR(*v.speed_mps, 1.0, 1e-12);
    EXPECT_EQ(v.mode_indicator, 'A');
    const Vtg kn = decode_as<Vtg>(framed("GPVTG,,T,,M,1.0,N,,K,A"));
    EXPECT_NEAR(*kn.speed_mps, 1852.0 / 3600.0, 1e-12);
    EXPECT_FALSE(kn.track_deg);
    const Vtg old = decode_as<Vtg>(framed("GPVTG,054.7,034.4,005.5,010.2"));
    EXPECT_DOUBLE_EQ(*old.track_deg, 54.7);
    EXPECT_NEAR(*old.speed_mps, 10.2 / 3.6, 1e-12);
}

TEST(NmeaGll, PositionStatus) {
    const Gll g = decode_as<Gll>(framed("GPGLL,3844.24011,N,00908.43828,W,112257.00,A,A"));
    EXPECT_TRUE(g.valid);
    EXPECT_NEAR(*g.lon_deg, -(9.0 + 8.43828 / 60.0), 1e-12);
    EXPECT_FALSE(decode_as<Gll>(framed("GPGLL,,,,,001901.00,V,N")).valid);
}

TEST(NmeaGns, ModeAndAltitude) {
    const Gns g = decode_as<Gns>(framed("GNGNS,043539.00,4333.190206,N,00127.618380,E,AAAAN,14,1.3,250.8,50.0,,,V"));
    EXPECT_TRUE(g.valid());
    EXPECT_EQ(g.mode, "AAAAN");
    EXPECT_EQ(*g.sats_used, 14);
    EXPECT_DOUBLE_EQ(*g.alt_msl_m, 250.8);
    EXPECT_DOUBLE_EQ(*g.geoid_sep_m, 50.0);
    EXPECT_FALSE(decode_as<Gns>(framed("GNGNS,043539.00,,,,,NN,00,,,,,,V")).valid());
}

}  // namespace
}  // namespace seampos::drivers::gnss::nmea
