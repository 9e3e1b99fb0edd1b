// Paths to test data and small helpers shared by the tests.
#pragma once

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

namespace mamm::test {

/// ../shared/data next to the repository (real CMU clips and audio).
inline std::filesystem::path shared_data() { return MAMM_SHARED_DATA; }
/// The repository's own data/ folder.
inline std::filesystem::path repo_data() { return MAMM_REPO_DATA; }

/// Every .bvh file under ../shared/data/motion, sorted.
inline std::vector<std::filesystem::path> shared_bvh_files() {
  std::vector<std::filesystem::path> out;
  const auto dir = shared_data() / "motion";
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace mamm::test
