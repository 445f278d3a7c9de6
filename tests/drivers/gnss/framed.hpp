// Test helper: a complete NMEA sentence from its body, with the checksum
// computed here, independently of the decoder's own checksum().
#pragma once

#include <cstdio>
#include <string>

namespace seampos::drivers::gnss::test {

inline std::string framed(const std::string& body) {
    unsigned sum = 0;
    for (char c : body) sum ^= static_cast<unsigned char>(c);
    char hex[8];
    std::snprintf(hex, sizeof hex, "*%02X", sum);
    return "$" + body + hex;
}

}  // namespace seampos::drivers::gnss::test
