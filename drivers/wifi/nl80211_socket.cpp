#include "drivers/wifi/nl80211_socket.hpp"

#include <linux/genetlink.h>
#include <netlink/attr.h>
#include <netlink/genl/ctrl.h>
#include <netlink/genl/genl.h>
#include <netlink/netlink.h>
#include <netlink/socket.h>

#include <cerrno>
#include <cstring>

namespace seampos::drivers::wifi::nl80211 {

namespace {

struct Reply {
    const std::function<void(nl_msg*)>* on_reply = nullptr;
    int result = 1;  // 1 = still waiting, 0 = done, < 0 = -errno
};

int on_valid(nl_msg* msg, void* arg) {
    auto* r = static_cast<Reply*>(arg);
    if (r->on_reply != nullptr && *r->on_reply) (*r->on_reply)(msg);
    return NL_OK;
}
int on_finish(nl_msg*, void* arg) {
    static_cast<Reply*>(arg)->result = 0;
    return NL_SKIP;
}
int on_ack(nl_msg*, void* arg) {
    static_cast<Reply*>(arg)->result = 0;
    return NL_STOP;
}
int on_error(sockaddr_nl*, nlmsgerr* err, void* arg) {
    // The kernel answers with a negative errno; 0 would be an ACK in disguise.
    static_cast<Reply*>(arg)->result = err->error < 0 ? err->error : -EPROTO;
    return NL_STOP;
}

struct CbDeleter {
    void operator()(nl_cb* cb) const { nl_cb_put(cb); }
};

std::string errno_text(int error) { return std::strerror(-error); }

}  // namespace

Socket::Socket() {
    sock_ = nl_socket_alloc();
    if (sock_ == nullptr) throw Nl80211Error(-ENOMEM, "nl80211: cannot allocate a netlink socket");
    if (int e = genl_connect(sock_); e < 0) {
        nl_socket_free(sock_);
        throw Nl80211Error(-ENOTCONN, std::string("nl80211: generic netlink connect: ") + nl_geterror(e));
    }
    // Resolve by hand (not genl_ctrl_resolve) to keep the raw reply for recordings.
    NlMsg msg(nlmsg_alloc());
    genlmsg_put(msg.get(), NL_AUTO_PORT, NL_AUTO_SEQ, GENL_ID_CTRL, 0, 0, CTRL_CMD_GETFAMILY, 1);
    nla_put_string(msg.get(), CTRL_ATTR_FAMILY_NAME, "nl80211");
    const std::function<void(nl_msg*)> keep = [this](nl_msg* reply) {
        nlattr* tb[CTRL_ATTR_MAX + 1] = {};
        if (genlmsg_parse(nlmsg_hdr(reply), 0, tb, CTRL_ATTR_MAX, nullptr) != 0) return;
        if (tb[CTRL_ATTR_FAMILY_ID] == nullptr || nla_len(tb[CTRL_ATTR_FAMILY_ID]) < 2) return;
        family_ = nla_get_u16(tb[CTRL_ATTR_FAMILY_ID]);
        const auto bytes = message_bytes(reply);
        family_reply_.assign(bytes.begin(), bytes.end());
    };
    const int r = request(std::move(msg), keep);
    if (r < 0 || family_ < 0) {
        nl_socket_free(sock_);
        sock_ = nullptr;
        throw Nl80211Error(r < 0 ? r : -ENOENT, "nl80211 not available (no wireless driver loaded?): " +
                                                    errno_text(r < 0 ? r : -ENOENT));
    }
}

Socket::~Socket() {
    if (sock_ != nullptr) nl_socket_free(sock_);
}

int Socket::fd() const { return nl_socket_get_fd(sock_); }

int Socket::request(NlMsg msg, const std::function<void(nl_msg*)>& on_reply) {
    std::unique_ptr<nl_cb, CbDeleter> cb(nl_cb_alloc(NL_CB_DEFAULT));
    if (!cb) return -ENOMEM;
    Reply reply{&on_reply};
    nl_cb_set(cb.get(), NL_CB_VALID, NL_CB_CUSTOM, on_valid, &reply);
    nl_cb_set(cb.get(), NL_CB_FINISH, NL_CB_CUSTOM, on_finish, &reply);
    nl_cb_set(cb.get(), NL_CB_ACK, NL_CB_CUSTOM, on_ack, &reply);
    nl_cb_err(cb.get(), NL_CB_CUSTOM, on_error, &reply);
    if (int e = nl_send_auto(sock_, msg.get()); e < 0) return -EIO;
    while (reply.result > 0) {
        if (int e = nl_recvmsgs(sock_, cb.get()); e < 0) {
            return reply.result < 0 ? reply.result : -EIO;
        }
    }
    return reply.result;
}

void Socket::subscribe(const std::string& group) {
    const int id = genl_ctrl_resolve_grp(sock_, "nl80211", group.c_str());
    if (id < 0) throw Nl80211Error(-ENOENT, "nl80211: no multicast group " + group);
    if (nl_socket_add_membership(sock_, id) < 0) throw Nl80211Error(-EIO, "nl80211: cannot join " + group);
    // Events carry sequence number 0; they are not replies to our requests.
    nl_socket_disable_seq_check(sock_);
    nl_socket_set_nonblocking(sock_);
}

void Socket::drain(const std::function<void(nl_msg*)>& on_message) {
    std::unique_ptr<nl_cb, CbDeleter> cb(nl_cb_alloc(NL_CB_DEFAULT));
    if (!cb) return;
    Reply reply{&on_message};
    nl_cb_set(cb.get(), NL_CB_VALID, NL_CB_CUSTOM, on_valid, &reply);
    // Stops at -NLE_AGAIN (nothing pending) or any error; a bounded loop so a
    // flood of events cannot starve the event loop.
    for (int i = 0; i < 64; ++i) {
        if (nl_recvmsgs(sock_, cb.get()) < 0) break;
    }
}

// ---- operations ----

namespace {

void check(int r, const std::string& what) {
    if (r < 0) throw Nl80211Error(r, "nl80211: " + what + ": " + errno_text(r));
}

}  // namespace

std::vector<Phy> list_phys(Socket& s) {
    std::vector<Phy> phys;
    check(s.request(build_get_wiphy_dump(s.family()), [&](nl_msg* m) { merge_phy(m, phys); }), "GET_WIPHY");
    return phys;
}

std::vector<Interface> list_interfaces(Socket& s) {
    std::vector<Interface> out;
    check(s.request(build_get_interface_dump(s.family()),
                    [&](nl_msg* m) {
                        if (auto i = parse_interface(m)) out.push_back(std::move(*i));
                    }),
          "GET_INTERFACE");
    return out;
}

Interface create_monitor(Socket& s, std::uint32_t phy, const std::string& name, const MonitorFlags& flags) {
    std::optional<Interface> created;
    check(s.request(build_new_monitor_interface(s.family(), phy, name, flags),
                    [&](nl_msg* m) { created = parse_interface(m); }),
          "NEW_INTERFACE " + name);
    if (created) return *created;
    // Older kernels only ACK; look the new interface up by name.
    for (auto& i : list_interfaces(s)) {
        if (i.name == name) return i;
    }
    throw Nl80211Error(-ENODEV, "nl80211: created " + name + " but cannot find it");
}

void delete_interface(Socket& s, std::uint32_t ifindex) {
    check(s.request(build_del_interface(s.family(), ifindex)), "DEL_INTERFACE");
}

void set_channel(Socket& s, std::uint32_t ifindex, const Channel& channel) {
    check(s.request(build_set_channel(s.family(), ifindex, channel)),
          "SET_WIPHY freq " + std::to_string(channel.freq_mhz));
}

std::uint64_t start_ftm(Socket& s, const FtmRequest& request) {
    std::optional<std::uint64_t> cookie;
    check(s.request(build_pmsr_start(s.family(), request), [&](nl_msg* m) { cookie = parse_pmsr_cookie(m); }),
          "PEER_MEASUREMENT_START");
    if (!cookie) throw Nl80211Error(-EPROTO, "nl80211: PEER_MEASUREMENT_START answered without a cookie");
    return *cookie;
}

}  // namespace seampos::drivers::wifi::nl80211
