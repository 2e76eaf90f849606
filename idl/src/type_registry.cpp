#include <fastdds/dds/topic/TopicDataType.hpp>
#include <memory>

#include "proxfusion/idl/type_info.h"

namespace proxfusion::idl {

TypeInfo make_type_info(const std::string& cpp_name, void* (*new_topic_data_type)()) {
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> probe(
      static_cast<eprosima::fastdds::dds::TopicDataType*>(new_topic_data_type()));
  return TypeInfo{cpp_name, probe->getName(), new_topic_data_type};
}

const TypeInfo* find_type_by_dds_name(const std::string& dds_name) {
  for (const TypeInfo* info : all_types()) {
    if (info->dds_name == dds_name) return info;
  }
  return nullptr;
}

}  // namespace proxfusion::idl
