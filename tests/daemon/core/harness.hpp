// Integration-test harness: writes a small recording with ground truth, runs
// the real seamposd binary, and talks to it over real sockets.
#pragma once

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace seampos::test {

struct TruthPoint {
    double east_m = 0, north_m = 0, up_m = 0;
};

struct SyntheticRecording {
    std::filesystem::path dir;
    double lat0_deg = 52.0, lon0_deg = -0.9, h0_m = 100.0;
    std::map<std::string, TruthPoint> truth_by_time;  // TPV "time" string -> truth
    std::size_t epochs = 0;
};

// GGA+RMC at 1 Hz along a 40 m circle, positions = truth + N(0, noise_m) per axis.
SyntheticRecording make_recording(const std::filesystem::path& dir, std::size_t epochs,
                                  double noise_m, unsigned seed);

// A unique, empty temporary folder, removed by the destructor.
struct TempDir {
    TempDir();
    ~TempDir();
    std::filesystem::path path;
};

class DaemonProcess {
public:
    // Runs seamposd with args; stderr and stdout go to log_file.
    DaemonProcess(const std::vector<std::string>& args, std::filesystem::path log_file);
    ~DaemonProcess();
    // Exit status, or nullopt when it is still running after the timeout.
    std::optional<int> wait(std::chrono::milliseconds timeout);
    void signal(int sig) const;
    std::string log() const;
    bool wait_for_log(const std::string& text, std::chrono::milliseconds timeout) const;

private:
    int pid_ = -1;
    std::optional<int> status_;
    std::filesystem::path log_file_;
};

class Client {
public:
    static Client connect_unix(const std::filesystem::path& path,
                               std::chrono::milliseconds retry_for = std::chrono::seconds(5));
    static Client connect_tcp(int port);
    Client(Client&& o) noexcept : fd_(o.fd_), buf_(std::move(o.buf_)) { o.fd_ = -1; }
    Client(const Client&) = delete;
    ~Client();
    bool send(const std::string& text);
    // Next "\r\n"-terminated line, or nullopt on timeout or EOF (see eof()).
    std::optional<std::string> read_line(std::chrono::milliseconds timeout);
    std::optional<nlohmann::json> read_json(std::chrono::milliseconds timeout);
    // Reads everything until EOF/reset or a quiet timeout; returns the bytes.
    std::string read_all(std::chrono::milliseconds quiet);
    bool eof() const { return eof_; }
    int fd() const { return fd_; }

private:
    explicit Client(int fd) : fd_(fd) {}
    int fd_ = -1;
    std::string buf_;
    bool eof_ = false;
};

// The bound TCP port from a STATUS object's "listeners", or -1.
int tcp_port_from_status(const nlohmann::json& status);

}  // namespace seampos::test
