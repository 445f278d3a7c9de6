// epoll/timerfd/signalfd wrappers. Errors that mean the loop cannot work are
// thrown as std::system_error; EINTR is retried.
#include "daemon/core/event_loop.hpp"

#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <ctime>
#include <system_error>
#include <vector>

namespace seampos::daemon {
namespace {

[[noreturn]] void throw_errno(const char* what) {
    throw std::system_error(errno, std::generic_category(), what);
}

timespec to_timespec(std::int64_t ns) {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(ns / hal::kNsPerSecond);
    ts.tv_nsec = static_cast<long>(ns % hal::kNsPerSecond);
    return ts;
}

std::int64_t read_clock_ns(clockid_t clock) {
    timespec ts{};
    clock_gettime(clock, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * hal::kNsPerSecond + ts.tv_nsec;
}

}  // namespace

hal::MonoTime monotonic_now() { return hal::mono_from_ns(read_clock_ns(CLOCK_MONOTONIC)); }
hal::UtcTime realtime_now() { return hal::utc_from_ns(read_clock_ns(CLOCK_REALTIME)); }

EventLoop::EventLoop() : epoll_(epoll_create1(EPOLL_CLOEXEC)) {
    if (!epoll_) throw_errno("epoll_create1");
}

void EventLoop::watch(int fd, std::uint32_t events, Callback cb) {
    epoll_event ev{};
    ev.events = events;
    ev.data.fd = fd;
    const int op = watching(fd) ? EPOLL_CTL_MOD : EPOLL_CTL_ADD;
    if (epoll_ctl(epoll_.get(), op, fd, &ev) != 0) {
        // The fd was closed and its number reused since it was watched: epoll
        // forgot it on close, so add it afresh.
        if (op == EPOLL_CTL_MOD && errno == ENOENT &&
            epoll_ctl(epoll_.get(), EPOLL_CTL_ADD, fd, &ev) == 0) {
            callbacks_[fd] = std::move(cb);
            return;
        }
        throw_errno("epoll_ctl(add)");
    }
    callbacks_[fd] = std::move(cb);
}

void EventLoop::modify(int fd, std::uint32_t events) {
    epoll_event ev{};
    ev.events = events;
    ev.data.fd = fd;
    if (epoll_ctl(epoll_.get(), EPOLL_CTL_MOD, fd, &ev) != 0) throw_errno("epoll_ctl(mod)");
}

void EventLoop::unwatch(int fd) {
    // ENOENT/EBADF: already gone with its close; nothing to undo.
    (void)epoll_ctl(epoll_.get(), EPOLL_CTL_DEL, fd, nullptr);
    callbacks_.erase(fd);
}

int EventLoop::run_once(int timeout_ms) {
    constexpr int kMaxEvents = 32;
    epoll_event events[kMaxEvents];
    const int n = epoll_wait(epoll_.get(), events, kMaxEvents, timeout_ms);
    if (n < 0) {
        if (errno == EINTR) return 0;
        throw_errno("epoll_wait");
    }
    for (int i = 0; i < n; ++i) {
        // A previous callback in this batch may have unwatched this fd.
        const auto it = callbacks_.find(events[i].data.fd);
        if (it == callbacks_.end()) continue;
        Callback cb = it->second;  // copy: the callback may unwatch itself
        cb(events[i].events);
    }
    return n;
}

TimerFd::TimerFd() : fd_(timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC)) {
    if (!fd_) throw_errno("timerfd_create");
}

void TimerFd::arm_at(hal::MonoTime deadline) {
    itimerspec spec{};
    // 0 would disarm; a deadline already past must still fire.
    spec.it_value = to_timespec(std::max<std::int64_t>(hal::to_ns(deadline), 1));
    if (timerfd_settime(fd_.get(), TFD_TIMER_ABSTIME, &spec, nullptr) != 0) {
        throw_errno("timerfd_settime");
    }
}

void TimerFd::arm_every(hal::Duration period) {
    itimerspec spec{};
    spec.it_value = to_timespec(std::max<std::int64_t>(period.count(), 1));
    spec.it_interval = spec.it_value;
    if (timerfd_settime(fd_.get(), 0, &spec, nullptr) != 0) throw_errno("timerfd_settime");
}

void TimerFd::disarm() {
    itimerspec spec{};
    if (timerfd_settime(fd_.get(), 0, &spec, nullptr) != 0) throw_errno("timerfd_settime");
}

std::uint64_t TimerFd::consume() {
    std::uint64_t expirations = 0;
    if (::read(fd_.get(), &expirations, sizeof expirations) != sizeof expirations) return 0;
    return expirations;
}

SignalFd::SignalFd(std::initializer_list<int> signals) {
    sigemptyset(&mask_);
    for (int s : signals) sigaddset(&mask_, s);
    if (sigprocmask(SIG_BLOCK, &mask_, nullptr) != 0) throw_errno("sigprocmask");
    fd_.reset(signalfd(-1, &mask_, SFD_NONBLOCK | SFD_CLOEXEC));
    if (!fd_) throw_errno("signalfd");
}

SignalFd::~SignalFd() { (void)sigprocmask(SIG_UNBLOCK, &mask_, nullptr); }

std::optional<int> SignalFd::next() {
    signalfd_siginfo info{};
    if (::read(fd_.get(), &info, sizeof info) != sizeof info) return std::nullopt;
    return static_cast<int>(info.ssi_signo);
}

}  // namespace seampos::daemon
