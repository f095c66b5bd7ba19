// The exit-code table of proto/contract/exit_codes.cpp is the one source of the codes: the status
// list of each row must be what ExitCodeForStatus maps, and the two README tables (README.md,
// "Exit codes"; client/cli/README.md, "Exit codes") must list the same meanings, statuses and
// names.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "contract/exit_codes.h"

namespace probebake {
namespace {

// The upper-case status names in a cell ("INTERNAL, UNKNOWN and every status ..." -> {INTERNAL,
// UNKNOWN}).
std::set<std::string> StatusNames(const std::string& cell) {
  std::set<std::string> out;
  static const std::regex word("[A-Z][A-Z_]+");
  for (auto it = std::sregex_iterator(cell.begin(), cell.end(), word); it != std::sregex_iterator();
       ++it) {
    out.insert(it->str());
  }
  return out;
}

std::set<std::string> StatusesMappedTo(contract::ExitCode code) {
  std::set<std::string> out;
  for (int s = 0; s <= 16; ++s) {
    const auto status = static_cast<grpc::StatusCode>(s);
    if (contract::ExitCodeForStatus(status) == code) {
      out.insert(std::string(contract::StatusCodeName(status)));
    }
  }
  return out;
}

TEST(ExitCodeDocs, EachRowListsTheStatusesThatMapToIt) {
  for (const contract::ExitCodeRow& row : contract::ExitCodeTable()) {
    const std::set<std::string> listed = StatusNames(std::string(row.statuses));
    const std::set<std::string> mapped = StatusesMappedTo(row.code);
    for (const std::string& s : listed) {
      EXPECT_TRUE(mapped.count(s)) << "exit " << row.code << " lists " << s
                                   << ", which maps to another code";
    }
    // Code 1 stands for every status no other row names; the others list theirs exactly.
    if (row.code != contract::kExitInternal) {
      EXPECT_EQ(listed, mapped) << "exit " << row.code;
    } else {
      EXPECT_NE(std::string(row.statuses).find("every status not listed"), std::string::npos);
    }
  }
}

struct DocRow {
  std::string name;     // "" when the table has no name column
  std::string meaning;  // the cell's text without its Markdown code quotes
  std::set<std::string> statuses;
};

// `cell` without the spaces around it and without backticks.
std::string PlainText(const std::string& cell) {
  std::string out;
  for (const char c : cell)
    if (c != '`') out += c;
  const std::size_t a = out.find_first_not_of(' '), b = out.find_last_not_of(' ');
  return a == std::string::npos ? "" : out.substr(a, b - a + 1);
}

// The rows "| <code> | ... |" of the first table after `heading` in `path`.
std::map<int, DocRow> ReadTable(const std::string& path, const std::string& heading) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot read " << path;
  std::string line;
  bool after = false;
  bool in_table = false;
  bool has_name = false;
  std::map<int, DocRow> rows;
  while (std::getline(in, line)) {
    if (!after) {
      after = line == heading;
      continue;
    }
    if (line.rfind("|", 0) != 0) {
      if (in_table) break;
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line.substr(1));
    std::string cell;
    while (std::getline(ss, cell, '|')) cells.push_back(cell);
    if (!in_table) {
      in_table = true;
      has_name = cells.size() > 1 && cells[1].find("name") != std::string::npos;
      continue;
    }
    if (cells.empty() || cells[0].find("---") != std::string::npos) continue;
    DocRow r;
    if (has_name) {
      const std::size_t a = cells[1].find('`'), b = cells[1].rfind('`');
      if (a != std::string::npos && b > a) r.name = cells[1].substr(a + 1, b - a - 1);
    }
    if (cells.size() >= 3) r.meaning = PlainText(cells[cells.size() - 2]);
    r.statuses = StatusNames(cells.back());
    rows[std::stoi(cells[0])] = r;
  }
  EXPECT_TRUE(in_table) << path << ": no table after \"" << heading << "\"";
  return rows;
}

void ExpectTableMatches(const std::string& path, const std::string& heading, bool names) {
  const std::map<int, DocRow> rows = ReadTable(path, heading);
  EXPECT_EQ(rows.size(), contract::ExitCodeTable().size()) << path;
  for (const contract::ExitCodeRow& row : contract::ExitCodeTable()) {
    const auto it = rows.find(row.code);
    if (it == rows.end()) {
      ADD_FAILURE() << path << ": no row for exit code " << row.code;
      continue;
    }
    EXPECT_EQ(it->second.statuses, StatusNames(std::string(row.statuses)))
        << path << ": exit code " << row.code;
    if (names) {
      EXPECT_EQ(it->second.name, row.name) << path << ": exit code " << row.code;
    }
    EXPECT_EQ(it->second.meaning, row.meaning) << path << ": exit code " << row.code;
  }
}

TEST(ExitCodeDocs, BothReadmeTablesAreTheContractTable) {
  ExpectTableMatches(PROBEBAKE_SOURCE_DIR "/README.md", "### Exit codes", false);
  ExpectTableMatches(PROBEBAKE_SOURCE_DIR "/client/cli/README.md", "## Exit codes", true);
}

}  // namespace
}  // namespace probebake
