#include "proxfusion/common/config.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/tokenizer.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <vector>

#include "options.pb.h"

namespace proxfusion {

namespace gp = google::protobuf;

struct ConfigFile::Impl {
  std::string name;
  const gp::Message* message = nullptr;  // not owned; used to resolve field paths
  gp::TextFormat::ParseInfoTree tree;
};

namespace {

class CollectErrors : public gp::io::ErrorCollector {
 public:
  explicit CollectErrors(const std::string& name) : name_(name) {}
  void AddError(int line, int column, const std::string& message) override {
    if (first_.empty()) {
      first_ = name_ + ":" + std::to_string(line + 1) + ":" + std::to_string(column + 1) + ": " + message;
    }
  }
  void AddWarning(int, int, const std::string&) override {}
  const std::string& first() const { return first_; }

 private:
  std::string name_;
  std::string first_;
};

struct PathStep {
  std::string field;
  int index = -1;  // -1: not indexed
};

std::vector<PathStep> split_path(const std::string& path) {
  std::vector<PathStep> steps;
  std::stringstream in(path);
  std::string part;
  while (std::getline(in, part, '.')) {
    PathStep step;
    const auto bracket = part.find('[');
    if (bracket != std::string::npos) {
      step.field = part.substr(0, bracket);
      step.index = std::stoi(part.substr(bracket + 1));
    } else {
      step.field = part;
    }
    steps.push_back(step);
  }
  return steps;
}

double numeric_value(const gp::Message& msg, const gp::FieldDescriptor* field, int index) {
  const gp::Reflection* r = msg.GetReflection();
  const bool rep = field->is_repeated();
  switch (field->cpp_type()) {
    case gp::FieldDescriptor::CPPTYPE_INT32:
      return rep ? r->GetRepeatedInt32(msg, field, index) : r->GetInt32(msg, field);
    case gp::FieldDescriptor::CPPTYPE_INT64:
      return static_cast<double>(rep ? r->GetRepeatedInt64(msg, field, index) : r->GetInt64(msg, field));
    case gp::FieldDescriptor::CPPTYPE_UINT32:
      return rep ? r->GetRepeatedUInt32(msg, field, index) : r->GetUInt32(msg, field);
    case gp::FieldDescriptor::CPPTYPE_UINT64:
      return static_cast<double>(rep ? r->GetRepeatedUInt64(msg, field, index) : r->GetUInt64(msg, field));
    case gp::FieldDescriptor::CPPTYPE_DOUBLE:
      return rep ? r->GetRepeatedDouble(msg, field, index) : r->GetDouble(msg, field);
    case gp::FieldDescriptor::CPPTYPE_FLOAT:
      return rep ? r->GetRepeatedFloat(msg, field, index) : r->GetFloat(msg, field);
    default:
      return 0.0;
  }
}

bool is_numeric(const gp::FieldDescriptor* field) {
  switch (field->cpp_type()) {
    case gp::FieldDescriptor::CPPTYPE_INT32:
    case gp::FieldDescriptor::CPPTYPE_INT64:
    case gp::FieldDescriptor::CPPTYPE_UINT32:
    case gp::FieldDescriptor::CPPTYPE_UINT64:
    case gp::FieldDescriptor::CPPTYPE_DOUBLE:
    case gp::FieldDescriptor::CPPTYPE_FLOAT:
      return true;
    default:
      return false;
  }
}

bool is_float(const gp::FieldDescriptor* field) {
  return field->cpp_type() == gp::FieldDescriptor::CPPTYPE_DOUBLE ||
         field->cpp_type() == gp::FieldDescriptor::CPPTYPE_FLOAT;
}

// Well-formed UTF-8 (no overlong forms, no surrogates, at most U+10FFFF).
bool is_utf8(const std::string& text) {
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  const unsigned char* end = p + text.size();
  while (p < end) {
    const unsigned char c = *p++;
    if (c < 0x80) continue;
    // Continuation bytes after the lead byte, its payload bits, the smallest code it may encode.
    int more = 0;
    uint32_t code = 0;
    uint32_t min = 0;
    if ((c & 0xE0) == 0xC0) {
      more = 1;
      code = c & 0x1Fu;
      min = 0x80;
    } else if ((c & 0xF0) == 0xE0) {
      more = 2;
      code = c & 0x0Fu;
      min = 0x800;
    } else if ((c & 0xF8) == 0xF0) {
      more = 3;
      code = c & 0x07u;
      min = 0x10000;
    } else {
      return false;
    }
    if (end - p < more) return false;
    for (int k = 0; k < more; ++k, ++p) {
      if ((*p & 0xC0) != 0x80) return false;
      code = (code << 6) | (*p & 0x3F);
    }
    if (code < min || code > 0x10FFFF || (code >= 0xD800 && code <= 0xDFFF)) return false;
  }
  return true;
}

std::string format_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

// Checks the (proxfusion.pb.rules) options of every field of `msg`, recursively; calls `fail` with
// the field path and the reason of the first violation.
// `present`: the message itself appears in the file. In an absent sub-message only the numeric
// defaults are checked (a required field of an absent block is not missing).
template <class Fail>
void check_rules(const gp::Message& msg, const std::string& prefix, const Fail& fail, bool present = true) {
  const gp::Descriptor* d = msg.GetDescriptor();
  const gp::Reflection* r = msg.GetReflection();
  for (int i = 0; i < d->field_count(); ++i) {
    const gp::FieldDescriptor* field = d->field(i);
    // An unset member of a oneof is not part of the config at all.
    if (field->containing_oneof() && !r->HasField(msg, field)) continue;
    const std::string path = prefix.empty() ? field->name() : prefix + "." + field->name();
    const bool has_rules = field->options().HasExtension(pb::rules);
    const pb::FieldRules& rules = field->options().GetExtension(pb::rules);
    const int count = field->is_repeated() ? r->FieldSize(msg, field) : 1;
    // Whatever the rules: no number of a config is NaN or infinite (the text format reads "nan"
    // and "inf"), and text is UTF-8 (the JSON of reports and --json cannot print anything else).
    if (is_float(field)) {
      for (int k = 0; k < count; ++k) {
        const std::string at = field->is_repeated() ? path + "[" + std::to_string(k) + "]" : path;
        if (!std::isfinite(numeric_value(msg, field, field->is_repeated() ? k : -1))) {
          fail(at, "field '" + at + "' must be finite");
        }
      }
    }
    if (field->type() == gp::FieldDescriptor::TYPE_STRING) {
      for (int k = 0; k < count; ++k) {
        const std::string at = field->is_repeated() ? path + "[" + std::to_string(k) + "]" : path;
        if (!is_utf8(field->is_repeated() ? r->GetRepeatedString(msg, field, k) : r->GetString(msg, field))) {
          fail(at, "field '" + at + "' is not valid UTF-8");
        }
      }
    }
    if (has_rules) {
      if (present && rules.required() && !field->is_repeated() && !r->HasField(msg, field)) {
        fail(prefix, "field '" + path + "' is required");
      }
      if (present && rules.non_empty()) {
        const bool empty = field->is_repeated() ? count == 0
                                                : (field->cpp_type() == gp::FieldDescriptor::CPPTYPE_STRING &&
                                                   r->GetString(msg, field).empty());
        if (empty)
          fail(field->is_repeated() || r->HasField(msg, field) ? path : prefix,
               "field '" + path + "' must not be empty");
      }
      if (is_numeric(field)) {
        for (int k = 0; k < count; ++k) {
          const double v = numeric_value(msg, field, field->is_repeated() ? k : -1);
          const std::string at = field->is_repeated() ? path + "[" + std::to_string(k) + "]" : path;
          if (!std::isfinite(v)) fail(at, "field '" + at + "' must be finite");
          if (rules.has_min() && (rules.exclusive_min() ? !(v > rules.min()) : !(v >= rules.min()))) {
            fail(at, "field '" + at + "' must be " + (rules.exclusive_min() ? "> " : ">= ") +
                         format_number(rules.min()) + " (is " + format_number(v) + ")");
          }
          if (rules.has_max() && !(v <= rules.max())) {
            fail(at, "field '" + at + "' must be <= " + format_number(rules.max()) + " (is " + format_number(v) + ")");
          }
        }
      }
    }
    if (field->cpp_type() == gp::FieldDescriptor::CPPTYPE_MESSAGE) {
      if (field->is_repeated()) {
        for (int k = 0; k < count; ++k) {
          check_rules(r->GetRepeatedMessage(msg, field, k), path + "[" + std::to_string(k) + "]", fail, present);
        }
      } else {
        // Absent sub-messages are checked too, so that schema defaults obey the rules.
        check_rules(r->GetMessage(msg, field), path, fail, present && r->HasField(msg, field));
      }
    }
  }
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open config file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace

ConfigFile::ConfigFile(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ConfigFile::ConfigFile(ConfigFile&&) noexcept = default;
ConfigFile& ConfigFile::operator=(ConfigFile&&) noexcept = default;
ConfigFile::~ConfigFile() = default;

ConfigFile ConfigFile::load(const std::string& path, gp::Message* message) {
  return parse(read_file(path), path, message);
}

ConfigFile ConfigFile::load(const std::string& path, gp::Message* message,
                            const std::vector<std::string>& override_paths) {
  if (override_paths.empty()) return load(path, message);
  // The base file alone first, for its own errors and its field locations.
  ConfigFile file = parse(read_file(path), path, message);
  for (const std::string& override_path : override_paths) {
    CollectErrors errors(override_path);
    gp::TextFormat::Parser parser;
    parser.RecordErrorsTo(&errors);
    if (!parser.MergeFromString(read_file(override_path), message)) {
      throw ConfigError(errors.first().empty() ? override_path + ": cannot parse" : errors.first());
    }
  }
  check_rules(*message, "", [&](const std::string& at, const std::string& reason) {
    throw ConfigError(file.location(at) + " (after overrides " + override_paths.front() + "...): " + reason);
  });
  return file;
}

ConfigFile ConfigFile::parse(const std::string& text, const std::string& name, gp::Message* message) {
  auto impl = std::make_unique<Impl>();
  impl->name = name;
  impl->message = message;
  CollectErrors errors(name);
  gp::TextFormat::Parser parser;
  parser.RecordErrorsTo(&errors);
  parser.WriteLocationsTo(&impl->tree);
  message->Clear();
  if (!parser.ParseFromString(text, message)) {
    throw ConfigError(errors.first().empty() ? name + ": cannot parse" : errors.first());
  }
  ConfigFile file(std::move(impl));
  check_rules(*message, "", [&](const std::string& at, const std::string& reason) {
    throw ConfigError(file.location(at) + ": " + reason);
  });
  return file;
}

std::string ConfigFile::location(const std::string& field_path) const {
  const gp::Message* msg = impl_->message;
  const gp::TextFormat::ParseInfoTree* tree = &impl_->tree;
  std::string best = impl_->name;
  if (field_path.empty()) return best;
  for (const PathStep& step : split_path(field_path)) {
    if (!msg || !tree) break;
    const gp::FieldDescriptor* field = msg->GetDescriptor()->FindFieldByName(step.field);
    if (!field) break;
    const int index = field->is_repeated() ? std::max(step.index, 0) : -1;
    const gp::TextFormat::ParseLocationRange loc = tree->GetLocationRange(field, index);
    if (loc.start.line < 0) break;
    best = impl_->name + ":" + std::to_string(loc.start.line + 1) + ":" + std::to_string(loc.start.column + 1);
    if (field->cpp_type() != gp::FieldDescriptor::CPPTYPE_MESSAGE) break;
    tree = tree->GetTreeForNested(field, index);
    const gp::Reflection* r = msg->GetReflection();
    msg = field->is_repeated()
              ? (index < r->FieldSize(*msg, field) ? &r->GetRepeatedMessage(*msg, field, index) : nullptr)
              : &r->GetMessage(*msg, field);
  }
  return best;
}

void ConfigFile::fail(const std::string& field_path, const std::string& reason) const {
  throw ConfigError(location(field_path) + ": field '" + field_path + "': " + reason);
}

const std::string& ConfigFile::name() const { return impl_->name; }

std::string directory_of(const std::string& path) {
  const auto slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string() : path.substr(0, slash);
}

std::string resolve_path(const std::string& base_dir, const std::string& path) {
  if (path.empty() || path[0] == '/' || base_dir.empty()) return path;
  return base_dir + "/" + path;
}

}  // namespace proxfusion
