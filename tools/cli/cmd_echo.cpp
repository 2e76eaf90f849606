// proxfusion echo TOPIC [--count N] [--timeout SECONDS] [--max-items K] [DDS options]
// Prints the samples of a topic as text, whatever its type, by decoding them with the project's
// IDL (the same files fastddsgen compiles).
#include <iostream>

#include "cli.h"
#include "proxfusion/idlcodec/cdr_codec.h"
#include "proxfusion/transport/qos.h"

namespace proxfusion::cli {

namespace {

constexpr const char* kUsage =
    "usage: proxfusion echo TOPIC [--count N] [--timeout SECONDS] [--max-items K] [--domain N] [--profile NAME]\n"
    "                       [--profiles FILE]\n"
    "  prints the samples of TOPIC as text (--count 0: until Ctrl-C); --timeout: how long to wait for a writer\n";

int run_echo(Args args) {
  const long count = static_cast<long>(to_integer("--count", take_option(args, "--count", "0"), 0, 1000000000));
  const std::string timeout_text = take_option(args, "--timeout", "5");
  const std::chrono::milliseconds timeout = to_duration("--timeout", timeout_text);
  const size_t max_items =
      static_cast<size_t>(to_integer("--max-items", take_option(args, "--max-items", "16"), 0, 100000000));
  DdsOptions options = take_dds_options(args, "proxfusion-cli/echo");
  expect_positional(args, 1, "TOPIC");
  const std::string topic = args[0];
  const idlcodec::Schema schema = idlcodec::load_project_schema();
  Executor executor;
  Diagnostics diagnostics;
  DdsNode node(options, executor, diagnostics);

  // The type comes from discovery: wait until some writer on the topic is seen.
  DdsNode::DiscoveredTopic found;
  const bool seen = executor.spin_until(
      [&] {
        for (const auto& t : node.discovered_topics()) {
          if (t.name == topic && t.writers > 0) {
            found = t;
            return true;
          }
        }
        return false;
      },
      timeout);
  if (!seen) {
    std::cerr << "proxfusion echo: no writer of " << topic << " seen on domain " << options.domain_id << " within "
              << timeout_text << " s\n";
    return 1;
  }
  const idl::TypeInfo* type = idl::find_type_by_dds_name(found.type);
  const idlcodec::StructDef* def = schema.find_by_dds_name(found.type);
  if (!type || !def) {
    std::cerr << "proxfusion echo: " << topic << " carries " << found.type << ", which is not a proxfusion IDL type\n";
    return 1;
  }
  long printed = 0;
  auto reader = node.subscribe_erased(
      topic, *type, found.transient_local ? qos::kLatched : qos::kSensor,
      [&](const void* sample) {
        std::cout << "--- " << topic << " (" << found.type << ") #" << ++printed << "\n";
        try {
          std::cout << idlcodec::to_text(idlcodec::decode(schema, *def, serialize_sample(*type, sample)), max_items);
        } catch (const idlcodec::IdlError& error) {
          std::cout << "(cannot decode: " << error.what() << ")\n";
        }
        std::cout.flush();
        if (count > 0 && printed >= count) executor.stop();
      },
      SubscribeOptions{64});
  executor.spin();
  return 0;
}

}  // namespace

const Command kEchoCommand = {"echo", "print the samples of a topic as text", kUsage, run_echo};

}  // namespace proxfusion::cli
