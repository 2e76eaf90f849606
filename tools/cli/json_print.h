#pragma once
// The JSON every `proxfusion` command prints: the report messages (idl/proto) stay the contract,
// this printer shapes them for people and for jq, the same way for every command:
//   - keys are the proto field names (snake_case), lists under a plural name (`objects`, not
//     protobuf's `object`), renamed keys carry their unit where it is not an SI base unit
//     (`corners_px`, `tag_size_m`, `elapsed_ms`); the renames are the table in json_print.cpp;
//   - numbers are JSON numbers, 64-bit counts included (protobuf's JSON mapping prints them as
//     strings); NaN and infinities are null; doubles round-trip (shortest form);
//   - a field that is not set is left out (not applicable), a list is always there, `[]` when
//     empty; enums by name;
//   - indented by two spaces; small messages of scalars (points, vectors, quaternions) on one line.
#include <google/protobuf/message.h>

#include <string>

namespace proxfusion::cli {

/// `message` as indented JSON, ending with a newline.
std::string to_json(const google::protobuf::Message& message);
/// The key `field` gets in to_json()'s output.
std::string json_key(const google::protobuf::FieldDescriptor& field);
/// Reads to_json()'s output back into `message` (tests, and scripts in C++ that read the output
/// of a command); unknown keys are errors. Numbers pass through doubles: integers above 2^53
/// (no count of the reports comes near) lose their last digits, as in jq or JavaScript.
/// Returns false and says why in `error`.
bool from_json(const std::string& json, google::protobuf::Message* message, std::string* error);

}  // namespace proxfusion::cli
