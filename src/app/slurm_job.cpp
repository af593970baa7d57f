#include "app/slurm_job.h"

#include "analysis/text_files.h"
#include "core/error.h"

#include <fmt/format.h>

namespace bendray {

namespace fs = std::filesystem;

namespace {

// The last non-empty line of a log, shortened.
std::string lastLine(const std::string& text) {
  std::size_t end = text.size();
  while (end > 0 && (text[end - 1] == '\n' || text[end - 1] == '\r' || text[end - 1] == ' ')) --end;
  const std::size_t begin = text.rfind('\n', end == 0 ? 0 : end - 1);
  std::string line = text.substr(begin == std::string::npos ? 0 : begin + 1,
                                 end - (begin == std::string::npos ? 0 : begin + 1));
  if (line.size() > 240) line = line.substr(0, 237) + "...";
  return line;
}

}  // namespace

const SlurmTask* SlurmJob::taskOf(int item) const {
  for (const SlurmTask& t : tasks)
    if (item >= t.first && item <= t.last) return &t;
  return nullptr;
}

std::string SlurmJob::taskNote(int index) const {
  const SlurmSubmission* last = nullptr;
  for (const SlurmSubmission& s : submissions)
    for (int t : s.tasks)
      if (t == index && !s.arrayJob.empty()) last = &s;
  if (!last) return fmt::format("Slurm task {} was never submitted", index);
  const std::string id = fmt::format("{}_{}", last->arrayJob, index);
  const fs::path log = logDir() / (id + ".log");
  std::error_code error;
  if (!fs::is_regular_file(log, error))
    return fmt::format("Slurm task {} left no log {}: cancelled before it started, or still queued",
                       id, log.string());
  const std::string tail = lastLine(readWholeFile(log));
  return fmt::format("Slurm task {} did not finish it; its log {} ends: '{}'", id, log.string(),
                     tail);
}

nlohmann::json toJson(const SlurmJob& job) {
  nlohmann::json tasks = nlohmann::json::array();
  for (const SlurmTask& t : job.tasks) {
    std::vector<std::string> pieces;
    for (const fs::path& p : t.pieces) pieces.push_back(p.string());
    tasks.push_back({{"index", t.index},
                     {"what", t.what},
                     {"first", t.first},
                     {"last", t.last},
                     {"pieces", pieces}});
  }
  nlohmann::json submissions = nlohmann::json::array();
  for (const SlurmSubmission& s : job.submissions)
    submissions.push_back(
        {{"array_job", s.arrayJob}, {"tasks", s.tasks}, {"merge_job", s.mergeJob}});
  return {{"kind", job.kind},          {"dir", job.dir.string()}, {"output", job.output.string()},
          {"hash", job.hash},          {"version", job.version},  {"tasks", tasks},
          {"submissions", submissions}};
}

SlurmJob readSlurmJob(const fs::path& manifest) {
  const std::string text = readWholeFile(manifest);
  SlurmJob job;
  std::string key;
  try {
    const nlohmann::json j = nlohmann::json::parse(text);
    key = "kind";
    job.kind = j.at("kind").get<std::string>();
    if (job.kind != "tiles" && job.kind != "frames" && job.kind != "sweep")
      throw InputError(manifest.string(), 0, "kind",
                       fmt::format("expected tiles, frames or sweep, found '{}'", job.kind));
    key = "dir";
    job.dir = j.at("dir").get<std::string>();
    key = "output";
    job.output = j.at("output").get<std::string>();
    key = "hash";
    job.hash = j.at("hash").get<std::string>();
    key = "version";
    job.version = j.at("version").get<std::string>();
    key = "tasks";
    for (const auto& t : j.at("tasks")) {
      SlurmTask task;
      task.index = t.at("index").get<int>();
      task.what = t.at("what").get<std::string>();
      task.first = t.at("first").get<int>();
      task.last = t.at("last").get<int>();
      for (const auto& p : t.at("pieces")) task.pieces.emplace_back(p.get<std::string>());
      job.tasks.push_back(std::move(task));
    }
    key = "submissions";
    for (const auto& s : j.at("submissions")) {
      SlurmSubmission sub;
      sub.arrayJob = s.at("array_job").get<std::string>();
      sub.tasks = s.at("tasks").get<std::vector<int>>();
      sub.mergeJob = s.at("merge_job").get<std::string>();
      job.submissions.push_back(std::move(sub));
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(manifest.string(), 0, key,
                     fmt::format("not a bendray slurm job file: {}", e.what()));
  }
  return job;
}

}  // namespace bendray
