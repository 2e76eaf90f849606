#pragma once
// A reader for the subset of OMG IDL that DDS type definitions use (modules, structs, typedefs,
// constants, sequences, bounded strings, arrays, annotations), and a description of the types it
// finds. It serves three purposes:
//   - the contract test compares proxfusion's IDL with the ROS 2 reference IDL (names, types,
//     order);
//   - `proxfusion echo` prints samples of any type as text;
//   - the round-trip test fills samples of every type with values and compares them field by field.
// It is not a general IDL compiler: unions, enums with explicit values, inheritance and
// interfaces are rejected with an error naming the file and line.
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace proxfusion::idlcodec {

class IdlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TypeRef {
  enum class Kind { kPrimitive, kString, kStruct, kSequence };
  Kind kind = Kind::kPrimitive;
  std::string name;                  ///< primitive name ("uint8", "double", ...) or struct scoped name
  std::vector<TypeRef> element;      ///< for sequences: one element type
  uint32_t bound = 0;                ///< for bounded strings and sequences (0: unbounded)
  std::vector<uint32_t> array_dims;  ///< non-empty for arrays: dimensions, outermost first
  /// Canonical spelling, e.g. "double[9]", "sequence<uint8>", "string<10>", "std_msgs::msg::Header".
  std::string canonical() const;
};

struct Field {
  std::string name;
  TypeRef type;
  bool key = false;
};

struct StructDef {
  std::string scoped_name;  ///< "sensor_msgs::msg::Image"
  std::vector<Field> fields;
  std::string file;  ///< where it was defined
  int line = 0;
  bool keyed() const;
};

struct ConstantDef {
  std::string scoped_name;  ///< "sensor_msgs::msg::PointField_Constants::FLOAT32"
  std::string type;
  std::string value;  ///< as written
};

class Schema {
 public:
  /// Parses a file and, once each, the files it #includes (searched in `include_dirs`).
  void parse_file(const std::string& path, const std::vector<std::string>& include_dirs);
  /// Parses IDL text; `name` appears in errors.
  void parse_text(const std::string& text, const std::string& name, const std::vector<std::string>& include_dirs = {});

  const std::vector<StructDef>& structs() const { return structs_; }
  const std::vector<ConstantDef>& constants() const { return constants_; }
  /// By scoped name ("sensor_msgs::msg::Image"), or nullptr.
  const StructDef* find(const std::string& scoped_name) const;
  /// By the DDS name that fastddsgen -typeros2 registers ("sensor_msgs::msg::dds_::Image_").
  const StructDef* find_by_dds_name(const std::string& dds_name) const;

 private:
  friend class Parser;
  void add_struct(StructDef def);
  std::vector<StructDef> structs_;
  std::vector<ConstantDef> constants_;
  std::map<std::string, TypeRef> typedefs_;
  std::map<std::string, size_t> struct_index_;
  std::vector<std::string> parsed_files_;
};

/// The DDS type name fastddsgen -typeros2 gives a struct: "a::msg::B" -> "a::msg::dds_::B_".
std::string ros2_dds_name(const std::string& scoped_name);

/// Loads every .idl file of the project (the directories compiled in as PROXFUSION_IDL_DIRS, or
/// those of the PROXFUSION_IDL_PATH environment variable, ':'-separated).
Schema load_project_schema();

}  // namespace proxfusion::idlcodec
