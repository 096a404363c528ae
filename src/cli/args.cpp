// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Splitting argv into global options and the chain of steps, `--op:mod=val` parsed once here.
#include "cli.h"

#include <OpenImageIO/strutil.h>

namespace idmatte::cli {

namespace {

bool is_modifier_of(const Command& cmd, std::string_view name)
{
    for (const ModifierHelp& m : cmd.modifiers)
        if (name == m.name)
            return true;
    return false;
}

// Split "a=1:b=x:y" into modifiers. A ':' starts a new modifier only when a known modifier
// name and '=' follow it, so values keep their colons ("highlight=bunny1:*" is one value:
// namespaced names are common in lists).
void split_modifiers(const Command& cmd, std::string_view text, Modifiers& mods,
                     const std::string& where)
{
    while (!text.empty()) {
        const size_t eq = text.find('=');
        if (eq == std::string_view::npos)
            throw UsageError(where, "modifier '" + std::string(text) + "' needs a value (name=value)");
        const std::string name(text.substr(0, eq));
        if (!is_modifier_of(cmd, name)) {
            std::vector<std::string> known;
            for (const ModifierHelp& m : cmd.modifiers)
                known.push_back(m.name);
            throw UsageError(where, "unknown modifier '" + name + "'"
                                        + (known.empty() ? std::string(" (it takes none)")
                                                         : " (known: "
                                                               + OIIO::Strutil::join(known, ", ")
                                                               + ")"));
        }
        text.remove_prefix(eq + 1);
        size_t end = 0;
        for (;;) {
            end = text.find(':', end);
            if (end == std::string_view::npos)
                break;
            const std::string_view rest = text.substr(end + 1);
            const size_t next_eq = rest.find('=');
            if (next_eq != std::string_view::npos && is_modifier_of(cmd, rest.substr(0, next_eq)))
                break;
            ++end;
        }
        mods[name] = std::string(text.substr(0, end));
        text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
    }
}

}  // namespace

CommandLine parse_command_line(int argc, const char* const* argv)
{
    CommandLine cl;
    for (int i = 1; i < argc; ++i) {
        const std::string word = argv[i];
        if (word.size() < 2 || word[0] != '-') {
            Step step;
            step.name = "input";
            step.arg = word;
            step.position = i;
            cl.chain.push_back(std::move(step));
            continue;
        }
        const size_t colon = word.find(':');
        const std::string name = word.substr(0, colon);
        const Command* cmd = find_command(name);
        if (!cmd)
            throw UsageError(name, "unknown option (see idmatte --help)");
        Step step;
        step.name = cmd->name;
        step.position = i;
        if (colon != std::string::npos)
            split_modifiers(*cmd, std::string_view(word).substr(colon + 1), step.mods, name);
        if (cmd->arg_name) {
            if (i + 1 >= argc)
                throw UsageError(name, std::string("needs an argument ") + cmd->arg_name);
            step.arg = argv[++i];
            // --pick 120,45:mode=remove: oiiotool-like modifiers may also follow the argument.
            if (step.name == "--pick") {
                const size_t c = step.arg.find(':');
                if (c != std::string::npos) {
                    split_modifiers(*cmd, std::string_view(step.arg).substr(c + 1), step.mods, name);
                    step.arg.resize(c);
                }
            }
        }
        if (cmd->global)
            cmd->apply(cl.options, step);
        else
            cl.chain.push_back(std::move(step));
    }
    return cl;
}

}  // namespace idmatte::cli
