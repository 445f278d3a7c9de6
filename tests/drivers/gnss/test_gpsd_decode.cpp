// gpsd_decode: libgps state filled by hand (as libgps leaves it after a TPV, SKY
// or GST) converted to hal measurements; the line classifier.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "drivers/gnss/gpsd_decode.hpp"

namespace seampos {
namespace {

using namespace drivers::gnss;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// libgps marks every absent double NaN; start from that state, as libgps does.
std::unique_ptr<gps_data_t> cleared() {
    auto d = std::make_unique<gps_data_t>();
    *d = gps_data_t{};
    gps_clear_fix(&d->fix);
    gps_clear_dop(&d->dop);
    return d;
}

// The first full TPV of gpsd's mt3339 regression output.
void fill_mt3339_tpv(gps_data_t& d) {
    d.fix.mode = MODE_3D;
    d.fix.status = STATUS_DGPS_FIX;
    d.fix.time = {1428956800, 0};  // 2015-04-13T20:26:40Z
    d.fix.latitude = 44.068843333;
    d.fix.longitude = -121.314191667;
    d.fix.altHAE = 1108.1;
    d.fix.altMSL = 1127.7;
    d.fix.geoid_sep = -19.6;
    d.fix.speed = 0.015;
    d.fix.track = 225.97;
    d.fix.magnetic_var = 14.4;
    d.fix.epx = 3.0;
    d.fix.epy = 4.0;
    d.fix.epv = 7.533;
}

const hal::MonoTime kRx = hal::mono_from_ns(5'000'000'000);

TEST(GpsdDecode, TpvCarriesPositionTimeAndHeights) {
    auto d = cleared();
    fill_mt3339_tpv(*d);
    d->dop.hdop = 0.98;
    d->dop.vdop = 1.31;
    d->dop.pdop = 1.64;
    d->satellites_used = 10;
    const auto fix = decode_tpv(*d, "gnss0", kRx, std::nullopt);
    ASSERT_TRUE(fix);
    EXPECT_EQ(fix->device, "gnss0");
    EXPECT_EQ(fix->t_rx, kRx);
    ASSERT_TRUE(fix->t_utc);
    EXPECT_EQ(hal::to_ns(*fix->t_utc), 1428956800LL * hal::kNsPerSecond);
    EXPECT_EQ(fix->mode, hal::FixMode::Fix3D);
    EXPECT_EQ(fix->quality, hal::GnssQuality::Differential);
    EXPECT_DOUBLE_EQ(*fix->lat_deg, 44.068843333);
    EXPECT_DOUBLE_EQ(*fix->lon_deg, -121.314191667);
    EXPECT_DOUBLE_EQ(*fix->alt_msl_m, 1127.7);
    EXPECT_DOUBLE_EQ(*fix->geoid_sep_m, -19.6);
    EXPECT_DOUBLE_EQ(*fix->speed_mps, 0.015);
    EXPECT_DOUBLE_EQ(*fix->track_deg, 225.97);
    EXPECT_DOUBLE_EQ(*fix->magvar_deg, 14.4);
    EXPECT_DOUBLE_EQ(*fix->hdop, 0.98);
    EXPECT_DOUBLE_EQ(*fix->vdop, 1.31);
    EXPECT_DOUBLE_EQ(*fix->pdop, 1.64);
    EXPECT_EQ(fix->sats_used, 10);
    EXPECT_FALSE(fix->errors) << "ep* are not errors unless asked";
}

TEST(GpsdDecode, MslFromHaeWhenOnlyHaeIsGiven) {
    auto d = cleared();
    fill_mt3339_tpv(*d);
    d->fix.altMSL = kNaN;
    const auto fix = decode_tpv(*d, "g", kRx, std::nullopt);
    ASSERT_TRUE(fix && fix->alt_msl_m);
    EXPECT_NEAR(*fix->alt_msl_m, 1108.1 + 19.6, 1e-9);
}

TEST(GpsdDecode, TwoDFixHasNoHeightAndNoFixHasNoPosition) {
    auto d = cleared();
    fill_mt3339_tpv(*d);
    d->fix.mode = MODE_2D;
    auto fix = decode_tpv(*d, "g", kRx, std::nullopt);
    ASSERT_TRUE(fix);
    EXPECT_TRUE(fix->lat_deg);
    EXPECT_FALSE(fix->alt_msl_m);
    d->fix.mode = MODE_NO_FIX;
    fix = decode_tpv(*d, "g", kRx, std::nullopt);
    ASSERT_TRUE(fix);
    EXPECT_EQ(fix->mode, hal::FixMode::NoFix);
    EXPECT_EQ(fix->quality, hal::GnssQuality::Invalid);
    EXPECT_FALSE(fix->lat_deg);
    EXPECT_FALSE(fix->lon_deg);
    d->fix.mode = MODE_NOT_SEEN;
    EXPECT_FALSE(decode_tpv(*d, "g", kRx, std::nullopt));
    d->fix.mode = 7;
    EXPECT_FALSE(decode_tpv(*d, "g", kRx, std::nullopt));
}

TEST(GpsdDecode, AbsentAndOutOfRangeFieldsStayEmpty) {
    auto d = cleared();
    d->fix.mode = MODE_2D;
    d->fix.latitude = 91.0;  // not a latitude
    d->fix.longitude = std::numeric_limits<double>::infinity();
    const auto fix = decode_tpv(*d, "g", kRx, std::nullopt);
    ASSERT_TRUE(fix);
    EXPECT_FALSE(fix->t_utc);
    EXPECT_FALSE(fix->lat_deg);
    EXPECT_FALSE(fix->lon_deg);
    EXPECT_FALSE(fix->speed_mps);
    EXPECT_FALSE(fix->hdop);
    EXPECT_FALSE(fix->sats_used);
}

TEST(GpsdDecode, EpErrorsAreNinetyFivePercentOverOnePointNineSix) {
    auto d = cleared();
    fill_mt3339_tpv(*d);
    const auto fix = decode_tpv(*d, "g", kRx, std::nullopt, GpsdDecodeOptions{true});
    ASSERT_TRUE(fix && fix->errors);
    EXPECT_NEAR(*fix->errors->std_lon_m, 3.0 / 1.96, 1e-12);
    EXPECT_NEAR(*fix->errors->std_lat_m, 4.0 / 1.96, 1e-12);
    EXPECT_NEAR(*fix->errors->std_alt_m, 7.533 / 1.96, 1e-12);
    EXPECT_FALSE(fix->errors->std_major_m);
}

TEST(GpsdDecode, GstWinsOverEp) {
    auto d = cleared();
    d->gst.utctime = {1428956800, 0};
    d->gst.rms_deviation = 7.2;
    d->gst.smajor_deviation = 3.5;
    d->gst.sminor_deviation = 1.25;
    d->gst.smajor_orientation = 32.0;
    d->gst.lat_err_deviation = 2.0;
    d->gst.lon_err_deviation = 1.5;
    d->gst.alt_err_deviation = kNaN;
    const auto gst = decode_gst(*d);
    ASSERT_TRUE(gst);
    EXPECT_DOUBLE_EQ(*gst->std_major_m, 3.5);
    EXPECT_DOUBLE_EQ(*gst->major_orientation_deg, 32.0);
    EXPECT_FALSE(gst->std_alt_m);
    fill_mt3339_tpv(*d);
    const auto fix = decode_tpv(*d, "g", kRx, gst, GpsdDecodeOptions{true});
    ASSERT_TRUE(fix && fix->errors);
    EXPECT_DOUBLE_EQ(*fix->errors->std_lat_m, 2.0);
    EXPECT_DOUBLE_EQ(*fix->errors->std_lon_m, 1.5);
}

TEST(GpsdDecode, GstWithNothingFiniteIsNothing) {
    auto d = cleared();
    d->gst.rms_deviation = kNaN;
    d->gst.smajor_deviation = kNaN;
    d->gst.sminor_deviation = kNaN;
    d->gst.smajor_orientation = kNaN;
    d->gst.lat_err_deviation = kNaN;
    d->gst.lon_err_deviation = -1.0;
    d->gst.alt_err_deviation = kNaN;
    EXPECT_FALSE(decode_gst(*d));
}

TEST(GpsdDecode, GstMatchesOnlyItsOwnOrThePreviousEpoch) {
    const auto t = hal::utc_from_ns(1428956800LL * hal::kNsPerSecond);
    EXPECT_TRUE(gst_matches_fix(t, t));
    EXPECT_TRUE(gst_matches_fix(t, t + hal::Duration(1'000'000'000)));
    EXPECT_FALSE(gst_matches_fix(t, t + hal::Duration(1'000'000'001)));
    EXPECT_FALSE(gst_matches_fix(std::nullopt, t));
    EXPECT_FALSE(gst_matches_fix(t, std::nullopt));
}

TEST(GpsdDecode, SkyListsSatellitesWithTheirSystems) {
    auto d = cleared();
    d->skyview_time = {1428956803, 0};
    d->satellites_visible = 3;
    d->skyview[0] = satellite_t{};
    d->skyview[0].PRN = 9;
    d->skyview[0].gnssid = GNSSID_GPS;
    d->skyview[0].elevation = 88.0;
    d->skyview[0].azimuth = 89.0;
    d->skyview[0].ss = 31.0;
    d->skyview[0].used = true;
    d->skyview[1] = satellite_t{};
    d->skyview[1].PRN = 70;
    d->skyview[1].gnssid = GNSSID_GLO;
    d->skyview[1].elevation = kNaN;
    d->skyview[1].azimuth = kNaN;
    d->skyview[1].ss = -1.0;  // not reported
    d->skyview[2] = satellite_t{};
    d->skyview[2].PRN = 0;    // empty slot
    d->dop.hdop = 0.84;
    const auto sky = decode_sky(*d, "gnss0", kRx);
    ASSERT_TRUE(sky);
    ASSERT_EQ(sky->satellites.size(), 2U);
    EXPECT_EQ(sky->satellites[0].gnss, "GP");
    EXPECT_EQ(sky->satellites[0].prn, 9);
    EXPECT_DOUBLE_EQ(*sky->satellites[0].snr_dbhz, 31.0);
    EXPECT_TRUE(sky->satellites[0].used);
    EXPECT_EQ(sky->satellites[1].gnss, "GL");
    EXPECT_FALSE(sky->satellites[1].elevation_deg);
    EXPECT_FALSE(sky->satellites[1].snr_dbhz);
    EXPECT_FALSE(sky->satellites[1].used);
    EXPECT_DOUBLE_EQ(*sky->hdop, 0.84);
    ASSERT_TRUE(sky->t_utc);
    EXPECT_EQ(hal::to_ns(*sky->t_utc), 1428956803LL * hal::kNsPerSecond);
    d->satellites_visible = 0;
    EXPECT_FALSE(decode_sky(*d, "gnss0", kRx));
}

TEST(GpsdDecode, StatusMapsToGgaQuality) {
    EXPECT_EQ(quality_from_gpsd_status(STATUS_FIX), hal::GnssQuality::Autonomous);
    EXPECT_EQ(quality_from_gpsd_status(STATUS_RTK_FIX), hal::GnssQuality::RtkFixed);
    EXPECT_EQ(quality_from_gpsd_status(STATUS_RTK_FLT), hal::GnssQuality::RtkFloat);
    EXPECT_EQ(quality_from_gpsd_status(STATUS_DR), hal::GnssQuality::DeadReckoning);
    EXPECT_FALSE(quality_from_gpsd_status(42));
}

TEST(GpsdDecode, TimespecValidation) {
    EXPECT_FALSE(utc_from_timespec({0, 0}));
    EXPECT_FALSE(utc_from_timespec({10, -1}));
    EXPECT_FALSE(utc_from_timespec({10, 1'000'000'000}));
    EXPECT_EQ(hal::to_ns(*utc_from_timespec({1, 5})), 1'000'000'005);
}

TEST(GpsdDecode, ClassifiesGpsdLines) {
    EXPECT_EQ(classify_gpsd_line(R"({"class":"TPV","device":"/dev/pts/3","mode":3})"), GpsdClass::Tpv);
    EXPECT_EQ(classify_gpsd_line(R"({"class":"SKY","satellites":[]})"), GpsdClass::Sky);
    EXPECT_EQ(classify_gpsd_line(R"({"class": "GST"})"), GpsdClass::Gst);
    EXPECT_EQ(classify_gpsd_line(R"({"class":"VERSION","release":"3.22"})"), GpsdClass::Version);
    EXPECT_EQ(classify_gpsd_line(R"({"class":"ERROR","message":"x"})"), GpsdClass::Error);
    EXPECT_EQ(classify_gpsd_line("$GPGGA,202640.000,4404.1306,N*6C"), GpsdClass::Nmea);
    EXPECT_EQ(classify_gpsd_line(R"({"class":"TPVX"})"), GpsdClass::Other);
    EXPECT_EQ(classify_gpsd_line(R"({"class":"TPV)"), GpsdClass::Other);
    EXPECT_EQ(classify_gpsd_line(R"({"class")"), GpsdClass::Other);
    EXPECT_EQ(classify_gpsd_line(""), GpsdClass::Other);
    EXPECT_EQ(classify_gpsd_line("garbage"), GpsdClass::Other);
}

}  // namespace
}  // namespace seampos
