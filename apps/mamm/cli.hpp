// Small command-line helpers shared by the mamm subcommands: flag parsing with exact usage
// errors, and the exit-code convention (0 success, 1 bad input, 2 bad usage).
#pragma once

#include <cstdio>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/io/error.hpp"

namespace mamm::cli {

constexpr int kExitOk = 0;
constexpr int kExitBadInput = 1;
constexpr int kExitUsage = 2;

/// Thrown for bad usage (unknown flag, missing value, bad number); the caller prints it and the
/// command's usage hint and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct FlagSpec {
  std::string name;         ///< "--fps"
  std::string value;        ///< metavariable ("F"); empty for a switch
  std::string help;         ///< one line
  bool repeatable = false;  ///< may be given more than once (Args::all lists the values)
};

/// Parsed arguments of one subcommand.
class Args {
 public:
  /// Parses argv-style words against the flag specs. "--help"/"-h" sets help(). Throws UsageError.
  Args(const std::vector<std::string>& words, const std::vector<FlagSpec>& specs);

  bool help() const { return help_; }
  bool has(const std::string& flag) const { return values_.count(flag) > 0; }
  /// The flag's value (a repeatable flag's first).
  std::optional<std::string> get(const std::string& flag) const;
  /// Every value of the flag, in the order given (empty when absent).
  std::vector<std::string> all(const std::string& flag) const;
  /// The flag's value as a finite number in [lo, hi]; throws UsageError naming the flag.
  std::optional<double> number(const std::string& flag, double lo, double hi) const;
  const std::vector<std::string>& positional() const { return positional_; }

 private:
  bool help_ = false;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> repeated_;  ///< every value of each flag
  std::vector<std::string> positional_;
};

/// Runs a command body, mapping UsageError to exit 2 (message and usage on stderr) and
/// io::IoError to exit 1 (its "FILE:LINE: message" on stderr); any other exception also exits 1.
template <class F>
int guarded(const char* command, const std::string& usage, F&& body) {
  try {
    return body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "mamm %s: %s\n%s", command, e.what(), usage.c_str());
    return kExitUsage;
  } catch (const io::IoError& e) {
    std::fprintf(stderr, "mamm %s: %s\n", command, e.what());
    return kExitBadInput;
  } catch (const std::exception& e) {
    // The library reports bad input as IoError; anything else is still an error, never a crash.
    std::fprintf(stderr, "mamm %s: error: %s\n", command, e.what());
    return kExitBadInput;
  }
}

/// "  --fps F      resample to F frames per second" lines for --help.
std::string format_flags(const std::vector<FlagSpec>& specs);

}  // namespace mamm::cli
