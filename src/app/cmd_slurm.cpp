// bendray slurm render SCENE --tiles N -o OUT.exr|.png [render options]
// bendray slurm render SCENE --path FILE [--frames a:b] -o DIR|PATTERN [--per-task K]
// bendray slurm sweep SWEEP.toml -o DIR [--per-task K]
//   [--job-dir DIR] [--cpus-per-task C] [--gres G] [--partition P] [--time T]
//   [--sbatch ARG ...] [--dry-run]
// Writes a job folder (job.json, array.sh, merge.sh, logs/) and submits the pieces that
// are not complete yet as one `sbatch --array` job and `bendray merge` as a job that runs
// after it succeeds (--dependency=afterok). Running the same command again submits what
// failed or never ran (docs/scale.md).
#include "analysis/pieces.h"
#include "analysis/sweep.h"
#include "analysis/text_files.h"
#include "app/camera_path_file.h"
#include "app/commands.h"
#include "app/slurm_job.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "loader/scene_loader.h"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <optional>

namespace bendray {

namespace {

namespace fs = std::filesystem;

struct SlurmArgs {
  std::string what, input, output, jobDir;
  int tiles = 0, perTask = 1, width = 0, height = 0;
  std::vector<std::string> sets;
  std::string backend, path, frames;
  int cpusPerTask = 0;
  std::string gres, partition, time;
  std::vector<std::string> sbatch;
  bool dryRun = false;
} args;

std::string shellQuote(const std::string& s) {
  if (!s.empty() &&
      s.find_first_not_of(
          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_-./=:,+@%") ==
          std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

std::string commandLine(const std::vector<std::string>& argv) {
  std::string out;
  for (const std::string& a : argv) {
    if (!out.empty()) out += ' ';
    out += shellQuote(a);
  }
  return out;
}

// Runs argv (searched on PATH) and returns its exit status and standard output; stderr
// is passed through.
int runCapture(const std::vector<std::string>& argv, std::string& output) {
  int fds[2];
  if (pipe(fds) != 0) throw RuntimeError("cannot create a pipe");
  const pid_t pid = fork();
  if (pid < 0) throw RuntimeError("cannot fork");
  if (pid == 0) {
    dup2(fds[1], 1);
    close(fds[0]);
    close(fds[1]);
    std::vector<char*> cargs;
    for (const std::string& a : argv) cargs.push_back(const_cast<char*>(a.c_str()));
    cargs.push_back(nullptr);
    execvp(cargs[0], cargs.data());
    _exit(127);
  }
  close(fds[1]);
  char buf[4096];
  ssize_t n = 0;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) output.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

// "0-3", "2,5-7": Slurm's --array list of the task ids.
std::string arrayList(const std::vector<int>& ids) {
  std::string out;
  for (std::size_t k = 0; k < ids.size();) {
    std::size_t e = k;
    while (e + 1 < ids.size() && ids[e + 1] == ids[e] + 1) ++e;
    if (!out.empty()) out += ',';
    out += e == k ? std::to_string(ids[k]) : fmt::format("{}-{}", ids[k], ids[e]);
    k = e + 1;
  }
  return out;
}

fs::path absolute(const fs::path& p) { return fs::absolute(p).lexically_normal(); }

fs::path selfExecutable() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  if (error) throw RuntimeError("cannot find the bendray executable (/proc/self/exe)");
  return exe;
}

std::string sbatchHeader(const SlurmJob& job, const std::string& name, const std::string& log,
                         bool resources) {
  std::string h = "#!/bin/bash\n";
  h += fmt::format(
      "# Written by bendray slurm for {}; run the same bendray slurm command again to\n"
      "# submit the pieces that failed or never ran (docs/scale.md).\n",
      job.output.string());
  h += fmt::format("#SBATCH --job-name={}\n", name);
  h += fmt::format("#SBATCH --output={}\n", (job.logDir() / log).string());
  if (resources) {
    if (args.cpusPerTask > 0) h += fmt::format("#SBATCH --cpus-per-task={}\n", args.cpusPerTask);
    if (!args.gres.empty()) h += fmt::format("#SBATCH --gres={}\n", args.gres);
  }
  if (!args.partition.empty()) h += fmt::format("#SBATCH --partition={}\n", args.partition);
  if (!args.time.empty()) h += fmt::format("#SBATCH --time={}\n", args.time);
  return h + "set -euo pipefail\n";
}

bool taskComplete(const SlurmJob& job, const SlurmTask& t, const std::optional<SweepSpec>& spec) {
  if (job.kind == "tiles")
    return pieceComplete(t.pieces.front(), job.hash,
                         fmt::format("{}/{}", t.first, job.tasks.size()));
  if (job.kind == "sweep") return sweepPieceComplete(*spec, t.pieces.front(), t.first, t.last);
  for (int f = t.first; f <= t.last; ++f) {
    const fs::path& file = t.pieces.at(static_cast<std::size_t>(f - t.first));
    std::string ext = file.extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    std::error_code error;
    if (ext == ".exr" ? !pieceComplete(file, job.hash, "", std::to_string(f))
                      : !fs::is_regular_file(file, error))
      return false;
  }
  return true;
}

// Tasks of `arrayJob` still pending or running (squeue); empty when squeue knows none.
std::vector<int> queuedTasks(const std::string& arrayJob) {
  std::string out;
  if (runCapture({"squeue", "-h", "-r", "-j", arrayJob, "-o", "%K"}, out) != 0) return {};
  std::vector<int> ids;
  std::size_t start = 0;
  while (start < out.size()) {
    const std::size_t end = std::min(out.find('\n', start), out.size());
    const std::string line = trimmed(out.substr(start, end - start));
    if (!line.empty() && line.find_first_not_of("0123456789") == std::string::npos)
      ids.push_back(std::stoi(line));
    start = end + 1;
  }
  return ids;
}

std::string submit(const std::vector<std::string>& argv) {
  std::string out;
  const int status = runCapture(argv, out);
  if (status != 0)
    throw RuntimeError(
        fmt::format("{} failed (exit status {}){}", commandLine(argv), status,
                    status == 127 ? ": sbatch not found (is Slurm's client installed?)" : ""));
  const std::string id = trimmed(out.substr(0, out.find(';')));
  if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw RuntimeError(
        fmt::format("{} printed '{}', not a job id", commandLine(argv), trimmed(out)));
  return id;
}

int run() {
  SlurmJob job;
  job.version = BENDRAY_VERSION;
  const fs::path exe = selfExecutable();
  std::string backend = args.backend;
  if (backend.empty()) backend = args.gres.find("gpu") != std::string::npos ? "vulkan" : "cpu";
  std::vector<std::string> pieceCommand;  // the task's command, before its per-task options
  std::string perTaskScript;              // bash that sets the task's options from $task
  std::optional<SweepSpec> spec;
  const int perTask = std::max(1, args.perTask);
  if (args.output.empty())
    throw InputError("", 0, "-o",
                     "an output is needed (an image, a frame folder or pattern, a sweep folder)");

  if (args.what == "render") {
    std::vector<std::string> overrides = args.sets;
    if (args.width > 0) overrides.push_back(fmt::format("render.width={}", args.width));
    if (args.height > 0) overrides.push_back(fmt::format("render.height={}", args.height));
    const fs::path scenePath = absolute(args.input);
    const Scene scene = loadScene(scenePath, overrides);
    pieceCommand = {exe.string(), "render", scenePath.string()};
    for (const std::string& s : args.sets) pieceCommand.insert(pieceCommand.end(), {"--set", s});
    if (args.width > 0)
      pieceCommand.insert(pieceCommand.end(), {"--width", std::to_string(args.width)});
    if (args.height > 0)
      pieceCommand.insert(pieceCommand.end(), {"--height", std::to_string(args.height)});
    pieceCommand.insert(pieceCommand.end(), {"--backend", backend});
    if (!args.path.empty()) {
      if (args.tiles > 0)
        throw InputError("", 0, "--tiles",
                         "--tiles splits one frame; with --path the frames are the pieces");
      job.kind = "frames";
      const fs::path pathFile = absolute(args.path);
      const CameraPath path = loadCameraPath(pathFile, scene.camera);
      const int count = path.frameCount();
      const IndexRange range = args.frames.empty()
                                   ? IndexRange{0, count - 1}
                                   : parseIndexRange(args.frames, count - 1, "--frames");
      const std::string pattern = absolute(framePattern(args.output)).string();
      const std::string ext = frameFile(pattern, 0).extension().string();
      if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
        throw InputError(
            "", 0, "-o",
            fmt::format("unsupported frame files '{}': expected .exr, .png or .jpg", pattern));
      job.output = pattern;
      job.hash = sceneHash(scene, overrides, path.text);
      for (int first = range.first, k = 0; first <= range.last; first += perTask, ++k) {
        SlurmTask t;
        t.index = k;
        t.first = first;
        t.last = std::min(range.last, first + perTask - 1);
        t.what = t.first == t.last ? fmt::format("frame {}", t.first)
                                   : fmt::format("frames {}..{}", t.first, t.last);
        for (int f = t.first; f <= t.last; ++f) t.pieces.push_back(frameFile(pattern, f));
        job.tasks.push_back(t);
      }
      job.dir = args.jobDir.empty() ? frameFile(pattern, 0).parent_path() / "slurm"
                                    : absolute(args.jobDir);
      pieceCommand.insert(pieceCommand.end(), {"--path", pathFile.string(), "-o", pattern});
      perTaskScript = fmt::format(
          "first=$(({} + task * {}))\nlast=$((first + {}))\nif [ \"$last\" -gt {} ]; then last={}; fi\n",
          range.first, perTask, perTask - 1, range.last, range.last);
      perTaskScript += commandLine(pieceCommand) + " --frames \"$first:$last\"";
    } else {
      if (args.tiles < 1)
        throw InputError("", 0, "--tiles",
                         "expected --tiles N (row bands of the frame) or --path FILE");
      if (args.tiles > scene.render.height)
        throw InputError("", 0, "--tiles",
                         fmt::format("{} tiles of a frame {} rows high: at most one a row",
                                     args.tiles, scene.render.height));
      if (backend != "cpu")
        throw InputError(
            "", 0, "--backend",
            "tiles are rendered by the CPU backend; split an animation by frames for GPUs");
      job.kind = "tiles";
      job.output = absolute(args.output);
      const std::string ext = job.output.extension().string();
      if (ext != ".exr" && ext != ".png" && ext != ".jpg" && ext != ".jpeg")
        throw InputError("", 0, "-o",
                         fmt::format("unsupported output '{}': expected .exr, .png or .jpg",
                                     job.output.string()));
      job.hash = sceneHash(scene, overrides);
      job.dir = args.jobDir.empty()
                    ? job.output.parent_path() / (job.output.stem().string() + ".slurm")
                    : absolute(args.jobDir);
      for (int k = 0; k < args.tiles; ++k) {
        SlurmTask t;
        t.index = t.first = t.last = k;
        t.what = fmt::format("tile {}/{}", k, args.tiles);
        t.pieces.push_back(job.dir / "pieces" / fmt::format("tile-{}-of-{}.exr", k, args.tiles));
        job.tasks.push_back(t);
      }
      perTaskScript =
          commandLine(pieceCommand) +
          fmt::format(" --tile \"$task/{}\" -o {}", args.tiles,
                      shellQuote((job.dir / "pieces").string() + "/tile-") + "\"$task\"" +
                          shellQuote(fmt::format("-of-{}.exr", args.tiles)));
    }
  } else {
    if (args.tiles > 0 || !args.path.empty() || !args.sets.empty())
      throw InputError("", 0, "",
                       "--tiles, --path and --set are for render; a sweep's pieces are its rows");
    job.kind = "sweep";
    const fs::path sweepFile = absolute(args.input);
    spec = loadSweep(sweepFile);
    job.output = absolute(args.output);
    job.hash = sweepHash(*spec);
    job.dir = args.jobDir.empty() ? job.output / "slurm" : absolute(args.jobDir);
    const int last = static_cast<int>(spec->configs.size()) - 1;
    for (int first = 0, k = 0; first <= last; first += perTask, ++k) {
      SlurmTask t;
      t.index = k;
      t.first = first;
      t.last = std::min(last, first + perTask - 1);
      t.what = t.first == t.last ? fmt::format("configuration {}", t.first)
                                 : fmt::format("configurations {}..{}", t.first, t.last);
      t.pieces.push_back(sweepPieceFile(job.output, t.first, t.last));
      job.tasks.push_back(t);
    }
    pieceCommand = {exe.string(), "sweep", sweepFile.string(), "-o", job.output.string()};
    perTaskScript = fmt::format(
        "first=$((task * {}))\nlast=$((first + {}))\nif [ \"$last\" -gt {} ]; then last={}; fi\n",
        perTask, perTask - 1, last, last);
    perTaskScript += commandLine(pieceCommand) + " --rows \"$first:$last\" --no-charts";
  }

  // The job folder, keeping the submissions of an earlier run of this command.
  std::error_code error;
  fs::create_directories(job.logDir(), error);
  if (!error && job.kind == "tiles") fs::create_directories(job.dir / "pieces", error);
  if (!error && job.kind == "frames")
    fs::create_directories(frameFile(job.output.string(), 0).parent_path(), error);
  if (error)
    throw RuntimeError(fmt::format("cannot create '{}': {}", job.dir.string(), error.message()));
  if (fs::exists(job.manifest())) {
    const SlurmJob before = readSlurmJob(job.manifest());
    if (before.kind == job.kind && before.output == job.output &&
        before.tasks.size() == job.tasks.size())
      job.submissions = before.submissions;
  }

  const std::string array =
      sbatchHeader(job, fmt::format("bendray-{}", job.kind), "%A_%a.log", true) +
      "task=\"${SLURM_ARRAY_TASK_ID:?this script runs as a Slurm array task}\"\n"
      "threads=\"${SLURM_CPUS_PER_TASK:-0}\"\n" +
      perTaskScript + " --threads \"$threads\" --quiet --skip-complete\n";
  const std::string merge =
      sbatchHeader(job, "bendray-merge", "merge-%j.log", false) +
      commandLine({exe.string(), "merge", "--manifest", job.manifest().string()}) + "\n";
  writeFileAtomic(job.dir / "array.sh", array);
  writeFileAtomic(job.dir / "merge.sh", merge);

  std::vector<int> todo;
  for (const SlurmTask& t : job.tasks)
    if (!taskComplete(job, t, spec)) todo.push_back(t.index);
  if (!args.dryRun && !job.submissions.empty() && !job.submissions.back().arrayJob.empty()) {
    const std::vector<int> queued = queuedTasks(job.submissions.back().arrayJob);
    if (!queued.empty())
      throw RuntimeError(fmt::format(
          "array job {} still has task{} {} pending or running: wait for it (squeue -j {}) or "
          "cancel it (scancel {}), then run this command again",
          job.submissions.back().arrayJob, queued.size() == 1 ? "" : "s", arrayList(queued),
          job.submissions.back().arrayJob, job.submissions.back().arrayJob));
  }

  SlurmSubmission submission;
  submission.tasks = todo;
  std::vector<std::string> arrayArgv = {"sbatch", "--parsable", "--array=" + arrayList(todo)};
  arrayArgv.insert(arrayArgv.end(), args.sbatch.begin(), args.sbatch.end());
  arrayArgv.push_back((job.dir / "array.sh").string());
  std::vector<std::string> mergeArgv = {"sbatch", "--parsable"};
  if (!todo.empty())
    mergeArgv.insert(mergeArgv.end(), {"--dependency=afterok:JOB", "--kill-on-invalid-dep=yes"});
  mergeArgv.insert(mergeArgv.end(), args.sbatch.begin(), args.sbatch.end());
  mergeArgv.push_back((job.dir / "merge.sh").string());

  std::fprintf(stderr, "%zu task%s: %zu complete, %zu to run\n", job.tasks.size(),
               job.tasks.size() == 1 ? "" : "s", job.tasks.size() - todo.size(), todo.size());
  if (args.dryRun) {
    if (!todo.empty()) std::printf("%s\n", commandLine(arrayArgv).c_str());
    std::printf("%s\n", commandLine(mergeArgv).c_str());
    writeFileAtomic(job.manifest(), toJson(job).dump(1) + "\n");
    return kExitSuccess;
  }
  if (!todo.empty()) {
    submission.arrayJob = submit(arrayArgv);
    std::replace(mergeArgv.begin(), mergeArgv.end(), std::string("--dependency=afterok:JOB"),
                 "--dependency=afterok:" + submission.arrayJob);
    std::string whats;
    for (int t : todo) {
      if (!whats.empty()) whats += ", ";
      whats += job.tasks[static_cast<std::size_t>(t)].what;
    }
    std::printf("array job %s: tasks %s (%s)\n", submission.arrayJob.c_str(),
                arrayList(todo).c_str(), whats.c_str());
  }
  // The manifest names the array job before the merge can run.
  job.submissions.push_back(submission);
  writeFileAtomic(job.manifest(), toJson(job).dump(1) + "\n");
  job.submissions.back().mergeJob = submit(mergeArgv);
  writeFileAtomic(job.manifest(), toJson(job).dump(1) + "\n");
  std::printf("merge job %s%s: %s\n", job.submissions.back().mergeJob.c_str(),
              todo.empty()
                  ? ""
                  : fmt::format(" (after array job {} succeeds)", submission.arrayJob).c_str(),
              job.output.string().c_str());
  std::printf("job folder %s\n", job.dir.string().c_str());
  return kExitSuccess;
}

}  // namespace

CommandSpec registerSlurm(CLI::App& app) {
  CLI::App* sub = app.add_subcommand(
      "slurm",
      "Submit a render's tiles, an animation's frames or a sweep's rows as a Slurm job array and merge them");
  sub->add_option("what", args.what, "render or sweep")
      ->required()
      ->check(CLI::IsMember({"render", "sweep"}));
  sub->add_option("input", args.input, "Scene file (render) or sweep file (sweep)")->required();
  sub->add_option(
      "-o,--output", args.output,
      "render: the merged image, or with --path a frame folder or %04d pattern; sweep: the output folder");
  sub->add_option("--tiles", args.tiles, "render: row bands of the frame, one array task each")
      ->check(CLI::PositiveNumber);
  sub->add_option("--path", args.path, "render: a camera path; its frames are the pieces");
  sub->add_option("--frames", args.frames,
                  "render --path: frames a:b only (both included, from 0)");
  sub->add_option("--per-task", args.perTask,
                  "Frames or sweep configurations per array task (default 1)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--backend", args.backend,
                  "cpu or vulkan (default: vulkan when --gres names a GPU)")
      ->check(CLI::IsMember({"cpu", "vulkan"}));
  sub->add_option("--width", args.width, "render: override render.width")
      ->check(CLI::PositiveNumber);
  sub->add_option("--height", args.height, "render: override render.height")
      ->check(CLI::PositiveNumber);
  sub->add_option("--set", args.sets,
                  "render: override a scene key, section.key=value (repeatable)");
  sub->add_option("--job-dir", args.jobDir, "Job folder (default: beside the output)");
  sub->add_option("--cpus-per-task", args.cpusPerTask,
                  "sbatch --cpus-per-task (the tasks' threads)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--gres", args.gres, "sbatch --gres for the array tasks, e.g. gpu:1");
  sub->add_option("--partition", args.partition, "sbatch --partition");
  sub->add_option("--time", args.time, "sbatch --time");
  sub->add_option("--sbatch", args.sbatch,
                  "Another sbatch option for both jobs (repeatable), e.g. --sbatch=--account=X");
  sub->add_flag("--dry-run", args.dryRun,
                "Write the job folder and print the sbatch commands without submitting");
  return {sub, &run};
}

}  // namespace bendray
