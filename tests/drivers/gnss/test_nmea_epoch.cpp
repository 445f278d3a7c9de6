// Fix-cycle assembly: grouping by time of day, learned cycle end, dates,
// midnight rollover, week rollover, mode rules, sky.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "framed.hpp"
#include "drivers/gnss/nmea_epoch.hpp"

namespace seampos::drivers::gnss {
namespace {

using namespace std::chrono;

using test::framed;

EpochOptions with_date(year_month_day d) {
    EpochOptions o;
    o.initial_date = d;
    return o;
}

struct Harness {
    explicit Harness(EpochOptions o = {}) : a(o) {}
    // Pushes one sentence body; returns how many measurements it completed.
    std::size_t push(const std::string& body, std::int64_t t_rx_ns = 0) {
        const nmea::DecodeResult r = nmea::decode_sentence(framed(body));
        EXPECT_EQ(r.error, nmea::DecodeError::None) << body;
        const std::size_t before = out.size();
        if (r.sentence) a.push(*r.sentence, hal::mono_from_ns(t_rx_ns), out);
        return out.size() - before;
    }
    std::vector<hal::GnssFix> fixes() const {
        std::vector<hal::GnssFix> f;
        for (const auto& m : out) {
            if (const auto* x = std::get_if<hal::GnssFix>(&m)) f.push_back(*x);
        }
        return f;
    }
    EpochAssembler a;
    std::vector<hal::Measurement> out;
};

std::int64_t utc_ns(year_month_day d, int h, int m, int s, int ms = 0) {
    return duration_cast<nanoseconds>(sys_days{d}.time_since_epoch() + hours{h} + minutes{m} +
                                      seconds{s} + milliseconds{ms}).count();
}

std::string gga(const char* t, const char* alt = "137.2") {
    return std::string("GPGGA,") + t + ",5213.1439,N,02100.6511,E,1,10,0.9," + alt + ",M,36.2,M,,";
}
std::string rmc(const char* t, const char* date = "160305") {
    return std::string("GPRMC,") + t + ",A,5213.1439,N,02100.6511,E,010.0,226.0," + date + ",004.2,E,A";
}
const std::string kGsa3 = "GPGSA,A,3,03,06,15,,,,,,,,,,1.6,0.9,1.3";
const std::string kGsv = "GPGSV,1,1,02,03,50,135,50,07,15,291,46";

TEST(NmeaEpoch, CombinesOneEpochAndEmitsOnNewTime) {
    Harness h;
    EXPECT_EQ(h.push(rmc("093802")), 0U);
    EXPECT_EQ(h.push(gga("093802")), 0U);
    EXPECT_EQ(h.push(kGsa3), 0U);
    EXPECT_EQ(h.push(kGsv, 77), 0U);
    EXPECT_EQ(h.push(rmc("093803"), 99), 2U);  // fix + sky of 09:38:02
    const hal::GnssFix f = h.fixes().at(0);
    EXPECT_EQ(hal::to_ns(*f.t_utc), utc_ns(year{2005} / 3 / 16, 9, 38, 2));
    EXPECT_EQ(hal::to_ns(f.t_rx), 77);  // the last sentence of the epoch
    EXPECT_EQ(f.mode, hal::FixMode::Fix3D);
    EXPECT_NEAR(*f.speed_mps, 10.0 * 1852.0 / 3600.0, 1e-12);
    EXPECT_DOUBLE_EQ(*f.alt_msl_m, 137.2);
    EXPECT_DOUBLE_EQ(*f.geoid_sep_m, 36.2);
    EXPECT_DOUBLE_EQ(*f.pdop, 1.6);
    const auto& sky = std::get<hal::GnssSky>(h.out.at(1));
    ASSERT_EQ(sky.satellites.size(), 2U);
    EXPECT_TRUE(sky.satellites[0].used);    // PRN 3 is in the GSA
    EXPECT_FALSE(sky.satellites[1].used);   // PRN 7 is not
}

TEST(NmeaEpoch, LearnsCycleEndAndEmitsWithoutWaiting) {
    Harness h;
    h.push(rmc("093802"));
    h.push(gga("093802"));
    h.push(kGsa3);
    h.push(rmc("093803"));  // closes 09:38:02, learns "GPGSA" ends a cycle
    EXPECT_EQ(h.a.cycle_end(), std::optional<std::string>("GPGSA"));
    h.push(gga("093803"));
    EXPECT_EQ(h.push(kGsa3), 2U);  // emitted at the GSA, not at the next RMC
    EXPECT_EQ(hal::to_ns(*h.fixes().back().t_utc), utc_ns(year{2005} / 3 / 16, 9, 38, 3));
    EXPECT_EQ(h.push(rmc("093804")), 0U);  // nothing pending to emit
}

TEST(NmeaEpoch, MultiPartGsvEndsCycleOnlyOnLastPart) {
    Harness h;
    const std::string p1 = "GPGSV,2,1,05,01,10,100,30,02,20,200,31,03,30,300,32,04,40,040,33";
    const std::string p2 = "GPGSV,2,2,05,05,50,050,34";
    h.push(gga("000001")); h.push(p1); h.push(p2);
    h.push(gga("000002"));
    EXPECT_EQ(h.a.cycle_end(), std::optional<std::string>("GPGSV"));
    EXPECT_EQ(h.push(p1), 0U);
    EXPECT_EQ(h.push(p2), 2U);
    EXPECT_EQ(std::get<hal::GnssSky>(h.out.back()).satellites.size(), 5U);
}

TEST(NmeaEpoch, WrongCycleEndIsUnlearnedAndEpochReEmittedComplete) {
    Harness h;
    h.push(gga("000001"));
    h.push(gga("000002"));  // learns GPGGA ends a cycle (it was alone)
    EXPECT_EQ(h.push(gga("000003")), 1U);
    EXPECT_EQ(h.push(rmc("000003", "010120")), 0U);  // same time after "the end": cycle is longer
    EXPECT_FALSE(h.a.cycle_end());
    h.push(gga("000004"));
    const auto f = h.fixes();
    ASSERT_GE(f.size(), 3U);
    // 00:00:03 is reported again, now with RMC's date and speed.
    EXPECT_EQ(hal::to_ns(*f.back().t_utc), utc_ns(year{2020} / 1 / 1, 0, 0, 3));
    EXPECT_TRUE(f.back().speed_mps);
}

TEST(NmeaEpoch, DateCarriedToGgaOnlyEpochsAndMidnightRollover) {
    Harness h;
    h.push(rmc("235958", "311299"));
    h.push(gga("235959"));
    h.push(gga("000000"));
    h.push(gga("000001"));
    h.a.flush(h.out);
    const auto f = h.fixes();
    ASSERT_EQ(f.size(), 4U);
    EXPECT_EQ(hal::to_ns(*f[1].t_utc), utc_ns(year{1999} / 12 / 31, 23, 59, 59));
    EXPECT_EQ(hal::to_ns(*f[2].t_utc), utc_ns(year{2000} / 1 / 1, 0, 0, 0));
    EXPECT_EQ(hal::to_ns(*f[3].t_utc), utc_ns(year{2000} / 1 / 1, 0, 0, 1));
}

TEST(NmeaEpoch, InitialDateSeedsDatelessLogAndNoDateMeansNoUtc) {
    Harness seeded(with_date(year{2012} / 7 / 4));
    seeded.push(gga("051135.5"));
    seeded.a.flush(seeded.out);
    EXPECT_EQ(hal::to_ns(*seeded.fixes().at(0).t_utc), utc_ns(year{2012} / 7 / 4, 5, 11, 35, 500));
    Harness bare;
    bare.push(gga("051135"));
    bare.a.flush(bare.out);
    EXPECT_FALSE(bare.fixes().at(0).t_utc);
    EXPECT_EQ(bare.fixes().at(0).mode, hal::FixMode::Fix3D);
}

TEST(NmeaEpoch, WeekRolloverRepairedAgainstReferenceAndFloor) {
    // april6_2019.log: "220899" sent on 2019-04-07 by a receiver hit by the rollover.
    Harness ref(with_date(year{2019} / 3 / 14));
    ref.push("GPRMC,000231.42,A,4829.0005,N,00022.0016,E,0.16,212.28,220899,,,A");
    ref.a.flush(ref.out);
    EXPECT_EQ(hal::to_ns(*ref.fixes().at(0).t_utc), utc_ns(year{2019} / 4 / 7, 0, 2, 31, 420));
    // A garbled date gives no time at all rather than a guessed one.
    Harness garbled(with_date(year{2019} / 3 / 14));
    garbled.push("GPRMC,000231.099,A,4829.0005,N,00022.0015,E,0.15,212.28,2208-1,,,A");
    garbled.a.flush(garbled.out);
    EXPECT_FALSE(garbled.fixes().at(0).t_utc);
    EXPECT_EQ(garbled.fixes().at(0).mode, hal::FixMode::Fix2D);
    // No reference but a floor: dates before it move forward by 1024 weeks.
    EpochOptions o;
    o.rollover_floor = year{2019} / 4 / 7;
    Harness floor(o);
    floor.push(rmc("120000", "010105"));  // 2005-01-01 -> 2024-08-17
    floor.a.flush(floor.out);
    EXPECT_EQ(hal::to_ns(*floor.fixes().at(0).t_utc),
              utc_ns(year_month_day{sys_days{year{2005} / 1 / 1} + weeks{1024}}, 12, 0, 0));
}

TEST(NmeaEpoch, ModeRules) {
    auto fix_of = [](std::vector<std::string> bodies) {
        Harness h;
        for (const auto& b : bodies) h.push(b);
        h.a.flush(h.out);
        return h.fixes().at(0);
    };
    const std::string gsa2 = "GPGSA,A,2,03,06,15,,,,,,,,,,1.6,0.9,1.3";
    const std::string gsa1 = "GPGSA,A,1,,,,,,,,,,,,,,,";
    EXPECT_EQ(fix_of({gga("000001"), gsa2}).mode, hal::FixMode::Fix3D);  // altitude given
    EXPECT_EQ(fix_of({gga("000001", ""), gsa2}).mode, hal::FixMode::Fix2D);
    EXPECT_EQ(fix_of({gga("000001", "")}).mode, hal::FixMode::Fix2D);
    EXPECT_EQ(fix_of({gga("000001"), gsa1}).mode, hal::FixMode::NoFix);
    EXPECT_EQ(fix_of({rmc("000001")}).mode, hal::FixMode::Fix2D);
    const hal::GnssFix v = fix_of({"GPRMC,000001,V,5213.1439,N,02100.6511,E,,,160305,,,N"});
    EXPECT_EQ(v.mode, hal::FixMode::NoFix);
    EXPECT_FALSE(v.lat_deg);  // a void RMC's position is not used
    const hal::GnssFix q0 = fix_of({"GPGGA,000001,5213.1439,N,02100.6511,E,0,00,,,M,,M,,"});
    EXPECT_EQ(q0.mode, hal::FixMode::NoFix);
    EXPECT_FALSE(q0.lat_deg);
    EXPECT_EQ(fix_of({kGsv}).mode, hal::FixMode::Unknown);
}

TEST(NmeaEpoch, GstAndVtgJoinTheEpoch) {
    Harness h;
    h.push(gga("112257.00"));
    h.push("GPVTG,339.1,T,333.5,M,0.1,N,3.6,K,A");
    h.push("GPGST,112257.00,0.387,317.719,3.872,1.791,317.563,10.659,180.746");
    h.a.flush(h.out);
    const hal::GnssFix f = h.fixes().at(0);
    EXPECT_NEAR(*f.speed_mps, 1.0, 1e-12);
    EXPECT_DOUBLE_EQ(*f.track_deg, 339.1);
    ASSERT_TRUE(f.errors);
    EXPECT_DOUBLE_EQ(*f.errors->std_lat_m, 317.563);
}

TEST(NmeaEpoch, TimelessReportsAreSeparateEpochs) {
    Harness h;
    h.push("GPRMC,,V,,,,,,,,,,N");
    h.push("GPRMC,,V,,,,,,,,,,N");  // a repeat starts a new (time-less) epoch
    EXPECT_EQ(h.fixes().size(), 1U);
    h.push("GPRMC,000231.42,A,4829.0005,N,00022.0016,E,0.16,212.28,220899,,,A");
    EXPECT_EQ(h.fixes().size(), 2U);  // the time-less report is not merged into a timed one
    h.a.flush(h.out);
    EXPECT_EQ(h.fixes().size(), 3U);
    EXPECT_EQ(h.fixes()[1].mode, hal::FixMode::NoFix);
    EXPECT_EQ(h.fixes()[2].mode, hal::FixMode::Fix2D);
}

TEST(NmeaEpoch, ParseIsoDate) {
    EXPECT_EQ(parse_iso_date("2019-3-14"), std::optional<year_month_day>(year{2019} / 3 / 14));
    EXPECT_EQ(parse_iso_date("2017-01-09"), std::optional<year_month_day>(year{2017} / 1 / 9));
    EXPECT_FALSE(parse_iso_date("2017-02-30"));
    EXPECT_FALSE(parse_iso_date("2017/01/09"));
    EXPECT_FALSE(parse_iso_date(""));
}

}  // namespace
}  // namespace seampos::drivers::gnss
