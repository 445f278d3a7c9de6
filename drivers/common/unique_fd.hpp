// Owns a file descriptor and closes it on destruction, so an early return or an
// exception between open() and the hand-over cannot leak it. Used by the device
// drivers and the daemon's event loop alike.
#pragma once

#include <unistd.h>

namespace seampos::drivers {

class UniqueFd {
public:
    UniqueFd() = default;
    explicit UniqueFd(int fd) : fd_(fd) {}
    UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
    UniqueFd& operator=(UniqueFd&& o) noexcept {
        if (this != &o) reset(o.release());
        return *this;
    }
    UniqueFd(const UniqueFd&) = delete;
    UniqueFd& operator=(const UniqueFd&) = delete;
    ~UniqueFd() { reset(); }

    int get() const { return fd_; }
    // Gives the fd up without closing it (for an owner that closes it another way).
    int release() {
        const int fd = fd_;
        fd_ = -1;
        return fd;
    }
    // Closes the fd held (if any) and holds `fd` instead.
    void reset(int fd = -1) {
        if (fd_ >= 0) ::close(fd_);
        fd_ = fd;
    }
    explicit operator bool() const { return fd_ >= 0; }

private:
    int fd_ = -1;
};

}  // namespace seampos::drivers
