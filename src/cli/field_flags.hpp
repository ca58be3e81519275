#pragma once
// Command-line flags made from a parameter table (pupilxt/fields.hpp): one flag per plain field,
// spelled "--" + the key with '-' for '_' unless the table says otherwise, its help the table's
// words with the range and the preset's value, and what was typed read and range-checked under
// the flag's own name. A front end adds only the flags whose meaning is not one field's value.
#include <deque>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "pupilxt/fields.hpp"

namespace pupilxt::cli {

// A comma list of reals: no empty items (a trailing comma is a typo, not "no more values");
// InputError(field, ..., accepted) otherwise.
std::vector<double> parse_list(const std::string& text, const std::string& field, const std::string& accepted);
// A whole integer as typed (no sign for an unsigned target is checked by the range).
long long parse_integer(const std::string& text, const std::string& field, const std::string& accepted);

// The flags a parameter key may be typed as on some subcommand: "--" + the dashed key, and the
// spelling any parameter table gives that key (memory_limit_gib: --memory-limit).
std::vector<std::string> flags_of_key(const std::string& key);

template <class Owner>
class FieldFlags {
 public:
  void add_to(CLI::App& command, Table<Owner> table, const Owner& preset) {
    for (const Field<Owner>& f : table) {
      if (f.member.index() == 0 || f.member.index() == 5 || fields::flag_name(f.key, f.flag).empty()) continue;  // the front end's own
      Flag& flag = flags_.emplace_back();
      flag.field = &f;
      flag.name = fields::flag_name(f.key, f.flag);
      // Errors name the flag as typed, and the key too where the flag spells it otherwise.
      flag.label = flag.name == fields::flag_name(f.key, nullptr) ? flag.name : flag.name + " (" + f.key + ")";
      flag.option = f.member.index() == 4 ? command.add_flag(flag.name, flag.set, f.help)
                                          : command.add_option(flag.name, flag.text, fields::help(f, preset));
    }
  }
  std::vector<CLI::Option*> options() const {
    std::vector<CLI::Option*> out;
    for (const Flag& flag : flags_) out.push_back(flag.option);
    return out;
  }
  // The flags given onto `owner`, each read as its field's type and checked against its range
  // under the flag's name (after all of them are applied: a range may depend on another field).
  void apply_to(Owner& owner) const {
    for (const Flag& flag : flags_)
      if (flag.option->count() > 0) read(flag, owner);
    for (const Flag& flag : flags_)
      if (flag.option->count() > 0) fields::check_one(*flag.field, owner, flag.label);
  }

 private:
  struct Flag {
    const Field<Owner>* field = nullptr;
    std::string name, text, label;
    bool set = false;
    CLI::Option* option = nullptr;
  };
  static void read(const Flag& flag, Owner& owner) {
    const Field<Owner>& f = *flag.field;
    if (f.member.index() != 4 && flag.text.empty()) throw InputError(flag.name, "is empty", "a value");
    std::visit([&](auto member) {
      using M = decltype(member);
      if constexpr (std::is_same_v<M, double Owner::*>) owner.*member = parse_real(flag.text, flag.name, f.range.text());
      else if constexpr (std::is_same_v<M, int Owner::*> || std::is_same_v<M, long Owner::*>) {
        const long long value = parse_integer(flag.text, flag.name, f.range.text());
        f.range.check(flag.label, static_cast<double>(value));  // before it is narrowed
        owner.*member = static_cast<std::remove_reference_t<decltype(owner.*member)>>(value);
      }
      else if constexpr (std::is_same_v<M, bool Owner::*>) owner.*member = true;
      else if constexpr (std::is_same_v<M, std::vector<double> Owner::*>)
        owner.*member = parse_list(flag.text, flag.name, "comma-separated numbers in " + f.range.text());
    }, f.member);
  }
  std::deque<Flag> flags_;  // a deque: CLI11 keeps the addresses of text and set
};

}  // namespace pupilxt::cli
