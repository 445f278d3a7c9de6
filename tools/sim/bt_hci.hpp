// Byte encoders for the HCI traffic the Bluetooth simulator writes (H4 framing:
// one packet-type byte, then the HCI packet), the seampos vendor-specific
// ranging report event, and the btsnoop v1 container. docs/sim-bt.md gives
// every byte layout; the decoders here exist so tests (and later the replay
// driver) read back exactly what was written.
#pragma once

#include <array>
#include <climits>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hal/address.hpp"

namespace seampos::sim::bt {

using Bytes = std::vector<std::uint8_t>;

// A BD_ADDR in printed order (most significant octet first; hal::BdAddr::parse
// and hal::to_string for text). HCI carries it least significant octet first.
using hal::BdAddr;

// H4 packet types.
inline constexpr std::uint8_t kH4Command = 0x01;
inline constexpr std::uint8_t kH4Event = 0x04;

// Event codes.
inline constexpr std::uint8_t kEvtConnectionComplete = 0x03;
inline constexpr std::uint8_t kEvtDisconnectionComplete = 0x05;
inline constexpr std::uint8_t kEvtCommandComplete = 0x0E;
inline constexpr std::uint8_t kEvtRoleChange = 0x12;
inline constexpr std::uint8_t kEvtVendor = 0xFF;

constexpr std::uint16_t opcode(std::uint16_t ogf, std::uint16_t ocf) {
    return static_cast<std::uint16_t>((ogf << 10) | ocf);
}
inline constexpr std::uint16_t kOpRoleDiscovery = opcode(0x02, 0x0009);  // 0x0809
inline constexpr std::uint16_t kOpReadBdAddr = opcode(0x04, 0x0009);     // 0x1009
inline constexpr std::uint16_t kOpReadRssi = opcode(0x05, 0x0005);       // 0x1405
inline constexpr std::uint16_t kOpReadClock = opcode(0x05, 0x0007);      // 0x1407

inline constexpr std::uint8_t kReasonConnectionTimeout = 0x08;
inline constexpr std::uint8_t kRoleMaster = 0x00;  // HCI "Central"
inline constexpr std::uint8_t kRoleSlave = 0x01;   // HCI "Peripheral"

// ---- host -> controller commands -----------------------------------------------
Bytes cmd_read_bd_addr();
Bytes cmd_role_discovery(std::uint16_t handle);
Bytes cmd_read_rssi(std::uint16_t handle);
Bytes cmd_read_clock(std::uint16_t handle, std::uint8_t which_clock);  // 0 local, 1 piconet

// ---- controller -> host events -------------------------------------------------
Bytes evt_connection_complete(std::uint16_t handle, const BdAddr& peer);  // ACL, no encryption
Bytes evt_disconnection_complete(std::uint16_t handle, std::uint8_t reason);
Bytes evt_role_change(const BdAddr& peer, std::uint8_t new_role);
Bytes evt_cc_read_bd_addr(const BdAddr& local);
Bytes evt_cc_role_discovery(std::uint16_t handle, std::uint8_t role);
Bytes evt_cc_read_rssi(std::uint16_t handle, std::int8_t rssi_dbm);
// clock: 28 significant bits in 312.5 us ticks; accuracy in the same ticks (0 for local).
Bytes evt_cc_read_clock(std::uint16_t handle, std::uint32_t clock, std::uint16_t accuracy);

// ---- the seampos vendor-specific ranging report (event 0xFF), layout version 1 ----
inline constexpr std::uint8_t kRangingSubevent = 0x53;  // 'S'
inline constexpr std::uint8_t kRangingVersion = 1;
inline constexpr std::size_t kRangingPayloadBytes = 56;
inline constexpr std::int32_t kTofAbsent = INT32_MIN;
inline constexpr std::int8_t kRssiAbsent = 127;

enum class RangingMethod : std::uint8_t { HopSync = 0, LeCsRoundTrip = 1, RssiOnly = 2 };

struct RangingReport {
    BdAddr peer;
    std::uint16_t handle = 0;
    std::uint8_t role = kRoleMaster;  // role of the reporting device on this link
    RangingMethod method = RangingMethod::HopSync;
    std::uint32_t sequence = 0;
    std::int64_t t1_gnss_ns = 0;  // POLL transmit, GNSS (UTC) ns since 1970; 0 = not available
    std::int64_t t3_gnss_ns = 0;  // NULL receive, same clock
    std::uint32_t processing_delay_ns = 0;
    std::uint32_t slot_ns = 625'000;
    std::int32_t tof_half_ns = kTofAbsent;  // one-way time of flight, 0.5 ns units
    std::int8_t rssi_dbm = kRssiAbsent;
    std::int32_t range_mm = 0;
    std::uint32_t variance_cm2 = 0;  // model variance of range, 1e-4 m^2, saturating
    friend bool operator==(const RangingReport&, const RangingReport&) = default;
};
Bytes evt_ranging_report(const RangingReport& report);
// From an event's parameters (after code and length); nullopt when not a v1 report.
std::optional<RangingReport> parse_ranging_report(const std::uint8_t* params, std::size_t size);

// ---- btsnoop v1 -----------------------------------------------------------------
inline constexpr std::uint32_t kBtsnoopDatalinkH4 = 1002;
// Microseconds from 0000-01-01 (btsnoop's epoch) to 1970-01-01.
inline constexpr std::int64_t kBtsnoopEpochOffsetUs = 0x00dcddb30f2f8000LL;
inline constexpr std::size_t kBtsnoopHeaderBytes = 16;
inline constexpr std::size_t kBtsnoopRecordHeaderBytes = 24;

struct BtsnoopRecord {
    std::int64_t timestamp_us = 0;  // as stored: since 0000-01-01
    std::uint32_t flags = 0;        // bit0 1 = received from controller; bit1 1 = command/event
    Bytes data;                     // H4 packet
};
// The time stored for a record received at device CLOCK_MONOTONIC t_mono_ns:
// floor(t_mono_ns / 1000) + kBtsnoopEpochOffsetUs (docs/sim-bt.md).
std::int64_t btsnoop_timestamp_us(std::int64_t t_mono_ns);
std::int64_t mono_ns_from_btsnoop_us(std::int64_t timestamp_us);
std::uint32_t btsnoop_flags(const Bytes& h4);  // from the H4 type byte
void append_btsnoop_header(Bytes& out);
void append_btsnoop_record(Bytes& out, std::int64_t t_mono_ns, const Bytes& h4);
// Whole file; nullopt on a bad header or a truncated record.
std::optional<std::vector<BtsnoopRecord>> parse_btsnoop(const Bytes& file);

}  // namespace seampos::sim::bt
