// `seampos plot` end to end: a hand-made evaluation (the schema of
// tools/eval/eval.hpp) drawn as SVG and PNG, the demo recording drawn from its
// folder, and bad inputs refused with exit status 1 and a message.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/shared_data.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* python() {
    const char* p = std::getenv("SEAMPOS_PYTHON");
    return (p != nullptr && *p != '\0') ? p : "/usr/bin/python3";
}

std::string quote(const std::string& s) {
    std::string out = "'";
    for (char c : s) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
    return out + "'";
}

struct Outcome {
    int status = -1;
    std::string err;
};

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

// Runs a shell command line with stderr captured to a file.
Outcome run(const std::string& cmd, const fs::path& err_file) {
    const int rc = std::system((cmd + " 2>" + quote(err_file.string())).c_str());
    Outcome r;
    r.status = (rc != -1 && WIFEXITED(rc)) ? WEXITSTATUS(rc) : -1;
    r.err = slurp(err_file);
    return r;
}

bool have_matplotlib() {
    const std::string cmd = quote(python()) + " -c 'import matplotlib' >/dev/null 2>&1";
    return std::system(cmd.c_str()) == 0;
}

// A device walking east with a sinusoidal north; fixes scattered around truth
// by a deterministic pattern; device 0 walks through the 1/2/3-wall zones.
json make_device(int k, int epochs) {
    json truth = json::array();
    json fixes = json::array();
    for (int i = 0; i < epochs; ++i) {
        const double t = i;
        const double e = -30.0 + 0.5 * i + 5.0 * k;
        const double n = 10.0 * std::sin(i / 20.0) + 3.0 * k;
        std::string zone = "outdoor";
        if (k == 0 && i >= epochs / 4 && i < 3 * epochs / 4) zone = i < epochs / 2 ? "2-walls" : "3-walls";
        truth.push_back({t, e, n, zone});
        const double de = 1.5 * std::cos(1.7 * i + k);
        const double dn = 1.5 * std::sin(2.3 * i + k);
        const std::string source = zone == "outdoor" ? "gnss" : "sils";
        fixes.push_back({t, e + de, n + dn, source, std::hypot(de, dn), 3.0});
    }
    return {{"id", "p" + std::to_string(k)}, {"truth", truth}, {"fixes", fixes}};
}

json make_evaluation(int devices, int epochs = 60) {
    json devs = json::array();
    for (int k = 0; k < devices; ++k) devs.push_back(make_device(k, epochs));
    json aps = json::array({
        {{"bssid", "02:00:00:00:00:01"}, {"true_enu_m", {0.0, 0.0, 3.0}}, {"est_enu_m", {1.0, 1.5, 3.0}}},
        {{"bssid", "02:00:00:00:00:02"}, {"true_enu_m", {40.0, 0.0, 3.0}}, {"est_enu_m", nullptr}},
    });
    return {{"scenario", "plot-test"}, {"overall", json::object()}, {"series", {{"devices", devs}, {"aps", aps}}}};
}

class PlotTest : public ::testing::Test {
protected:
    void SetUp() override {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        dir_ = fs::path(SEAMPOS_BINARY_DIR) / "tests" / "plot" / "work" / info->name();
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }

    fs::path write_json(const std::string& name, const std::string& text) const {
        const fs::path p = dir_ / name;
        std::ofstream(p, std::ios::binary) << text;
        return p;
    }

    Outcome plot(const std::string& input, const fs::path& out, const std::string& extra = "") const {
        return run(quote(SEAMPOS_CLI) + " plot " + quote(input) + " --out " + quote(out.string()) + " " + extra,
                   dir_ / "stderr.txt");
    }

    // The ids of the SVG groups whose id starts with `prefix` and that hold a path,
    // read with Python's XML parser (so the file must also be well-formed XML).
    std::set<std::string> svg_groups(const fs::path& svg, const std::string& prefix) const {
        const fs::path script = dir_ / "groups.py";
        std::ofstream(script) << "import sys, xml.etree.ElementTree as ET\n"
                                 "ns = '{http://www.w3.org/2000/svg}'\n"
                                 "root = ET.parse(sys.argv[1]).getroot()\n"
                                 "assert root.tag == ns + 'svg', root.tag\n"
                                 "for g in root.iter(ns + 'g'):\n"
                                 "    has_path = g.find('.//' + ns + 'path') is not None\n"
                                 "    if g.get('id', '').startswith(sys.argv[2]) and has_path:\n"
                                 "        print(g.get('id'))\n";
        const fs::path out = dir_ / "groups.txt";
        const Outcome r = run(quote(python()) + " " + quote(script.string()) + " " + quote(svg.string()) + " " +
                              quote(prefix) + " >" + quote(out.string()),
                          dir_ / "groups.err");
        EXPECT_EQ(r.status, 0) << r.err;
        std::set<std::string> ids;
        std::istringstream lines(slurp(out));
        for (std::string line; std::getline(lines, line);) ids.insert(line);
        return ids;
    }

    fs::path dir_;
};

#define REQUIRE_MATPLOTLIB()                                                                 \
    if (!have_matplotlib()) {                                                                \
        if (::seampos::test::running_in_ci()) FAIL() << python() << " lacks matplotlib";     \
        GTEST_SKIP() << python() << " lacks matplotlib (Debian: apt install python3-matplotlib)"; \
    }

TEST_F(PlotTest, SvgHasOneTruthPathPerDevice) {
    REQUIRE_MATPLOTLIB();
    const fs::path in = write_json("eval.json", make_evaluation(3).dump());
    const fs::path out = dir_ / "plot.svg";
    const Outcome r = plot(in.string(), out);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(svg_groups(out, "truth-"), (std::set<std::string>{"truth-p0", "truth-p1", "truth-p2"}));
    EXPECT_EQ(svg_groups(out, "estimate-"), (std::set<std::string>{"estimate-p0", "estimate-p1", "estimate-p2"}));
    EXPECT_EQ(svg_groups(out, "aps-true").size(), 1U);
    // Same evaluation, same bytes.
    ASSERT_EQ(plot(in.string(), dir_ / "again.svg").status, 0);
    EXPECT_EQ(slurp(out), slurp(dir_ / "again.svg"));
}

TEST_F(PlotTest, DeviceOptionDrawsOnlyTheChosenDevices) {
    REQUIRE_MATPLOTLIB();
    const fs::path in = write_json("eval.json", make_evaluation(4).dump());
    const fs::path out = dir_ / "plot.svg";
    const Outcome r = plot(in.string(), out, "--device p1 --device p3");
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(svg_groups(out, "truth-"), (std::set<std::string>{"truth-p1", "truth-p3"}));
}

TEST_F(PlotTest, PngStartsWithThePngSignature) {
    REQUIRE_MATPLOTLIB();
    const fs::path in = write_json("eval.json", make_evaluation(2, 20).dump());
    const fs::path out = dir_ / "plot.PNG";  // the extension is case-insensitive
    const Outcome r = plot(in.string(), out);
    ASSERT_EQ(r.status, 0) << r.err;
    const std::string bytes = slurp(out);
    ASSERT_GT(bytes.size(), 8U);
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
}

// More devices than the error panel draws one by one (and than the zone strip holds).
TEST_F(PlotTest, ManyDevicesArePooled) {
    REQUIRE_MATPLOTLIB();
    const fs::path in = write_json("eval.json", make_evaluation(13, 20).dump());
    const fs::path out = dir_ / "plot.svg";
    const Outcome r = plot(in.string(), out);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(svg_groups(out, "truth-").size(), 13U);
    EXPECT_EQ(svg_groups(out, "error-gnss-").size(), 13U);
}

// The folder path: the demo recording (built with the tree) evaluated in process.
TEST_F(PlotTest, RecordingFolderIsEvaluatedAndDrawn) {
    REQUIRE_MATPLOTLIB();
    const fs::path rec = fs::path(SEAMPOS_BINARY_DIR) / "demo-recording";
    ASSERT_TRUE(fs::exists(rec / "recording.json")) << rec;
    const json manifest = json::parse(slurp(rec / "recording.json"));
    std::set<std::string> expected;
    for (const auto& d : manifest.at("devices")) expected.insert("truth-" + d.at("id").get<std::string>());
    const fs::path out = dir_ / "demo.svg";
    const Outcome r = plot(rec.string(), out);
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(svg_groups(out, "truth-"), expected);
}

struct BadCase {
    const char* name;
    const char* json_text;  // nullptr: the input file does not exist
    const char* out;
    const char* extra;
    const char* message;  // a part of the expected error message
};

TEST_F(PlotTest, BadInputsFailCleanly) {
    const std::string one_device = make_evaluation(1).dump();
    const BadCase cases[] = {
        {"missing", nullptr, "x.svg", "", "no such file"},
        {"not-json", "{\"series\": [", "x.svg", "", "not valid JSON"},
        {"no-series", "{\"overall\": {}}", "x.svg", "", "series"},
        {"bad-extension", "{\"series\": {\"devices\": []}}", "x.pdf", "", ".svg or .png"},
        {"bad-row", "{\"series\": {\"devices\": [{\"id\": \"a\", \"truth\": [[0, \"x\", 1]]}]}}", "x.svg", "",
         "truth[0][1]"},
        {"no-devices", "{\"series\": {\"devices\": []}}", "x.svg", "", "nothing to draw"},
        {"unknown-device", one_device.c_str(), "x.svg", "--device zz", "no device zz"},
    };
    for (const BadCase& c : cases) {
        const fs::path in = dir_ / (std::string(c.name) + ".json");
        if (c.json_text != nullptr) write_json(in.filename().string(), c.json_text);
        const fs::path out = dir_ / c.out;
        const Outcome r = plot(in.string(), out, c.extra);
        EXPECT_EQ(r.status, 1) << c.name << ": " << r.err;
        EXPECT_NE(r.err.find(c.message), std::string::npos) << c.name << ": " << r.err;
        EXPECT_FALSE(fs::exists(out)) << c.name;
    }
}

TEST_F(PlotTest, MissingInterpreterIsReported) {
    const fs::path in = write_json("eval.json", make_evaluation(1).dump());
    const Outcome r = run("SEAMPOS_PYTHON=/nonexistent/python3 " + quote(SEAMPOS_CLI) + " plot " + quote(in.string()) +
                          " --out " + quote((dir_ / "x.svg").string()),
                      dir_ / "stderr.txt");
    EXPECT_EQ(r.status, 1);
    EXPECT_NE(r.err.find("/nonexistent/python3"), std::string::npos) << r.err;
}

}  // namespace
