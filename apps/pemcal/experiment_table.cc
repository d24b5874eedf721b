// PREFIX.csv of an experiment: written, read back and merged. Numbers are
// written once ("%.17g") and afterwards only copied as text, so a merged
// table holds the bytes one process writes.
#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <map>
#include <string>

#include "apps/pemcal/compare_backends.h"
#include "apps/pemcal/experiment.h"
#include "apps/pemcal/experiment_fleet.h"
#include "framework/error.h"

namespace pemcal {

namespace {

// Fields split at commas outside quotes; "" in a quoted field is a quote.
std::vector<std::string> SplitLine(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (c == '"' && quoted && i + 1 < line.size() && line[i + 1] == '"') {
      out.back() += '"';
      ++i;
    } else if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

bool ParseLong(const std::string& text, long long* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtoll(text.c_str(), &end, 10);
  return errno == 0 && *end == '\0';
}

bool ParseUnsigned(const std::string& text, std::uint64_t* value) {
  if (text.empty() || text[0] == '-') return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtoull(text.c_str(), &end, 10);
  return errno == 0 && *end == '\0';
}

bool IsNumber(const std::string& text) {
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  return !text.empty() && *end == '\0';
}

std::string NotATable(const std::string& source, const std::string& why) {
  return source + ": not a pemcal experiment table (" + why + ")";
}

}  // namespace

std::string ExperimentCsv(const ExperimentTable& table) {
  std::string out;
  for (const char* c : kExperimentColumns) out += (out.empty() ? "" : ",") + std::string(c);
  for (const std::string& c : table.columns) out += "," + c;
  out += "\n";
  for (const ExperimentRow& r : table.rows) {
    out += std::to_string(r.index) + "," + std::to_string(r.seed) + "," + r.status + "," +
           std::to_string(r.exit_status);
    for (std::size_t i = 0; i < table.columns.size(); ++i) {
      out += ",";
      if (i < r.fields.size()) out += CsvField(r.fields[i]);
    }
    out += "\n";
  }
  return out;
}

ExperimentTable ParseExperimentCsv(const std::string& text, const std::string& source) {
  ExperimentTable table;
  table.source = source;
  std::vector<std::string> lines;
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
    begin = end + 1;
  }
  if (lines.empty()) throw Error(NotATable(source, "the file is empty"));
  const std::vector<std::string> header = SplitLine(lines[0]);
  const std::size_t fixed = std::size(kExperimentColumns);
  for (std::size_t i = 0; i < fixed; ++i) {
    if (i >= header.size() || header[i] != kExperimentColumns[i]) {
      throw Error(
          NotATable(source, "line 1: the header must start with index,seed,status,exit_status"));
    }
  }
  table.columns.assign(header.begin() + fixed, header.end());
  std::map<long, std::size_t> line_of;
  for (std::size_t n = 1; n < lines.size(); ++n) {
    if (lines[n].empty()) continue;
    const std::string where = source + ":" + std::to_string(n + 1) + ": ";
    const std::vector<std::string> cells = SplitLine(lines[n]);
    if (cells.size() != header.size()) {
      throw Error(where + std::to_string(cells.size()) + " fields; the header has " +
                  std::to_string(header.size()));
    }
    ExperimentRow row;
    long long index = 0, exit_status = 0;
    if (!ParseLong(cells[0], &index) || index < 0) {
      throw Error(where + "index '" + cells[0] + "' is not a run index (0, 1, ...)");
    }
    if (!ParseUnsigned(cells[1], &row.seed))
      throw Error(where + "seed '" + cells[1] + "' is not a seed");
    if (!ParseLong(cells[3], &exit_status)) {
      throw Error(where + "exit_status '" + cells[3] + "' is not an integer");
    }
    row.index = static_cast<long>(index);
    row.status = cells[2];
    row.exit_status = static_cast<int>(exit_status);
    row.fields.assign(cells.begin() + fixed, cells.end());
    for (std::size_t i = 0; i < row.fields.size(); ++i) {
      if (!row.fields[i].empty() && !IsNumber(row.fields[i]) &&
          !IsExperimentTextColumn(table.columns[i])) {
        throw Error(where + "column '" + table.columns[i] + "': '" + row.fields[i] +
                    "' is not a number");
      }
    }
    const auto [it, inserted] = line_of.emplace(row.index, n + 1);
    if (!inserted) {
      throw Error(where + "run index " + std::to_string(row.index) + " is also on line " +
                  std::to_string(it->second));
    }
    table.rows.push_back(std::move(row));
  }
  std::sort(table.rows.begin(),
            table.rows.end(),
            [](const ExperimentRow& a, const ExperimentRow& b) { return a.index < b.index; });
  return table;
}

ExperimentTable MergeExperimentTables(const std::vector<ExperimentTable>& tables) {
  ExperimentTable merged;
  if (tables.empty()) return merged;
  merged.columns = tables[0].columns;
  std::map<long, const std::string*> file_of;
  for (const ExperimentTable& t : tables) {
    if (t.columns != merged.columns) {
      std::size_t i = 0;
      while (i < t.columns.size() && i < merged.columns.size() && t.columns[i] == merged.columns[i])
        ++i;
      const std::string theirs = i < t.columns.size() ? "'" + t.columns[i] + "'" : "none";
      const std::string ours = i < merged.columns.size() ? "'" + merged.columns[i] + "'" : "none";
      throw Error(t.source + ": its header differs from " + tables[0].source + "'s (column " +
                  std::to_string(i + 5) + ": " + theirs + " against " + ours +
                  "); only tables of one experiment can be merged");
    }
    for (const ExperimentRow& r : t.rows) {
      const auto [it, inserted] = file_of.emplace(r.index, &t.source);
      if (!inserted) {
        throw Error(t.source + ": run index " + std::to_string(r.index) + " is also in " +
                    *it->second + "; each run must come from one shard");
      }
      merged.rows.push_back(r);
    }
  }
  std::sort(merged.rows.begin(),
            merged.rows.end(),
            [](const ExperimentRow& a, const ExperimentRow& b) { return a.index < b.index; });
  return merged;
}

}  // namespace pemcal
