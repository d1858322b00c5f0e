// src/app/commands.hpp — the subcommands of the `ilgm` program.
#pragma once

#include <string>
#include <vector>

namespace ilgm::app {

using Args = std::vector<std::string>;  ///< arguments after the subcommand name

int cmd_presets(const Args& args);
int cmd_plan(const Args& args);
int cmd_hash(const Args& args);
int cmd_status(const Args& args);
int cmd_verify(const Args& args);
int cmd_index(const Args& args);
int cmd_run(const Args& args);
int cmd_attempt(const Args& args);
int cmd_learn(const Args& args);
int cmd_babble(const Args& args);
int cmd_report(const Args& args);

}  // namespace ilgm::app
