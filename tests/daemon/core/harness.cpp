// Integration-test harness implementation (real processes, real sockets).
#include "harness.hpp"

#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "daemon/socket/protocol.hpp"
#include "engine/core/frame.hpp"

extern char** environ;

namespace seampos::test {
namespace {

using namespace std::chrono_literals;

std::string checksum(const std::string& body) {
    unsigned c = 0;
    for (char ch : body) c ^= static_cast<unsigned char>(ch);
    char buf[4];
    std::snprintf(buf, sizeof buf, "%02X", c);
    return buf;
}

std::string degmin(double v, bool lat) {
    const double a = std::fabs(v);
    const int d = static_cast<int>(a);
    const double m = (a - d) * 60.0;
    char buf[32];
    std::snprintf(buf, sizeof buf, lat ? "%02d%09.6f,%c" : "%03d%09.6f,%c", d, m,
                  lat ? (v >= 0 ? 'N' : 'S') : (v >= 0 ? 'E' : 'W'));
    return buf;
}

}  // namespace

SyntheticRecording make_recording(const std::filesystem::path& dir, std::size_t epochs,
                                  double noise_m, unsigned seed) {
    SyntheticRecording rec;
    rec.dir = dir;
    rec.epochs = epochs;
    std::filesystem::create_directories(dir / "dev0");
    std::ofstream(dir / "recording.json")
        << R"({"format":"seampos-recording","version":1,"devices":[{"id":"dev0","streams":["gnss.nmea"]}]})";
    const engine::LocalFrame frame({rec.lat0_deg, rec.lon0_deg, rec.h0_m});
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, noise_m);
    std::ofstream nmea(dir / "dev0" / "gnss.nmea");
    const std::int64_t utc0_ns = 1714564800LL * 1'000'000'000;  // 2024-05-01T12:00:00Z
    for (std::size_t i = 0; i < epochs; ++i) {
        const double a = 2.0 * M_PI * static_cast<double>(i) / 120.0;
        const TruthPoint t{40.0 * std::cos(a), 40.0 * std::sin(a), 2.0 * std::sin(a / 2)};
        const auto g = frame.to_geodetic({t.east_m + noise(rng), t.north_m + noise(rng), t.up_m + noise(rng)});
        const std::int64_t utc_ns = utc0_ns + static_cast<std::int64_t>(i) * 1'000'000'000;
        rec.truth_by_time[daemon::protocol::format_utc(hal::utc_from_ns(utc_ns))] = t;
        const long s = static_cast<long>(i);
        char hms[48];
        std::snprintf(hms, sizeof hms, "%02ld%02ld%02ld.00", 12 + s / 3600, (s / 60) % 60, s % 60);
        const std::string pos = degmin(g.lat_deg, true) + "," + degmin(g.lon_deg, false);
        char alt[64];
        std::snprintf(alt, sizeof alt, "%.2f,M,47.00,M", g.h_m - 47.0);
        const std::string gga = "GPGGA," + std::string(hms) + "," + pos + ",1,09,1.0," + alt + ",,";
        const std::string rmc = "GPRMC," + std::string(hms) + ",A," + pos + ",1.0,90.0,010524,,,A";
        const std::int64_t mono = 1'000'000'000'000LL + static_cast<std::int64_t>(i) * 1'000'000'000;
        nmea << mono << " $" << gga << "*" << checksum(gga) << "\n";
        nmea << mono + 20'000'000 << " $" << rmc << "*" << checksum(rmc) << "\n";
    }
    return rec;
}

TempDir::TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "seampos-it-XXXXXX").string();
    path = ::mkdtemp(tmpl.data());
}
TempDir::~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
}

DaemonProcess::DaemonProcess(const std::vector<std::string>& args, std::filesystem::path log_file)
    : log_file_(std::move(log_file)) {
    std::vector<std::string> all{SEAMPOSD_PATH};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log_file_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    if (posix_spawn(&pid_, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
}

DaemonProcess::~DaemonProcess() {
    if (pid_ > 0 && !status_) {
        ::kill(pid_, SIGKILL);
        int st = 0;
        ::waitpid(pid_, &st, 0);
    }
}

std::optional<int> DaemonProcess::wait(std::chrono::milliseconds timeout) {
    if (status_) return status_;
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (pid_ > 0) {
        int st = 0;
        if (::waitpid(pid_, &st, WNOHANG) == pid_) {
            status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
            return status_;
        }
        if (std::chrono::steady_clock::now() > end) return std::nullopt;
        std::this_thread::sleep_for(10ms);
    }
    return std::nullopt;
}

void DaemonProcess::signal(int sig) const {
    if (pid_ > 0 && !status_) ::kill(pid_, sig);
}

std::string DaemonProcess::log() const {
    std::ifstream in(log_file_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

bool DaemonProcess::wait_for_log(const std::string& text, std::chrono::milliseconds timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
        if (log().find(text) != std::string::npos) return true;
        std::this_thread::sleep_for(20ms);
    }
    return false;
}

Client Client::connect_unix(const std::filesystem::path& path, std::chrono::milliseconds retry_for) {
    const auto end = std::chrono::steady_clock::now() + retry_for;
    while (true) {
        const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        sockaddr_un addr{};
        addr.sun_family = AF_UNIX;
        std::strncpy(addr.sun_path, path.c_str(), sizeof addr.sun_path - 1);
        if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0) return Client(fd);
        ::close(fd);
        if (std::chrono::steady_clock::now() > end) return Client(-1);
        std::this_thread::sleep_for(20ms);
    }
}

Client Client::connect_tcp(int port) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<std::uint16_t>(port));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
        ::close(fd);
        return Client(-1);
    }
    return Client(fd);
}

Client::~Client() {
    if (fd_ >= 0) ::close(fd_);
}

bool Client::send(const std::string& text) {
    return fd_ >= 0 && ::send(fd_, text.data(), text.size(), MSG_NOSIGNAL) ==
                           static_cast<ssize_t>(text.size());
}

std::optional<std::string> Client::read_line(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (true) {
        if (const auto pos = buf_.find("\r\n"); pos != std::string::npos) {
            std::string line = buf_.substr(0, pos);
            buf_.erase(0, pos + 2);
            return line;
        }
        if (eof_ || fd_ < 0) return std::nullopt;
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
        if (left.count() <= 0) return std::nullopt;
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
        char chunk[65536];
        const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
        if (n <= 0) {
            eof_ = true;
            continue;
        }
        buf_.append(chunk, static_cast<std::size_t>(n));
    }
}

std::optional<nlohmann::json> Client::read_json(std::chrono::milliseconds timeout) {
    const auto line = read_line(timeout);
    if (!line) return std::nullopt;
    return nlohmann::json::parse(*line, nullptr, false);
}

std::string Client::read_all(std::chrono::milliseconds quiet) {
    std::string out = std::move(buf_);
    buf_.clear();
    char chunk[65536];
    while (!eof_) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(quiet.count())) <= 0) break;
        const ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
        if (n <= 0) {
            eof_ = true;
            break;
        }
        out.append(chunk, static_cast<std::size_t>(n));
    }
    return out;
}

int tcp_port_from_status(const nlohmann::json& status) {
    for (const auto& l : status.value("listeners", nlohmann::json::array())) {
        const std::string s = l.get<std::string>();
        if (s.rfind("tcp:", 0) == 0) return std::stoi(s.substr(s.rfind(':') + 1));
    }
    return -1;
}

}  // namespace seampos::test
