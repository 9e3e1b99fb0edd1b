// Control flags shared by mamm align and mamm control: the kind and how the file is loaded.
#pragma once

#include <string>

#include "cli.hpp"
#include "mamm/control/load.hpp"

namespace mamm::cli {

/// --control-type when given (UsageError on an unknown name), else the kind inferred from the file.
control::Kind control_kind(const Args& args, const std::string& path);

/// LoadOptions from --control-fps, --sigma, --standardize and --control-range, with `fps` the
/// working rate.
control::LoadOptions control_load_options(const Args& args, double fps);

}  // namespace mamm::cli
