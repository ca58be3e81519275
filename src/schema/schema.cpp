// The input files' schemas and the docs' tables, from the parameter tables.
#include "pupilxt/schema.hpp"

#include <functional>
#include <map>

#include "pupilxt/assign.hpp"
#include "pupilxt/conditions.hpp"
#include "pupilxt/detector.hpp"
#include "pupilxt/fields.hpp"
#include "pupilxt/io.hpp"
#include "pupilxt/rank.hpp"
#include "pupilxt/sampling.hpp"
#include "pupilxt/search.hpp"
#include "pupilxt/sky.hpp"

namespace pupilxt {

namespace {

using nlohmann::json;

constexpr const char* kDialect = "https://json-schema.org/draft/2020-12/schema";

json ref(const std::string& name) { return {{"$ref", "#/$defs/" + name}}; }

// What every condition document may refer to.
json condition_defs() {
  return {{"condition", fields::object_schema(Condition::field_table(), Condition{})},
          {"physical_conditions", fields::object_schema(PhysicalConditions::field_table(), PhysicalConditions{})},
          {"path_leg", fields::object_schema(PathLeg::field_table(), PathLeg{})}};
}

json document(const std::string& title, json body, json defs = json::object()) {
  body["$schema"] = kDialect;
  body["title"] = title;
  if (!defs.empty()) body["$defs"] = defs;
  return body;
}

// A --config file: a condition's keys and a sampling's in one object (plus a verb's own keys).
json config(const std::string& title, const json& extra) {
  json defs = condition_defs();
  json s = defs["condition"];
  const json sampling = fields::object_schema(Sampling::field_table(), Sampling{});  // alive while iterated
  for (const auto& [key, value] : sampling["properties"].items()) s["properties"][key] = value;
  for (const auto& [key, value] : extra.items()) s["properties"][key] = value;
  return document(title, s, defs);
}

json layout_schema() {
  return {{"type", "object"},
          {"required", {"positions"}},
          {"properties",
           {{"positions", {{"type", "array"}, {"minItems", 2}, {"items", {{"type", "number"}}},
                           {"description", "beam positions in beam diameters, the first at 0, increasing"}}},
            {"grid", {{"type", "number"}, {"exclusiveMinimum", 0}, {"description", "the grid step, beam diameters"}}},
            {"name", {{"type", "string"}}},
            {"instrument", {{"type", "string"}}},
            {"reference", {{"type", "string"}}},
            {"units", {{"type", "string"}}},
            {"kind", {{"type", "string"}}}}}};
}

const std::map<std::string, std::function<json()>>& schemas() {
  static const std::map<std::string, std::function<json()>> kSchemas = {
      {"config",
       [] {
         json detector = fields::object_schema(Detector::field_table(), Detector{});
         detector["description"] = "evaluate and rank only: the detector (docs/detector.md), as --magnitude and its flags";
         return config("pupilxt --config (evaluate, rank, assign)", {{"detector", detector}});
       }},
      {"simulate-config",
       [] {
         return config("pupilxt simulate --config",
                       {{"separation", {{"type", "number"}, {"description", "beam separation in beam diameters (0: the paper's)"}}}});
       }},
      {"condition", [] { return document("one pupilxt condition", ref("condition"), condition_defs()); }},
      {"conditions",
       [] {
         const json list = {{"type", "array"}, {"minItems", 1}, {"items", ref("condition")}};
         return document("pupilxt --conditions (an envelope)",
                         {{"anyOf", {ref("condition"), list,
                                     {{"type", "object"}, {"required", {"conditions"}}, {"properties", {{"conditions", list}}}}}}},
                         condition_defs());
       }},
      {"physical",
       [] {
         json defs = condition_defs();
         return document("pupilxt conditions --config (physical units)", ref("physical_conditions"), defs);
       }},
      {"array",
       [] {
         return document("pupilxt --array file", fields::object_schema(Array::field_table(), Array{}),
                         {{"station", fields::object_schema(Station::field_table(), Station{})}});
       }},
      {"target", [] { return document("pupilxt --target file", fields::object_schema(Target::field_table(), Target{})); }},
      {"layout", [] { return document("pupilxt --layout file (and a catalogue entry)", layout_schema()); }},
      {"candidates",
       [] {
         const json item = {{"anyOf", {{{"type", "string"}, {"description", "a catalogue key or a comma list"}},
                                       ref("layout"),
                                       {{"type", "object"}, {"required", {"layout"}}, {"properties", {{"layout", ref("layout")}}}}}}};
         const json list = {{"type", "array"}, {"minItems", 1}, {"items", item}};
         return document("pupilxt rank --candidates",
                         {{"anyOf", {list, {{"type", "object"}, {"required", {"layouts"}}, {"properties", {{"layouts", list}}}}}}},
                         {{"layout", layout_schema()}});
       }},
  };
  return kSchemas;
}

// The Python stub's lines of a table's plain fields, the attributes the binding makes from it
// (python/src/physics.cpp bind_fields): "    key: float" per field, in table order; the build writes
// them into the package's __init__.pyi (cmake/stub.cmake), so a new field needs no stub line.
template <class Owner>
std::string stub_lines(Table<Owner> table) {
  static constexpr const char* kTypes[] = {"", "float", "int", "int", "bool", "str", "List[float]"};
  std::string out;
  for (const Field<Owner>& f : table)
    if (f.member.index() != 0) out += "    " + std::string(f.key) + ": " + kTypes[f.member.index()] + "\n";
  return out;
}

// A parameter set's docs table, or (`stub`) its Python stub lines.
template <class Owner>
std::string table_text(bool stub, Table<Owner> table, const Owner& defaults) {
  return stub ? stub_lines(table) : fields::markdown(table, defaults);
}

const std::map<std::string, std::function<std::string(bool)>>& tables() {
  static const RankOptions kRank;
  static const SearchOptions kSearch;
  static const std::map<std::string, std::function<std::string(bool)>> kTables = {
      {"condition", [](bool stub) { return table_text(stub, Condition::field_table(), Condition{}); }},
      {"sampling", [](bool stub) { return table_text(stub, Sampling::field_table(), Sampling{}); }},
      {"physical", [](bool stub) { return table_text(stub, PhysicalConditions::field_table(), PhysicalConditions{}); }},
      {"path-leg", [](bool stub) { return table_text(stub, PathLeg::field_table(), PathLeg{}); }},
      {"array", [](bool stub) { return table_text(stub, Array::field_table(), Array{}); }},
      {"station", [](bool stub) { return table_text(stub, Station::field_table(), Station{}); }},
      {"target", [](bool stub) { return table_text(stub, Target::field_table(), Target{}); }},
      {"assign", [](bool stub) { return table_text(stub, AssignOptions::field_table(), AssignOptions{}); }},
      {"telescope-paths",
       [](bool stub) { return table_text(stub, TelescopePathOptions::field_table(), TelescopePathOptions{}); }},
      {"detector", [](bool stub) { return table_text(stub, Detector::field_table(), Detector{}); }},
      {"rank", [](bool stub) { return table_text(stub, RankOptions::field_table(), kRank); }},
      {"search", [](bool stub) { return table_text(stub, SearchOptions::field_table(), kSearch); }},
  };
  return kTables;
}

template <class Map>
std::vector<std::string> names_of(const Map& map) {
  std::vector<std::string> out;
  for (const auto& [name, make] : map) out.push_back(name);
  return out;
}

template <class Map>
std::string joined_names(const Map& map) {
  std::string out;
  for (const std::string& name : names_of(map)) out += (out.empty() ? "" : ", ") + name;
  return out;
}

}  // namespace

std::vector<std::string> schema_names() { return names_of(schemas()); }
std::vector<std::string> table_names() { return names_of(tables()); }

json input_schema(const std::string& name) {
  const auto found = schemas().find(name);
  if (found == schemas().end()) throw InputError("schema", "'" + name + "' is not a document pupilxt reads", joined_names(schemas()));
  return found->second();
}

namespace {
std::string table_of(const std::string& name, const std::string& field, bool stub) {
  const auto found = tables().find(name);
  if (found == tables().end()) throw InputError(field, "'" + name + "' is not a parameter set", joined_names(tables()));
  return found->second(stub);
}
}  // namespace

std::string options_table(const std::string& name) { return table_of(name, "table", false); }

std::string stub_fields(const std::string& name) { return table_of(name, "stub", true); }

}  // namespace pupilxt
