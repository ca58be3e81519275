// A program outside the pupilxt tree, built against the installed package by tests/install.
#include <iostream>

#include <pupilxt/search.hpp>
#include <pupilxt/version.hpp>

int main() {
  pupilxt::SearchOptions options;
  options.beams = 4;
  options.threads = 1;
  const auto result = pupilxt::search_layouts(options);
  std::cout << "pupilxt " << pupilxt::kVersion << ": optimal 4-beam length " << result.optimal_length_in_steps << "\n";
  return result.optimal_length_in_steps == 6 ? 0 : 1;
}
