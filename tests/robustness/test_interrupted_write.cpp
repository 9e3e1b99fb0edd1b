// Output safety of `mamm align` (issue 8, item 4): every output goes through a temporary file and a
// rename (io::write_file_atomically), so a run that is killed, or that fails, leaves the previous
// output byte-identical; SIGINT and SIGTERM cancel the run, which then writes nothing. Runs the
// real CLI (MAMM_CLI) on the bundled CMU clip.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

// A waveform of `frames` values (a sine with a 1.5 s period at 30 fps), one per line.
std::string sine_csv(int frames) {
  std::string s = "# sine, one value per frame\n";
  for (int i = 0; i < frames; ++i) s += std::to_string(std::sin(2 * M_PI * i / 45.0)) + "\n";
  return s;
}

// The previous outputs: text no alignment writes, so any change to them shows.
const std::string kOldBvh = "previous output: not rewritten by an interrupted run\n";
const std::string kOldReport = "{\"previous\": \"report\"}\n";

struct ChildRun {
  int status = 0;       // waitpid status
  std::string err;      // stderr up to a SIGKILL, else to the end
  bool killed = false;  // we sent the signal
};

// A scratch folder per test holding the control and the outputs, removed at the end.
class OutputSafety : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "mamm-robustness-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    out_ = dir_ / "out.bvh";
    report_ = dir_ / "out.json";
    spit(out_, kOldBvh);
    spit(report_, kOldReport);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // Starts `mamm align ARGS`; when `kill_after` is non-empty, sends it `sig` as soon as its stderr
  // contains that text (after SIGKILL stops reading, after any other signal reads stderr to the
  // end), and waits for it to end.
  ChildRun spawn(const std::vector<std::string>& args, const std::string& kill_after = "",
                 int sig = SIGKILL) {
    std::vector<std::string> argv_s = {MAMM_CLI, "align"};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
    posix_spawn_file_actions_addclose(&fa, fds[0]);
    posix_spawn_file_actions_addclose(&fa, fds[1]);
    pid_t pid = 0;
    const int rc = ::posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    ::close(fds[1]);
    ChildRun r;
    if (rc != 0) {
      ADD_FAILURE() << "cannot start " << argv[0];
      ::close(fds[0]);
      return r;
    }
    char buf[4096];
    ssize_t n = 0;
    while ((n = ::read(fds[0], buf, sizeof buf)) > 0) {
      r.err.append(buf, static_cast<size_t>(n));
      if (!r.killed && !kill_after.empty() && r.err.find(kill_after) != std::string::npos) {
        ::kill(pid, sig);
        r.killed = true;
        if (sig == SIGKILL) break;
      }
    }
    ::close(fds[0]);
    ::waitpid(pid, &r.status, 0);
    return r;
  }

  // Files in the scratch folder other than the inputs and outputs named here.
  std::vector<std::string> strays(std::initializer_list<std::string> expected) const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) {
      const std::string name = e.path().filename().string();
      if (std::find(expected.begin(), expected.end(), name) == expected.end()) out.push_back(name);
    }
    return out;
  }

  fs::path dir_, out_, report_;
  const std::string motion_ = std::string(MAMM_REPO_DATA) + "/cmu_01_01_30fps.bvh";
};

// "out.bvh.tmp-XXXXXX" or "out.json.tmp-XXXXXX": a temporary file of write_file_atomically.
bool is_temporary_name(const std::string& f) {
  for (const std::string base : {"out.bvh.tmp-", "out.json.tmp-"}) {
    if (f.size() == base.size() + 6 && f.compare(0, base.size(), base) == 0 &&
        std::all_of(f.begin() + static_cast<long>(base.size()), f.end(),
                    [](unsigned char c) { return std::isalnum(c); })) {
      return true;
    }
  }
  return false;
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

TEST_F(OutputSafety, KilledMidAlignmentLeavesThePreviousOutputsByteIdentical) {
  // 600 control frames: the full 6-stage schedule takes well over a second, so the kill, sent as
  // soon as stage 1 reports, lands while the aligner is running.
  spit(dir_ / "control.csv", sine_csv(600));
  const ChildRun r =
      spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(), "--out",
             out_.string(), "--report", report_.string(), "--plots", (dir_ / "plots").string()},
            "stage 1/6 done");
  ASSERT_TRUE(r.killed) << "the run ended before stage 1 reported; stderr:\n" << r.err;
  ASSERT_TRUE(WIFSIGNALED(r.status) && WTERMSIG(r.status) == SIGKILL)
      << "the run finished before the kill landed (status " << r.status << "); stderr:\n"
      << r.err;
  EXPECT_EQ(slurp(out_), kOldBvh);
  EXPECT_EQ(slurp(report_), kOldReport);
  // Killed while aligning, before any output was opened: nothing else may exist. (A SIGKILL that
  // lands inside write_file_atomically itself can leave one "out.bvh.tmp-XXXXXX" file, never a
  // damaged out.bvh; see docs/robustness.md.)
  const std::vector<std::string> left = strays({"control.csv", "out.bvh", "out.json"});
  for (const std::string& f : left) EXPECT_TRUE(is_temporary_name(f)) << "unexpected file " << f;
  EXPECT_TRUE(left.empty()) << "left behind: " << joined(left);
}

// SIGINT (Ctrl-C) and SIGTERM part-way: the run is cancelled after the solve in progress, says so,
// writes nothing (not the BVH, the report, the plots folder, nor a temporary file), and then ends
// by the same signal, so that a parent (a shell loop) sees the interruption as such.
void expect_cancelled_by(const ChildRun& r, int sig, const std::string& name) {
  ASSERT_TRUE(r.killed) << "the run ended before stage 1 reported; stderr:\n" << r.err;
  ASSERT_TRUE(WIFSIGNALED(r.status) && WTERMSIG(r.status) == sig)
      << "expected death by " << name << ", got " << (WIFEXITED(r.status) ? "exit " : "signal ")
      << (WIFEXITED(r.status) ? WEXITSTATUS(r.status) : WTERMSIG(r.status)) << "; stderr:\n"
      << r.err;
  const std::string message = "mamm align: interrupted (" + name + "); nothing written\n";
  EXPECT_TRUE(r.err.size() >= message.size() &&
              r.err.compare(r.err.size() - message.size(), message.size(), message) == 0)
      << "stderr does not end with the message; stderr:\n"
      << r.err;
}

TEST_F(OutputSafety, SigintMidAlignmentCancelsAndWritesNothing) {
  spit(dir_ / "control.csv", sine_csv(600));
  const ChildRun r =
      spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(), "--out",
             out_.string(), "--report", report_.string(), "--plots", (dir_ / "plots").string()},
            "stage 1/6 done", SIGINT);
  expect_cancelled_by(r, SIGINT, "SIGINT");
  EXPECT_EQ(slurp(out_), kOldBvh);
  EXPECT_EQ(slurp(report_), kOldReport);
  const std::vector<std::string> left = strays({"control.csv", "out.bvh", "out.json"});
  EXPECT_TRUE(left.empty()) << "left behind: " << joined(left);
}

TEST_F(OutputSafety, SigtermMidAlignmentCancelsAndWritesNothing) {
  spit(dir_ / "control.csv", sine_csv(600));
  const ChildRun r =
      spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(), "--out",
             out_.string(), "--report", report_.string(), "--plots", (dir_ / "plots").string()},
            "stage 1/6 done", SIGTERM);
  expect_cancelled_by(r, SIGTERM, "SIGTERM");
  EXPECT_EQ(slurp(out_), kOldBvh);
  EXPECT_EQ(slurp(report_), kOldReport);
  const std::vector<std::string> left = strays({"control.csv", "out.bvh", "out.json"});
  EXPECT_TRUE(left.empty()) << "left behind: " << joined(left);
}

TEST_F(OutputSafety, BadControlFailsWithoutTouchingTheOutputs) {
  spit(dir_ / "control.csv", "value\n0.1\n0.x2\n");
  const ChildRun r = spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(),
                            "--out", out_.string(), "--report", report_.string()});
  ASSERT_TRUE(WIFEXITED(r.status));
  EXPECT_EQ(WEXITSTATUS(r.status), 1) << r.err;
  EXPECT_NE(r.err.find("control.csv:3: value 1 ('0.x2') is not a number"), std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(out_), kOldBvh);
  EXPECT_EQ(slurp(report_), kOldReport);
  EXPECT_TRUE(strays({"control.csv", "out.bvh", "out.json"}).empty())
      << joined(strays({"control.csv", "out.bvh", "out.json"}));
}

TEST_F(OutputSafety, FailedWriteRemovesItsTemporaryFile) {
  // --out names an existing folder: the aligner runs, write_file_atomically writes its temporary
  // file beside it, the rename fails (EISDIR), and the temporary file must be gone.
  spit(dir_ / "control.csv", sine_csv(60));
  fs::create_directory(dir_ / "taken");
  spit(dir_ / "taken" / "keep.txt", "inside\n");
  const ChildRun r = spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(),
                            "--out", (dir_ / "taken").string(), "--stages", "1", "--rounds", "1"});
  ASSERT_TRUE(WIFEXITED(r.status));
  EXPECT_EQ(WEXITSTATUS(r.status), 1) << r.err;
  EXPECT_NE(r.err.find((dir_ / "taken").string() +
                       ": cannot rename the temporary file into place: Is a directory"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(dir_ / "taken" / "keep.txt"), "inside\n");
  EXPECT_EQ(slurp(out_), kOldBvh);
  const std::vector<std::string> left = strays({"control.csv", "out.bvh", "out.json", "taken"});
  EXPECT_TRUE(left.empty()) << "left behind: " << joined(left);
}

TEST_F(OutputSafety, FailedReportWriteLeavesNoTemporaryFile) {
  // The report path is a folder: the BVH is written, the report's rename fails, nothing is left.
  spit(dir_ / "control.csv", sine_csv(60));
  fs::create_directory(dir_ / "report_dir");
  const ChildRun r = spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(),
                            "--out", out_.string(), "--report", (dir_ / "report_dir").string(),
                            "--stages", "1", "--rounds", "1"});
  ASSERT_TRUE(WIFEXITED(r.status));
  EXPECT_EQ(WEXITSTATUS(r.status), 1) << r.err;
  EXPECT_NE(r.err.find("report_dir: cannot rename the temporary file into place: Is a directory"),
            std::string::npos)
      << r.err;
  EXPECT_NE(slurp(out_).rfind("HIERARCHY", 0), std::string::npos)
      << "the BVH was written before the report";
  const std::vector<std::string> left =
      strays({"control.csv", "out.bvh", "out.json", "report_dir"});
  EXPECT_TRUE(left.empty()) << "left behind: " << joined(left);
}

TEST_F(OutputSafety, FinishedRunReplacesTheOutputAndLeavesNoTemporaryFile) {
  spit(dir_ / "control.csv", sine_csv(60));
  const ChildRun r =
      spawn({"--motion", motion_, "--control", (dir_ / "control.csv").string(), "--out",
             out_.string(), "--report", report_.string(), "--stages", "1", "--rounds", "1"});
  ASSERT_TRUE(WIFEXITED(r.status));
  ASSERT_EQ(WEXITSTATUS(r.status), 0) << r.err;
  EXPECT_EQ(slurp(out_).rfind("HIERARCHY\n", 0), 0u);
  EXPECT_EQ(slurp(report_).rfind("{", 0), 0u);
  // Written as an ordinary file would be (mkstemp's 0600 widened by the umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  EXPECT_EQ(static_cast<unsigned>(fs::status(out_).permissions() & fs::perms::all), 0666u & ~mask);
  const std::vector<std::string> left = strays({"control.csv", "out.bvh", "out.json"});
  EXPECT_TRUE(left.empty()) << "left behind: " << joined(left);
}

}  // namespace
