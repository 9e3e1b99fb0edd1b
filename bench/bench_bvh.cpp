// Parsing and writing back the 2752-frame, 31-joint CMU 01_01 (120 fps): median wall time of
// repeated runs. Prints figures; never passes or fails on time.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "mamm/io/atomic_file.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"

namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  std::string path =
      argc > 1 ? argv[1] : std::string(MAMM_SHARED_DATA) + "/motion/cmu_mb/01_01.bvh";
  if (!std::filesystem::exists(path)) path = "/usr/share/assimp/models/BVH/01_01.bvh";
  const int reps = argc > 2 ? std::atoi(argv[2]) : 21;
  const std::string out = (std::filesystem::temp_directory_path() / "mamm-bench-bvh.bvh").string();
  using clock = std::chrono::steady_clock;
  std::vector<double> parse_ms, parse_file_ms, format_ms, write_ms;
  const std::string text = mamm::io::read_file(path);
  mamm::motion::Motion m;
  for (int r = 0; r < reps; ++r) {
    auto t0 = clock::now();
    m = mamm::io::parse_bvh(text, path);
    auto t1 = clock::now();
    m = mamm::io::read_bvh(path);
    auto t2 = clock::now();
    const std::string s = mamm::io::format_bvh(m);
    auto t3 = clock::now();
    mamm::io::write_bvh(out, m);
    auto t4 = clock::now();
    parse_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    parse_file_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    format_ms.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
    write_ms.push_back(std::chrono::duration<double, std::milli>(t4 - t3).count());
  }
  std::filesystem::remove(out);
  std::printf("bench_bvh: %s (%d frames, %d joints, %zu bytes), median of %d runs\n", path.c_str(),
              m.frames(), m.joints(), text.size(), reps);
  std::printf("  parse (in memory)      %8.2f ms\n", median(parse_ms));
  std::printf("  read_bvh (file+parse)  %8.2f ms\n", median(parse_file_ms));
  std::printf("  format_bvh (in memory) %8.2f ms\n", median(format_ms));
  std::printf("  write_bvh (format+fsync+rename) %8.2f ms\n", median(write_ms));
  std::printf("  target: under 50 ms each on a 2-core machine\n");
  return 0;
}
