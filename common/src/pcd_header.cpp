// The PCD header check that runs before PCL's reader sees a file (pcd_header.h).
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "proxfusion/common/pcd_header.h"

namespace proxfusion {

namespace {

constexpr size_t kMaxHeaderBytes = 1 << 20;            // a header is a few hundred bytes
constexpr uint64_t kMaxDataBytes = uint64_t{1} << 31;  // 2 GiB of point data
constexpr size_t kMaxFields = 1024;

std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  for (std::string word; in >> word;) words.push_back(word);
  return words;
}

bool parse_unsigned(const std::string& text, uint64_t max, uint64_t* value) {
  if (text.empty() || text.size() > 19) return false;
  uint64_t v = 0;
  for (const char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<uint64_t>(c - '0');
  }
  if (v > max) return false;
  *value = v;
  return true;
}

uint32_t read_le32(const char* p) {
  const auto* b = reinterpret_cast<const unsigned char*>(p);
  return static_cast<uint32_t>(b[0]) | static_cast<uint32_t>(b[1]) << 8 | static_cast<uint32_t>(b[2]) << 16 |
         static_cast<uint32_t>(b[3]) << 24;
}

// PCL's reader does not stop at DATA: it goes on reading header lines after it (comparing each
// line's first word by prefix: "FIELDSx" is FIELDS) until the first line that is no keyword. A
// FIELDS with no names there made it read past its own field list (tools/fuzz.sh pcd), and any
// keyword there would redefine the cloud the check has measured. So the first line after DATA
// (line `data_line`, ending at `data_offset`) that is not empty or a comment must not start like a
// keyword. Stricter than PCL where a line starts with blanks (PCL's first word is then empty and
// it stops).
template <class Fail>
void check_no_header_after_data(const std::string& bytes, size_t data_offset, int data_line, const Fail& fail) {
  static const char* const kPclKeywords[] = {"VERSION", "FIELDS", "COLUMNS",   "SIZE",   "TYPE", "COUNT",
                                             "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  size_t at = data_offset;
  int line_number = data_line;
  while (at < bytes.size()) {
    size_t end = bytes.find('\n', at);
    if (end == std::string::npos) end = bytes.size();
    const std::string line = bytes.substr(at, std::min(end - at, size_t{256}));  // enough for a keyword
    at = end + 1;
    ++line_number;
    if (line.empty()) continue;
    const std::vector<std::string> words = split_words(line);
    if (words.empty()) return;
    if (words[0][0] == '#') continue;
    for (const char* keyword : kPclKeywords) {
      if (words[0].compare(0, std::strlen(keyword), keyword) == 0) {
        fail("line " + std::to_string(line_number) + ", after DATA, starts with the header keyword " + keyword +
             " (corrupt: PCL would read it as header)");
      }
    }
    return;
  }
}

}  // namespace

PcdHeader check_pcd_bytes(const std::string& bytes, const std::string& name) {
  const auto fail = [&](const std::string& reason) -> void {
    throw std::runtime_error("PCD file '" + name + "': " + reason);
  };
  if (bytes.empty()) fail("the file is empty (0 bytes)");
  PcdHeader header;
  bool have_fields = false, have_size = false, have_type = false, have_width = false, have_height = false,
       have_points = false, have_data = false;
  size_t pos = 0;
  int line_number = 0;
  while (!have_data) {
    if (pos >= bytes.size()) fail("the header ends before its DATA line (truncated, or not a PCD file)");
    if (pos > kMaxHeaderBytes) fail("no DATA line in the first MiB (not a PCD file)");
    size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) end = bytes.size();
    std::string line = bytes.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    // PCL's reader splits a line at blanks and ends its header at the first line whose first word
    // is no keyword: a line that starts with a blank (" ", "\t", a lone "\r") has an empty first
    // word, so PCL would stop there, with no fields, and read the rest as points (a SEGV in
    // pcl::PCDReader::read, found by tools/fuzz.sh pcd). Empty lines it skips, as this does.
    if (!line.empty() && (line[0] == ' ' || line[0] == '\t' || line[0] == '\r')) {
      fail("line " + std::to_string(line_number) + " of the header starts with a blank (PCL's reader ends the " +
           "header there)");
    }
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const bool comment = !line.empty() && line[0] == '#';  // no line starts with a blank (above)
    for (const char c : line) {
      const auto u = static_cast<unsigned char>(c);
      // Keywords and values are ASCII; comments may be UTF-8.
      if ((u < 0x20 && c != '\t') || u == 0x7F || (u >= 0x80 && !comment)) {
        fail("line " + std::to_string(line_number) + " of the header is not text (not a PCD file)");
      }
    }
    const std::vector<std::string> words = split_words(line);
    if (words.empty() || comment) continue;
    const std::string& key = words[0];
    const std::string where = key + " (header line " + std::to_string(line_number) + ")";
    const size_t values = words.size() - 1;
    if (key == "VERSION") continue;
    if (key == "FIELDS" || key == "COLUMNS") {
      if (values == 0 || values > kMaxFields) fail(where + " needs 1 to 1024 field names");
      header.fields.assign(words.begin() + 1, words.end());
      header.sizes.assign(values, 4);
      header.types.assign(values, 'F');
      header.counts.assign(values, 1);
      have_fields = true;
    } else if (key == "SIZE" || key == "TYPE" || key == "COUNT") {
      if (!have_fields) fail(where + " comes before FIELDS");
      if (values != header.fields.size()) {
        fail(where + " has " + std::to_string(values) + " values for " + std::to_string(header.fields.size()) +
             " fields");
      }
      for (size_t i = 0; i < values; ++i) {
        const std::string& v = words[i + 1];
        uint64_t n = 0;
        if (key == "SIZE") {
          if (!parse_unsigned(v, 8, &n) || (n != 1 && n != 2 && n != 4 && n != 8)) fail(where + ": size '" + v + "'");
          header.sizes[i] = static_cast<int>(n);
        } else if (key == "TYPE") {
          if (v != "F" && v != "I" && v != "U") fail(where + ": type '" + v + "' (F, I or U)");
          header.types[i] = v[0];
        } else {
          if (!parse_unsigned(v, 1 << 16, &n) || n == 0) fail(where + ": count '" + v + "'");
          header.counts[i] = static_cast<int>(n);
        }
      }
      if (key == "SIZE") have_size = true;
      if (key == "TYPE") have_type = true;
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      uint64_t n = 0;
      if (values != 1 || !parse_unsigned(words[1], std::numeric_limits<uint32_t>::max(), &n)) {
        fail(where + " needs one non-negative integer");
      }
      if (key == "WIDTH") header.width = n, have_width = true;
      if (key == "HEIGHT") header.height = n, have_height = true;
      if (key == "POINTS") header.points = n, have_points = true;
    } else if (key == "VIEWPOINT") {
      if (values != 7) fail(where + " needs 7 numbers (tx ty tz qw qx qy qz)");
      for (size_t i = 0; i < 7; ++i) {
        char* stop = nullptr;
        header.viewpoint[i] = std::strtod(words[i + 1].c_str(), &stop);
        if (*stop != '\0') fail(where + ": '" + words[i + 1] + "' is not a number");
      }
    } else if (key == "DATA") {
      if (values != 1 || (words[1] != "ascii" && words[1] != "binary" && words[1] != "binary_compressed")) {
        fail(where + " needs ascii, binary or binary_compressed");
      }
      header.data = words[1];
      header.data_offset = std::min(pos, bytes.size());
      have_data = true;
    } else {
      fail("'" + key.substr(0, 40) + "' on line " + std::to_string(line_number) +
           " is not a PCD header keyword (not a PCD file)");
    }
  }
  check_no_header_after_data(bytes, header.data_offset, line_number, fail);
  if (!have_fields) fail("the header has no FIELDS");
  if (!have_size || !have_type) fail("the header needs SIZE and TYPE for its fields");
  for (size_t i = 0; i < header.fields.size(); ++i) {
    if (header.types[i] == 'F' && header.sizes[i] != 4 && header.sizes[i] != 8) {
      fail("field '" + header.fields[i] + "' is a float of " + std::to_string(header.sizes[i]) + " bytes");
    }
  }
  if (!have_points && !have_width) fail("the header has neither POINTS nor WIDTH");
  if (!have_points) header.points = header.width * (have_height ? header.height : 1);
  if (!have_width) header.width = header.points;
  if (!have_height) header.height = header.width == 0 ? 0 : 1;
  if (header.width * header.height != header.points) {
    fail("WIDTH x HEIGHT (" + std::to_string(header.width) + " x " + std::to_string(header.height) +
         ") is not POINTS (" + std::to_string(header.points) + ")");
  }
  header.point_step = 0;
  for (size_t i = 0; i < header.fields.size(); ++i) {
    header.point_step += static_cast<uint64_t>(header.sizes[i]) * static_cast<uint64_t>(header.counts[i]);
  }
  const uint64_t data_bytes = header.points * header.point_step;
  if (data_bytes > kMaxDataBytes) fail("the header announces " + std::to_string(data_bytes) + " bytes of points");
  const uint64_t available = bytes.size() - header.data_offset;
  if (header.data == "binary") {
    if (available < data_bytes) {
      fail("truncated: " + std::to_string(header.points) + " points need " + std::to_string(data_bytes) +
           " bytes of data, the file has " + std::to_string(available));
    }
  } else if (header.data == "binary_compressed") {
    if (header.points > 0) {
      if (available < 8) fail("truncated: no compressed block after the header");
      const char* block = bytes.data() + header.data_offset;
      const uint64_t compressed = read_le32(block);
      const uint64_t uncompressed = read_le32(block + 4);
      if (uncompressed != data_bytes) {
        fail("the compressed block holds " + std::to_string(uncompressed) + " bytes, the header's points need " +
             std::to_string(data_bytes) + " (corrupt)");
      }
      if (compressed == 0 || compressed > available - 8) {
        fail("truncated: the compressed block is " + std::to_string(compressed) + " bytes, the file has " +
             std::to_string(available - 8) + " after its size fields");
      }
    }
  } else {  // ascii: one point per non-empty line
    uint64_t lines = 0;
    bool in_line = false;
    for (size_t i = header.data_offset; i < bytes.size() && lines < header.points; ++i) {
      const char c = bytes[i];
      if (c == '\n') {
        if (in_line) ++lines;
        in_line = false;
      } else if (c != '\r' && c != ' ' && c != '\t') {
        in_line = true;
      }
    }
    if (in_line) ++lines;
    if (lines < header.points) {
      fail("truncated: " + std::to_string(header.points) + " points announced, " + std::to_string(lines) +
           " lines of data");
    }
  }
  return header;
}

PcdHeader check_pcd_file(const std::string& path) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) {
    throw std::runtime_error("PCD file '" + path + "': " + std::strerror(errno));
  }
  if (!S_ISREG(info.st_mode)) throw std::runtime_error("PCD file '" + path + "': not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("PCD file '" + path + "': cannot open (" + std::strerror(errno) + ")");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw std::runtime_error("PCD file '" + path + "': cannot read");
  return check_pcd_bytes(bytes, path);
}

}  // namespace proxfusion
