// A small epoll loop with timerfd and signalfd wrappers. Single-threaded: every
// callback runs on the loop's thread, so daemon state needs no locks.
#pragma once

#include <signal.h>
#include <sys/epoll.h>

#include <cstdint>
#include <functional>
#include <initializer_list>
#include <optional>
#include <unordered_map>

#include "drivers/common/unique_fd.hpp"
#include "hal/time.hpp"

namespace seampos::daemon {

// CLOCK_MONOTONIC, the clock sources' wake_at() deadlines are on.
hal::MonoTime monotonic_now();
// CLOCK_REALTIME as UTC (for DEVICE.activated and POLL.time).
hal::UtcTime realtime_now();

// The drivers' fd owner (drivers/common/unique_fd.hpp), under the name daemon code uses.
using drivers::UniqueFd;

class EventLoop {
public:
    using Callback = std::function<void(std::uint32_t events)>;

    EventLoop();  // throws std::system_error
    // Watches fd for `events` (EPOLLIN, EPOLLOUT, ...). Replaces an existing watch.
    void watch(int fd, std::uint32_t events, Callback cb);
    void modify(int fd, std::uint32_t events);
    void unwatch(int fd);
    bool watching(int fd) const { return callbacks_.count(fd) != 0; }
    // Waits up to timeout_ms (-1: forever) and dispatches ready fds. Returns how many.
    int run_once(int timeout_ms);

private:
    UniqueFd epoll_;
    std::unordered_map<int, Callback> callbacks_;
};

// A CLOCK_MONOTONIC timerfd.
class TimerFd {
public:
    TimerFd();  // throws std::system_error
    void arm_at(hal::MonoTime deadline);  // one shot, absolute
    void arm_every(hal::Duration period);  // periodic, first expiry one period from now
    void disarm();
    // Reads the expiration count (0 if not expired; the fd is non-blocking).
    std::uint64_t consume();
    int fd() const { return fd_.get(); }

private:
    UniqueFd fd_;
};

// Blocks the given signals for the process and delivers them through a signalfd.
class SignalFd {
public:
    SignalFd(std::initializer_list<int> signals);  // throws std::system_error
    ~SignalFd();  // unblocks them again
    SignalFd(const SignalFd&) = delete;
    SignalFd& operator=(const SignalFd&) = delete;
    // The next pending signal number, if any.
    std::optional<int> next();
    int fd() const { return fd_.get(); }

private:
    UniqueFd fd_;
    sigset_t mask_{};
};

}  // namespace seampos::daemon
