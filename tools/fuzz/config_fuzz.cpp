// libFuzzer target: bytes as a config textproto, loaded the way run_service() and the tools load
// one (ConfigFile: parse, the (rules) checks, field locations for error messages, override files).
// The schema is the one the text names on its "# proto-message:" line, as every shipped file
// does (the seeds are the shipped files); else one of the shipped files' schemas, chosen by the
// first byte. A loaded config must print (--print-config) to text that loads again to the same
// message. Any crash, hang or sanitizer report is a bug; a ConfigError is the expected outcome.
#include <dirent.h>
#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>
#include <google/protobuf/text_format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "proxfusion/common/config.h"

namespace {

namespace gp = google::protobuf;

std::vector<const gp::Descriptor*> g_schemas;

const gp::Descriptor* find_schema(const std::string& name) {
  return gp::DescriptorPool::generated_pool()->FindMessageTypeByName(name);
}

std::string declared_message(const std::string& text) {
  static const std::regex header("^#\\s*proto-message:\\s*([A-Za-z0-9_.]+)\\s*$");
  size_t start = 0;
  for (int line = 0; line < 5 && start < text.size(); ++line) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::smatch match;
    const std::string current = text.substr(start, end - start);
    if (std::regex_match(current, match, header)) return match[1];
    start = end + 1;
  }
  return {};
}

// Field paths ("a.b[2].c") of everything set in `message`, as services pass them to fail().
void collect_paths(const gp::Message& message, const std::string& prefix, std::vector<std::string>* out, int depth) {
  if (depth > 8 || out->size() > 200) return;
  const gp::Reflection* r = message.GetReflection();
  std::vector<const gp::FieldDescriptor*> fields;
  r->ListFields(message, &fields);
  for (const gp::FieldDescriptor* field : fields) {
    const std::string path = prefix.empty() ? field->name() : prefix + "." + field->name();
    if (!field->is_repeated()) {
      out->push_back(path);
      if (field->cpp_type() == gp::FieldDescriptor::CPPTYPE_MESSAGE) {
        collect_paths(r->GetMessage(message, field), path, out, depth + 1);
      }
      continue;
    }
    const int count = r->FieldSize(message, field);
    for (int k = 0; k < count && k < 4; ++k) {
      const std::string at = path + "[" + std::to_string(k) + "]";
      out->push_back(at);
      if (field->cpp_type() == gp::FieldDescriptor::CPPTYPE_MESSAGE) {
        collect_paths(r->GetRepeatedMessage(message, field, k), at, out, depth + 1);
      }
    }
    out->push_back(path + "[" + std::to_string(count + 3) + "]");  // an index past the end
  }
}

void write_file(const std::string& path, const std::string& text) {
  if (FILE* file = std::fopen(path.c_str(), "wb")) {
    std::fwrite(text.data(), 1, text.size(), file);
    std::fclose(file);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // The schemas of every shipped text file (as shipped_config_test finds them).
  std::set<std::string> names;
  for (const char* folder : {"deploy/config", "deploy/launch", "deploy/scenes"}) {
    const std::string dir = std::string(PROXFUSION_SOURCE_DIR) + "/" + folder;
    DIR* handle = opendir(dir.c_str());
    if (!handle) continue;
    while (const dirent* entry = readdir(handle)) {
      const std::string name = entry->d_name;
      if (name.size() < 10 || name.substr(name.size() - 10) != ".textproto") continue;
      std::ifstream in(dir + "/" + name);
      const std::string head((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      const std::string type = declared_message(head.substr(0, 2000));
      if (!type.empty()) names.insert(type);
    }
    closedir(handle);
  }
  for (const std::string& name : names) {
    if (const gp::Descriptor* d = find_schema(name)) g_schemas.push_back(d);
  }
  if (g_schemas.empty()) {
    std::fprintf(stderr, "config_fuzz: no schema found under %s/deploy\n", PROXFUSION_SOURCE_DIR);
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  // "#---" on a line of its own splits the input into the base file and an override file.
  std::string base = bytes, over;
  const size_t split = bytes.find("\n#---\n");
  if (split != std::string::npos) {
    base = bytes.substr(0, split + 1);
    over = bytes.substr(split + 6);
  }
  const gp::Descriptor* schema = find_schema(declared_message(base));
  if (!schema) schema = g_schemas[(size ? data[0] : 0) % g_schemas.size()];
  std::unique_ptr<gp::Message> message(gp::MessageFactory::generated_factory()->GetPrototype(schema)->New());

  std::unique_ptr<proxfusion::ConfigFile> file;
  try {
    file =
        std::make_unique<proxfusion::ConfigFile>(proxfusion::ConfigFile::parse(base, "fuzz.textproto", message.get()));
  } catch (const proxfusion::ConfigError&) {
    return 0;
  }

  // Error locations of every field that is set, and of some that are not.
  std::vector<std::string> paths;
  collect_paths(*message, "", &paths, 0);
  paths.push_back("no_such_field.x");
  paths.push_back("");
  for (const std::string& path : paths) {
    (void)file->location(path);
    try {
      file->fail(path, "fuzz");
    } catch (const proxfusion::ConfigError&) {
    }
  }

  // --print-config: what a loaded config prints loads again to the same message.
  std::string printed;
  if (!gp::TextFormat::PrintToString(*message, &printed)) std::abort();
  std::unique_ptr<gp::Message> again(message->New());
  try {
    (void)proxfusion::ConfigFile::parse(printed, "printed.textproto", again.get());
  } catch (const proxfusion::ConfigError& error) {
    std::fprintf(stderr, "config_fuzz: a loaded config does not load again once printed: %s\n%s\n", error.what(),
                 printed.c_str());
    std::abort();
  }
  std::string a, b;
  message->SerializeToString(&a);
  again->SerializeToString(&b);
  if (a != b) {
    std::fprintf(stderr, "config_fuzz: printing and loading again changes the config:\n%s\n", printed.c_str());
    std::abort();
  }

  if (!over.empty()) {
    static const std::string dir = "/tmp/proxfusion_config_fuzz_" + std::to_string(getpid());
    static const bool made = [] { return std::system(("mkdir -p " + dir).c_str()) == 0; }();
    if (!made) return 0;
    write_file(dir + "/base.textproto", base);
    write_file(dir + "/over.textproto", over);
    try {
      (void)proxfusion::ConfigFile::load(dir + "/base.textproto", message.get(), {dir + "/over.textproto"});
    } catch (const proxfusion::ConfigError&) {
    }
  }
  return 0;
}
