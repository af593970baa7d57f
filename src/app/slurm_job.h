// The job folder `bendray slurm` writes (docs/scale.md): job.json (what the pieces are,
// which array task renders which, and every submission), the array and merge scripts,
// and the tasks' logs. `bendray merge --manifest job.json` reads it to name the task of a
// missing piece and what its log says.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace bendray {

struct SlurmTask {
  int index = 0;                              // the array task id
  std::string what;                           // "tile 2/4", "frames 3..5", "configurations 0..1"
  int first = 0, last = 0;                    // tile index, frames or sweep rows (both included)
  std::vector<std::filesystem::path> pieces;  // the files it writes
};

struct SlurmSubmission {
  std::string arrayJob;    // "" when every task was complete and only the merge was submitted
  std::vector<int> tasks;  // array task ids submitted
  std::string mergeJob;
};

struct SlurmJob {
  std::string kind;              // "tiles", "frames" or "sweep"
  std::filesystem::path dir;     // the job folder
  std::filesystem::path output;  // merged image, frame pattern, or sweep folder
  std::string hash;              // of the scene (and path) or sweep
  std::string version;
  std::vector<SlurmTask> tasks;
  std::vector<SlurmSubmission> submissions;

  std::filesystem::path manifest() const { return dir / "job.json"; }
  std::filesystem::path logDir() const { return dir / "logs"; }
  // Where task `index` went: "Slurm task 12_2 failed; its log ...: 'last line'", or that
  // it left no log (cancelled or never started), or that it was never submitted.
  std::string taskNote(int index) const;
  // The task that renders tile/frame/configuration `item`.
  const SlurmTask* taskOf(int item) const;
};

nlohmann::json toJson(const SlurmJob& job);
// Reads job.json; InputError naming the file and key when it is not one.
SlurmJob readSlurmJob(const std::filesystem::path& manifest);

}  // namespace bendray
