// What every zbar executable shares: parsing with its messages, and the exit code of each error.
#include <algorithm>
#include <array>
#include <string_view>
#include <iostream>
#include <string>
#include <vector>

#include "app.hpp"
#include "command.hpp"
#include "zbar/kinematics/machine_file.hpp"
#include "zbar/kinematics/validation.hpp"
#include "zbar/reports/io.hpp"

namespace zbar::cli {

namespace {
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}
}  // namespace

std::string suggest_option(const CLI::App& sub, const std::string& unknown) {
  // An option the unknown one begins (--boom for --boom-cyl) or is a slip of (two edits).
  // Options come in the order they were declared.
  std::string best;
  std::size_t best_score = 3;
  for (const CLI::Option* o : sub.get_options()) {
    for (const std::string& name : o->get_lnames()) {
      const std::string full = "--" + name;
      const std::size_t score = full.rfind(unknown, 0) == 0 ? 1 : edit_distance(unknown, full);
      if (score < best_score) {  // ties: the option declared first, the command's main one
        best_score = score;
        best = full;
      }
    }
  }
  return best.empty() ? std::string() : " (did you mean " + best + "?)";
}

void refuse_negative_unsigned(CLI::App& app) {
  for (CLI::App* sub : app.get_subcommands({}))
    for (CLI::Option* o : sub->get_options())
      if (o->get_type_name() == "UINT")
        o->check(CLI::Validator(
            [](const std::string& v) {
              const auto b = v.find_first_not_of(" \t");
              return b != std::string::npos && v[b] == '-' ? "value " + v + ": must be zero or more" : std::string();
            },
            "", "non-negative"));
}

int parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // A misspelt option of the chosen command: name the nearest one.
    std::string hint;
    // A misspelt command (`zbar stdy`): CLI11 says only "A subcommand is required".
    if (app.get_subcommands().empty() && argc > 1 && argv[1][0] != '-') {
      const std::string unknown = argv[1];
      std::string best;
      std::size_t best_score = 3;
      for (const CLI::App* sub : app.get_subcommands({})) {
        const std::string& name = sub->get_name();
        const std::size_t score = name.rfind(unknown, 0) == 0 ? 1 : edit_distance(unknown, name);
        if (score < best_score) {
          best_score = score;
          best = name;
        } else if (score == best_score && !best.empty()) {
          best += " or " + name;  // `zbar simulate`: both simulate commands
        }
      }
      std::cerr << "zbar: error: unknown command '" << unknown << "'"
                << (best.empty() ? std::string() : " (did you mean " + best + "?)")
                << "\n(run 'zbar --help' for the commands)\n";
      return kExitBadInput;
    }
    for (const CLI::App* sub : app.get_subcommands())
      for (int i = 1; i < argc && hint.empty(); ++i) {
        std::string arg = argv[i];
        if (arg.rfind("--", 0) != 0) continue;
        arg = arg.substr(0, arg.find('='));
        if (sub->get_option_no_throw(arg) == nullptr && arg != "--help") hint = suggest_option(*sub, arg);
      }
    std::string message = e.what();
    // CLI11's "Could not convert: --samples = 1.5": say what the option takes instead.
    if (const std::string prefix = "Could not convert: "; message.rfind(prefix, 0) == 0) {
      const std::size_t eq = message.find(" = ", prefix.size());
      if (eq != std::string::npos) {
        const std::string name = message.substr(prefix.size(), eq - prefix.size()), value = message.substr(eq + 3);
        std::string type;
        for (const CLI::App* sub : app.get_subcommands())
          if (const CLI::Option* o = sub->get_option_no_throw(name)) type = o->get_type_name();
        const std::string takes = type == "FLOAT" ? "a number"
                                  : type == "INT" ? "a whole number"
                                  : type == "UINT" ? "a whole number, zero or more"
                                                   : "a value of type " + (type.empty() ? std::string("?") : type);
        message = "option " + name + ": '" + value + "' is not " + takes;
      }
    }
    std::cerr << "zbar: error: " << message << hint << "\n(run 'zbar --help' or 'zbar COMMAND --help')\n";
    return kExitBadInput;
  }
  return -1;
}

int execute(const Runner& run) {
  try {
    return run ? run() : kExitOk;
  } catch (const zbar::MachineFileError& e) {
    // A scenario given where the machine belongs fails on its first table, which says nothing
    // of the mix-up.
    static const std::array<std::string_view, 8> scenario_tables{"scenario", "start",      "road",     "segment",
                                                                 "vehicle",  "hydraulics", "friction", "solver"};
    const bool scenario = std::find(scenario_tables.begin(), scenario_tables.end(), e.field()) != scenario_tables.end();
    std::cerr << "zbar: error: " << e.what()
              << (scenario ? " (this is a scenario file, not a machine: zbar simulate-run [MACHINE.toml] SCENARIO.toml)"
                           : "")
              << "\n";
    return kExitBadInput;
  } catch (const zbar::MachineInvalid& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const zbar::reports::OutputPathError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const UsageError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const AssemblyError& e) {
    std::cerr << "zbar: error: " << e.what() << "\n";
    return kExitDoesNotAssemble;
  } catch (const std::exception& e) {
    std::cerr << "zbar: internal error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace zbar::cli
