#pragma once
// Run-time description of one IDL type, so that code which moves samples (the DDS transport, the
// in-process fake, `proxfusion echo`) can handle every type without Fast DDS headers in the
// headers that services include. The specialisations of type_info<T>() are generated from the
// IDL (see cmake/ProxfusionTypeRegistry.cmake).
#include <string>
#include <vector>

namespace proxfusion::idl {

struct TypeInfo {
  std::string cpp_name;  ///< e.g. "sensor_msgs::msg::Image"
  std::string dds_name;  ///< the registered DDS type name, e.g. "sensor_msgs::msg::dds_::Image_"
  /// Returns a new eprosima::fastdds::dds::TopicDataType* (as void*, owned by the caller).
  void* (*new_topic_data_type)() = nullptr;
};

/// Builds a TypeInfo, reading the DDS name from the generated type support itself.
TypeInfo make_type_info(const std::string& cpp_name, void* (*new_topic_data_type)());

/// The TypeInfo of IDL type T. Declared for every IDL struct in proxfusion_idl_types.h.
template <class T>
const TypeInfo& type_info();

/// Every IDL type of the project, in IDL order.
const std::vector<const TypeInfo*>& all_types();

/// The type with this DDS name, or nullptr.
const TypeInfo* find_type_by_dds_name(const std::string& dds_name);

}  // namespace proxfusion::idl
