// `pupilxt schema [NAME]`: the JSON Schema of an input file, or the docs' table of a parameter set
// (`--table NAME`), both made from the parameter tables; no NAME lists what there is.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "cli/commands.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/schema.hpp"

namespace pupilxt::cli {

namespace {

struct SchemaArguments {
  std::string name, table, stub, output_path, all_folder;
};

// Every schema as FOLDER/NAME.schema.json, all or none.
void write_all(const std::string& folder) {
  create_folders(folder, "schema folder");
  OutputBatch batch;
  for (const std::string& name : schema_names())
    batch.stage(std::filesystem::path(folder) / (name + ".schema.json"), json_text(input_schema(name), 2) + "\n");
  batch.commit();
}

std::string listing() {
  std::string text = "schemas (pupilxt schema NAME):";
  for (const std::string& name : schema_names()) text += " " + name;
  text += "\ntables (pupilxt schema --table NAME):";
  for (const std::string& name : table_names()) text += " " + name;
  return text + "\n";
}

}  // namespace

void add_schema_command(CLI::App& app, CommandContext& context) {
  auto arguments = std::make_shared<SchemaArguments>();
  CLI::App* command = app.add_subcommand("schema", "Print the JSON Schema (draft 2020-12) of an input file, or a parameter "
                                                   "set's options table (Markdown), made from the parameter tables");
  command->add_option("name", arguments->name, "config, simulate-config, condition, conditions, physical, array, target, "
                                               "layout or candidates (none: list them)");
  auto* table = command->add_option("--table", arguments->table, "print this parameter set's options table instead");
  table->excludes(command->get_option("name"));
  command->add_option("--stub", arguments->stub,
                      "print the Python stub lines of this parameter set's fields instead (the build writes them into "
                      "the package's __init__.pyi)")
      ->excludes(table)->excludes(command->get_option("name"));
  command->add_option("-o,--output", arguments->output_path, "write it to this file (atomically) instead of stdout");
  command->add_option("--write-all", arguments->all_folder, "write every schema into this folder as NAME.schema.json")
      ->excludes(table)->excludes(command->get_option("name"));
  command->callback([arguments, &context] {
    if (!context.is_root()) return;
    check_outputs({}, {{"--output", arguments->output_path}});
    if (!arguments->all_folder.empty()) return write_all(arguments->all_folder);
    const std::string text = !arguments->stub.empty()  ? stub_fields(arguments->stub)
                             : !arguments->table.empty() ? options_table(arguments->table)
                             : !arguments->name.empty() ? json_text(input_schema(arguments->name), 2) + "\n"
                                                        : listing();
    if (arguments->output_path.empty()) std::cout << text;
    else write_text_atomically(arguments->output_path, text);
  });
}

}  // namespace pupilxt::cli
