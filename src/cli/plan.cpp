// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Planning: each step of the chain checked and pre-parsed once, before any work, so that usage
// errors stop the run (exit 2) before anything is read or written, and per-frame work never
// parses text.
#include "steps.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <fstream>

namespace idmatte::cli {

int flag_modifier(const Step& step, const char* name, int fallback)
{
    auto it = step.mods.find(name);
    if (it == step.mods.end())
        return fallback;
    if (it->second == "1" || it->second == "true" || it->second == "on")
        return 1;
    if (it->second == "0" || it->second == "false" || it->second == "off")
        return 0;
    throw Error(ErrorKind::Usage, step.name + ":" + name, "expected 0 or 1, not '" + it->second + "'");
}

std::string word_modifier(const Step& step, const char* name, const char* fallback,
                          std::initializer_list<const char*> allowed)
{
    auto it = step.mods.find(name);
    const std::string value = it == step.mods.end() ? fallback : it->second;
    for (const char* a : allowed)
        if (value == a)
            return value;
    throw Error(ErrorKind::Usage, step.name + ":" + name,
                     "expected " + OIIO::Strutil::join(std::vector<std::string>(allowed.begin(), allowed.end()), " or ")
                         + ", not '" + value + "'");
}

std::string quoted_arg(const std::string& text) { return "'" + text + "'"; }

namespace {

void need_layer_input(const PlanState& ps, const Step& step)
{
    if (!ps.has_input)
        throw Error(ErrorKind::Usage, step.name, "needs an input file before it");
}

// A step that reads the layer's ranks: it needs an input, and any but a matte means the ranks
// are not read in one pass of mattes.
void reads_ranks(PlanState& ps, const Step& step, bool matte)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    if (!matte)
        ps.only_mattes_read_ranks = false;
}

void need_kind(const PlanState& ps, const Step& step, ResultKind kind, const char* what)
{
    if (ps.kind != kind)
        throw Error(ErrorKind::Usage, step.name, std::string("needs ") + what + " before it (the current result is "
                                        + result_kind_name(ps.kind) + ")");
}

}  // namespace

Error layer_with_graph(const Step& graph)
{
    return Error(ErrorKind::Usage, "--layer",
                 "does not apply to --graph " + quoted_arg(graph.arg)
                     + ": its CryptoSource nodes name their layers (--set src.layer=NAME sets "
                       "the one of the node 'src')");
}

void plan_input(PlanState& ps, Step& step)
{
    ps.layer_before_input = nullptr;
    step.path = PathPattern(step.arg);
    ps.has_input = true;
    ++ps.stacked;
    ps.kind = ResultKind::None;
    ps.inputs.push_back(step.arg);
}

int tree_depth_modifier(const Step& step)
{
    auto it = step.mods.find("tree-depth");
    if (it == step.mods.end())
        return -1;
    int depth = 0;
    OIIO::string_view text = it->second;
    if (!OIIO::Strutil::parse_int(text, depth) || !text.empty() || depth < 1)
        throw Error(ErrorKind::Usage, step.name + ":tree-depth",
                    "expected a whole number of levels, 1 or more, not '" + it->second + "'");
    return depth;
}

void plan_info(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    step.text_value = word_modifier(step, "format", "text", { "text", "json" });
    step.int_value = flag_modifier(step, "check", 0);
    flag_modifier(step, "names", 0);
    flag_modifier(step, "tree", 0);
    tree_depth_modifier(step);
}

void plan_layer(PlanState& ps, Step& step)
{
    if (step.arg.empty())
        throw Error(ErrorKind::Usage, "--layer", "empty layer name");
    if (ps.kind == ResultKind::Layers && ps.authoring) {
        // `A B --cryptomerge --layer L`: the layer the step before works on (INTERFACE.md).
        ps.authoring->mods["layer"] = step.arg;
        step.text_value = "authoring";
        return;
    }
    if (!ps.has_input && ps.graph)
        throw layer_with_graph(*ps.graph);
    if (!ps.has_input)
        ps.layer_before_input = &step;
    if (ps.rank_readers > 0)
        ps.only_mattes_read_ranks = false;  // mattes of two layers: not one pass over one
}

void plan_matte(PlanState& ps, Step& step)
{
    reads_ranks(ps, step, true);
    step.entries = parse_checked_list(step.arg, "--matte");
    if (step.entries.empty())
        ps.warnings.push_back("--matte " + quoted_arg(step.arg)
                              + ": the list is empty: the matte is black");
    ps.kind = ResultKind::Matte;
}

void plan_matte_file(PlanState& ps, Step& step)
{
    reads_ranks(ps, step, true);
    // One entry per line, as a Python list holds one entry per item: no comma splitting, so
    // names pasted from a manifest need no quoting. Blank lines and lines starting with '#'
    // (comments) are skipped; a name that starts with '#' is the entry [#]name.
    std::ifstream in(step.arg, std::ios::binary);
    if (!in)
        throw Error(ErrorKind::Usage, step.arg, "cannot read the names file");
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (!OIIO::Strutil::strip(line).empty() && line[0] != '#')
            step.entries.push_back(line);
    }
    if (in.bad())
        throw Error(ErrorKind::Usage, step.arg, "cannot read the names file");
    check_raw_ids(step.entries, step.arg);
    if (step.entries.empty())
        ps.warnings.push_back(step.arg + ": no entries: the matte is black");
    ps.kind = ResultKind::Matte;
}

void plan_invert(PlanState& ps, Step& step) { need_kind(ps, step, ResultKind::Matte, "a matte"); }

void plan_premult(PlanState& ps, Step& step)
{
    need_kind(ps, step, ResultKind::Matte, "a matte");
    ps.kind = ResultKind::Rgba;
}

void plan_keyable(PlanState& ps, Step& step)
{
    reads_ranks(ps, step, false);
    ps.kind = ResultKind::Color;
    ps.keyable = true;
}

void plan_preview(PlanState& ps, Step& step)
{
    reads_ranks(ps, step, false);
    step.text_value = word_modifier(step, "mode", "colors", { "colors", "colours", "edges" });
    if (auto it = step.mods.find("highlight"); it != step.mods.end()) {
        step.entries = parse_checked_list(it->second, "--preview:highlight");
        step.has_entries = true;
    }
    ps.kind = ResultKind::Color;
    ps.keyable = false;
}

void plan_pick(PlanState& ps, Step& step)
{
    reads_ranks(ps, step, false);
    const auto xy = OIIO::Strutil::splitsv(step.arg, ",");
    auto number = [&](std::string_view text, int& v) {
        OIIO::string_view s = OIIO::Strutil::strip(text);
        return OIIO::Strutil::parse_int(s, v) && s.empty();
    };
    if (xy.size() != 2 || !number(xy[0], step.x) || !number(xy[1], step.y))
        throw Error(ErrorKind::Usage, "--pick " + step.arg, "expected pixel coordinates X,Y, e.g. 120,45");
    step.text_value = word_modifier(step, "mode", "add", { "add", "remove" });
    if (word_modifier(step, "format", "text", { "text", "json" }) == "json")
        step.int_value = 1;
    step.bottom_origin = word_modifier(step, "origin", "top", { "top", "bottom" }) == "bottom";
}

void plan_decrypt(PlanState& ps, Step& step)
{
    reads_ranks(ps, step, false);
    step.int_value = flag_modifier(step, "split", 0);
    ps.kind = ResultKind::Decrypt;
    ps.split = step.int_value != 0;
}

void plan_render(PlanState& ps, Step& step)
{
    step.path = PathPattern(step.arg);
    if (auto it = step.mods.find("holdout"); it != step.mods.end())
        step.entries = parse_checked_list(it->second, "--render:holdout");
    ps.kind = ResultKind::Render;
    ps.render_pending = true;
    ps.inputs.push_back(step.arg);
}

void plan_default_type(PlanState& ps, Step& step)
{
    static const std::vector<std::string> types = { "float", "half", "uint8", "uint16" };
    if (std::count(types.begin(), types.end(), step.arg) == 0)
        throw Error(ErrorKind::Usage, "-d " + step.arg, "expected float, half, uint8 or uint16"
                                               + did_you_mean(step.arg, types));
    ps.default_type = step.arg;
}

namespace {

// "-o x.exr:type=half": the modifier was typed on the path, where it would become part of the
// file name; say where it goes.
void check_path_modifiers(const Step& step)
{
    const Command* out = find_command("-o");
    for (size_t c = step.arg.find(':'); c != std::string::npos; c = step.arg.find(':', c + 1)) {
        const std::string rest = step.arg.substr(c + 1);
        const size_t eq = rest.find('=');
        if (eq == std::string::npos)
            continue;
        const std::string name = rest.substr(0, eq);
        for (const ModifierHelp& m : out->modifiers)
            if (name == m.name)
                throw Error(ErrorKind::Usage, "-o " + step.arg,
                                 "modifiers go on the option, not the path: -o:" + rest + " "
                                     + step.arg.substr(0, c));
    }
}

}  // namespace

void plan_output(PlanState& ps, Step& step)
{
    if (ps.kind == ResultKind::None)
        throw Error(ErrorKind::Usage, "-o " + step.arg, "nothing to write: put --matte, --keyable, --preview, "
                                           "--decrypt, --premult or --render before -o");
    check_path_modifiers(step);
    step.path = PathPattern(step.arg);
    flag_modifier(step, "keep-metadata", 0);
    if (!step.mods.count("type") && !ps.default_type.empty())
        step.mods["type"] = ps.default_type;  // -d TYPE before it
    const std::string type = word_modifier(step, "type", "default",
                                           { "default", "float", "half", "uint8", "uint16" });
    for (const std::string& o : ps.outputs)
        if (o == step.arg)
            throw Error(ErrorKind::Usage, "-o " + step.arg, "is written twice in one chain");
    ps.outputs.push_back(step.arg);
    // The result a split decrypt writes is a set of files, one per name.
    if (ps.kind == ResultKind::Decrypt && ps.split)
        step.text_value = "split";
    step.int_value = int(ps.kind);
    if (auto it = step.mods.find("compression"); it != step.mods.end()) {
        // The modifier as typed names an unknown codec; check_output_path() says what the
        // result allows (no lossy codec for ids or coverage).
        parse_exr_compression(it->second, "-o:compression=" + it->second);
        if (output_format(step.arg) != "openexr")
            throw Error(ErrorKind::Usage, "-o:compression=" + it->second, "applies to .exr outputs only");
        if (ps.kind == ResultKind::Render)
            throw Error(ErrorKind::Usage, "-o:compression=" + it->second, "a render is written as the "
                                                             "sampler writes it (zips)");
    }
    check_output_path(ps, step, type);
    if (auto it = step.mods.find("colorspace"); it != step.mods.end())
        check_colorspace(it->second);
    if (ps.kind == ResultKind::Render || ps.kind == ResultKind::Layers) {
        // After a render or authored layers are written, the file is the input of what follows.
        ps.render_pending = false;
        ps.has_input = true;
        ++ps.stacked;
        ps.kind = ResultKind::None;
        ps.inputs.push_back(step.arg);
    }
}

namespace {

// The step as typed, for messages: "--matte 'a, b'".
std::string step_text(const Step& step)
{
    const Command* cmd = find_command(step.name);
    return cmd && cmd->arg_name ? step.name + " " + quoted_arg(step.arg) : step.name;
}

bool makes_result(const std::string& name)
{
    return name == "--matte" || name == "--matte-file" || name == "--keyable"
           || name == "--preview" || name == "--decrypt" || name == "--cryptomerge"
           || name == "--encrypt" || name == "--crypto-pack" || name == "--graph";
}

// `idmatte --info a.exr b.exr`, oiiotool's order: an --info before every input asks about each
// input, so it runs after each of them. An input alone is a question about the file too: it
// gets --info.
void place_info(std::vector<Step>& chain)
{
    std::vector<Step> leading;
    auto first_input = std::find_if(chain.begin(), chain.end(),
                                    [](const Step& s) { return s.name == "input"; });
    if (first_input == chain.end())
        return;
    for (auto it = chain.begin(); it != first_input;)
        if (it->name == "--info")
            leading.push_back(*it), it = chain.erase(it), --first_input;
        else
            ++it;
    const bool inputs_only = std::all_of(chain.begin(), chain.end(),
                                         [](const Step& s) { return s.name == "input"; });
    if (leading.empty() && inputs_only) {
        leading.emplace_back();
        leading.back().name = "--info";
    }
    if (leading.empty())
        return;
    std::vector<Step> placed;
    for (Step& s : chain) {
        const bool input = s.name == "input";
        const int position = s.position;
        placed.push_back(std::move(s));
        if (input)
            for (Step info : leading) {
                info.position = position;
                placed.push_back(std::move(info));
            }
    }
    chain = std::move(placed);
}

}  // namespace

std::vector<std::string> plan_chain(CommandLine& cl)
{
    std::vector<Step>& chain = cl.chain;
    place_info(chain);

    PlanState ps;
    ps.options = &cl.options;
    // The step whose result no -o has written yet: a result never written is a mistake (the
    // run would exit 0 having done nothing), found before any work.
    const Step* unwritten = nullptr;
    const auto never_written = [&]() {
        return Error(ErrorKind::Usage, step_text(*unwritten),
                     std::string("the ") + result_kind_name(ps.kind)
                         + " it makes is never written: add -o PATH after it");
    };
    for (Step& step : chain) {
        if (step.name == "input") {
            if (ps.render_pending)
                throw Error(ErrorKind::Usage, step.arg, "--render must be followed by -o");
            if (unwritten)
                throw never_written();
            plan_input(ps, step);
            continue;
        }
        if (ps.render_pending && step.name != "-o")
            throw Error(ErrorKind::Usage, step.name, "--render must be followed by -o");
        if (makes_result(step.name) && unwritten)
            throw never_written();
        find_command(step.name)->plan(ps, step);
        if (makes_result(step.name))
            unwritten = &step;
        else if (step.name == "-o" || step.name == "--pick" || step.name == "--export-looks")
            unwritten = nullptr;  // written, printed (a pick prints the edited list), or its
                                  // grades exported (a graph run for its looks alone)
    }
    if (ps.render_pending)
        throw Error(ErrorKind::Usage, "--render", "needs -o after it");
    if (unwritten)
        throw never_written();
    // How the frames read the ranks: several mattes of one layer of one input are made in one
    // pass over the file (nothing kept); any other chain that reads them more than once keeps
    // them in the cache.
    const int inputs = int(std::count_if(chain.begin(), chain.end(), [](const Step& s) { return s.name == "input"; }));
    cl.options.one_pass_mattes = ps.rank_readers > 1 && ps.only_mattes_read_ranks && inputs == 1;
    cl.options.keep_ranks = ps.rank_readers > 1 && !cl.options.one_pass_mattes;
    // Doubtful lists: warnings, or with --strict errors before any work.
    if (cl.options.strict && !ps.warnings.empty())
        throw Error(ErrorKind::Usage, {}, ps.warnings.front() + " (--strict)");
    return ps.warnings;
}

}  // namespace idmatte::cli
