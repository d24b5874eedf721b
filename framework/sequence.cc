#include "framework/sequence.h"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

#include "framework/atomic_file.h"
#include "framework/error.h"

namespace pemcal {

double Sequence::MedianPeriod() const {
  std::vector<double> dts;
  for (const auto& p : parts) {
    for (int k = p.begin + 1; k < p.end; ++k) dts.push_back(t[k] - t[k - 1]);
  }
  if (dts.empty()) return 0.0;
  std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
  return dts[dts.size() / 2];
}

Sequence Sequence::Head(int n) const {
  Sequence out;
  out.source = source;
  out.units = units;
  n = std::max(0, std::min(n, size()));
  out.t.assign(t.begin(), t.begin() + n);
  out.acc.assign(acc.begin(), acc.begin() + n);
  out.gyro.assign(gyro.begin(), gyro.begin() + n);
  if (!mag.empty()) out.mag.assign(mag.begin(), mag.begin() + n);
  for (const SampleRange& p : parts) {
    if (p.begin < n) out.parts.push_back({p.begin, std::min(p.end, n)});
  }
  return out;
}

void Sequence::SplitParts(double gap_factor) {
  parts.clear();
  if (t.empty()) return;
  std::vector<double> dts;
  for (std::size_t k = 1; k < t.size(); ++k) dts.push_back(t[k] - t[k - 1]);
  double median = 0.0;
  if (!dts.empty()) {
    std::vector<double> sorted = dts;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    median = sorted[sorted.size() / 2];
  }
  int begin = 0;
  for (std::size_t k = 1; k < t.size(); ++k) {
    if (dts[k - 1] > gap_factor * median) {
      parts.push_back({begin, static_cast<int>(k)});
      begin = static_cast<int>(k);
    }
  }
  parts.push_back({begin, static_cast<int>(t.size())});
}

namespace {

// What surrounds a field's text: blanks, a stray carriage return, quotes.
constexpr const char* kBlank = " \t\r\"";

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(kBlank);
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(kBlank);
  return s.substr(b, e - b + 1);
}

// The fields of a line separated by `separator`, as views into it (this
// runs once per line of logs with millions of lines: no copies).
void SplitFieldsInto(const std::string& line,
                     std::vector<std::string_view>* out,
                     char separator = ',') {
  out->clear();
  const std::string_view view(line);
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = view.find(separator, begin);
    const std::size_t end = comma == std::string_view::npos ? view.size() : comma;
    out->push_back(view.substr(begin, end - begin));
    if (comma == std::string_view::npos) break;
    begin = comma + 1;
  }
}

std::vector<std::string> SplitFields(const std::string& line, char separator) {
  std::vector<std::string_view> views;
  SplitFieldsInto(line, &views, separator);
  return std::vector<std::string>(views.begin(), views.end());
}

// The header line tells the separator: a comma, or where the header has no
// comma and one of them only, a tab or a semicolon (spreadsheet exports in
// locales whose decimal mark is the comma). A number written with a decimal
// comma is then refused by the number parser, with a hint.
char SeparatorOf(const std::string& header) {
  if (header.find(',') != std::string::npos) return ',';
  const bool tab = header.find('\t') != std::string::npos;
  const bool semicolon = header.find(';') != std::string::npos;
  if (tab && !semicolon) return '\t';
  if (semicolon && !tab) return ';';
  return ',';
}

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '"'; }

struct Layout {
  bool euroc = false;
  int t = -1;
  int acc[3] = {-1, -1, -1};
  int gyro[3] = {-1, -1, -1};
  int mag[3] = {-1, -1, -1};
  bool has_mag = false;
};

// The header's names as the message lists them: at most 12, then a count.
std::string HeaderList(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < 12; ++i) {
    out += (i ? "," : "") + Trim(names[i]);
  }
  if (names.size() > 12) out += ",... (" + std::to_string(names.size()) + " columns)";
  return out;
}

Layout ParseHeader(const std::string& path,
                   const std::vector<std::string>& names,
                   const std::map<std::string, std::string>& columns) {
  Layout layout;
  std::map<std::string, int> index;
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    const std::string name = Trim(names[i]);
    if (name.empty()) continue;
    if (index.count(name)) {
      throw Error(path + ":1:" + std::to_string(i + 1) + ": duplicated column '" + name +
                  "' (first at column " + std::to_string(index[name] + 1) + ")");
    }
    index[name] = i;
  }
  layout.euroc = columns.empty() && !names.empty() && Trim(names[0]).rfind("#timestamp", 0) == 0;
  // The header's name of pemcal's column `name` (data.columns, else itself).
  auto header_name = [&](const std::string& name) {
    const auto it = columns.find(name);
    return it == columns.end() ? name : it->second;
  };
  auto find = [&](const std::string& name) {
    auto it = index.find(header_name(name));
    return it == index.end() ? -1 : it->second;
  };
  if (layout.euroc) {
    layout.t = 0;
    const char* axes = "xyz";
    for (int i = 0; i < 3; ++i) {
      layout.gyro[i] = find(std::string("w_RS_S_") + axes[i] + " [rad s^-1]");
      layout.acc[i] = find(std::string("a_RS_S_") + axes[i] + " [m s^-2]");
      if (layout.gyro[i] < 0 || layout.acc[i] < 0) {
        throw Error(path + ":1: EuRoC header (it starts with '#timestamp') lacks column '" +
                    (layout.gyro[i] < 0 ? std::string("w_RS_S_") + axes[i] + " [rad s^-1]"
                                        : std::string("a_RS_S_") + axes[i] + " [m s^-2]") +
                    "'");
      }
    }
    return layout;
  }
  const char* acc_names[3] = {"ax", "ay", "az"};
  const char* gyro_names[3] = {"gx", "gy", "gz"};
  const char* mag_names[3] = {"mx", "my", "mz"};
  std::string missing;
  auto need = [&](const std::string& name, int* slot) {
    *slot = find(name);
    if (*slot >= 0) return;
    const std::string mapped = header_name(name);
    missing += (missing.empty() ? "" : ", ") + name +
               (mapped == name ? "" : " (data.columns." + name + ": '" + mapped + "')");
  };
  need("t", &layout.t);
  for (int i = 0; i < 3; ++i) need(acc_names[i], &layout.acc[i]);
  for (int i = 0; i < 3; ++i) need(gyro_names[i], &layout.gyro[i]);
  if (!missing.empty()) {
    throw Error(path + ":1: missing column(s) " + missing + "; the header has " +
                HeaderList(names) +
                "; expected t,ax,ay,az,gx,gy,gz (any order; optional mx,my,mz), an EuRoC IMU "
                "header starting with '#timestamp [ns]', or data.columns in the config mapping "
                "the header's names, e.g. data: {columns: {t: timestamp_ns, ax: acc_x, ...}}");
  }
  int mags = 0;
  for (int i = 0; i < 3; ++i) mags += (layout.mag[i] = find(mag_names[i])) >= 0;
  if (mags != 0 && mags != 3) {
    throw Error(path + ":1: magnetometer columns are incomplete; expected all of mx,my,mz or none");
  }
  layout.has_mag = mags == 3;
  return layout;
}

}  // namespace

Sequence LoadSequence(const std::string& path, const LoadOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw Error(path + ": is a folder; expected a CSV log file");
  }
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int e = errno;
    throw Error(path + ": cannot open the log file for reading" +
                (e != 0 ? " (" + std::string(std::strerror(e)) + ")" : std::string()));
  }
  Sequence seq;
  seq.source = path;
  std::string line;
  const bool has_first_line = static_cast<bool>(std::getline(in, line));
  // A UTF-8 byte order mark (spreadsheet exports) is not part of the header.
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  if (!line.empty() && line.back() == '\r') line.pop_back();  // Windows line ends
  if (!has_first_line || Trim(line).empty()) {
    std::string rest;
    while (std::getline(in, rest)) {
      if (!Trim(rest).empty()) {
        throw Error(path +
                    ":1: the first line is blank; expected the CSV header line, such "
                    "as t,ax,ay,az,gx,gy,gz");
      }
    }
    throw Error(path +
                ":1: the file is empty; expected a CSV header line such as "
                "t,ax,ay,az,gx,gy,gz");
  }
  const char separator = SeparatorOf(line);
  const std::vector<std::string> header = SplitFields(line, separator);
  if (header.size() == 1 && line.find_first_of(";\t") != std::string::npos) {
    throw Error(path +
                ":1: the header mixes tabs and semicolons; fields must be separated by "
                "one of commas, tabs or semicolons, e.g. t,ax,ay,az,gx,gy,gz");
  }
  const char* separator_name = separator == ',' ? "comma" : separator == ';' ? "semicolon" : "tab";
  const Layout layout = ParseHeader(path, header, options.columns);
  const double time_scale =
      options.units.time_explicit ? options.units.time_to_s : (layout.euroc ? 1e-9 : 1.0);
  seq.units = options.units;
  seq.units.time_to_s = time_scale;
  if (!options.units.time_explicit) seq.units.time_name = layout.euroc ? "ns" : "s";

  int line_no = 1;
  std::vector<std::string_view> fields;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty()) continue;
    if (seq.t.empty()) {
      // Reserve from the file size and this first data line's length (give
      // or take the digits of later lines): growing the vectors of a long
      // log copies them repeatedly and faults in fresh pages each time.
      std::error_code size_ec;
      const auto bytes = std::filesystem::file_size(path, size_ec);
      if (!size_ec) {
        const std::size_t estimate =
            std::min<std::size_t>(bytes / (line.size() + 1) + 16, std::size_t{1} << 27);
        seq.t.reserve(estimate);
        seq.acc.reserve(estimate);
        seq.gyro.reserve(estimate);
      }
    }
    SplitFieldsInto(line, &fields, separator);
    if (fields.size() != header.size()) {
      // Too many fields: the column of the first one the header does not have.
      const std::string column =
          fields.size() > header.size() ? ":" + std::to_string(header.size() + 1) : "";
      throw Error(path + ":" + std::to_string(line_no) + column + ": expected " +
                  std::to_string(header.size()) + " " + separator_name +
                  "-separated fields as in the header, got " + std::to_string(fields.size()));
    }
    // Reads column col and converts it to SI with the factor to_si. The
    // message prefix is built only on error: this runs for every field of
    // logs with millions of lines.
    auto where = [&](int col) {
      return path + ":" + std::to_string(line_no) + ":" + std::to_string(col + 1) + ": column '" +
             Trim(header[col]) + "'";
    };
    auto parse = [&](int col, double to_si) {
      const std::string_view raw = fields[col];
      const char* begin = raw.data();
      const char* stop = raw.data() + raw.size();
      while (begin < stop && IsBlank(*begin)) ++begin;
      while (stop > begin && IsBlank(stop[-1])) --stop;
      // std::from_chars (exact, locale-free and several times faster than
      // strtod); it takes no leading '+', and strtod handles what it calls
      // out of range (overflow to inf, underflow to 0 or a denormal).
      const char* digits = begin + (begin < stop && *begin == '+' && begin + 1 < stop &&
                                    begin[1] != '-' && begin[1] != '+');
      double v = 0.0;
      auto [end, ec] = std::from_chars(digits, stop, v);
      if (ec == std::errc::result_out_of_range) {
        char* e = nullptr;
        v = std::strtod(begin, &e);
        end = e;
        ec = std::errc();
      }
      auto text = [&] { return std::string(begin, stop); };
      if (begin == stop || ec != std::errc() || end != stop) {
        const bool decimal_comma = separator != ',' && std::find(begin, stop, ',') != stop;
        throw Error(where(col) + ": expected a number, got '" + text() + "'" +
                    (decimal_comma ? "; numbers need a decimal point, not a decimal comma "
                                     "(export the log with '.' as the decimal mark)"
                                   : ""));
      }
      if (!std::isfinite(v)) throw Error(where(col) + ": value '" + text() + "' is not finite");
      if (!std::isfinite(v * to_si)) {
        throw Error(where(col) + ": value '" + text() +
                    "' is not finite in SI units (check data.units)");
      }
      return v * to_si;
    };
    const double t = parse(layout.t, time_scale);
    if (!seq.t.empty() && !(t > seq.t.back())) {
      throw Error(
          path + ":" + std::to_string(line_no) + ":" + std::to_string(layout.t + 1) +
          ": timestamp " + Trim(std::string(fields[layout.t])) +
          (t == seq.t.back() ? " repeats the previous one" : " is earlier than the previous one") +
          "; timestamps must increase strictly");
    }
    Eigen::Vector3d a, g, m;
    for (int i = 0; i < 3; ++i) {
      a[i] = parse(layout.acc[i], options.units.acc_to_mps2);
      g[i] = parse(layout.gyro[i], options.units.gyro_to_radps);
      if (layout.has_mag) m[i] = parse(layout.mag[i], 1.0);
    }
    seq.t.push_back(t);
    seq.acc.push_back(a);
    seq.gyro.push_back(g);
    if (layout.has_mag) seq.mag.push_back(m);
  }
  if (seq.t.empty()) {
    throw Error(path + ":2: the file has a header but no samples");
  }
  seq.SplitParts(options.gap_factor);
  return seq;
}

void SaveSequence(const Sequence& seq, const std::string& path) {
  std::ostringstream out;
  out.precision(17);
  out << "t,ax,ay,az,gx,gy,gz" << (seq.has_magnetometer() ? ",mx,my,mz" : "") << "\n";
  for (int k = 0; k < seq.size(); ++k) {
    out << seq.t[k];
    for (int i = 0; i < 3; ++i) out << "," << seq.acc[k][i];
    for (int i = 0; i < 3; ++i) out << "," << seq.gyro[k][i];
    if (seq.has_magnetometer()) {
      for (int i = 0; i < 3; ++i) out << "," << seq.mag[k][i];
    }
    out << "\n";
  }
  WriteFileAtomically(path, out.str());
}

}  // namespace pemcal
