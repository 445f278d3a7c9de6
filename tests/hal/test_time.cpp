// hal/time.hpp: the strong time types keep their clock and count whole ns.
#include <gtest/gtest.h>

#include <limits>
#include <type_traits>

#include "hal/time.hpp"

namespace seampos::hal {
namespace {

// A time point of one clock neither converts to nor subtracts from another's.
template <class A, class B>
concept Subtractable = requires(A a, B b) { a - b; };
static_assert(!std::is_convertible_v<ApTsfTime, UtcTime>);
static_assert(!std::is_convertible_v<UtcTime, ApTsfTime>);
static_assert(!std::is_convertible_v<BtTime, MonoTime>);
static_assert(!std::is_convertible_v<ApTsfTime, BtTime>);
static_assert(Subtractable<ApTsfTime, ApTsfTime>);
static_assert(!Subtractable<UtcTime, ApTsfTime>);
static_assert(!Subtractable<ApTsfTime, MonoTime>);
static_assert(!Subtractable<BtTime, ApTsfTime>);
static_assert(ApTsfClock::domain == ClockDomain::ApTsf && !ApTsfClock::is_steady);
static_assert(BtClock::domain == ClockDomain::Bluetooth && !BtClock::is_steady);

TEST(TimeTypes, ApTsfArithmeticIsWholeNanoseconds) {
    const ApTsfTime t = ap_tsf_from_ns(123'456'789);
    EXPECT_EQ(to_ns(t), 123'456'789);
    EXPECT_EQ(to_ns(t + Duration{11}), 123'456'800);
    EXPECT_EQ(to_ns(t - Duration{789}), 123'456'000);
    EXPECT_EQ((ap_tsf_from_ns(1'000'000'500) - t).count(), 876'543'711);
    EXPECT_EQ((t - ap_tsf_from_ns(1'000'000'500)).count(), -876'543'711);
    EXPECT_LT(t, ap_tsf_from_ns(123'456'790));
    EXPECT_EQ(seconds_between(to_ns(t), to_ns(t + Duration{kNsPerSecond / 4})), 0.25);
}

TEST(TimeTypes, ApTsfHoldsTheFullInt64Range) {
    // A TSF counts from the AP's power-up; the vendor IE may carry any int64.
    constexpr auto kMax = std::numeric_limits<std::int64_t>::max();
    constexpr auto kMin = std::numeric_limits<std::int64_t>::min();
    EXPECT_EQ(to_ns(ap_tsf_from_ns(kMax)), kMax);
    EXPECT_EQ(to_ns(ap_tsf_from_ns(kMin)), kMin);
    EXPECT_EQ(to_ns(ap_tsf_from_ns(-5)), -5);
}

TEST(TimeTypes, BluetoothNativeClockTicksAreHalfSlots) {
    EXPECT_EQ(to_ns(bt_from_ticks(0)), 0);
    EXPECT_EQ(to_ns(bt_from_ticks(1)), 312'500);
    EXPECT_EQ((bt_from_ticks(2) - bt_from_ticks(0)).count(), 625'000);  // one slot
    // CLKN is 28 bits: its largest value is about 23.3 hours and fits without overflow.
    constexpr std::uint32_t kClknMax = (1U << 28) - 1;
    EXPECT_EQ(to_ns(bt_from_ticks(kClknMax)), static_cast<std::int64_t>(kClknMax) * 312'500);
    EXPECT_EQ(to_ns(bt_from_ns(-7) + Duration{7}), 0);
}

}  // namespace
}  // namespace seampos::hal
