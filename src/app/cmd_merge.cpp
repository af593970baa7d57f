// bendray merge -o OUT PIECE... [--manifest JOB.json] [--no-charts] [--quiet]
// Tiles (`render --tile I/N`, .exr) into the frame one process renders (.exr or .png),
// sweep pieces (`sweep --rows a:b`) into the sweep's table and charts; with the job file
// of `bendray slurm`, the pieces and output come from it, frames of an animation are
// checked, and a missing piece is named with its Slurm task (docs/scale.md).
#include "analysis/pieces.h"
#include "analysis/sweep.h"
#include "app/commands.h"
#include "app/slurm_job.h"
#include "core/error.h"
#include "image/image_io.h"

#include <fmt/format.h>

#include <cstdio>
#include <optional>

namespace bendray {

namespace {

namespace fs = std::filesystem;

struct MergeArgs {
  std::string output, manifest;
  std::vector<std::string> pieces;
  bool noCharts = false, quiet = false;
} args;

bool isSweepPiece(const fs::path& p) {
  std::error_code error;
  return fs::is_directory(p, error) || p.extension() == ".json";
}

std::string lowercaseExtension(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

// Frames of an animation job: every one complete, or a message naming the missing ones.
int checkFrames(const SlurmJob& job) {
  std::vector<std::string> missing;
  int complete = 0;
  for (const SlurmTask& t : job.tasks)
    for (int f = t.first; f <= t.last; ++f) {
      const fs::path file = t.pieces.at(static_cast<std::size_t>(f - t.first));
      std::error_code error;
      const bool done = lowercaseExtension(file) == ".exr"
                            ? pieceComplete(file, job.hash, "", std::to_string(f))
                            : fs::is_regular_file(file, error);
      if (done) ++complete;
      else
        missing.push_back(fmt::format("frame {} {} ({})", f, file.string(), job.taskNote(t.index)));
    }
  if (!missing.empty())
    throw InputError("", 0, "",
                     fmt::format("{} of {} frames missing: {}", missing.size(),
                                 complete + missing.size(), fmt::join(missing, "; ")));
  if (!args.quiet) std::fprintf(stderr, "%d frames complete\n", complete);
  std::printf("%s\n", job.output.string().c_str());
  return kExitSuccess;
}

int run() {
  std::optional<SlurmJob> job;
  std::vector<fs::path> pieces(args.pieces.begin(), args.pieces.end());
  fs::path output = args.output;
  std::string kind;
  if (!args.manifest.empty()) {
    job = readSlurmJob(args.manifest);
    kind = job->kind;
    if (job->version != BENDRAY_VERSION)
      throw InputError(
          args.manifest, 0, "version",
          fmt::format(
              "the job was written by bendray {}, this is {}: run the same bendray slurm command "
              "with this build",
              job->version, BENDRAY_VERSION));
    if (pieces.empty())
      for (const SlurmTask& t : job->tasks)
        pieces.insert(pieces.end(), t.pieces.begin(), t.pieces.end());
    if (output.empty()) output = job->output;
  } else {
    if (pieces.empty()) throw InputError("", 0, "PIECE", "no pieces given (or --manifest)");
    kind = isSweepPiece(pieces.front()) ? "sweep" : "tiles";
  }
  if (kind == "frames") return checkFrames(*job);
  if (output.empty()) throw InputError("", 0, "-o", "no output given");
  const auto note = [&](int item) -> std::string {
    if (!job) return "";
    const SlurmTask* t = job->taskOf(item);
    return t ? job->taskNote(t->index) : "";
  };
  if (kind == "sweep") {
    SweepOptions options;
    options.quiet = args.quiet;
    options.charts = !args.noCharts;
    const SweepOutcome outcome = mergeSweepPieces(pieces, output, options, note);
    std::printf("%s\n", outcome.resultsCsv.string().c_str());
    return kExitSuccess;
  }
  const std::string ext = lowercaseExtension(output);
  if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw InputError(
        "", 0, "-o",
        fmt::format("unsupported output '{}': expected .exr, .png or .jpg", output.string()));
  for (const fs::path& p : pieces)
    if (isSweepPiece(p))
      throw InputError(p.string(), 0, "", "a sweep piece among tiles: merge one kind at a time");
  const Film frame = mergeTiles(pieces, note);
  writeFilm(frame, output, recordedToneMap(frame.metadata));
  if (!args.quiet)
    std::fprintf(stderr, "%s: %dx%d from %zu tiles\n", output.string().c_str(), frame.width(),
                 frame.height(), pieces.size());
  std::printf("%s\n", output.string().c_str());
  return kExitSuccess;
}

}  // namespace

CommandSpec registerMerge(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "merge",
      "Join the pieces of a render (tiles) or a sweep (rows) into what one process writes");
  sub->add_option(
      "pieces", args.pieces,
      "Tiles (.exr from render --tile), or sweep pieces (folders or sweep-piece-*.json)");
  sub->add_option("-o,--output", args.output, "The frame (.exr, .png, .jpg) or the sweep folder");
  sub->add_option("--manifest", args.manifest,
                  "job.json of bendray slurm: its pieces, output and tasks");
  sub->add_flag("--no-charts", args.noCharts, "Sweeps: skip the charts and report.html");
  sub->add_flag("-q,--quiet", args.quiet, "No summary line");
  return {sub, &run};
}

}  // namespace bendray
