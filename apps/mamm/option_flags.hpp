// The library's run options (pipeline::option_table) as flags: --control-fps for control_fps.
// mamm align takes all of them, mamm control those that shape the control.
#pragma once

#include <string>
#include <vector>

#include "cli.hpp"
#include "mamm/pipeline/run_options.hpp"

namespace mamm::cli {

/// "--control-fps" for the option key "control_fps".
std::string flag_of(const std::string& key);

/// FlagSpecs of the table's options named in `keys` (every option when empty), in table order.
std::vector<FlagSpec> option_flags(const std::vector<std::string>& keys = {});

/// The options given as flags, parsed by pipeline::set_option; a value it refuses is a
/// UsageError "option '--alpha': expected a number from 0 to 1, got 1.5".
pipeline::RunOptions options_from_flags(const Args& args);

}  // namespace mamm::cli
