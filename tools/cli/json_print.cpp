#include "json_print.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include <charconv>
#include <cmath>
#include <map>
#include <string>

namespace proxfusion::cli {

namespace {

using google::protobuf::FieldDescriptor;
using google::protobuf::Message;
using google::protobuf::Reflection;

// Keys that are not the field's own name: units the name does not say (the proto comments say
// them), and the one time name of the commands. Full field name -> key.
const std::map<std::string, std::string>& renamed_keys() {
  static const std::map<std::string, std::string> keys = {
      {"proxfusion.pb.SegmentReport.milliseconds", "elapsed_ms"},
      {"proxfusion.pb.RecognizeReport.milliseconds", "elapsed_ms"},
      {"proxfusion.pb.DetectTagsReport.tag_size", "tag_size_m"},
      {"proxfusion.pb.DetectedTagReport.corners", "corners_px"},
      {"proxfusion.pb.DetectedTagReport.center", "center_px"},
      {"proxfusion.pb.TagPoseReport.object_space_error", "object_space_error_m2"},
      {"proxfusion.pb.TagDetectorSettings.quad_sigma", "quad_sigma_px"},
      {"proxfusion.pb.FingerCalibrateReport.Sensor.noise_floor", "noise_floor_counts"},
      {"proxfusion.pb.FingerCalibrateReport.Sensor.base_spread", "base_spread_counts"},
  };
  return keys;
}

std::string plural(const std::string& name) {
  if (name.empty() || name.back() == 's') return name;
  if (name.size() > 1 && name.back() == 'y' && std::string("aeiou").find(name[name.size() - 2]) == std::string::npos)
    return name.substr(0, name.size() - 1) + "ies";
  return name + "s";
}

void append_string(const std::string& text, std::string* out) {
  out->push_back('"');
  for (const char c : text) {
    switch (c) {
      case '"':
        *out += "\\\"";
        break;
      case '\\':
        *out += "\\\\";
        break;
      case '\n':
        *out += "\\n";
        break;
      case '\r':
        *out += "\\r";
        break;
      case '\t':
        *out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          static const char* const kHex = "0123456789abcdef";
          *out += "\\u00";
          out->push_back(kHex[(c >> 4) & 0xF]);
          out->push_back(kHex[c & 0xF]);
        } else {
          out->push_back(c);
        }
    }
  }
  out->push_back('"');
}

template <class Number>
void append_number(Number value, std::string* out) {
  if constexpr (std::is_floating_point_v<Number>) {
    if (!std::isfinite(value)) {
      *out += "null";  // JSON has no NaN or infinity
      return;
    }
  }
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out->append(buffer, result.ptr);
}

void append_message(const Message& message, int depth, std::string* out);

void append_value(const Message& message, const FieldDescriptor& field, int index, int depth, std::string* out) {
  const Reflection& r = *message.GetReflection();
  const bool repeated = field.is_repeated();
  switch (field.cpp_type()) {
    case FieldDescriptor::CPPTYPE_INT32:
      append_number(repeated ? r.GetRepeatedInt32(message, &field, index) : r.GetInt32(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_INT64:
      append_number(repeated ? r.GetRepeatedInt64(message, &field, index) : r.GetInt64(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_UINT32:
      append_number(repeated ? r.GetRepeatedUInt32(message, &field, index) : r.GetUInt32(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_UINT64:
      append_number(repeated ? r.GetRepeatedUInt64(message, &field, index) : r.GetUInt64(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_DOUBLE:
      append_number(repeated ? r.GetRepeatedDouble(message, &field, index) : r.GetDouble(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_FLOAT:
      append_number(repeated ? r.GetRepeatedFloat(message, &field, index) : r.GetFloat(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_BOOL:
      *out += (repeated ? r.GetRepeatedBool(message, &field, index) : r.GetBool(message, &field)) ? "true" : "false";
      break;
    case FieldDescriptor::CPPTYPE_ENUM:
      append_string((repeated ? r.GetRepeatedEnum(message, &field, index) : r.GetEnum(message, &field))->name(), out);
      break;
    case FieldDescriptor::CPPTYPE_STRING:
      append_string(repeated ? r.GetRepeatedString(message, &field, index) : r.GetString(message, &field), out);
      break;
    case FieldDescriptor::CPPTYPE_MESSAGE:
      append_message(repeated ? r.GetRepeatedMessage(message, &field, index) : r.GetMessage(message, &field), depth,
                     out);
      break;
  }
}

void newline(int depth, std::string* out) {
  out->push_back('\n');
  out->append(static_cast<size_t>(2 * depth), ' ');
}

bool printed(const Message& message, const FieldDescriptor& field) {
  return field.is_repeated() || !field.has_presence() || message.GetReflection()->HasField(message, &field);
}

// Small messages of scalars (points, vectors, quaternions) go on one line: {"x": 1, "y": 2}.
bool on_one_line(const Message& message) {
  const google::protobuf::Descriptor& type = *message.GetDescriptor();
  int fields = 0;
  for (int i = 0; i < type.field_count(); ++i) {
    const FieldDescriptor& field = *type.field(i);
    if (!printed(message, field)) continue;
    if (field.is_repeated() || field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE ||
        field.cpp_type() == FieldDescriptor::CPPTYPE_STRING || ++fields > 4)
      return false;
  }
  return true;
}

void append_message(const Message& message, int depth, std::string* out) {
  const Reflection& r = *message.GetReflection();
  const google::protobuf::Descriptor& type = *message.GetDescriptor();
  const bool one_line = on_one_line(message);
  bool first = true;
  out->push_back('{');
  for (int i = 0; i < type.field_count(); ++i) {
    const FieldDescriptor& field = *type.field(i);
    if (!printed(message, field)) continue;
    if (!first) *out += one_line ? ", " : ",";
    first = false;
    if (!one_line) newline(depth + 1, out);
    append_string(json_key(field), out);
    *out += ": ";
    if (!field.is_repeated()) {
      append_value(message, field, 0, depth + 1, out);
      continue;
    }
    const int size = r.FieldSize(message, &field);
    const bool messages = field.cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE;
    out->push_back('[');
    for (int k = 0; k < size; ++k) {
      if (k > 0) *out += messages ? "," : ", ";
      if (messages) newline(depth + 2, out);
      append_value(message, field, k, depth + 2, out);
    }
    if (messages && size > 0) newline(depth + 1, out);
    out->push_back(']');
  }
  if (!first && !one_line) newline(depth, out);
  out->push_back('}');
}

// Renames the keys of `object` (to_json()'s) back to protobuf's JSON names of `type`'s fields
// (the proto names), recursively; drops nulls (NaN and infinities, which the message reads as
// its default). False and `error` for a key `type` has no field for.
bool to_proto_names(const google::protobuf::Descriptor& type, google::protobuf::Struct* object, std::string* error) {
  google::protobuf::Struct renamed;
  for (auto& [key, value] : *object->mutable_fields()) {
    const FieldDescriptor* field = nullptr;
    for (int i = 0; i < type.field_count() && !field; ++i) {
      if (json_key(*type.field(i)) == key) field = type.field(i);
    }
    if (!field) {
      *error = "unknown key '" + key + "' in " + type.full_name();
      return false;
    }
    if (value.kind_case() == google::protobuf::Value::kNullValue) continue;
    if (field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      if (field->is_repeated() && value.has_list_value()) {
        for (google::protobuf::Value& item : *value.mutable_list_value()->mutable_values()) {
          if (item.has_struct_value() && !to_proto_names(*field->message_type(), item.mutable_struct_value(), error))
            return false;
        }
      } else if (value.has_struct_value() &&
                 !to_proto_names(*field->message_type(), value.mutable_struct_value(), error)) {
        return false;
      }
    }
    (*renamed.mutable_fields())[field->name()] = std::move(value);
  }
  *object = std::move(renamed);
  return true;
}

}  // namespace

bool from_json(const std::string& json, Message* message, std::string* error) {
  google::protobuf::Struct object;
  auto status = google::protobuf::util::JsonStringToMessage(json, &object);
  if (!status.ok()) {
    *error = "not a JSON object: " + status.ToString();
    return false;
  }
  if (!to_proto_names(*message->GetDescriptor(), &object, error)) return false;
  std::string text;
  status = google::protobuf::util::MessageToJsonString(object, &text);
  if (status.ok()) {
    google::protobuf::util::JsonParseOptions options;
    status = google::protobuf::util::JsonStringToMessage(text, message, options);
  }
  if (!status.ok()) {
    *error = status.ToString();
    return false;
  }
  return true;
}

std::string json_key(const FieldDescriptor& field) {
  const auto& keys = renamed_keys();
  const auto it = keys.find(field.full_name());
  if (it != keys.end()) return it->second;
  return field.is_repeated() ? plural(field.name()) : field.name();
}

std::string to_json(const Message& message) {
  std::string out;
  append_message(message, 0, &out);
  out.push_back('\n');
  return out;
}

}  // namespace proxfusion::cli
