// bendray sweep, profile and report end to end: the page opens in headless Chromium
// with every image decoded and the results table present; profile.json adds up.
#include "analysis_test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <regex>

namespace bendray {
namespace {

using testing::quoted;
using testing::TempDir;

std::string chromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"}) {
    if (testing::runCommand(std::string("command -v ") + name + " > /dev/null 2>&1") == 0)
      return name;
  }
  return "";
}

// Loads the page headless and returns the DOM after scripts ran.
std::string dumpDom(const std::string& browser, const TempDir& dir,
                    const std::filesystem::path& page) {
  const auto profile = dir / "chromium-profile";
  std::filesystem::create_directories(profile);
  const auto dom = dir / "dom.html";
  const std::string command =
      browser +
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
      " --disable-component-update --disable-sync --virtual-time-budget=5000 --user-data-dir=" +
      quoted(profile.string()) + " --dump-dom " +
      quoted("file://" + std::filesystem::absolute(page).string()) + " > " + quoted(dom.string()) +
      " 2> " + quoted((dir / "chromium.log").string());
  testing::runCommand(command);
  return testing::readText(dom);
}

// The count the page's script writes on <body>: data-images-loaded / -total.
int bodyAttribute(const std::string& dom, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(dom, m, std::regex(name + "=\"([0-9]+)\""))) return -1;
  return std::stoi(m[1]);
}

TEST(Report, SweepPageLoadsEveryImageInChromium) {
  TempDir dir("report");
  testing::writeText(dir / "scene.toml", testing::schwarzschildScene(16, 12));
  testing::writeText(dir / "sweep.toml",
                     "scene = \"scene.toml\"\nruns = 1\n[reference]\nintegrator.tolerance = 1e-11\n"
                     "[[grid]]\nintegrator.method = [\"rk4\"]\nintegrator.step = [0.2, 0.1]\n"
                     "[[grid]]\nintegrator.tolerance = [1e-5, 1e-7]\n");
  const auto log = dir / "sweep.log";
  ASSERT_EQ(testing::runBendray("sweep " + quoted((dir / "sweep.toml").string()) + " -o " +
                                    quoted((dir / "out").string()),
                                log),
            0)
      << testing::readText(log);
  const auto page = dir / "out" / "report.html";
  ASSERT_TRUE(std::filesystem::exists(page));
  const std::string html = testing::readText(page);
  EXPECT_EQ(html.find("src=\"images/"), std::string::npos);  // self-contained
  EXPECT_NE(html.find("<table id=\"results\">"), std::string::npos);
  // bendray report rewrites the same page.
  std::filesystem::remove(page);
  ASSERT_EQ(testing::runBendray("report " + quoted((dir / "out").string()), log), 0)
      << testing::readText(log);
  ASSERT_TRUE(std::filesystem::exists(page));

  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "chromium is not installed";
  const std::string dom = dumpDom(browser, dir, page);
  ASSERT_FALSE(dom.empty()) << testing::readText(dir / "chromium.log");
  const int total = bodyAttribute(dom, "data-images-total"),
            loaded = bodyAttribute(dom, "data-images-loaded");
  // 4 configurations x (reference, test, difference, steps), plus the charts when
  // matplotlib is there.
  EXPECT_GE(total, 16);
  EXPECT_EQ(loaded, total);
  EXPECT_NE(dom.find("<table id=\"results\">"), std::string::npos);
  EXPECT_NE(dom.find("<td>rk4</td>"), std::string::npos);
}

TEST(Report, ProfileOfTheDemoScene) {
  TempDir dir("profile");
  const auto log = dir / "profile.log";
  const std::string scene = quoted(std::string(BENDRAY_SOURCE_DIR) + "/scenes/demo.toml");
  ASSERT_EQ(testing::runBendray("profile " + scene + " --width 48 --height 27 -q -o " +
                                    quoted((dir / "p").string()),
                                log),
            0)
      << testing::readText(log);
  const nlohmann::json p = nlohmann::json::parse(testing::readText(dir / "p" / "profile.json"));
  long long pixels = 0;
  for (const auto& [fate, count] : p["fates"].items()) pixels += count.get<long long>();
  EXPECT_EQ(pixels, 48 * 27);
  const auto& slow = p["slowest_percent"];
  EXPECT_EQ(slow["pixels"].size(), 13u);  // ceil(1% of 1296)
  long long causes = 0;
  for (const auto& [cause, count] : slow["causes"].items()) causes += count.get<long long>();
  EXPECT_EQ(causes, 13);
  // Slowest first, and the first is the maximum of the distribution.
  EXPECT_EQ(slow["pixels"][0]["steps"].get<double>(), p["steps_per_pixel"]["max"].get<double>());
  for (std::size_t k = 1; k < slow["pixels"].size(); ++k)
    EXPECT_LE(slow["pixels"][k]["steps"].get<double>(),
              slow["pixels"][k - 1]["steps"].get<double>());
  // Near a Schwarzschild hole the slowest rays skim the photon sphere (r_ph = 3).
  EXPECT_GT(slow["causes"]["photon sphere"].get<int>(), 6);
  for (const auto& s : slow["pixels"]) {
    if (s["cause"] == "photon sphere") {
      EXPECT_LE(s["min_r_over_photon_orbit"].get<double>(), 1.5);
    }
  }
  const auto& split = p["time_split"];
  EXPECT_NEAR(split["integration_seconds"].get<double>() +
                  split["intersection_seconds"].get<double>() +
                  split["other_seconds"].get<double>(),
              p["render"]["seconds"].get<double>(), 1e-9);
  EXPECT_GT(p["influence_regions"]["steps_inside"].get<long long>(), 0);
  long long histogram = 0;
  for (const auto& [fate, counts] : p["steps_histogram"]["counts"].items())
    for (const auto& c : counts) histogram += c.get<long long>();
  EXPECT_EQ(histogram, 48 * 27);
  EXPECT_TRUE(std::filesystem::exists(dir / "p" / "steps_heatmap.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "p" / "render.exr"));
  EXPECT_TRUE(std::filesystem::exists(dir / "p" / "steps_outside_regions.png"));
  ASSERT_EQ(testing::runBendray("report " + quoted((dir / "p").string()), log), 0)
      << testing::readText(log);
  const auto page = dir / "p" / "report.html";
  ASSERT_TRUE(std::filesystem::exists(page));
  const std::string html = testing::readText(page);
  EXPECT_NE(html.find("<figcaption>steps outside influence regions</figcaption>"),
            std::string::npos);
  EXPECT_NE(html.find("<table id=\"time-split\">"), std::string::npos);
  EXPECT_NE(html.find("<td>integration</td>"), std::string::npos);

  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "chromium is not installed";
  const std::string dom = dumpDom(browser, dir, page);
  ASSERT_FALSE(dom.empty()) << testing::readText(dir / "chromium.log");
  const int total = bodyAttribute(dom, "data-images-total"),
            loaded = bodyAttribute(dom, "data-images-loaded");
  EXPECT_GE(total, 3);  // render, steps, steps outside regions (and the charts with matplotlib)
  EXPECT_EQ(loaded, total);
}

TEST(Report, FolderWithoutResultsIsBadInput) {
  TempDir dir("report-empty");
  EXPECT_EQ(testing::runBendray("report " + quoted(dir.path().string()), dir / "log.txt"), 2);
}

}  // namespace
}  // namespace bendray
