// `recoil help [TOPIC]`: the help of recoil (no topic), of a command (`recoil help simulate`,
// the same as `recoil simulate --help`) or of the run limits (`recoil help limits`: every
// --max-<name> option, which each command takes but lists only where it bounds the work).
#include <iostream>

#include "app/commands.h"
#include "common/error.h"
#include "common/text.h"

namespace recoil::app {

Command register_help(CLI::App& cli, const std::string&) {
  auto topic = std::make_shared<std::string>();
  auto* sub = cli.add_subcommand(
      "help",
      "print the help of recoil, of a command (recoil help simulate) or of the run limits (recoil help limits)");
  sub->add_option("topic", *topic, "a command, or 'limits' (every --max-<name> option)");
  return {sub, [&cli, topic] {
            if (topic->empty()) {
              // Not cli.help(): that is the help of the chosen command, this one.
              std::cout << cli.get_formatter()->make_help(&cli, "recoil", CLI::AppFormatMode::Normal);
              return 0;
            }
            if (*topic == "limits") {
              std::cout << limits_help();
              return 0;
            }
            std::vector<std::string> topics{"limits"};
            for (CLI::App* s : cli.get_subcommands([](CLI::App*) { return true; })) {
              if (s->get_name() == *topic) {
                std::cout << s->help("recoil");
                return 0;
              }
              topics.push_back(s->get_name());
            }
            const auto near = text::nearest(*topic, topics);
            throw InputError("help: unknown topic '" + text::echo(*topic) + "'" +
                             (near ? "; did you mean '" + *near + "'?" : "") +
                             " (the topics: limits and the commands)");
          }};
}

}  // namespace recoil::app
