// Writes the bundled demo recording (run at build time by the demo_recording target).
#include <cstdio>
#include <filesystem>

#include "tools/cli11.hpp"

#include "tools/demo.hpp"

int main(int argc, char** argv) {
    CLI::App app{"seampos_make_demo: write the demo recording folder"};
    std::string out;
    seampos::tools::DemoOptions options;
    app.add_option("OUT", out, "folder to write (replaced if it holds a recording)")->required();
    app.add_option("--seed", options.seed, "seed of the GNSS error model")->capture_default_str();
    CLI11_PARSE(app, argc, argv);
    try {
        const std::filesystem::path dir(out);
        if (std::filesystem::exists(dir)) {
            // Only ever replace an earlier recording, never an unrelated folder.
            if (!std::filesystem::exists(dir / "recording.json") && !std::filesystem::is_empty(dir)) {
                std::fprintf(stderr, "seampos_make_demo: %s exists and is not a recording\n", out.c_str());
                return 1;
            }
            std::filesystem::remove_all(dir);
        }
        const auto demo = seampos::tools::generate_demo(options);
        seampos::tools::write_demo(demo, options, dir);
        std::printf("%s: %zu NMEA lines, %zu PPS edges, %zu truth rows\n", out.c_str(), demo.nmea.size(),
                    demo.pps_mono_ns.size(), demo.truth.size());
    } catch (const std::exception& e) {
        std::fprintf(stderr, "seampos_make_demo: %s\n", e.what());
        return 1;
    }
    return 0;
}
