// Event-loop basics on real kernel objects: timerfd, signalfd, socket readiness.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <csignal>

#include "daemon/core/event_loop.hpp"

using namespace seampos::daemon;
using namespace std::chrono_literals;

TEST(EventLoop, AbsoluteTimerFiresNotBeforeItsDeadline) {
    EventLoop loop;
    TimerFd timer;
    int fired = 0;
    seampos::hal::MonoTime fired_at{};
    loop.watch(timer.fd(), EPOLLIN, [&](std::uint32_t) {
        fired += static_cast<int>(timer.consume());
        fired_at = monotonic_now();
    });
    const auto deadline = monotonic_now() + 30ms;
    timer.arm_at(deadline);
    for (int i = 0; i < 50 && fired == 0; ++i) loop.run_once(100);
    EXPECT_EQ(fired, 1);
    EXPECT_GE(fired_at, deadline);
    EXPECT_LT(fired_at - deadline, 500ms);
}

TEST(EventLoop, PastDeadlineFiresImmediatelyAndDisarmStops) {
    EventLoop loop;
    TimerFd timer;
    int fired = 0;
    loop.watch(timer.fd(), EPOLLIN, [&](std::uint32_t) { fired += static_cast<int>(timer.consume()); });
    timer.arm_at(seampos::hal::mono_from_ns(0));
    loop.run_once(1000);
    EXPECT_EQ(fired, 1);
    timer.arm_at(monotonic_now() + 20ms);
    timer.disarm();
    loop.run_once(60);
    EXPECT_EQ(fired, 1);
}

TEST(EventLoop, PeriodicTimerCountsExpirations) {
    TimerFd timer;
    timer.arm_every(10ms);
    ::usleep(55'000);
    const auto n = timer.consume();
    EXPECT_GE(n, 4u);
    EXPECT_LE(n, 6u);
}

TEST(EventLoop, SignalFdDeliversBlockedSignals) {
    EventLoop loop;
    SignalFd signals({SIGUSR1, SIGUSR2});
    std::vector<int> got;
    loop.watch(signals.fd(), EPOLLIN, [&](std::uint32_t) {
        while (auto s = signals.next()) got.push_back(*s);
    });
    ASSERT_EQ(::raise(SIGUSR2), 0);  // blocked, so pending instead of fatal
    loop.run_once(1000);
    ASSERT_EQ(got.size(), 1u);
    EXPECT_EQ(got[0], SIGUSR2);
}

TEST(EventLoop, SocketReadinessAndUnwatchInsideCallback) {
    int sv[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK, 0, sv), 0);
    UniqueFd a(sv[0]), b(sv[1]);
    EventLoop loop;
    int calls = 0;
    loop.watch(a.get(), EPOLLIN, [&](std::uint32_t ev) {
        ++calls;
        EXPECT_NE(ev & EPOLLIN, 0u);
        loop.unwatch(a.get());
    });
    EXPECT_EQ(loop.run_once(0), 0);
    ASSERT_EQ(::write(b.get(), "x", 1), 1);
    EXPECT_EQ(loop.run_once(1000), 1);
    EXPECT_EQ(calls, 1);
    EXPECT_FALSE(loop.watching(a.get()));
    EXPECT_EQ(loop.run_once(0), 0);  // data still unread, but no longer watched
}

TEST(EventLoop, WatchSurvivesFdNumberReuse) {
    EventLoop loop;
    int first[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, first), 0);
    const int n = first[0];
    loop.watch(n, EPOLLIN, [](std::uint32_t) {});
    ::close(first[0]);
    ::close(first[1]);
    int second[2];
    ASSERT_EQ(::socketpair(AF_UNIX, SOCK_STREAM, 0, second), 0);
    UniqueFd keep0(second[0]), keep1(second[1]);
    ASSERT_EQ(second[0], n);  // lowest free number is reused
    int calls = 0;
    loop.watch(n, EPOLLIN, [&](std::uint32_t) { ++calls; });  // epoll forgot the old one
    ASSERT_EQ(::write(second[1], "y", 1), 1);
    loop.run_once(1000);
    EXPECT_EQ(calls, 1);
}
