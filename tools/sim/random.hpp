// Seeded, named random streams for the simulator. Every component draws from
// its own stream derived from (scenario seed, stream name, index), so adding a
// device or a source never changes the numbers another component draws, and
// the same seed always gives the same recording, byte for byte.
#pragma once

#include <cstdint>
#include <random>
#include <string_view>

namespace seampos::sim {

// splitmix64 over the seed, a FNV-1a hash of the name, and the index.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::string_view stream,
                                    std::uint64_t index = 0) {
    std::uint64_t h = 0xcbf29ce484222325ULL;
    for (const char c : stream) {
        h ^= static_cast<unsigned char>(c);
        h *= 0x100000001b3ULL;
    }
    std::uint64_t z = seed ^ h ^ (index * 0x9e3779b97f4a7c15ULL);
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

using Rng = std::mt19937_64;

inline Rng make_rng(std::uint64_t seed, std::string_view stream, std::uint64_t index = 0) {
    return Rng(derive_seed(seed, stream, index));
}

}  // namespace seampos::sim
