#include "proxfusion/idlcodec/cdr_codec.h"

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>

namespace proxfusion::idlcodec {

namespace {

size_t primitive_size(const std::string& name) {
  if (name == "boolean" || name == "char" || name == "int8" || name == "uint8") return 1;
  if (name == "int16" || name == "uint16") return 2;
  if (name == "int32" || name == "uint32" || name == "float") return 4;
  return 8;  // int64, uint64, double
}

bool is_signed(const std::string& name) { return name.rfind("int", 0) == 0 || name == "char"; }

// Reads CDR with alignment measured from the end of the encapsulation header.
class Reader {
 public:
  Reader(const std::vector<uint8_t>& bytes, bool little_endian) : bytes_(bytes), little_(little_endian) {}

  void align(size_t n) {
    const size_t offset = pos_ - 4;
    pos_ += (n - offset % n) % n;
  }
  const uint8_t* take(size_t n) {
    if (pos_ + n > bytes_.size()) throw IdlError("CDR payload ends early at byte " + std::to_string(pos_));
    const uint8_t* p = bytes_.data() + pos_;
    pos_ += n;
    return p;
  }
  uint64_t unsigned_of(size_t n) {
    align(n);
    const uint8_t* p = take(n);
    uint64_t v = 0;
    for (size_t k = 0; k < n; ++k) v |= static_cast<uint64_t>(little_ ? p[k] : p[n - 1 - k]) << (8 * k);
    return v;
  }
  size_t pos() const { return pos_; }
  void set_pos(size_t pos) { pos_ = pos; }

 private:
  const std::vector<uint8_t>& bytes_;
  bool little_;
  size_t pos_ = 4;
};

class Writer {
 public:
  Writer() { bytes_ = {0x00, 0x01, 0x00, 0x00}; }  // CDR_LE, no options
  void align(size_t n) {
    const size_t offset = bytes_.size() - 4;
    bytes_.resize(bytes_.size() + (n - offset % n) % n, 0);
  }
  void put_unsigned(uint64_t v, size_t n) {
    align(n);
    for (size_t k = 0; k < n; ++k) bytes_.push_back(static_cast<uint8_t>(v >> (8 * k)));
  }
  void put_bytes(const uint8_t* p, size_t n) { bytes_.insert(bytes_.end(), p, p + n); }
  std::vector<uint8_t> take() { return std::move(bytes_); }

 private:
  std::vector<uint8_t> bytes_;
};

Value decode_type(const Schema& schema, const TypeRef& type, Reader& in, size_t dim);
Value decode_struct(const Schema& schema, const StructDef& def, Reader& in);

Value decode_primitive(const std::string& name, Reader& in) {
  Value v;
  const size_t n = primitive_size(name);
  const uint64_t raw = in.unsigned_of(n);
  if (name == "boolean") {
    // Fast CDR throws on any other byte (its arrays of booleans ignore it: read as false).
    if (raw > 1) throw IdlError("boolean byte " + std::to_string(raw) + " at byte " + std::to_string(in.pos() - 1));
    v.kind = Value::Kind::kBool;
    v.b = raw != 0;
  } else if (name == "float") {
    v.kind = Value::Kind::kFloat;
    float f;
    const uint32_t r32 = static_cast<uint32_t>(raw);
    std::memcpy(&f, &r32, 4);
    v.f = f;
  } else if (name == "double") {
    v.kind = Value::Kind::kFloat;
    std::memcpy(&v.f, &raw, 8);
  } else if (is_signed(name)) {
    v.kind = Value::Kind::kInt;
    const uint64_t sign = 1ull << (8 * n - 1);
    v.i = (n == 8) ? static_cast<int64_t>(raw) : static_cast<int64_t>((raw ^ sign)) - static_cast<int64_t>(sign);
  } else {
    v.kind = Value::Kind::kUInt;
    v.u = raw;
  }
  return v;
}

Value decode_element(const Schema& schema, const TypeRef& type, Reader& in) {
  switch (type.kind) {
    case TypeRef::Kind::kPrimitive:
      return decode_primitive(type.name, in);
    case TypeRef::Kind::kString: {
      const uint32_t length = static_cast<uint32_t>(in.unsigned_of(4));
      const uint8_t* p = in.take(length);
      Value v;
      v.kind = Value::Kind::kString;
      v.s.assign(reinterpret_cast<const char*>(p), length > 0 && p[length - 1] == 0 ? length - 1 : length);
      // An IDL string holds no NUL (the generated code would send it cut at the first one).
      if (v.s.find('\0') != std::string::npos) {
        throw IdlError("string with a NUL inside at byte " + std::to_string(in.pos() - length));
      }
      return v;
    }
    case TypeRef::Kind::kSequence: {
      const uint32_t count = static_cast<uint32_t>(in.unsigned_of(4));
      Value v;
      v.kind = Value::Kind::kList;
      const TypeRef& element = type.element.front();
      if (element.kind == TypeRef::Kind::kPrimitive && primitive_size(element.name) == 1 && element.name != "boolean" &&
          element.array_dims.empty()) {
        const uint8_t* p = in.take(count);
        v.packed_bytes = true;
        v.bytes.assign(p, p + count);
        return v;
      }
      // Guard against a corrupt count before reserving anything.
      if (count > 64u * 1024u * 1024u) throw IdlError("sequence of " + std::to_string(count) + " elements");
      for (uint32_t k = 0; k < count; ++k) v.items.push_back(decode_type(schema, element, in, 0));
      return v;
    }
    case TypeRef::Kind::kStruct: {
      const StructDef* def = schema.find(type.name);
      if (!def) throw IdlError("unknown struct " + type.name);
      return decode_struct(schema, *def, in);
    }
  }
  return {};
}

// `dim` indexes into type.array_dims; past the last dimension the element itself is decoded.
Value decode_type(const Schema& schema, const TypeRef& type, Reader& in, size_t dim) {
  if (dim < type.array_dims.size()) {
    Value v;
    v.kind = Value::Kind::kList;
    for (uint32_t k = 0; k < type.array_dims[dim]; ++k) v.items.push_back(decode_type(schema, type, in, dim + 1));
    return v;
  }
  return decode_element(schema, type, in);
}

Value decode_struct(const Schema& schema, const StructDef& def, Reader& in) {
  Value v;
  v.kind = Value::Kind::kStruct;
  for (const Field& field : def.fields) v.fields.emplace_back(field.name, decode_type(schema, field.type, in, 0));
  return v;
}

void encode_type(const Schema& schema, const TypeRef& type, const Value& value, Writer& out, size_t dim);

void encode_primitive(const std::string& name, const Value& v, Writer& out) {
  const size_t n = primitive_size(name);
  uint64_t raw = 0;
  if (name == "boolean") {
    raw = v.b ? 1 : 0;
  } else if (name == "float") {
    const float f = static_cast<float>(v.f);
    uint32_t r32;
    std::memcpy(&r32, &f, 4);
    raw = r32;
  } else if (name == "double") {
    std::memcpy(&raw, &v.f, 8);
  } else if (is_signed(name)) {
    raw = static_cast<uint64_t>(v.i);
  } else {
    raw = v.u;
  }
  out.put_unsigned(raw, n);
}

void encode_struct(const Schema& schema, const StructDef& def, const Value& value, Writer& out) {
  if (value.kind != Value::Kind::kStruct || value.fields.size() != def.fields.size()) {
    throw IdlError("value does not match struct " + def.scoped_name);
  }
  for (size_t k = 0; k < def.fields.size(); ++k)
    encode_type(schema, def.fields[k].type, value.fields[k].second, out, 0);
}

void encode_element(const Schema& schema, const TypeRef& type, const Value& value, Writer& out) {
  switch (type.kind) {
    case TypeRef::Kind::kPrimitive:
      encode_primitive(type.name, value, out);
      return;
    case TypeRef::Kind::kString:
      out.put_unsigned(value.s.size() + 1, 4);
      out.put_bytes(reinterpret_cast<const uint8_t*>(value.s.c_str()), value.s.size() + 1);
      return;
    case TypeRef::Kind::kSequence:
      if (value.packed_bytes) {
        out.put_unsigned(value.bytes.size(), 4);
        out.put_bytes(value.bytes.data(), value.bytes.size());
      } else {
        out.put_unsigned(value.items.size(), 4);
        for (const Value& item : value.items) encode_type(schema, type.element.front(), item, out, 0);
      }
      return;
    case TypeRef::Kind::kStruct: {
      const StructDef* def = schema.find(type.name);
      if (!def) throw IdlError("unknown struct " + type.name);
      encode_struct(schema, *def, value, out);
      return;
    }
  }
}

void encode_type(const Schema& schema, const TypeRef& type, const Value& value, Writer& out, size_t dim) {
  if (dim < type.array_dims.size()) {
    if (value.items.size() != type.array_dims[dim]) throw IdlError("array value of the wrong length");
    for (const Value& item : value.items) encode_type(schema, type, item, out, dim + 1);
    return;
  }
  encode_element(schema, type, value, out);
}

Value test_type(const Schema& schema, const TypeRef& type, std::mt19937_64& rng, size_t dim);

Value test_primitive(const std::string& name, std::mt19937_64& rng) {
  Value v;
  const size_t n = primitive_size(name);
  if (name == "boolean") {
    v.kind = Value::Kind::kBool;
    v.b = true;  // the default is false
  } else if (name == "float" || name == "double") {
    v.kind = Value::Kind::kFloat;
    // Values exact in float, so float fields compare equal after the round trip.
    v.f = static_cast<double>(static_cast<int>(rng() % 2000) - 1000) / 8.0 + 0.125;
  } else if (is_signed(name)) {
    v.kind = Value::Kind::kInt;
    const int64_t span = n == 1 ? 100 : n == 2 ? 30000 : 1000000000;
    v.i = static_cast<int64_t>(rng() % static_cast<uint64_t>(span)) + 1;
    if (rng() % 2) v.i = -v.i;
  } else {
    v.kind = Value::Kind::kUInt;
    const uint64_t span = n == 1 ? 250 : n == 2 ? 60000 : 4000000000ull;
    v.u = rng() % span + 1;
  }
  return v;
}

Value test_element(const Schema& schema, const TypeRef& type, std::mt19937_64& rng) {
  switch (type.kind) {
    case TypeRef::Kind::kPrimitive:
      return test_primitive(type.name, rng);
    case TypeRef::Kind::kString: {
      Value v;
      v.kind = Value::Kind::kString;
      const size_t length = 1 + rng() % 8;
      for (size_t k = 0; k < length; ++k) v.s.push_back(static_cast<char>('a' + rng() % 26));
      return v;
    }
    case TypeRef::Kind::kSequence: {
      Value v;
      v.kind = Value::Kind::kList;
      const TypeRef& element = type.element.front();
      if (element.kind == TypeRef::Kind::kPrimitive && primitive_size(element.name) == 1 && element.name != "boolean" &&
          element.array_dims.empty()) {
        v.packed_bytes = true;
        const size_t length = 1 + rng() % 64;
        for (size_t k = 0; k < length; ++k) v.bytes.push_back(static_cast<uint8_t>(rng()));
        return v;
      }
      const size_t length = 1 + rng() % 4;
      for (size_t k = 0; k < length; ++k) v.items.push_back(test_type(schema, element, rng, 0));
      return v;
    }
    case TypeRef::Kind::kStruct: {
      const StructDef* def = schema.find(type.name);
      if (!def) throw IdlError("unknown struct " + type.name);
      Value v;
      v.kind = Value::Kind::kStruct;
      for (const Field& field : def->fields) v.fields.emplace_back(field.name, test_type(schema, field.type, rng, 0));
      return v;
    }
  }
  return {};
}

Value test_type(const Schema& schema, const TypeRef& type, std::mt19937_64& rng, size_t dim) {
  if (dim < type.array_dims.size()) {
    Value v;
    v.kind = Value::Kind::kList;
    for (uint32_t k = 0; k < type.array_dims[dim]; ++k) v.items.push_back(test_type(schema, type, rng, dim + 1));
    return v;
  }
  return test_element(schema, type, rng);
}

std::string scalar_text(const Value& v) {
  std::ostringstream out;
  switch (v.kind) {
    case Value::Kind::kBool:
      out << (v.b ? "true" : "false");
      break;
    case Value::Kind::kInt:
      out << v.i;
      break;
    case Value::Kind::kUInt:
      out << v.u;
      break;
    case Value::Kind::kFloat:
      out.precision(17);
      out << v.f;
      break;
    case Value::Kind::kString:
      out << '"' << v.s << '"';
      break;
    default:
      break;
  }
  return out.str();
}

bool is_scalar(const Value& v) { return v.kind != Value::Kind::kList && v.kind != Value::Kind::kStruct; }

void write_text(const Value& v, size_t max_items, int indent, std::ostringstream& out);

void write_list(const Value& v, size_t max_items, int indent, std::ostringstream& out) {
  const std::string pad(indent, ' ');
  if (v.packed_bytes) {
    out << "[" << v.bytes.size() << " bytes:";
    for (size_t k = 0; k < std::min(v.bytes.size(), max_items); ++k) out << " " << static_cast<int>(v.bytes[k]);
    out << (v.bytes.size() > max_items ? " ...]" : "]") << "\n";
    return;
  }
  const bool scalars = !v.items.empty() && is_scalar(v.items.front());
  if (v.items.empty()) {
    out << "[]\n";
  } else if (scalars) {
    out << "[";
    for (size_t k = 0; k < std::min(v.items.size(), max_items); ++k) out << (k ? ", " : "") << scalar_text(v.items[k]);
    if (v.items.size() > max_items) out << ", ... (" << v.items.size() << " in all)";
    out << "]\n";
  } else {
    out << "\n";
    for (size_t k = 0; k < std::min(v.items.size(), max_items); ++k) {
      out << pad << "- ";
      std::ostringstream item;
      write_text(v.items[k], max_items, indent + 2, item);
      std::string text = item.str();
      // First line of the item follows the dash.
      const auto first = text.find_first_not_of(' ');
      out << (first == std::string::npos ? text : text.substr(first));
    }
    if (v.items.size() > max_items) out << pad << "- ... (" << v.items.size() << " in all)\n";
  }
}

void write_text(const Value& v, size_t max_items, int indent, std::ostringstream& out) {
  const std::string pad(indent, ' ');
  if (v.kind == Value::Kind::kStruct) {
    for (const auto& [name, field] : v.fields) {
      out << pad << name << ":";
      if (field.kind == Value::Kind::kStruct) {
        out << "\n";
        write_text(field, max_items, indent + 2, out);
      } else if (field.kind == Value::Kind::kList) {
        out << " ";
        write_list(field, max_items, indent + 2, out);
      } else {
        out << " " << scalar_text(field) << "\n";
      }
    }
  } else if (v.kind == Value::Kind::kList) {
    write_list(v, max_items, indent, out);
  } else {
    out << pad << scalar_text(v) << "\n";
  }
}

}  // namespace

Value decode(const Schema& schema, const StructDef& type, const std::vector<uint8_t>& payload) {
  if (payload.size() < 4) throw IdlError("payload shorter than its encapsulation header");
  if (payload[0] != 0x00 || (payload[1] != 0x00 && payload[1] != 0x01)) {
    throw IdlError("not a plain CDR payload (encapsulation " + std::to_string(payload[0]) + "," +
                   std::to_string(payload[1]) + ")");
  }
  Reader in(payload, payload[1] == 0x01);
  return decode_struct(schema, type, in);
}

std::vector<uint8_t> encode(const Schema& schema, const StructDef& type, const Value& value) {
  Writer out;
  encode_struct(schema, type, value, out);
  return out.take();
}

Value make_test_value(const Schema& schema, const StructDef& type, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Value v;
  v.kind = Value::Kind::kStruct;
  for (const Field& field : type.fields) v.fields.emplace_back(field.name, test_type(schema, field.type, rng, 0));
  return v;
}

std::string to_text(const Value& value, size_t max_items) {
  std::ostringstream out;
  write_text(value, max_items, 0, out);
  return out.str();
}

std::string first_difference(const Value& a, const Value& b, const std::string& path) {
  const std::string here = path.empty() ? "(root)" : path;
  if (a.kind != b.kind) return here + ": kinds differ";
  switch (a.kind) {
    case Value::Kind::kStruct:
      if (a.fields.size() != b.fields.size()) return here + ": field counts differ";
      for (size_t k = 0; k < a.fields.size(); ++k) {
        const std::string sub = path.empty() ? a.fields[k].first : path + "." + a.fields[k].first;
        std::string diff = first_difference(a.fields[k].second, b.fields[k].second, sub);
        if (!diff.empty()) return diff;
      }
      return {};
    case Value::Kind::kList:
      if (a.packed_bytes != b.packed_bytes) return here + ": representations differ";
      if (a.packed_bytes) {
        if (a.bytes.size() != b.bytes.size()) {
          return here + ": " + std::to_string(a.bytes.size()) + " bytes != " + std::to_string(b.bytes.size());
        }
        for (size_t k = 0; k < a.bytes.size(); ++k) {
          if (a.bytes[k] != b.bytes[k]) {
            return here + "[" + std::to_string(k) + "]: " + std::to_string(a.bytes[k]) +
                   " != " + std::to_string(b.bytes[k]);
          }
        }
        return {};
      }
      if (a.items.size() != b.items.size()) {
        return here + ": " + std::to_string(a.items.size()) + " items != " + std::to_string(b.items.size());
      }
      for (size_t k = 0; k < a.items.size(); ++k) {
        std::string diff = first_difference(a.items[k], b.items[k], here + "[" + std::to_string(k) + "]");
        if (!diff.empty()) return diff;
      }
      return {};
    default: {
      const bool equal = a.kind == Value::Kind::kFloat ? (a.f == b.f || (std::isnan(a.f) && std::isnan(b.f)))
                                                       : scalar_text(a) == scalar_text(b);
      return equal ? std::string() : here + ": " + scalar_text(a) + " != " + scalar_text(b);
    }
  }
}

}  // namespace proxfusion::idlcodec
