#pragma once
// Where pupilxt's data files (the layouts/ catalogue, the plot and report scripts) live at run
// time, found relative to the running executable so that neither the source tree nor a fixed
// install prefix is needed: the build tree stages them in <build>/share/pupilxt, an install puts
// them in <prefix>/share/pupilxt next to <prefix>/bin.
#include <filesystem>
#include <string>

namespace pupilxt::resources {

// share/pupilxt for the running executable (/proc/self/exe): <exe_dir>/share/pupilxt (the build
// tree), else <exe_dir>/../share/pupilxt (an install prefix): the first that holds `subfolder`
// (any, when empty). InputError naming both places looked in when neither does.
std::filesystem::path data_directory(const std::string& subfolder = "");

// data_directory(name)/name, e.g. directory("layouts", "PUPILXT_LAYOUTS"); the folder in the
// environment variable `override_variable` instead when it is set and not empty (used as given,
// even if it does not exist). InputError(override_variable) when neither is there.
std::filesystem::path directory(const std::string& name, const char* override_variable);

}  // namespace pupilxt::resources
