// The shared reconnect policy of the device drivers: one Lost per outage,
// exponential backoff capped at max, Opened first and Recovered after an outage,
// and option sanitising. Driven with explicit times; no device involved.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <limits>
#include <vector>

#include "drivers/common/reconnect.hpp"

namespace seampos {
namespace {

using drivers::BackoffOptions;
using drivers::Reconnect;
using Kind = hal::SourceEvent::Kind;
using namespace std::chrono_literals;

// The gaps between the retries a run of `n` failed attempts schedules, in ms,
// each attempt made exactly when the previous one said it was due.
std::vector<std::int64_t> failure_gaps_ms(Reconnect& r, hal::MonoTime start, int n) {
    std::vector<std::int64_t> gaps;
    hal::MonoTime now = start;
    for (int i = 0; i < n; ++i) {
        (void)r.on_failure(now);
        const hal::MonoTime next = r.retry_at().value();
        gaps.push_back(std::chrono::duration_cast<std::chrono::milliseconds>(next - now).count());
        now = next;
    }
    return gaps;
}

TEST(Reconnect, FirstAttemptIsDueAtOnce) {
    const Reconnect r(BackoffOptions{100ms, 400ms});
    ASSERT_TRUE(r.retry_at());
    EXPECT_EQ(*r.retry_at(), hal::MonoTime{});
    EXPECT_TRUE(r.retry_due(hal::mono_from_ns(0)));
    EXPECT_FALSE(r.in_outage());
    EXPECT_EQ(r.successes() + r.failures() + r.losses(), 0U);
}

TEST(Reconnect, BackoffDoublesUpToMax) {
    Reconnect r(BackoffOptions{100ms, 450ms});
    EXPECT_EQ(failure_gaps_ms(r, hal::mono_from_ns(5'000'000'000), 6),
              (std::vector<std::int64_t>{100, 200, 400, 450, 450, 450}));
    EXPECT_EQ(r.failures(), 6U);
    EXPECT_EQ(r.next_backoff(), 450ms);
}

TEST(Reconnect, LostIsDueOncePerOutage) {
    Reconnect r(BackoffOptions{10ms, 40ms});
    hal::MonoTime now = hal::mono_from_ns(1'000);
    EXPECT_TRUE(r.on_failure(now)) << "the first failure starts an outage";
    EXPECT_TRUE(r.in_outage());
    for (int i = 0; i < 4; ++i) {
        now = *r.retry_at();
        EXPECT_FALSE(r.on_failure(now)) << "retry " << i << " of the same outage";
    }
    EXPECT_EQ(r.on_success(), Kind::Recovered) << "the device was reported Lost before its first open";
    EXPECT_FALSE(r.in_outage());
    r.on_lost(now);
    EXPECT_FALSE(r.on_failure(*r.retry_at())) << "a Lost was already due at on_lost";
    EXPECT_EQ(r.on_success(), Kind::Recovered);
    EXPECT_TRUE(r.on_failure(now)) << "an open that fails after a recovery is a new outage";
}

TEST(Reconnect, OpenedFirstThenRecoveredAfterALoss) {
    Reconnect r(BackoffOptions{10ms, 40ms});
    const hal::MonoTime t0 = hal::mono_from_ns(0);
    EXPECT_EQ(r.on_success(), Kind::Opened);
    EXPECT_FALSE(r.retry_at()) << "nothing is pending while the device is open";
    EXPECT_FALSE(r.retry_due(t0 + 1h));
    r.on_lost(t0 + 1s);
    EXPECT_TRUE(r.in_outage());
    EXPECT_EQ(r.on_success(), Kind::Recovered);
    EXPECT_EQ(r.successes(), 2U);
    EXPECT_EQ(r.losses(), 1U);
    EXPECT_EQ(r.failures(), 0U);
}

TEST(Reconnect, ALossRetriesAfterMinEvenAfterALongOutage) {
    Reconnect r(BackoffOptions{100ms, 250ms});
    (void)failure_gaps_ms(r, hal::mono_from_ns(0), 5);
    EXPECT_EQ(r.next_backoff(), 250ms);
    (void)r.on_success();
    EXPECT_EQ(r.next_backoff(), 100ms) << "a success starts the backoff again";
    const hal::MonoTime t_lost = hal::mono_from_ns(9'000'000'000);
    r.on_lost(t_lost);
    ASSERT_TRUE(r.retry_at());
    EXPECT_EQ(*r.retry_at() - t_lost, 100ms);
    EXPECT_FALSE(r.retry_due(t_lost + 99ms));
    EXPECT_TRUE(r.retry_due(t_lost + 100ms));
    EXPECT_EQ(failure_gaps_ms(r, *r.retry_at(), 3), (std::vector<std::int64_t>{200, 250, 250}));
}

TEST(Reconnect, OptionsAreSanitised) {
    const BackoffOptions defaults;
    EXPECT_EQ((BackoffOptions{0ns, 1s}.sanitized().min), defaults.min) << "zero min would busy-loop";
    EXPECT_EQ((BackoffOptions{-5ms, 1s}.sanitized().min), defaults.min);
    const BackoffOptions low_max = BackoffOptions{300ms, 100ms}.sanitized();
    EXPECT_EQ(low_max.min, 300ms);
    EXPECT_EQ(low_max.max, 300ms) << "max is raised to min";
    Reconnect r(BackoffOptions{0ns, 0ns});
    EXPECT_EQ(r.options().min, defaults.min);
    EXPECT_EQ(failure_gaps_ms(r, hal::mono_from_ns(0), 2),
              (std::vector<std::int64_t>{250, 250}));
}

TEST(Reconnect, DoublingNeverOverflowsAHugeMax) {
    const hal::Duration huge = hal::Duration{std::numeric_limits<std::int64_t>::max()};
    Reconnect r(BackoffOptions{1s, huge});
    hal::Duration last = r.next_backoff();
    for (int i = 0; i < 80; ++i) {
        (void)r.on_failure(hal::mono_from_ns(1'000'000'000));
        ASSERT_GE(*r.retry_at(), hal::mono_from_ns(1'000'000'000)) << "the retry time saturates";
        ASSERT_GE(r.next_backoff(), last) << "after " << i << " failures";
        last = r.next_backoff();
    }
    EXPECT_EQ(r.next_backoff(), huge);
}

}  // namespace
}  // namespace seampos
