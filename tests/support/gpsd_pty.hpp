// Debian's real gpsd (/usr/sbin/gpsd) reading a real pseudo-terminal, for the
// tests that put gpsd between a receiver log and seampos. The pty master
// outlives gpsd restarts, so a test can kill gpsd and start it again on the
// same device while it keeps writing the receiver's sentences.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace seampos::test {

inline constexpr const char* kGpsdPath = "/usr/sbin/gpsd";

// A loopback TCP port that was free a moment ago.
inline int free_tcp_port() {
    const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t len = sizeof a;
    const bool ok = s >= 0 && ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
                    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0;
    if (s >= 0) ::close(s);
    return ok ? ntohs(a.sin_port) : -1;
}

inline bool loopback_port_accepts(int port) {
    const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const bool ok = s >= 0 && ::connect(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
    if (s >= 0) ::close(s);
    return ok;
}

// A gpsd regression log's sentences (comments and blank lines dropped), CRLF-terminated.
inline std::vector<std::string> receiver_lines(const std::filesystem::path& log) {
    std::vector<std::string> out;
    std::ifstream in(log);
    for (std::string line; std::getline(in, line);) {
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.empty() || line.front() == '#') continue;
        out.push_back(line + "\r\n");
    }
    return out;
}

class GpsdOnPty {
public:
    GpsdOnPty() {
        master_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
        char name[128] = {};
        if (master_ < 0 || ::grantpt(master_) != 0 || ::unlockpt(master_) != 0 ||
            ::ptsname_r(master_, name, sizeof name) != 0) {
            return;
        }
        slave_ = name;
        port_ = free_tcp_port();
        dir_ = std::filesystem::temp_directory_path() /
               ("seampos-gpsd-" + std::to_string(::getpid()) + "-" + std::to_string(port_));
        std::filesystem::create_directories(dir_);
    }
    ~GpsdOnPty() {
        stop();
        if (master_ >= 0) ::close(master_);
        std::error_code ec;
        std::filesystem::remove_all(dir_, ec);
    }
    GpsdOnPty(const GpsdOnPty&) = delete;
    GpsdOnPty& operator=(const GpsdOnPty&) = delete;

    bool ready() const { return master_ >= 0 && port_ > 0; }
    int port() const { return port_; }
    int master() const { return master_; }
    bool running() const { return pid_ > 0; }

    // Starts gpsd and waits (up to 5 s) until it accepts connections.
    bool start() {
        const std::string port = std::to_string(port_);
        const std::string control = (dir_ / "gpsd.sock").string();
        pid_ = ::fork();
        if (pid_ == 0) {
            // -N foreground, -n open the device at once, -b never write to it.
            ::execl(kGpsdPath, kGpsdPath, "-N", "-n", "-b", "-S", port.c_str(), "-F", control.c_str(),
                    slave_.c_str(), static_cast<char*>(nullptr));
            ::_exit(127);
        }
        for (int i = 0; i < 100 && pid_ > 0; ++i) {
            if (loopback_port_accepts(port_)) return true;
            ::usleep(50'000);
        }
        return false;
    }
    void stop() {
        if (pid_ <= 0) return;
        ::kill(pid_, SIGTERM);
        int status = 0;
        ::waitpid(pid_, &status, 0);
        pid_ = -1;
    }

private:
    int master_ = -1;
    std::string slave_;
    int port_ = -1;
    pid_t pid_ = -1;
    std::filesystem::path dir_;
};

}  // namespace seampos::test
