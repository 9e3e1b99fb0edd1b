// mamm: command-line front end. Thin: parse flags, call the library, print.
#include <malloc.h>
#include <sys/mman.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>&);
};

const Command kCommands[] = {
    {"align",
     "re-time a motion so that it follows a control (sketch, waveform, labels, audio, motion, "
     "matrix)",
     mamm::cli::run_align},
    {"control", "write a control file as the aligner sees it (CSV, optional PNG plot)",
     mamm::cli::run_control},
    {"make-control", "generate a waveform (Fig. 6 of the paper) or a label strip",
     mamm::cli::run_make_control},
    {"stream",
     "align to a control read from standard input as it arrives, writing BVH frames as they are "
     "final",
     mamm::cli::run_stream},
    {"studio", "the local web studio (runs mamm-studio; mamm studio --help)",
     mamm::cli::run_studio},
    {"inspect", "describe a BVH file (joints, channels, frames, fps, root height, up axis)",
     mamm::cli::run_inspect},
    {"convert", "re-write a BVH file in the safe subset, optionally resampled",
     mamm::cli::run_convert},
};

// Backs the heap's first kHeapReserve bytes with transparent huge pages where the kernel offers
// them (THP "madvise" or "always"; a no-op under "never"). A command touches its memory once:
// every fresh 4 KiB page is a fault, and a 300-frame sketch's whole command took about 5,700 of
// them, which cost more than the part of the run outside the solver's stages (the final blend of
// the full frames 37 ms, of which about 3 ms arithmetic; reading the BVH 29 ms, 11 ms without).
// Touched in 2 MiB pages the same run takes about 560 faults. The reservation is address space
// only: a block malloc'ed from the heap's top (below M_MMAP_THRESHOLD, so from sbrk), advised,
// and freed back into the heap, which keeps it (M_TRIM_THRESHOLD); pages are faulted in only
// when used, so the peak memory is the run's own, rounded up to 2 MiB pages. One arena for every
// thread keeps the workers' allocations in that heap too (their own arenas are separate
// mappings, faulted page by page). Skipped under AddressSanitizer, whose allocator does not use
// the heap and would poison the whole block.
void reserve_huge_page_heap() {
#if !defined(__SANITIZE_ADDRESS__)
  constexpr std::size_t kHeapReserve = std::size_t{256} << 20;
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  mallopt(M_ARENA_MAX, 1);
  void* block = std::malloc(kHeapReserve);
  if (block == nullptr) return;  // no address space to spare: ordinary pages
  const auto start = reinterpret_cast<std::uintptr_t>(block);
  const std::uintptr_t first = (start + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t last = (start + kHeapReserve) & ~(kHugePage - 1);
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  std::free(block);
#endif
}

void print_usage(std::FILE* to) {
  std::fprintf(to,
               "mamm %s: Metric-Aligning Motion Matching\n\n"
               "usage: mamm <command> [options]   (mamm <command> --help for its options)\n\n"
               "commands:\n",
               MAMM_VERSION);
  for (const Command& c : kCommands) std::fprintf(to, "  %-13s %s\n", c.name, c.summary);
  std::fprintf(to, "\nexit codes: 0 success, 1 bad input, 2 bad usage\n");
}

}  // namespace

int main(int argc, char** argv) {
  // A command runs once and exits: memory it frees is kept for its next allocation instead of
  // being handed back to the system and faulted in again page by page. (An alignment allocates
  // and frees matrices of the same sizes in every round; with glibc's defaults those above the
  // mmap threshold were mapped afresh each time, and page faults were a tenth of a 300-frame
  // sketch's whole command.) The peak is unchanged: the same matrices are live at once.
  mallopt(M_MMAP_THRESHOLD, 512 << 20);
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);
  reserve_huge_page_heap();
  std::vector<std::string> words(argv + 1, argv + argc);
  if (words.empty()) {
    print_usage(stderr);
    return mamm::cli::kExitUsage;
  }
  if (words[0] == "--help" || words[0] == "-h" || words[0] == "help") {
    print_usage(stdout);
    return mamm::cli::kExitOk;
  }
  if (words[0] == "--version") {
    std::printf("mamm %s\n", MAMM_VERSION);
    return mamm::cli::kExitOk;
  }
  for (const Command& c : kCommands) {
    if (words[0] == c.name) return c.run(std::vector<std::string>(words.begin() + 1, words.end()));
  }
  std::fprintf(stderr, "mamm: unknown command '%s' (try 'mamm --help')\n", words[0].c_str());
  return mamm::cli::kExitUsage;
}
