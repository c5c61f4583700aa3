// Errors about the options of an API call (app/api/), named the way each face names them: the
// library speaks of parameters (`kinetics`, `relative_error`), the CLI of its flags (`--kinetics`,
// `--relative-error`). A message is written once, as a template with the option names in braces
// ("{compare_kinetics} fits every kinetics"); what() renders it with the parameter names and the
// CLI re-renders it with flags (app/cli/commands.h, translate_option_error).
#pragma once

#include <string>
#include <utility>

#include "src/common/input_error.h"

namespace millpbm::api {

class OptionError : public InputError {
 public:
  // `command_line_prefix`: the message is about the options alone, and the API writes "options: "
  // before it and the CLI "command line: " (the messages of `millpbm fit` and `millpbm predict`);
  // otherwise it starts with what it is about (a file, an option: those of `millpbm rates`).
  explicit OptionError(std::string message_template, bool command_line_prefix = true)
      : InputError((command_line_prefix ? "options: " : "") + render(message_template, false)),
        template_(std::move(message_template)),
        command_line_prefix_(command_line_prefix) {}

  const std::string& message_template() const { return template_; }
  bool command_line_prefix() const { return command_line_prefix_; }

  // "{name}" -> "name" (parameters), or "--name" with '_' written '-' (flags).
  static std::string render(const std::string& message_template, bool as_flags) {
    std::string out;
    for (std::size_t i = 0; i < message_template.size(); ++i) {
      const std::size_t close = message_template[i] == '{' ? message_template.find('}', i) : std::string::npos;
      if (close == std::string::npos) {
        out += message_template[i];
        continue;
      }
      std::string name = message_template.substr(i + 1, close - i - 1);
      if (as_flags) {
        for (char& c : name)
          if (c == '_') c = '-';
        name = "--" + name;
      }
      out += name;
      i = close;
    }
    return out;
  }

 private:
  std::string template_;
  bool command_line_prefix_ = true;
};

}  // namespace millpbm::api
