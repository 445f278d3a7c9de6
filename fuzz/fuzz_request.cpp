// Fuzzes what a client can send: bytes -> the per-client request framer, in
// arbitrary chunks, -> the request parser -> the WATCH state and the replies
// encoded from it. Nothing may crash, leak or grow beyond its bound.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "daemon/socket/protocol.hpp"

namespace proto = seampos::daemon::protocol;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view all(reinterpret_cast<const char*>(data), size);
    // The first byte picks the chunk size so framing across read boundaries is covered.
    const std::size_t chunk = size == 0 ? 1 : 1 + data[0] % 64;
    proto::RequestFramer framer(512);
    proto::WatchState watch;
    for (std::size_t off = 0; off < all.size(); off += chunk) {
        for (const std::string& req : framer.push(all.substr(off, chunk))) {
            if (req.size() > 512 + 1) std::abort();  // bound (plus its ';') must hold
            const proto::ParseResult r = proto::parse_request(req);
            if (const auto* ok = std::get_if<proto::Request>(&r)) {
                proto::apply_watch(watch, ok->watch);
                (void)proto::encode_watch(watch);
            } else {
                (void)proto::encode_error(std::get<proto::RequestError>(r).message);
            }
        }
        if (framer.pending_bytes() > 512) std::abort();
    }
    // The whole input as a single request, too.
    (void)proto::parse_request(all);
    return 0;
}
