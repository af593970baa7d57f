// The repository's documents hold together: no file names a specification that lives
// outside the repository, every link between the Markdown files of docs/ (and README.md)
// reaches an existing file and heading, and every `docs/<name>.md "<Section>"` reference in
// code, scenes, tools and docs names an existing file and section.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

// --- Markdown: headings and their anchors ----------------------------------------------

// Length of the UTF-8 sequence that starts with `lead` (1 for a stray continuation byte).
std::size_t utf8Length(unsigned char lead) {
  if (lead >= 0xF0) return 4;
  if (lead >= 0xE0) return 3;
  if (lead >= 0xC0) return 2;
  return 1;
}

char32_t decodeUtf8(const std::string& s, std::size_t i, std::size_t n) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  if (n == 2) return (char32_t(byte(0) & 0x1F) << 6) | (byte(1) & 0x3F);
  if (n == 3)
    return (char32_t(byte(0) & 0x0F) << 12) | (char32_t(byte(1) & 0x3F) << 6) | (byte(2) & 0x3F);
  return (char32_t(byte(0) & 0x07) << 18) | (char32_t(byte(1) & 0x3F) << 12) |
         (char32_t(byte(2) & 0x3F) << 6) | (byte(3) & 0x3F);
}

// Whether GitHub keeps a non-ASCII code point in an anchor (letters, marks and numbers),
// for the scripts these documents use: Latin, Greek, Cyrillic, super- and subscript digits.
bool keptInAnchor(char32_t c) {
  if (c == 0xD7 || c == 0xF7) return false;  // multiplication and division signs
  if (c == 0xB2 || c == 0xB3 || c == 0xB9) return true;
  if (c >= 0xC0 && c <= 0x24F) return true;
  if (c >= 0x300 && c <= 0x4FF) return true;
  if (c == 0x2070 || (c >= 0x2074 && c <= 0x2079) || (c >= 0x2080 && c <= 0x2089)) return true;
  return false;
}

// The text a heading renders to: inline code marks, emphasis marks and link targets
// dropped, link texts kept.
std::string headingText(const std::string& raw) {
  std::string s = std::regex_replace(raw, std::regex(R"(\[([^\]]*)\]\([^)]*\))"), "$1");
  std::string out;
  for (char c : s)
    if (c != '`' && c != '*') out += c;
  const auto first = out.find_first_not_of(' ');
  const auto last = out.find_last_not_of(' ');
  return first == std::string::npos ? "" : out.substr(first, last - first + 1);
}

// GitHub's anchor of a heading: lower case, spaces to hyphens, everything but letters,
// numbers, hyphens and underscores removed.
std::string githubSlug(const std::string& heading) {
  const std::string text = headingText(heading);
  std::string slug;
  for (std::size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    const std::size_t n = std::min(utf8Length(c), text.size() - i);
    if (n == 1) {
      if (std::isalnum(c) || c == '-' || c == '_') slug += static_cast<char>(std::tolower(c));
      else if (c == ' ') slug += '-';
    } else if (keptInAnchor(decodeUtf8(text, i, n))) {
      slug += text.substr(i, n);  // non-ASCII letters: lower-casing them is not needed here
    }
    i += n;
  }
  return slug;
}

struct Section {
  std::string text;  // as rendered
  std::string anchor;
};

// The headings of a Markdown text (outside fenced code blocks), with GitHub's anchors
// (a repeated heading gets -1, -2, ...), and the bold run-in labels ("**Memory.** ...")
// that some documents use as sections of a paragraph list.
struct MarkdownFile {
  std::vector<Section> sections;
  std::set<std::string> anchors;
  std::set<std::string> labels;
};

MarkdownFile parseMarkdown(const std::string& text) {
  MarkdownFile md;
  std::map<std::string, int> seen;
  std::istringstream in(text);
  std::string line;
  bool fenced = false;
  const std::regex heading(R"(^#{1,6}\s+(.*?)\s*#*\s*$)");
  const std::regex label(R"((?:^|[\s*(])\*\*([^*]+?)\.\*\*)");
  const std::regex explicitAnchor(R"re(<a\s+(?:id|name)\s*=\s*"([^"]+)")re");
  while (std::getline(in, line)) {
    if (line.rfind("```", 0) == 0 || line.rfind("~~~", 0) == 0) {
      fenced = !fenced;
      continue;
    }
    if (fenced) continue;
    std::smatch m;
    if (std::regex_match(line, m, heading)) {
      const std::string base = githubSlug(m[1]);
      const int k = seen[base]++;
      const std::string anchor = k == 0 ? base : base + "-" + std::to_string(k);
      md.sections.push_back({headingText(m[1]), anchor});
      md.anchors.insert(anchor);
    }
    for (auto it = std::sregex_iterator(line.begin(), line.end(), label);
         it != std::sregex_iterator(); ++it)
      md.labels.insert((*it)[1]);
    for (auto it = std::sregex_iterator(line.begin(), line.end(), explicitAnchor);
         it != std::sregex_iterator(); ++it)
      md.anchors.insert((*it)[1]);
  }
  return md;
}

// Whether `name` names a section of `md`: a heading equal to it or beginning with it as
// whole words ("The step relation" for "The step relation (measured)"), or a bold label.
bool namesSection(const MarkdownFile& md, const std::string& name) {
  for (const Section& s : md.sections)
    if (s.text == name || (s.text.rfind(name + " ", 0) == 0)) return true;
  return md.labels.count(name) > 0;
}

// --- files ------------------------------------------------------------------------------

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writeFile(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

// The repository's files (tracked, and new ones git does not ignore), relative to `root`;
// without git, every regular file below it outside .git and build folders.
std::vector<fs::path> repositoryFiles(const fs::path& root) {
  std::vector<fs::path> files;
  const std::string cmd =
      "git -C '" + root.string() + "' ls-files -z --cached --others --exclude-standard 2>/dev/null";
  if (FILE* p = popen(cmd.c_str(), "r")) {
    std::string out;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    const int status = pclose(p);
    if (status == 0) {
      std::size_t start = 0;
      for (std::size_t end; (end = out.find('\0', start)) != std::string::npos; start = end + 1)
        files.emplace_back(out.substr(start, end - start));
      return files;
    }
  }
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    if (it->is_directory() && (name == ".git" || name.rfind("build", 0) == 0 || it->is_symlink())) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && !it->is_symlink()) files.push_back(fs::relative(it->path(), root));
  }
  return files;
}

// --- the checks -------------------------------------------------------------------------

// "FILE:LINE: NAME" for every line of `text` that names one of `names`.
std::vector<std::string> mentions(const std::string& file, const std::string& text,
                                  const std::vector<std::string>& names) {
  std::vector<std::string> found;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number)
    for (const std::string& name : names)
      if (line.find(name) != std::string::npos)
        found.push_back(file + ":" + std::to_string(number) + ": " + name);
  return found;
}

// The links of the Markdown file `doc` (below `root`) that point nowhere: to a missing
// file, or to an anchor its target does not have. Links in code are not links.
std::vector<std::string> brokenLinks(const fs::path& root, const fs::path& doc) {
  std::vector<std::string> broken;
  std::map<fs::path, std::set<std::string>> anchors;
  const std::string text = readFile(root / doc);
  std::istringstream in(text);
  std::string line;
  bool fenced = false;
  const std::regex link(R"re(\]\(([^)\s]+)(?:\s+"[^"]*")?\))re");
  const std::regex code("`[^`]*`");
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.rfind("```", 0) == 0 || line.rfind("~~~", 0) == 0) {
      fenced = !fenced;
      continue;
    }
    if (fenced) continue;
    const std::string prose = std::regex_replace(line, code, "");
    for (auto it = std::sregex_iterator(prose.begin(), prose.end(), link);
         it != std::sregex_iterator(); ++it) {
      const std::string target = (*it)[1];
      if (target.find("://") != std::string::npos || target.rfind("mailto:", 0) == 0) continue;
      const auto hash = target.find('#');
      const std::string path = target.substr(0, hash);
      const std::string anchor = hash == std::string::npos ? "" : target.substr(hash + 1);
      const fs::path file = path.empty() ? root / doc : root / doc.parent_path() / path;
      const std::string where = doc.string() + ":" + std::to_string(number) + ": " + target;
      if (!fs::exists(file)) {
        broken.push_back(where + " (no such file)");
        continue;
      }
      if (anchor.empty()) continue;
      if (!anchors.count(file)) anchors[file] = parseMarkdown(readFile(file)).anchors;
      if (!anchors[file].count(anchor)) broken.push_back(where + " (no such heading)");
    }
  }
  return broken;
}

// References in any text to docs/<name>.md that point nowhere: a missing file, or a
// section `docs/<name>.md "<Section>"` (also with a comma or a closing backtick before the
// quote) that the file does not have.
std::vector<std::string> brokenReferences(const fs::path& root, const std::string& file,
                                          const std::string& text) {
  std::vector<std::string> broken;
  const std::regex reference(R"re(docs/([A-Za-z0-9_-]+)\.md(`?,? \\?"([^"\\]+)\\?")?)re");
  std::istringstream in(text);
  std::string line;
  std::map<std::string, MarkdownFile> parsed;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.find("docs/") == std::string::npos) continue;
    for (auto it = std::sregex_iterator(line.begin(), line.end(), reference);
         it != std::sregex_iterator(); ++it) {
      const std::string doc = "docs/" + (*it)[1].str() + ".md";
      const std::string where = file + ":" + std::to_string(number) + ": " + (*it)[0].str();
      if (!fs::exists(root / doc)) {
        broken.push_back(where + " (no such file)");
        continue;
      }
      if (!(*it)[3].matched) continue;
      if (!parsed.count(doc)) parsed[doc] = parseMarkdown(readFile(root / doc));
      if (!namesSection(parsed[doc], (*it)[3].str()))
        broken.push_back(where + " (no such section)");
    }
  }
  return broken;
}

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const std::string& l : lines) s += l + "\n";
  return s;
}

bool isText(const std::string& content) { return content.find('\0') == std::string::npos; }

const fs::path kRoot = BENDRAY_SOURCE_DIR;

// The founding specification's file names and the folder beside the repository that holds
// them, spelled so that this file does not name them.
const std::vector<std::string> kOutsideDocuments = {
    std::string("DESIGN") + ".md", std::string("PHYSICS") + ".md", std::string("../") + "shared/"};

// --- the checker itself ------------------------------------------------------------------

TEST(DocsChecker, AnchorsAreGitHubs) {
  EXPECT_EQ(githubSlug("`[[spacetime.masses]]`"), "spacetimemasses");
  EXPECT_EQ(githubSlug("Lavapipe's loop cap"), "lavapipes-loop-cap");
  EXPECT_EQ(githubSlug("--explain"), "--explain");
  EXPECT_EQ(githubSlug("Several masses: an approximation"), "several-masses-an-approximation");
  EXPECT_EQ(githubSlug("1920×1080 on an NVIDIA H100, the current kernel (run 2)"),
            "19201080-on-an-nvidia-h100-the-current-kernel-run-2");
  EXPECT_EQ(githubSlug("Equirectangular (latitude–longitude): width = 2 × height"),
            "equirectangular-latitudelongitude-width--2--height");
  EXPECT_EQ(githubSlug("`type = \"mesh\"`"), "type--mesh");
  const MarkdownFile md =
      parseMarkdown("# A\n## Twice\n```\n# not a heading\n```\n## Twice\n**Memory.** text\n");
  EXPECT_EQ(md.anchors, (std::set<std::string>{"a", "twice", "twice-1"}));
  EXPECT_TRUE(namesSection(md, "Memory"));
  EXPECT_FALSE(namesSection(md, "not a heading"));
}

TEST(DocsChecker, FindsBrokenLinksReferencesAndOutsideDocuments) {
  const fs::path dir =
      fs::temp_directory_path() / ("bendray_docs_checker_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  writeFile(
      dir / "docs/a.md",
      "# A\n## The step relation (measured)\n"
      "[ok](b.md#second-part) [ok](#a) [ok](b.md) [ok](https://example.org/x.md#y) `[code](c.md)`\n"
      "[bad](b.md#missing) [bad](c.md) [bad](#nowhere)\n```\n[code](d.md)\n```\n");
  writeFile(dir / "docs/b.md", "# B\n## Second part\n");
  EXPECT_EQ(brokenLinks(dir, "docs/a.md"),
            (std::vector<std::string>{"docs/a.md:4: b.md#missing (no such heading)",
                                      "docs/a.md:4: c.md (no such file)",
                                      "docs/a.md:4: #nowhere (no such heading)"}));
  const std::string code =
      "// see docs/a.md \"The step relation\" and docs/b.md, \"Second part\"\n"
      "// see docs/a.md \"Error budget\" and docs/c.md\n";
  EXPECT_EQ(brokenReferences(dir, "x.cpp", code),
            (std::vector<std::string>{"x.cpp:2: docs/a.md \"Error budget\" (no such section)",
                                      "x.cpp:2: docs/c.md (no such file)"}));
  EXPECT_EQ(
      mentions("y.h", "one\n// the spec's " + kOutsideDocuments[1] + " says\n", kOutsideDocuments),
      (std::vector<std::string>{"y.h:2: " + kOutsideDocuments[1]}));
  fs::remove_all(dir);
}

// --- the repository ------------------------------------------------------------------------

TEST(RepositoryDocs, NoFileNamesADocumentOutsideTheRepository) {
  const std::vector<fs::path> files = repositoryFiles(kRoot);
  ASSERT_GT(files.size(), 100u) << "the repository's files were not found below " << kRoot;
  std::vector<std::string> found;
  for (const fs::path& f : files) {
    if (!fs::is_regular_file(fs::symlink_status(kRoot / f))) continue;
    const std::string content = readFile(kRoot / f);
    if (!isText(content)) continue;
    for (const std::string& m : mentions(f.string(), content, kOutsideDocuments))
      found.push_back(m);
  }
  EXPECT_TRUE(found.empty()) << "point these at the repository's own docs (docs/conventions.md, "
                                "docs/physics.md):\n"
                             << joined(found);
}

TEST(RepositoryDocs, LinksBetweenDocsReachAFileAndHeading) {
  std::vector<fs::path> docs{"README.md"};
  for (const auto& e : fs::directory_iterator(kRoot / "docs"))
    if (e.path().extension() == ".md") docs.push_back(fs::relative(e.path(), kRoot));
  ASSERT_GT(docs.size(), 10u);
  std::vector<std::string> broken;
  int links = 0;
  for (const fs::path& d : docs) {
    for (const std::string& b : brokenLinks(kRoot, d)) broken.push_back(b);
    const std::string text = readFile(kRoot / d);
    for (std::size_t at = text.find("]("); at != std::string::npos; at = text.find("](", at + 2))
      ++links;
  }
  EXPECT_GT(links, 20);  // the check has links to check
  EXPECT_TRUE(broken.empty()) << joined(broken);
}

TEST(RepositoryDocs, SectionReferencesNameAnExistingSection) {
  std::vector<std::string> broken;
  int references = 0;
  for (const fs::path& f : repositoryFiles(kRoot)) {
    // This file's own examples point at the checker's scratch docs.
    if (f == "tests/cli/docs_test.cpp" || !fs::is_regular_file(fs::symlink_status(kRoot / f)))
      continue;
    const std::string content = readFile(kRoot / f);
    if (!isText(content) || content.find("docs/") == std::string::npos) continue;
    references +=
        content.find(".md \"") != std::string::npos || content.find(".md, \"") != std::string::npos;
    for (const std::string& b : brokenReferences(kRoot, f.string(), content)) broken.push_back(b);
  }
  EXPECT_GT(references, 10);  // files with section references were found and read
  EXPECT_TRUE(broken.empty()) << joined(broken);
}

}  // namespace
