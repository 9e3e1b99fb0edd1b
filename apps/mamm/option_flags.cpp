#include "option_flags.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

namespace mamm::cli {

std::string flag_of(const std::string& key) {
  std::string f = "--" + key;
  std::replace(f.begin(), f.end(), '_', '-');
  return f;
}

std::vector<FlagSpec> option_flags(const std::vector<std::string>& keys) {
  std::vector<FlagSpec> f;
  for (const pipeline::OptionInfo& o : pipeline::option_table()) {
    if (keys.empty() || std::find(keys.begin(), keys.end(), o.key) != keys.end())
      f.push_back({flag_of(o.key), o.value_name, o.help});
  }
  return f;
}

pipeline::RunOptions options_from_flags(const Args& args) {
  pipeline::RunOptions o;
  for (const pipeline::OptionInfo& info : pipeline::option_table()) {
    const std::string flag = flag_of(info.key);
    if (!args.has(flag)) continue;
    try {
      pipeline::set_option(
          o, info.key,
          info.value_name.empty() ? nlohmann::json(true) : nlohmann::json(*args.get(flag)));
    } catch (const pipeline::OptionError& e) {
      throw UsageError("option '" + flag + "': " + e.detail());
    }
  }
  if (const std::string m = o.validate(); !m.empty()) throw UsageError(m);
  return o;
}

}  // namespace mamm::cli
