#pragma once
// One binding of command-line options into a library's options struct: the struct's own
// default is the option's default (shown in --help), the struct's IsValid is the check, and
// its reason, which names the field, is reported with the option's name. So each default and
// each check exists once, in the library.

#include <array>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "command.hpp"
#include "zbar/kinematics/enum_names.hpp"

namespace zbar::cli {

class OptionBinding {
 public:
  explicit OptionBinding(CLI::App* app) : app_(app) {}

  // `flag` sets `target`, the field the library's messages call `field`.
  template <class T>
  CLI::Option* bind(const std::string& flag, const std::string& field, T& target, const std::string& help) {
    fields_.emplace_back(field, flag);
    return app_->add_option(flag, target, help)->capture_default_str();
  }

  // An enum field, given by the names of its ToString/FromString pair (and only by them).
  template <class E, std::size_t N>
  CLI::Option* bind_enum(const std::string& flag, const std::string& field, E& target, const std::array<E, N>& values,
                         const std::string& help) {
    fields_.emplace_back(field, flag);
    return app_->add_option_function<std::string>(flag, [&target](const std::string& name) { FromString(name, &target); },
                                                  help)
        ->check(CLI::IsMember(names_of(values)))
        ->default_str(ToString(target));
  }

  // Throws UsageError "option FLAG: <reason>" when the options' IsValid refuses them.
  template <class Options>
  void check(const Options& options) const {
    if (std::string why; !options.IsValid(&why)) throw UsageError(explain(why));
  }

  // A library reason that starts with a bound field's name, stated for its option.
  std::string explain(const std::string& why) const {
    for (const auto& [field, flag] : fields_)
      if (why.size() > field.size() && why.compare(0, field.size(), field) == 0 &&
          (why[field.size()] == ':' || why[field.size()] == ' '))
        return "option " + flag + ": " + why;
    return why;
  }

 private:
  CLI::App* app_;
  std::vector<std::pair<std::string, std::string>> fields_;  // (field, flag)
};

}  // namespace zbar::cli
