// mamm_consumer IN.bvh OUT.bvh: reads a BVH, re-times it to a 3-second sine (one coarse stage, so
// it is quick), writes the output and reads it back; prints "aligned N frames at F fps".
#include <cmath>
#include <cstdio>
#include <exception>
#include <numbers>

#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/pipeline/prepared_control.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "mamm/pipeline/run_options.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: mamm_consumer IN.bvh OUT.bvh\n");
    return 2;
  }
  try {
    mamm::pipeline::RunOptions options;
    options.align.stages = 1;
    options.align.rounds = 2;
    const auto original =
        mamm::pipeline::prepare_original(mamm::io::read_bvh(argv[1]), options, argv[1]);
    mamm::control::Sequence sine;
    sine.kind = "wave";
    sine.fps = 30.0;
    sine.values.resize(90, 1);
    for (int f = 0; f < 90; ++f) sine.values(f, 0) = std::sin(2.0 * std::numbers::pi * f / 30.0);
    const auto control = mamm::pipeline::prepare_control(sine, options, "sine");
    const mamm::pipeline::Outcome out = mamm::pipeline::run_alignment(original, control, options);
    if (!out.ok()) {
      std::fprintf(stderr, "mamm_consumer: the alignment failed: %s\n", out.result.message.c_str());
      return 1;
    }
    mamm::io::write_bvh(argv[2], out.output);
    const mamm::motion::Motion back = mamm::io::read_bvh(argv[2]);
    std::printf("aligned %d frames at %g fps\n", back.frames(), back.fps);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mamm_consumer: %s\n", e.what());
    return 1;
  }
  return 0;
}
