// Shared by the replay tests: a sink that keeps what it gets, temp folders.
#pragma once

#include "support/temp_dir.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "hal/source.hpp"

namespace seampos::test {

struct CollectingSink final : hal::MeasurementSink {
    std::vector<hal::Measurement> all;
    void on_measurement(const hal::Measurement& m) override { all.push_back(m); }
    template <class T>
    std::vector<T> of() const {
        std::vector<T> out;
        for (const auto& m : all) {
            if (const T* t = std::get_if<T>(&m)) out.push_back(*t);
        }
        return out;
    }
    std::vector<hal::SourceEvent::Kind> event_kinds() const {
        std::vector<hal::SourceEvent::Kind> out;
        for (const auto& e : of<hal::SourceEvent>()) out.push_back(e.kind);
        return out;
    }
};


inline void write_file(const std::filesystem::path& p, const std::string& text) {
    std::filesystem::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << text;
}

inline std::string read_file(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

inline std::uint64_t counter(const hal::Counters& cs, const std::string& name) {
    for (const auto& c : cs) {
        if (c.name == name) return c.value;
    }
    ADD_FAILURE() << "no counter " << name;
    return 0;
}

}  // namespace seampos::test
