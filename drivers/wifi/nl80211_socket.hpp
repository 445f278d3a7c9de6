// The I/O half of nl80211: a libnl generic-netlink socket with the nl80211
// family resolved, request/reply with the kernel's ACK or error, dumps, and the
// multicast subscription that peer-measurement results arrive on. Messages are
// built and parsed by nl80211_msg.hpp; this file only moves them.
#pragma once

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "drivers/wifi/nl80211_msg.hpp"

struct nl_sock;

namespace seampos::drivers::wifi::nl80211 {

// A failed netlink operation; `error` is the negative errno the kernel answered
// (e.g. -ENODEV, -EBUSY, -EOPNOTSUPP) or a libnl error mapped to one.
struct Nl80211Error : std::runtime_error {
    Nl80211Error(int error_, const std::string& what) : std::runtime_error(what), error(error_) {}
    int error;
};

class Socket {
public:
    // Connects and resolves "nl80211". Throws Nl80211Error (no kernel support:
    // "nl80211 not available (no wireless driver loaded?)").
    Socket();
    ~Socket();
    Socket(const Socket&) = delete;
    Socket& operator=(const Socket&) = delete;

    int family() const { return family_; }
    int fd() const;

    // Sends msg and reads until the kernel's ACK (or the end of a dump), calling
    // on_reply for each reply message. Returns 0 or the negative errno.
    int request(NlMsg msg, const std::function<void(nl_msg*)>& on_reply = {});

    // Joins an nl80211 multicast group ("mlme" carries PEER_MEASUREMENT_RESULT)
    // and makes the socket non-blocking for event reading.
    void subscribe(const std::string& group);
    // Reads the messages that are pending now (non-blocking).
    void drain(const std::function<void(nl_msg*)>& on_message);

    // The CTRL_CMD_GETFAMILY reply for nl80211, raw: recorded at the start of
    // ftm.pcap so a reader (tshark) learns which family id is nl80211.
    std::vector<std::uint8_t> family_announcement() const { return family_reply_; }

private:
    nl_sock* sock_ = nullptr;
    int family_ = -1;
    std::vector<std::uint8_t> family_reply_;
};

// ---- the operations the monitor source needs ----

std::vector<Phy> list_phys(Socket& s);
std::vector<Interface> list_interfaces(Socket& s);
// Creates a monitor interface on phy; returns it as the kernel describes it.
Interface create_monitor(Socket& s, std::uint32_t phy, const std::string& name, const MonitorFlags& flags);
void delete_interface(Socket& s, std::uint32_t ifindex);
void set_channel(Socket& s, std::uint32_t ifindex, const Channel& channel);
// Starts an FTM session; returns the cookie the results will carry.
std::uint64_t start_ftm(Socket& s, const FtmRequest& request);

}  // namespace seampos::drivers::wifi::nl80211
