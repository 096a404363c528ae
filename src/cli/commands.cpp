// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The command table: every command with its modifiers and help, and the functions that plan it
// (plan.cpp: before any work) and run it (run.cpp: once per frame).
#include "steps.h"

#include <OpenImageIO/strutil.h>

namespace idmatte::cli {

const char* result_kind_name(ResultKind kind)
{
    switch (kind) {
    case ResultKind::Matte: return "matte";
    case ResultKind::Color: return "colour image";
    case ResultKind::Rgba: return "RGBA image";
    case ResultKind::Decrypt: return "decrypt";
    case ResultKind::Render: return "render";
    case ResultKind::Layers: return "crypto layers";
    default: return "nothing";
    }
}

namespace {

// ---------------------------------------------------------------------------------------------
// Global options

// The core's grammar errors name the text ("frames '1-x': ..."); on the command line they name
// the option as it was typed ("--frames 1-x: ...").
template<class F> auto as_option(const Step& step, F parse)
{
    try {
        return parse();
    } catch (const Error& e) {
        throw Error(e.kind(), step.name + " " + step.arg, e.message());
    }
}

int int_arg(const Step& step, int lo, int hi)
{
    int v = 0;
    OIIO::string_view s = step.arg;
    if (!OIIO::Strutil::parse_int(s, v) || !s.empty() || v < lo || v > hi)
        throw Error(ErrorKind::Usage, step.name + " " + step.arg, "expected a whole number from "
                                                         + std::to_string(lo) + " to "
                                                         + std::to_string(hi));
    return v;
}

// -q and -v contradict each other: neither silently wins.
int verbosity_arg(const Options& o, const Step& step, int level)
{
    if (o.verbosity != 1 && o.verbosity != level)
        throw Error(ErrorKind::Usage, step.name, "contradicts " + std::string(level ? "-q" : "-v")
                                                     + ": give -q (errors only) or -v (more), "
                                                       "not both");
    return level;
}

std::vector<Command> make_table()
{
    auto global = [](const char* name, const char* alias, const char* arg, const char* help,
                     std::function<void(Options&, const Step&)> apply) {
        Command c { name, alias, arg, {}, help, true, std::move(apply), nullptr, nullptr };
        return c;
    };
    auto step = [](const char* name, const char* arg, std::vector<ModifierHelp> mods,
                   const char* help, std::function<void(PlanState&, Step&)> plan,
                   std::function<void(FrameState&, const Step&)> run) {
        Command c { name, nullptr, arg, std::move(mods), help, false, nullptr, std::move(plan),
                    std::move(run) };
        return c;
    };
    return {
        step("--info", nullptr,
             { { "format", "text (default) or json (schema: see --help)" },
               { "check", "1: validate against the format rules, list every problem, exit 1 if any" },
               { "names", "1: list every manifest name with its id, per layer (also with -v)" },
               { "tree", "1: the names as a tree (split on / and :) with a count per node" },
               { "tree-depth", "N: only N levels of the tree" } },
             "Describe the current input: parts, windows, layers, depth, manifests, warnings. "
             "Before the inputs (idmatte --info a.exr b.exr, as oiiotool), it describes each.",
             plan_info, run_info),
        step("--layer", "NAME", {},
             "Choose the crypto layer by full name or unambiguous suffix (CryptoObject matches "
             "ViewLayer.CryptoObject); optional when the file has one layer.",
             plan_layer, run_layer),
        step("--matte", "LIST", {},
             "Matte of a Nuke-style list (commas, \"quotes\", \\ escapes, wildcards, <raw id>).",
             plan_matte, run_matte),
        step("--matte-file", "FILE", {},
             "Matte of the entries in FILE, one entry (name or pattern) per line, no quoting; "
             "blank lines and lines starting with # are skipped (a name starting with # is "
             "the entry [#]name).",
             plan_matte_file, run_matte),
        step("--invert", nullptr, {}, "Invert the current matte (1 - matte).", plan_invert,
             run_invert),
        step("--premult", nullptr, {},
             "Multiply the input's beauty RGBA by the current matte.", plan_premult, run_premult),
        step("--keyable", nullptr, {},
             "Keyable image: R, G id colours blended by coverage, B the rank-0 id (float, exact).",
             plan_keyable, run_keyable),
        step("--preview", nullptr,
             { { "mode", "colors (default) or edges" },
               { "highlight", "a list whose pixels are lifted towards white", true } },
             "Colour preview of the ids, as Nuke shows them.", plan_preview, run_preview),
        step("--pick", "X,Y",
             { { "mode", "add (default) or remove" },
               { "format", "text (default: the new list) or json ({id, name, coverage, rank, list})" },
               { "origin", "top (default: y counts down from the top, as in OpenImageIO) or "
                           "bottom (y counts up from the bottom, as in Nuke)" } },
             "Pick the id at pixel X,Y and print the edited list (edits the --matte before it; "
             "modifiers may also follow the coordinates: --pick 120,45:mode=remove).",
             plan_pick, run_pick),
        step("--decrypt", nullptr,
             { { "split", "1: one file per name ({name} in the -o path, else .<name> before the "
                          "extension)" } },
             "One matte channel per manifest name (safe, unique channel names; the real names in "
             "the header attribute idmatte/channel_names).",
             plan_decrypt, run_decrypt),
        step("--render", "SCENE",
             { { "holdout", "a list of object names (wildcards) rendered as holdouts: they hide "
                            "what is behind them but count for the null id", true } },
             "Render a scene JSON with the reference sampler; the next -o writes it (.exr), and "
             "the written file becomes the input of what follows.",
             plan_render, run_render),
        step("--cryptomerge", nullptr,
             { { "mode", "over (default: A over B) or plus (A + B, exact for holdout-split renders)" },
               { "depth", "ranks kept (default: the larger input depth)" },
               { "drop-a", "a list of ids removed from A first (their coverage becomes nothing)", true },
               { "drop-b", "a list of ids removed from B first", true } },
             "Merge the crypto layers of the two most recent inputs (the earlier is A, the "
             "foreground): every layer both have, or --layer's; beauty A over B (or A + B). "
             "-o writes an .exr that becomes the input of what follows.",
             plan_cryptomerge, run_cryptomerge),
        step("--encrypt", nullptr,
             { { "name", "the new id's name (required)" },
               { "mode", "over (default), under or plus" },
               { "channel", "the matte's channel (default: A, else Y, else its only channel)" },
               { "depth", "ranks kept (default: the layer's)" } },
             "Add the last input's matte to the layer of the input before it as a new named id "
             "(Encryptomatte); --layer chooses the layer when the file has several.",
             plan_encrypt, run_encrypt),
        step("--crypto-pack", nullptr,
             { { "rename", "K/LAYER=NAME[,K/LAYER=NAME...]: write layer LAYER of the K-th input "
                           "(1: the first) as NAME (its channels and metadata key follow)" } },
             "Every crypto layer of the inputs so far, with the first one's beauty, in one .exr "
             "(two layers of one name are an error: rename one).",
             plan_crypto_pack, run_crypto_pack),
        step("--graph", "GRAPH",  {},
             "Evaluate a node graph file (JSON, see the README) for each frame; -o writes its "
             "output node. A CryptoSource file with #### makes a sequence (--frames).",
             plan_graph, run_graph),
        step("--set", "NODE.PARAM=VALUE", {},
             "After --graph: override a parameter for this run (--set key.matte_list=bunny2; "
             "JSON for non-string parameters).",
             plan_set, [](FrameState&, const Step&) {}),
        step("--export-looks", "PATH.ccc", {},
             "After --graph: write each CDL MatteGrade as an ASC CDL ColorCorrection (id = the "
             "node's name, description = its list) and looks.json beside it (each grade's list "
             "and the names it selects), for the 3D side.",
             plan_export_looks, run_export_looks),
        step("-o", "PATH",
             { { "keep-metadata", "1: copy the layer's cryptomatte/* metadata (sidecar manifests "
                                  "become inline)" },
               { "colorspace", "OCIO colour space for colour images in PNG/TIFF/JPEG (default: "
                               "the config's default display view, sRGB; none: no transform)" },
               { "type", "float, half, uint8 or uint16 (default: float for EXR, uint16 for "
                         "PNG/TIFF, uint8 for JPEG; EXR has no uint8/uint16; -d TYPE sets it for "
                         "the outputs that follow)" },
               { "compression", "EXR compression: none, rle, zips[:level], zip[:level] (default; "
                                "level 1-9, 1 writes about twice as fast), piz, or the "
                                "lossy pxr24, b44, b44a, dwaa[:level], dwab[:level], which only "
                                "colour images (--preview, --premult) may use", true } },
             "Write the current result. Several -o in one chain are fine; the input is read once. "
             "Modifiers go on the option: -o:type=half PATH.",
             plan_output, run_output),
        step("-d", "TYPE", {},
             "Default type of the outputs that follow (as oiiotool -d): float, half, uint8, "
             "uint16; -o:type= overrides it.",
             plan_default_type, [](FrameState&, const Step&) {}),
        global("--frames", nullptr, "LIST",
               "Frames of the sequence: 1-240, 1-240x2, 1,5,10-12 (default: the files on disk).",
               [](Options& o, const Step& s) {
                   o.frames = as_option(s, [&] { return parse_frame_list(s.arg); });
                   o.frames_text = s.arg;
               }),
        global("--chunk", nullptr, "K/N",
               "Run only the K-th of N equal slices of the frame list (farm tasks, K = 1..N).",
               [](Options& o, const Step& s) {
                   o.chunk = as_option(s, [&] { return parse_chunk(s.arg); });
               }),
        global("--strict", nullptr, nullptr,
               "Stop at the first frame that fails; list warnings (a name the manifest lacks, a "
               "list that selects no pixel, an empty list) become errors.",
               [](Options& o, const Step&) { o.strict = true; }),
        global("-n", "--dry-run", nullptr,
               "Dry run: print what would be read and written, frame by frame; touch nothing.",
               [](Options& o, const Step&) { o.dry_run = true; }),
        global("--no-clobber", nullptr, nullptr,
               "Leave existing outputs alone (a warning names each one not overwritten).",
               [](Options& o, const Step&) { o.no_clobber = true; }),
        global("--skip-existing", nullptr, nullptr,
               "Skip frames whose outputs all exist already (resume a farm job).",
               [](Options& o, const Step&) { o.skip_existing = true; }),
        global("--threads", nullptr, "N", "Threads to use (default 0: all cores).",
               [](Options& o, const Step& s) { o.threads = int_arg(s, 0, 1024); }),
        global("-q", "--quiet", nullptr, "Quiet: errors only (not with -v).",
               [](Options& o, const Step& s) { o.verbosity = verbosity_arg(o, s, 0); }),
        global("-v", "--verbose", nullptr, "Verbose: every file written, timings (not with -q).",
               [](Options& o, const Step& s) { o.verbosity = verbosity_arg(o, s, 2); }),
        global("--help", "-h", nullptr, "This help.", [](Options& o, const Step&) { o.help = true; }),
        global("--version", nullptr, nullptr, "Print the version.",
               [](Options& o, const Step&) { o.version = true; }),
    };
}

}  // namespace

const std::vector<Command>& command_table()
{
    static const std::vector<Command> table = make_table();
    return table;
}

const Command* find_command(const std::string& name)
{
    for (const Command& c : command_table())
        if (name == c.name || (c.alias && name == c.alias))
            return &c;
    return nullptr;
}

}  // namespace idmatte::cli
