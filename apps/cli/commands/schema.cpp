// dfmrac schema [KIND]: every key of every input file kind (the text of docs/schema.md).
#include "dfmrac/config/schema.hpp"

#include <cstdio>
#include <memory>
#include <string>

#include "command.hpp"

namespace dfmrac::cli {

Command add_schema(CLI::App& app) {
  auto kind = std::make_shared<std::string>();
  Command c;
  c.app = app.add_subcommand("schema", "Print every key of every input file kind (the text of docs/schema.md)");
  c.app->add_option("kind", *kind, "Only this kind: scenario, study, tune, batch or margin");
  c.run = [kind](const Context&) {
    std::fputs(schema_markdown(*kind).c_str(), stdout);
    return 0;
  };
  return c;
}

}  // namespace dfmrac::cli
