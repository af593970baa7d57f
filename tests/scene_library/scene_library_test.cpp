// The scene library (issue 6): every scene file under scenes/ loads and renders at a tiny
// size on the CPU (and on Vulkan when a device exists), and the validation scenes give
// their known answers. Renders go through the bendray command line (BENDRAY_BINARY);
// images are read back with OpenImageIO by channel name.
#include <gtest/gtest.h>

#include <OpenImageIO/imageio.h>

#include <sys/wait.h>
#include <unistd.h>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kSourceDir = BENDRAY_SOURCE_DIR;
const std::string kBinary = BENDRAY_BINARY;

struct RunResult {
  int exitCode = -1;
  std::string output;  // stdout and stderr together
};

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  return q + "'";
}

RunResult run(const std::string& args) {
  RunResult r;
  const std::string cmd = quote(kBinary) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf{};
  size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(pipe);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// One EXR read back: every channel by name, row-major.
struct Exr {
  int width = 0, height = 0;
  std::vector<std::string> names;
  std::vector<float> data;  // width * height * names.size()
  std::optional<int> channel(const std::string& name) const {
    for (size_t c = 0; c < names.size(); ++c) {
      if (names[c] == name) return static_cast<int>(c);
    }
    return std::nullopt;
  }
  float at(int c, int i, int j) const { return data[(size_t(j) * width + i) * names.size() + c]; }
};

std::optional<Exr> readExr(const fs::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return std::nullopt;
  const OIIO::ImageSpec& spec = in->spec();
  Exr e;
  e.width = spec.width;
  e.height = spec.height;
  e.names = spec.channelnames;
  e.data.resize(size_t(e.width) * e.height * e.names.size());
  if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, e.data.data()))
    return std::nullopt;
  return e;
}

fs::path scratchDir() {
  const fs::path dir =
      fs::temp_directory_path() / ("bendray_scene_library_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir;
}

// Every scene file under scenes/, recursively, without scenes/sweeps/ (sweep files).
std::vector<std::string> sceneFiles() {
  std::vector<std::string> out;
  const fs::path root = kSourceDir / "scenes";
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (!entry.is_regular_file() || entry.path().extension() != ".toml") continue;
    const fs::path rel = fs::relative(entry.path(), root);
    if (*rel.begin() == "sweeps") continue;
    out.push_back(rel.generic_string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Files the scene refers to (`path = "..."`, `transforms_file = "..."`, relative to the
// scene's folder) that do not exist: assets/ not fetched.
std::vector<std::string> missingFiles(const fs::path& scene) {
  std::ifstream in(scene);
  std::vector<std::string> missing;
  const std::regex key(R"re(^\s*(path|transforms_file)\s*=\s*"([^"]+)")re");
  std::string line;
  while (std::getline(in, line)) {
    std::smatch m;
    if (!std::regex_search(line, m, key)) continue;
    fs::path p = m[2].str();
    if (p.is_relative()) p = scene.parent_path() / p;
    if (!fs::exists(p))
      missing.push_back(fs::relative(p.lexically_normal(), kSourceDir).generic_string());
  }
  return missing;
}

// The failure demonstrations (paper figures 8 and 9, crude twins): fate 4 is their point.
bool isFailureDemonstration(const std::string& rel) {
  return rel.find("_crude") != std::string::npos;
}

std::string testName(const testing::TestParamInfo<std::string>& info) {
  std::string s = info.param;
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return s;
}

struct FateCount {
  int total = 0, failed = 0;
};

FateCount countFates(const Exr& e) {
  FateCount f;
  const auto c = e.channel("fate");
  if (!c) return f;
  for (int j = 0; j < e.height; ++j)
    for (int i = 0; i < e.width; ++i) {
      ++f.total;
      if (std::lround(e.at(*c, i, j)) == 4) ++f.failed;
    }
  return f;
}

// The scenes the Vulkan backend does not render, each with the exit status and the
// message it must give (docs/vulkan.md, "What the backend draws"). Every other scene must
// render on any Vulkan device: a device lost, memory exhausted or any other Vulkan error
// fails the test.
struct Refusal {
  int exitCode;
  const char* message;
};
const std::map<std::string, Refusal> kVulkanRefusals = {};

void renderTiny(const std::string& rel, const std::string& backend) {
  const fs::path scene = kSourceDir / "scenes" / rel;
  const auto missing = missingFiles(scene);
  if (!missing.empty()) {
    std::string list;
    for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
    GTEST_SKIP() << rel << ": missing asset " << list << " (run tools/fetch_assets.sh --meshes)";
  }
  std::string stem = rel;
  for (char& c : stem) {
    if (c == '/') c = '_';
  }
  const fs::path out = scratchDir() / (stem + "." + backend + ".exr");
  fs::remove(out);
  const RunResult r = run("render " + quote(scene.string()) + " --backend " + backend +
                          " --width 24 --height 16 --quiet -o " + quote(out.string()));
  if (backend == "vulkan") {
    const auto refused = kVulkanRefusals.find(rel);
    if (refused != kVulkanRefusals.end()) {
      // A scene the backend refuses is refused as documented, and for that reason alone.
      EXPECT_EQ(r.exitCode, refused->second.exitCode) << rel << ":\n" << r.output;
      EXPECT_NE(r.output.find(refused->second.message), std::string::npos) << rel << ":\n"
                                                                           << r.output;
      EXPECT_FALSE(fs::exists(out)) << rel << ": an image was written";
      return;
    }
  }
  ASSERT_EQ(r.exitCode, 0) << rel << ":\n" << r.output;
  ASSERT_TRUE(fs::exists(out)) << rel << ": no image written";
  const auto exr = readExr(out);
  ASSERT_TRUE(exr.has_value()) << rel << ": unreadable " << out;
  EXPECT_EQ(exr->width, 24);
  EXPECT_EQ(exr->height, 16);
  const FateCount f = countFates(*exr);
  EXPECT_EQ(f.total, 24 * 16);
  if (!isFailureDemonstration(rel)) {
    EXPECT_EQ(f.failed, 0) << rel << " (" << backend << "): " << f.failed
                           << " numerical-failure pixels";
  }
  fs::remove(out);
}

class SceneLibraryCpu : public testing::TestWithParam<std::string> {};
class SceneLibraryVulkan : public testing::TestWithParam<std::string> {};

TEST_P(SceneLibraryCpu, RendersTiny) { renderTiny(GetParam(), "cpu"); }

TEST_P(SceneLibraryVulkan, RendersTiny) {
  static const bool haveVulkan = [] {
    const RunResult info = run("info");
    return info.exitCode == 0 && info.output.find("Vulkan device") != std::string::npos;
  }();
  if (!haveVulkan) GTEST_SKIP() << "bendray info lists no Vulkan device";
  renderTiny(GetParam(), "vulkan");
}

INSTANTIATE_TEST_SUITE_P(Scenes, SceneLibraryCpu, testing::ValuesIn(sceneFiles()), testName);
INSTANTIATE_TEST_SUITE_P(Scenes, SceneLibraryVulkan, testing::ValuesIn(sceneFiles()), testName);

TEST(SceneLibrary, FindsTheLibrary) {
  const auto files = sceneFiles();
  int paper = 0, meshes = 0, validation = 0;
  for (const auto& f : files) {
    paper += f.rfind("paper/", 0) == 0;
    meshes += f.rfind("meshes/", 0) == 0;
    validation += f.rfind("validation/", 0) == 0;
    EXPECT_NE(f.rfind("sweeps/", 0), 0u) << f;
  }
  EXPECT_GE(paper, 9);
  EXPECT_GE(meshes, 4);
  EXPECT_GE(validation, 4);
}

TEST(SceneLibrary, InstanceSceneHasAThousandCopies) {
  std::ifstream in(kSourceDir / "scenes/meshes/bunny_ring_1000.txt");
  ASSERT_TRUE(in.good());
  int copies = 0;
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::array<double, 7> v{};
    int n = 0;
    while (n < 7 && ls >> v[n]) ++n;
    if (n == 0) continue;
    ASSERT_EQ(n, 7) << line;
    EXPECT_GT(v[6], 0.0);
    ++copies;
  }
  EXPECT_GE(copies, 1000);
  // 1000 x the 75,408-triangle bunny: over 50 million triangles in effect.
  EXPECT_GE(copies * 75408.0, 50e6);
}

// --- validation scenes: known answers ------------------------------------------------------

std::optional<Exr> renderValidation(const std::string& name, const std::string& extra = "") {
  const fs::path scene = kSourceDir / "scenes/validation" / (name + ".toml");
  const fs::path out = scratchDir() / (name + ".exr");
  const RunResult r =
      run("render " + quote(scene.string()) + " --quiet -o " + quote(out.string()) + " " + extra);
  EXPECT_EQ(r.exitCode, 0) << r.output;
  auto e = readExr(out);
  fs::remove(out);
  return e;
}

constexpr double kPi = 3.14159265358979323846;
double deg(double d) { return d * kPi / 180.0; }

TEST(ValidationScenes, SchwarzschildShadowAtTwentyM) {
  const auto e = renderValidation("shadow_schwarzschild_r20");
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->width, 256);
  ASSERT_EQ(e->height, 256);
  const int fate = *e->channel("fate");
  int captured = 0;
  for (int j = 0; j < e->height; ++j)
    for (int i = 0; i < e->width; ++i) {
      const long f = std::lround(e->at(fate, i, j));
      EXPECT_TRUE(f == 0 || f == 1) << "pixel " << i << "," << j << " fate " << f;
      captured += f == 1;
    }
  const double r0 = 20.0, M = 1.0;
  const double alpha = std::asin(3.0 * std::sqrt(3.0) * M * std::sqrt(1.0 - 2.0 * M / r0) / r0);
  const double expected = std::tan(alpha) / std::tan(deg(20.0)) * 128.0;  // 89.44 px
  const double measured = std::sqrt(captured / kPi);
  EXPECT_NEAR(expected, 89.44, 0.01);
  EXPECT_NEAR(measured, expected, 0.5) << captured << " captured pixels";
}

TEST(ValidationScenes, WeakFieldEinsteinRing) {
  const auto e = renderValidation("einstein_ring_weak");
  ASSERT_TRUE(e.has_value());
  const int R = *e->channel("R"), fate = *e->channel("fate"), id = *e->channel("id");
  double sumW = 0, sumWr = 0, rMin = 1e9, rMax = 0;
  for (int j = 0; j < e->height; ++j)
    for (int i = 0; i < e->width; ++i) {
      if (std::lround(e->at(fate, i, j)) != 2 || std::lround(e->at(id, i, j)) != 0) continue;
      const double r = std::hypot(i + 0.5 - 128.0, j + 0.5 - 128.0);
      const double w = e->at(R, i, j);
      sumW += w;
      sumWr += w * r;
      rMin = std::min(rMin, r);
      rMax = std::max(rMax, r);
    }
  ASSERT_GT(sumW, 0.0) << "no pixel sees the source";
  const double measured = sumWr / sumW;
  const double M = 1, DL = 5000, DLS = 5000, DS = 10000;
  const double thetaE = std::sqrt(4 * M * DLS / (DL * DS));  // 0.02 rad
  const double pxPerTan = 128.0 / std::tan(deg(3.0));
  const double expected = std::tan(thetaE) * pxPerTan;  // 48.9 px
  EXPECT_GE(expected, 10.0);
  // The weak-field formula to 3%; with the next order of the deflection,
  // 4M/b + 15 pi M^2 / (4 b^2), solved for the ring (beta = 0), to 1%.
  EXPECT_NEAR(measured, expected, 0.03 * expected)
      << "ring pixels r in [" << rMin << ", " << rMax << "]";
  double theta = thetaE;
  for (int k = 0; k < 50; ++k) {
    const double b = DL * theta;
    theta = std::sqrt(DLS / DS * (4 * M / b + 15 * kPi * M * M / (4 * b * b)) * theta);
  }
  EXPECT_NEAR(measured, std::tan(theta) * pxPerTan, 0.01 * expected);
  // The ring is round: no source pixel near the centre or far out.
  EXPECT_GT(rMin, 0.85 * expected);
  EXPECT_LT(rMax, 1.15 * expected);
}

TEST(ValidationScenes, KerrShadowFlattenedOnTheLeft) {
  const auto e = renderValidation("kerr_shadow_a09");
  ASSERT_TRUE(e.has_value());
  ASSERT_EQ(e->width, 256);
  const int fate = *e->channel("fate");
  const double a = 0.9, r0 = 500.0;
  auto xi = [a](double r) { return (r * r * (3 - r) - a * a * (r + 1)) / (a * (r - 1)); };
  const double rPro = 2 * (1 + std::cos(2.0 / 3.0 * std::acos(-a)));
  const double rRetro = 2 * (1 + std::cos(2.0 / 3.0 * std::acos(a)));
  const double pxPerTan = 128.0 / std::tan(deg(1.0));
  const double leftExpected = std::tan(xi(rPro) / r0) * pxPerTan;      // 41.7 px
  const double rightExpected = std::tan(-xi(rRetro) / r0) * pxPerTan;  // 100.2 px
  for (int j : {127, 128}) {
    int left = 0, right = 0;
    for (int i = 0; i < 128; ++i) left += std::lround(e->at(fate, i, j)) == 1;
    for (int i = 128; i < 256; ++i) right += std::lround(e->at(fate, i, j)) == 1;
    EXPECT_NEAR(left, leftExpected, 1.5) << "row " << j;
    EXPECT_NEAR(right, rightExpected, 1.5) << "row " << j;
    EXPECT_LT(left, right) << "the flattened (prograde) edge must be on the image's left";
  }
}

// A 3-vector out of a JSON text: the first "key": [x, y, z] after `after`.
std::optional<std::array<double, 3>> jsonVector(const std::string& json, const std::string& key,
                                                const std::string& after = "") {
  size_t from = after.empty() ? 0 : json.find("\"" + after + "\"");
  if (from == std::string::npos) return std::nullopt;
  const std::regex re(
      "\"" + key +
      "\"\\s*:\\s*\\[\\s*([-+0-9.eE]+)\\s*,\\s*([-+0-9.eE]+)\\s*,\\s*([-+0-9.eE]+)\\s*\\]");
  std::smatch m;
  const std::string tail = json.substr(from);
  if (!std::regex_search(tail, m, re)) return std::nullopt;
  return std::array<double, 3>{std::stod(m[1]), std::stod(m[2]), std::stod(m[3])};
}

TEST(ValidationScenes, FlatSpaceHitPositions) {
  const fs::path scene = kSourceDir / "scenes/validation/flat_hits.toml";
  const int W = 65, H = 65;
  const double t = std::tan(deg(30.0));
  // Camera at the origin, forward +z, up +y, right = cross(forward, up) = -x.
  auto direction = [&](int i, int j) {
    const double u = 2.0 * (i + 0.5) / W - 1.0, v = 1.0 - 2.0 * (j + 0.5) / H;
    std::array<double, 3> d{-u * t * W / H, v * t, 1.0};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (double& x : d) x /= n;
    return d;
  };
  auto sphereHit = [](const std::array<double, 3>& d, const std::array<double, 3>& c, double rad) {
    const double b = d[0] * c[0] + d[1] * c[1] + d[2] * c[2];
    const double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] - rad * rad;
    const double s = b - std::sqrt(b * b - cc);
    return std::array<double, 3>{s * d[0], s * d[1], s * d[2]};
  };
  struct Case {
    int i, j;
    std::array<double, 3> expected;
  };
  const auto dPlane = direction(32, 64);
  const double sPlane = -3.0 / dPlane[1];
  const std::vector<Case> cases = {
      {32, 32, {0, 0, 8}},
      {32, 64, {sPlane * dPlane[0], -3.0, sPlane * dPlane[2]}},
      {18, 27, sphereHit(direction(18, 27), {3, 1, 12}, 1.0)},
  };
  EXPECT_NEAR(cases[1].expected[2], 5.27735, 1e-4);
  for (const auto& c : cases) {
    const RunResult r = run("trace " + quote(scene.string()) + " --pixel " + std::to_string(c.i) +
                            "," + std::to_string(c.j) + " --json");
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const auto p = jsonVector(r.output, "point", "hit");
    ASSERT_TRUE(p.has_value()) << "no hit.point for pixel " << c.i << "," << c.j << ":\n"
                               << r.output;
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR((*p)[k], c.expected[k], 1e-6)
          << "pixel " << c.i << "," << c.j << " component " << k;
  }
}

}  // namespace
