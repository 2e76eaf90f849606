#pragma once
// Schema-driven CDR (XCDR1, as Fast DDS 2.x puts on the wire) encoding and decoding of any IDL
// struct known to a Schema, through a generic value tree.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "proxfusion/idlcodec/idl_schema.h"

namespace proxfusion::idlcodec {

struct Value {
  enum class Kind { kBool, kInt, kUInt, kFloat, kString, kList, kStruct };
  Kind kind = Kind::kStruct;
  bool b = false;
  int64_t i = 0;
  uint64_t u = 0;
  double f = 0.0;
  std::string s;
  std::vector<Value> items;                           // sequences and arrays
  std::vector<std::pair<std::string, Value>> fields;  // structs, in IDL order
  /// For byte sequences the items are kept packed here instead (images are megabytes).
  std::vector<uint8_t> bytes;
  bool packed_bytes = false;
};

/// Decodes a serialized payload (with its 4-byte encapsulation header). Throws IdlError when the
/// bytes end early or the encapsulation is not plain CDR.
Value decode(const Schema& schema, const StructDef& type, const std::vector<uint8_t>& payload);
/// Encodes little-endian CDR with the encapsulation header.
std::vector<uint8_t> encode(const Schema& schema, const StructDef& type, const Value& value);

/// A value of `type` where every field holds something other than its default, drawn from
/// `seed`: strings of a few letters, sequences of 1-4 elements (byte sequences of 1-64 bytes).
Value make_test_value(const Schema& schema, const StructDef& type, uint64_t seed);

/// YAML-like text, one field a line. Sequences longer than `max_items` are abbreviated.
std::string to_text(const Value& value, size_t max_items = 16);

/// Empty when equal; else the path of the first difference and both values, e.g.
/// "header.stamp.sec: 12 != 13".
std::string first_difference(const Value& a, const Value& b, const std::string& path = "");

}  // namespace proxfusion::idlcodec
