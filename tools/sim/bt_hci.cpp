#include "tools/sim/bt_hci.hpp"

#include <algorithm>
#include <cstdio>

namespace seampos::sim::bt {
namespace {

void put_u8(Bytes& out, std::uint8_t v) { out.push_back(v); }
void put_le(Bytes& out, std::uint64_t v, int bytes) {
    for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put_be(Bytes& out, std::uint64_t v, int bytes) {
    for (int i = bytes - 1; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint64_t get_le(const std::uint8_t* p, int bytes) {
    std::uint64_t v = 0;
    for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
    return v;
}
std::uint64_t get_be(const std::uint8_t* p, int bytes) {
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v = (v << 8) | p[i];
    return v;
}
// HCI carries BD_ADDR least significant octet first.
void put_addr(Bytes& out, const BdAddr& a) {
    for (int i = 5; i >= 0; --i) out.push_back(a.octets[static_cast<std::size_t>(i)]);
}
BdAddr get_addr(const std::uint8_t* p) {
    BdAddr a;
    for (std::size_t i = 0; i < 6; ++i) a.octets[5 - i] = p[i];
    return a;
}

// The buffers are reserved before the first byte goes in: GCC 12 at -O3 reports
// false -Warray-bounds / -Wstringop-overread on a vector grown from a braced
// initialiser and then inserted into.
Bytes command(std::uint16_t op, const Bytes& params) {
    Bytes out;
    out.reserve(4 + params.size());
    put_u8(out, kH4Command);
    put_le(out, op, 2);
    put_u8(out, static_cast<std::uint8_t>(params.size()));
    out.insert(out.end(), params.begin(), params.end());
    return out;
}
Bytes event(std::uint8_t code, const Bytes& params) {
    Bytes out;
    out.reserve(3 + params.size());
    put_u8(out, kH4Event);
    put_u8(out, code);
    put_u8(out, static_cast<std::uint8_t>(params.size()));
    out.insert(out.end(), params.begin(), params.end());
    return out;
}
// Command Complete: Num_HCI_Command_Packets = 1, the opcode, status 0x00, return parameters.
Bytes command_complete(std::uint16_t op, const Bytes& returns) {
    Bytes p{0x01};
    put_le(p, op, 2);
    put_u8(p, 0x00);
    p.insert(p.end(), returns.begin(), returns.end());
    return event(kEvtCommandComplete, p);
}
Bytes handle_only(std::uint16_t handle) {
    Bytes p;
    put_le(p, handle, 2);
    return p;
}

}  // namespace

Bytes cmd_read_bd_addr() { return command(kOpReadBdAddr, {}); }
Bytes cmd_role_discovery(std::uint16_t handle) { return command(kOpRoleDiscovery, handle_only(handle)); }
Bytes cmd_read_rssi(std::uint16_t handle) { return command(kOpReadRssi, handle_only(handle)); }
Bytes cmd_read_clock(std::uint16_t handle, std::uint8_t which_clock) {
    Bytes p = handle_only(handle);
    put_u8(p, which_clock);
    return command(kOpReadClock, p);
}

Bytes evt_connection_complete(std::uint16_t handle, const BdAddr& peer) {
    Bytes p{0x00};  // status
    put_le(p, handle, 2);
    put_addr(p, peer);
    put_u8(p, 0x01);  // link type ACL
    put_u8(p, 0x00);  // encryption disabled
    return event(kEvtConnectionComplete, p);
}
Bytes evt_disconnection_complete(std::uint16_t handle, std::uint8_t reason) {
    Bytes p{0x00};
    put_le(p, handle, 2);
    put_u8(p, reason);
    return event(kEvtDisconnectionComplete, p);
}
Bytes evt_role_change(const BdAddr& peer, std::uint8_t new_role) {
    Bytes p{0x00};
    put_addr(p, peer);
    put_u8(p, new_role);
    return event(kEvtRoleChange, p);
}
Bytes evt_cc_read_bd_addr(const BdAddr& local) {
    Bytes r;
    put_addr(r, local);
    return command_complete(kOpReadBdAddr, r);
}
Bytes evt_cc_role_discovery(std::uint16_t handle, std::uint8_t role) {
    Bytes r = handle_only(handle);
    put_u8(r, role);
    return command_complete(kOpRoleDiscovery, r);
}
Bytes evt_cc_read_rssi(std::uint16_t handle, std::int8_t rssi_dbm) {
    Bytes r = handle_only(handle);
    put_u8(r, static_cast<std::uint8_t>(rssi_dbm));
    return command_complete(kOpReadRssi, r);
}
Bytes evt_cc_read_clock(std::uint16_t handle, std::uint32_t clock, std::uint16_t accuracy) {
    Bytes r = handle_only(handle);
    put_le(r, clock & 0x0FFFFFFFu, 4);
    put_le(r, accuracy, 2);
    return command_complete(kOpReadClock, r);
}

Bytes evt_ranging_report(const RangingReport& r) {
    Bytes p{kRangingSubevent, kRangingVersion};
    put_addr(p, r.peer);
    put_le(p, r.handle, 2);
    put_u8(p, r.role);
    put_u8(p, static_cast<std::uint8_t>(r.method));
    put_le(p, r.sequence, 4);
    put_le(p, static_cast<std::uint64_t>(r.t1_gnss_ns), 8);
    put_le(p, static_cast<std::uint64_t>(r.t3_gnss_ns), 8);
    put_le(p, r.processing_delay_ns, 4);
    put_le(p, r.slot_ns, 4);
    put_le(p, static_cast<std::uint32_t>(r.tof_half_ns), 4);
    put_u8(p, static_cast<std::uint8_t>(r.rssi_dbm));
    put_le(p, 0, 3);  // reserved, zero
    put_le(p, static_cast<std::uint32_t>(r.range_mm), 4);
    put_le(p, r.variance_cm2, 4);
    return event(kEvtVendor, p);
}

std::optional<RangingReport> parse_ranging_report(const std::uint8_t* p, std::size_t size) {
    if (size != kRangingPayloadBytes || p[0] != kRangingSubevent || p[1] != kRangingVersion) {
        return std::nullopt;
    }
    RangingReport r;
    r.peer = get_addr(p + 2);
    r.handle = static_cast<std::uint16_t>(get_le(p + 8, 2));
    r.role = p[10];
    r.method = static_cast<RangingMethod>(p[11]);
    r.sequence = static_cast<std::uint32_t>(get_le(p + 12, 4));
    r.t1_gnss_ns = static_cast<std::int64_t>(get_le(p + 16, 8));
    r.t3_gnss_ns = static_cast<std::int64_t>(get_le(p + 24, 8));
    r.processing_delay_ns = static_cast<std::uint32_t>(get_le(p + 32, 4));
    r.slot_ns = static_cast<std::uint32_t>(get_le(p + 36, 4));
    r.tof_half_ns = static_cast<std::int32_t>(static_cast<std::uint32_t>(get_le(p + 40, 4)));
    r.rssi_dbm = static_cast<std::int8_t>(p[44]);
    r.range_mm = static_cast<std::int32_t>(static_cast<std::uint32_t>(get_le(p + 48, 4)));
    r.variance_cm2 = static_cast<std::uint32_t>(get_le(p + 52, 4));
    return r;
}

std::int64_t btsnoop_timestamp_us(std::int64_t t_mono_ns) {
    // floor division: CLOCK_MONOTONIC is never negative in practice, but be exact anyway
    const std::int64_t us = t_mono_ns >= 0 ? t_mono_ns / 1000 : -((-t_mono_ns + 999) / 1000);
    return us + kBtsnoopEpochOffsetUs;
}
std::int64_t mono_ns_from_btsnoop_us(std::int64_t timestamp_us) {
    return (timestamp_us - kBtsnoopEpochOffsetUs) * 1000;
}

std::uint32_t btsnoop_flags(const Bytes& h4) {
    const bool command_or_event = !h4.empty() && (h4[0] == kH4Command || h4[0] == kH4Event);
    const bool received = h4.empty() || h4[0] != kH4Command;  // only commands go to the controller
    return (command_or_event ? 2u : 0u) | (received ? 1u : 0u);
}

void append_btsnoop_header(Bytes& out) {
    static constexpr char kMagic[8] = {'b', 't', 's', 'n', 'o', 'o', 'p', '\0'};
    out.insert(out.end(), kMagic, kMagic + 8);
    put_be(out, 1, 4);
    put_be(out, kBtsnoopDatalinkH4, 4);
}

void append_btsnoop_record(Bytes& out, std::int64_t t_mono_ns, const Bytes& h4) {
    put_be(out, h4.size(), 4);  // original length
    put_be(out, h4.size(), 4);  // included length
    put_be(out, btsnoop_flags(h4), 4);
    put_be(out, 0, 4);          // cumulative drops
    put_be(out, static_cast<std::uint64_t>(btsnoop_timestamp_us(t_mono_ns)), 8);
    out.insert(out.end(), h4.begin(), h4.end());
}

std::optional<std::vector<BtsnoopRecord>> parse_btsnoop(const Bytes& file) {
    static constexpr char kMagic[8] = {'b', 't', 's', 'n', 'o', 'o', 'p', '\0'};
    if (file.size() < kBtsnoopHeaderBytes || !std::equal(kMagic, kMagic + 8, file.begin()) ||
        get_be(file.data() + 8, 4) != 1 || get_be(file.data() + 12, 4) != kBtsnoopDatalinkH4) {
        return std::nullopt;
    }
    std::vector<BtsnoopRecord> records;
    std::size_t at = kBtsnoopHeaderBytes;
    while (at < file.size()) {
        if (file.size() - at < kBtsnoopRecordHeaderBytes) return std::nullopt;
        const std::uint8_t* h = file.data() + at;
        const std::size_t included = get_be(h + 4, 4);
        if (file.size() - at - kBtsnoopRecordHeaderBytes < included) return std::nullopt;
        BtsnoopRecord r;
        r.flags = static_cast<std::uint32_t>(get_be(h + 8, 4));
        r.timestamp_us = static_cast<std::int64_t>(get_be(h + 16, 8));
        r.data.assign(h + kBtsnoopRecordHeaderBytes, h + kBtsnoopRecordHeaderBytes + included);
        records.push_back(std::move(r));
        at += kBtsnoopRecordHeaderBytes + included;
    }
    return records;
}

}  // namespace seampos::sim::bt
