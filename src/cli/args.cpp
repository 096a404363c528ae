// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Splitting argv into global options and the chain of steps, `--op:mod=val` parsed once here.
#include "cli.h"

#include <OpenImageIO/strutil.h>

#include <cctype>

namespace idmatte::cli {

namespace {

const ModifierHelp* modifier_of(const Command& cmd, std::string_view name)
{
    for (const ModifierHelp& m : cmd.modifiers)
        if (name == m.name)
            return &m;
    return nullptr;
}

// The length of a modifier name at the start of `text` followed by '=' ("mode=..." -> 4), or 0.
size_t modifier_name_length(std::string_view text)
{
    size_t n = 0;
    while (n < text.size() && (std::islower(static_cast<unsigned char>(text[n])) || text[n] == '-'))
        ++n;
    return n > 0 && n < text.size() && text[n] == '=' ? n : 0;
}

// Split "a=1:b=x:y" into modifiers. Modifiers combine: a ':' ends a value. Only list values
// (":highlight=bunny1:*") keep their colons, since namespaced names are common in lists; there
// a ':' ends the value only where another modifier ("name=") follows.
void split_modifiers(const Command& cmd, std::string_view text, Modifiers& mods,
                     const std::string& where)
{
    std::vector<std::string> known;
    for (const ModifierHelp& m : cmd.modifiers)
        known.push_back(m.name);
    while (!text.empty()) {
        const size_t eq = text.find('=');
        const size_t colon = text.find(':');
        if (eq == std::string_view::npos || (colon != std::string_view::npos && colon < eq))
            throw Error(ErrorKind::Usage, where, "modifier '" + std::string(text.substr(0, colon))
                                        + "' needs a value (:name=value)");
        const std::string name(text.substr(0, eq));
        const ModifierHelp* mod = modifier_of(cmd, name);
        if (!mod)
            throw Error(ErrorKind::Usage, where, "unknown modifier '" + name + "'" + did_you_mean(name, known)
                                        + (known.empty() ? std::string(" (it takes none)")
                                                         : " (known: "
                                                               + OIIO::Strutil::join(known, ", ")
                                                               + ")"));
        if (mods.count(name))
            throw Error(ErrorKind::Usage, where, "modifier '" + name + "' is given twice");
        text.remove_prefix(eq + 1);
        size_t end = 0;
        for (;;) {
            end = text.find(':', end);
            if (end == std::string_view::npos || !mod->list
                || modifier_name_length(text.substr(end + 1)) > 0)
                break;
            ++end;
        }
        mods[name] = std::string(text.substr(0, end));
        text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
    }
}

std::vector<std::string> option_names()
{
    std::vector<std::string> names;
    for (const Command& c : command_table()) {
        names.push_back(c.name);
        if (c.alias)
            names.push_back(c.alias);
    }
    return names;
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
            throw Error(ErrorKind::Usage, name, "unknown option" + did_you_mean(name, option_names())
                                       + " (see idmatte --help)");
        Step step;
        step.name = cmd->name;
        step.position = i;
        if (colon != std::string::npos)
            split_modifiers(*cmd, std::string_view(word).substr(colon + 1), step.mods, name);
        if (cmd->arg_name) {
            if (i + 1 >= argc)
                throw Error(ErrorKind::Usage, name, std::string("needs an argument ") + cmd->arg_name);
            step.arg = argv[++i];
            // "--matte -o e.exr": the list was forgotten, and the next option would be read
            // as it.
            if (step.arg.size() >= 2 && step.arg[0] == '-'
                && find_command(step.arg.substr(0, step.arg.find(':'))))
                throw Error(ErrorKind::Usage, name, std::string("needs a ") + cmd->arg_name
                                                        + " after it, not the option '"
                                                        + step.arg + "'");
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
