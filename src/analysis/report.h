// bendray report DIR: one self-contained HTML page (images embedded as base64 data
// URIs) for a sweep folder (results.csv, summary.json, images/, charts/) or a profile
// folder (profile.json, render.png, steps_heatmap.png, charts/).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace bendray {

// RFC 4180 CSV: rows of fields (quoted fields may hold commas, quotes and newlines).
std::vector<std::vector<std::string>> parseCsv(const std::string& text);

// Writes DIR/report.html and returns its path. InputError when DIR holds neither a
// sweep nor a profile.
std::filesystem::path writeReport(const std::filesystem::path& dir);

}  // namespace bendray
