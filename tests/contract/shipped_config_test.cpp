// Every text-format file the project ships (service configs, launch systems, scenes) loads and
// passes validation against the schema named on its first lines:
//   # proto-message: proxfusion.pb.PerceptionConfig
#include <dirent.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <regex>

#include "proxfusion/common/config.h"

namespace proxfusion {
namespace {

namespace gp = google::protobuf;

std::vector<std::string> shipped_files() {
  std::vector<std::string> files;
  for (const char* folder : {"deploy/config", "deploy/config/cam1", "deploy/launch", "deploy/scenes"}) {
    const std::string dir = std::string(PROXFUSION_SOURCE_DIR) + "/" + folder;
    DIR* handle = opendir(dir.c_str());
    if (!handle) continue;
    while (dirent* entry = readdir(handle)) {
      const std::string name = entry->d_name;
      if (name.size() > 10 && name.substr(name.size() - 10) == ".textproto") files.push_back(dir + "/" + name);
    }
    closedir(handle);
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string declared_message(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  const std::regex header("^#\\s*proto-message:\\s*([A-Za-z0-9_.]+)\\s*$");
  for (int i = 0; i < 5 && std::getline(in, line); ++i) {
    std::smatch match;
    if (std::regex_match(line, match, header)) return match[1];
  }
  return {};
}

TEST(ShippedConfig, EveryFileNamesItsSchemaAndLoads) {
  const auto files = shipped_files();
  ASSERT_FALSE(files.empty());
  for (const std::string& path : files) {
    SCOPED_TRACE(path);
    const std::string type = declared_message(path);
    ASSERT_FALSE(type.empty()) << "no '# proto-message:' header";
    const gp::Descriptor* descriptor = gp::DescriptorPool::generated_pool()->FindMessageTypeByName(type);
    ASSERT_NE(descriptor, nullptr) << "unknown message " << type;
    std::unique_ptr<gp::Message> message(gp::MessageFactory::generated_factory()->GetPrototype(descriptor)->New());
    // A camera chain's folder (deploy/config/cam1) holds overrides: each loads merged over the
    // shipped config of the same name, as its compose service loads it.
    const std::string folder = path.substr(0, path.rfind('/'));
    const bool is_override =
        folder.substr(folder.rfind('/') + 1) != "config" &&
        folder.substr(0, folder.rfind('/')) == std::string(PROXFUSION_SOURCE_DIR) + "/deploy/config";
    const std::string base = folder.substr(0, folder.rfind('/')) + path.substr(path.rfind('/'));
    EXPECT_NO_THROW({
      try {
        if (is_override)
          ConfigFile::load(base, message.get(), {path});
        else
          ConfigFile::load(path, message.get());
      } catch (const ConfigError& error) {
        ADD_FAILURE() << error.what();
        throw;
      }
    });
    if (!is_override) continue;
    // Every topic of a chain is its own (rt/<chain>/...): one left at the first chain's name
    // would wire the two chains together. The inputs both chains share are listed.
    const std::string chain = folder.substr(folder.rfind('/') + 1);
    std::string text;
    gp::TextFormat::PrintToString(*message, &text);
    const std::regex topic("\"(rt/[^\"]*)\"");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), topic); it != std::sregex_iterator(); ++it) {
      const std::string name = (*it)[1];
      const bool shared = name == "rt/robot/arm/state" || name == "rt/sim/camera/rgbd";
      EXPECT_TRUE(shared || name.rfind("rt/" + chain + "/", 0) == 0) << name << " is not under rt/" << chain << "/";
    }
  }
}

}  // namespace
}  // namespace proxfusion
