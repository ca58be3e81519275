#pragma once
// JSON Schemas (draft 2020-12) of every file a user gives pupilxt, made from the parameter tables
// (pupilxt/fields.hpp), so that an editor can check a file before a run and the schema cannot
// drift from what the program accepts; and the docs' option tables, made from the same tables.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace pupilxt {

// The documents a schema exists for: config, simulate-config, condition, conditions, physical,
// array, target, layout, candidates.
std::vector<std::string> schema_names();
// The schema of `name` (one of schema_names(); InputError naming "schema" otherwise).
nlohmann::json input_schema(const std::string& name);
// The parameter sets with an options table in the docs: condition, sampling, physical, path-leg,
// array, station, target, assign, detector, rank.
std::vector<std::string> table_names();
// The Markdown table of one parameter set (| key | meaning, accepted range (default) |).
std::string options_table(const std::string& name);
// The Python stub lines of one parameter set's plain fields ("    alpha: float"), which the build
// writes into the package's __init__.pyi; InputError naming "stub" for an unknown name.
std::string stub_fields(const std::string& name);

}  // namespace pupilxt
