// bendray sweep: render one scene over a grid of settings, time each configuration,
// compare it with a converged reference, and chart speed against accuracy
// (docs/analysis.md describes the sweep file and the outputs).
#pragma once

#include "analysis/compare.h"

#include <filesystem>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace bendray {

struct SweepSetting {
  std::string key;      // "integrator.method", "render.width", "backend", ...
  std::string value;    // as a TOML literal for --set ("\"rk4\"", "0.05")
  std::string display;  // for the table ("rk4", "0.05")
};

struct SweepConfig {
  std::vector<SweepSetting> settings;
  std::string backend = "cpu";
  std::string get(const std::string& key) const;  // display value, "" when not set
};

struct SweepSpec {
  std::filesystem::path file;
  std::filesystem::path scene;              // resolved against the sweep file's folder
  int runs = 3;                             // renders per configuration (median time)
  int threads = 0;                          // 0: all cores
  std::vector<std::string> sceneOverrides;  // `set = [...]`: applied to every render
  std::vector<SweepSetting> reference;      // [reference]
  std::vector<std::string> keys;            // grid keys in first-seen order (table columns)
  std::vector<SweepConfig> configs;         // the union of each [[grid]] table's product
};

// Reads and checks a sweep file (InputError naming the file, line and key). Every
// configuration's scene is loaded once so that a bad override fails before any render.
SweepSpec loadSweep(const std::filesystem::path& file);

struct SweepRow {
  SweepConfig config;
  bool rendered = false;  // false: skipped (backend not available)
  std::string note;
  std::string method;  // "dopri5", "rk4", ..., "vulkan adaptive rk4 fp32", "vulkan uniform fp64"
  // Seconds of CpuRenderer::render or VulkanRenderer::render (no scene or device setup).
  double timeMedian = 0, timeMin = 0;
  // Vulkan: GPU milliseconds from timestamps (NaN for cpu rows), and the device.
  double gpuMsMedian = std::numeric_limits<double>::quiet_NaN();
  double gpuMsMin = std::numeric_limits<double>::quiet_NaN();
  std::string device;
  std::int64_t steps = 0, segmentQueries = 0;
  // Vulkan: pixels the device cut short (VulkanStats::loopCapPixels); such a row's errors
  // are not the method's, so fitOrders leaves it out.
  std::int64_t loopCapPixels = 0;
  // The worst pixel's steps (the steps AOV, all samples) and the camera's pixel angle
  // (radians; errors in px times it are angles): what the fixed-step fits of
  // tools/fit_fixed_step.py need.
  double stepsMax = 0, pixelAngle = 0;
  CompareResult metrics;
  std::string testPng, diffPng, stepsPng, referencePng;  // relative to the sweep folder
};

// Error against a knob, fitted as error ~ knob^order by least squares in log-log over
// the rows of one series (every other setting equal).
struct OrderFit {
  std::string key;     // integrator.step, integrator.tolerance or vulkan.uniform_step
  std::string series;  // the other settings, "integrator.method=rk4"
  int points = 0;
  double order = 0;
};

struct SweepOptions {
  bool quiet = false;
  bool charts = true;  // run tools/plot_sweep.py and write report.html
  // A piece (`sweep --rows a:b`, docs/scale.md): configurations rowFirst..rowLast only
  // (both included; rowLast -1: not a piece). The piece writes its rows' images and
  // sweep-piece-A-B.json; `bendray merge` writes the table and charts of all pieces.
  int rowFirst = 0, rowLast = -1;
  bool skipComplete = false;  // a piece whose file is complete (same hash, build) is kept
};

struct SweepOutcome {
  std::vector<SweepRow> rows;
  std::vector<OrderFit> orders;
  std::filesystem::path resultsCsv;
};

SweepOutcome runSweep(const SweepSpec& spec, const std::filesystem::path& dir,
                      const SweepOptions& options);

// The hash of what a sweep renders: the sweep file, its scene and the files the scene
// reads (analysis/pieces.h), as 16 hex digits.
std::string sweepHash(const SweepSpec& spec);

// The piece file of rows first..last in `dir`.
std::filesystem::path sweepPieceFile(const std::filesystem::path& dir, int first, int last);
// Whether that file holds rows first..last of this sweep and build.
bool sweepPieceComplete(const SweepSpec& spec, const std::filesystem::path& file, int first,
                        int last);

// Joins the pieces (sweep-piece-*.json files, or folders holding them) into `dir`:
// results.csv, summary.json, charts and report.html as one `bendray sweep` writes them,
// with every piece's images copied in. Throws InputError, before writing anything,
// naming the configurations no piece holds (`missingNote(config)` may add where its
// task went) and any piece of another sweep or build.
SweepOutcome mergeSweepPieces(const std::vector<std::filesystem::path>& pieces,
                              const std::filesystem::path& dir, const SweepOptions& options,
                              const std::function<std::string(int config)>& missingNote = {});

// The metric the order fits and the charts use: mean escape-direction error, pixels.
inline constexpr const char* kSweepErrorColumn = "escape_px_mean";

std::vector<OrderFit> fitOrders(const std::vector<SweepRow>& rows,
                                const std::vector<std::string>& keys);

}  // namespace bendray
