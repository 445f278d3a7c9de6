// Radiotap walker and decoder: never reads outside the input, every field the
// walker hands out lies inside it_len at its natural alignment, and the decoder
// agrees with the walker on success.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "drivers/wifi/radiotap.hpp"

using namespace seampos::drivers::wifi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::span<const std::uint8_t> in(data, size);
    // A known vendor namespace as well, so that path is reached.
    static const FieldLayout fields[] = {{1, 4}, {2, 2}, {0, 0}, {8, 8}};
    const VendorNamespaceLayout vns{{0x00, 0x00, 0x00}, 0, fields};
    RadiotapWalker walker(in, RadiotapWalkOptions{{&vns, 1}, {}});
    std::size_t last_end = 0;
    while (const auto f = walker.next()) {
        const std::size_t end = f->offset + f->data.size();
        if (end > walker.length() || f->data.data() != data + f->offset) std::abort();
        if (!f->is_vendor_blob && f->in_radiotap_ns) {
            const FieldLayout l = radiotap_field_layout(f->bit);
            if (l.align == 0 || f->offset % l.align != 0 || f->data.size() != l.size) std::abort();
        }
        if (f->offset < last_end && f->in_radiotap_ns) std::abort();  // fields never overlap
        last_end = end;
    }
    // The decoder registers no vendor namespace: compare with a walker that has none.
    RadiotapWalker plain(in);
    while (plain.next()) {
    }
    const RadiotapResult r = decode_radiotap(in);
    if (r.ok() != (plain.status() == RadiotapStatus::Ok && plain.length() != 0)) std::abort();
    if (r.ok() && r.header.length > size) std::abort();
    return 0;
}
