// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The pieces of the `idmatte` command, private to it.
//
// How a command line runs (oiiotool style):
//   1. parse_command_line() splits argv into global options (--threads, --frames, ...) and a
//      chain of Steps read left to right; every `--op:mod=val` is split once here.
//   2. plan_chain() walks the chain once before any work: it checks modifiers, parses lists,
//      coordinates and names files, checks that each -o has something to write and a format
//      that can be written. Usage errors stop here (exit 2) and nothing is read or written.
//   3. run_batch() runs the chain once per frame (one frame when the input is a plain file) on
//      OIIO's thread pool. A frame reads its input once: a chain with one matte streams the
//      ranks (nothing kept), any other chain works on the layer's cached ranks. Errors are caught per frame and become the exit code.

#include <idmatte/idmatte.h>
#include <idmatte/sequence.h>
#include <idmatte/sampler.h>
#include <idmatte/scene.h>

#include <OpenImageIO/imagebuf.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace idmatte::nodes {
class Graph;
}

namespace idmatte::cli {

/// The exit code of a run that failed with an error of this kind, decided by kind alone:
/// 1 for an output that cannot be written, and for any failure of a frame in a batch (the other
/// frames go on); 2 for bad usage (found before any work) and for an input of a single run that
/// cannot be read, is corrupt or is too large.
int exit_code(ErrorKind kind, bool batch);

// ---------------------------------------------------------------------------------------------
// The command line (args.cpp)

using Modifiers = std::map<std::string, std::string>;

/// One action of the chain, as typed, plus what plan_chain() parsed out of it.
struct Step {
    std::string name;  ///< "--matte", "-o", or "input" for a positional argument
    std::string arg;   ///< the argument, if the command takes one
    Modifiers mods;
    int position = 0;  ///< index in argv, for messages

    // Filled by planning (so per-frame work never parses text).
    PathPattern path;                  ///< input / output / scene / names file
    std::vector<std::string> entries;  ///< --matte, --matte-file, highlight
    bool has_entries = false;
    int x = 0, y = 0;                  ///< --pick
    bool bottom_origin = false;        ///< --pick:origin=bottom (Nuke's y)
    int int_value = 0;                 ///< modifiers that are numbers or flags
    std::string text_value;            ///< modifiers that are words
    /// --graph: the graph, loaded once with its --set assignments applied; every frame
    /// evaluates it in a context of its own (frames run in parallel on one graph).
    std::shared_ptr<nodes::Graph> graph;
};

struct Options {
    int threads = 0;  ///< 0: all cores
    int verbosity = 1;  ///< 0 quiet, 1 normal, 2 verbose
    std::string frames_text;  ///< --frames as given ("" without it)
    std::vector<int> frames;  ///< --frames parsed
    std::optional<std::pair<int, int>> chunk;
    bool strict = false;
    bool skip_existing = false;
    bool dry_run = false;    ///< -n: print what would be read and written, touch nothing
    bool no_clobber = false; ///< --no-clobber: leave existing outputs alone (warning)
    bool help = false, version = false;
    bool keep_ranks = false;  ///< set by planning: more than one step reads a layer's ranks
    bool one_pass_mattes = false;  ///< set by planning: they are all mattes of one layer
};

struct CommandLine {
    Options options;
    std::vector<Step> chain;
};

CommandLine parse_command_line(int argc, const char* const* argv);

// ---------------------------------------------------------------------------------------------
// Per-frame state and the command table (commands.cpp; the steps: steps.h, plan.cpp, run.cpp;
// help.cpp)

enum class ResultKind { None, Matte, Color, Rgba, Decrypt, Render, Layers };
const char* result_kind_name(ResultKind kind);

/// The current result of the chain: what the next -o writes.
struct Result {
    ResultKind kind = ResultKind::None;
    OIIO::ImageBuf image;                 ///< Matte, Color, Rgba
    std::vector<SparseMatte> mattes;      ///< Decrypt
    OIIO::ROI region, display;            ///< Decrypt: the data and display windows
    LayerRef layer;                       ///< the layer it came from
    bool ids = false;                     ///< Color: a keyable image (ids in B)
    std::string list_text;                ///< Matte: the list it was made from
    bool inverted = false;
    bool split = false;                   ///< Decrypt: one file per name
    std::optional<Scene> scene;           ///< Render: parsed, rendered by -o
    std::vector<LayerRef> layers;         ///< Layers: merged, encrypted or packed (author.h)
    OIIO::ImageBuf beauty;                ///< Layers: their beauty, if any
    std::vector<std::string> names;       ///< Layers: the name each is written under (renames)
    OIIO::ParamValueList attributes;      ///< Layers: more header attributes (a graph's record)
};

/// A matte made ahead, in the one pass over the layer, for its step to take.
struct PreparedMatte {
    OIIO::ImageBuf image;
    CheckedList checked;  ///< its list and the list's match diagnostics
};

/// Everything one frame's run of the chain knows. One per frame; never shared.
struct FrameState {
    const Options* options = nullptr;
    const std::vector<Step>* chain = nullptr;  ///< the whole chain (one-pass mattes look ahead)
    int frame = 0;
    bool batch = false;
    std::string input;  ///< the current input path (this frame's)
    std::vector<std::string> stack;  ///< every input of the frame so far, oldest first
    FileRef file;       ///< opened on first use
    std::string layer_name;
    std::vector<std::string> entries;  ///< the current list
    bool has_list = false;
    Result result;
    std::string out;  ///< text for stdout, printed in frame order
    std::vector<std::string> warnings;
    std::vector<std::string> written;
    std::vector<std::string> inputs_seen;  ///< files this frame read, never to be overwritten
    int status = 0;  ///< 1 when a check found problems
    std::map<const Step*, PreparedMatte> prepared_mattes;  ///< made in one pass, taken in turn
    std::vector<LayerRef> warned_layers;  ///< layers whose warnings are among `warnings`

    const File& open_file();
    LayerRef layer();
};

/// What planning tracks while it walks the chain (the kind of the current result).
struct PlanState {
    const Options* options = nullptr;
    ResultKind kind = ResultKind::None;
    bool keyable = false;        ///< the current colour image holds ids (--keyable)
    std::string default_type;    ///< -d TYPE: the type of the outputs that follow
    std::vector<std::string> warnings;
    bool has_input = false;
    int stacked = 0;  ///< inputs so far (two-input steps take the last two)
    bool render_pending = false;
    bool split = false;  ///< the current decrypt writes one file per name
    std::vector<std::string> outputs;  ///< output pattern texts, to refuse duplicates
    std::vector<std::string> inputs;
    Step* authoring = nullptr;  ///< the --cryptomerge / --encrypt a --layer after it limits
    Step* graph = nullptr;  ///< the last --graph step (its --set assignments go into its entries)
    const Step* layer_before_input = nullptr;  ///< a --layer with no input before it (yet)
    int rank_readers = 0;   ///< steps that read a layer's ranks (a matte, a pick, a decrypt, ...)
    bool only_mattes_read_ranks = true;  ///< ... and they are all --matte / --matte-file of one layer
};

struct ModifierHelp {
    const char* name;
    const char* help;
    bool list = false;  ///< the value is a matte list: its colons are kept (namespaced names)
};

struct Command {
    const char* name;      ///< "--matte"
    const char* alias;     ///< another spelling, or nullptr
    const char* arg_name;  ///< nullptr when the command takes no argument
    std::vector<ModifierHelp> modifiers;
    const char* help;
    bool global;  ///< an option for the whole run, not a step of the chain
    /// Global options: apply to Options (called while parsing).
    std::function<void(Options&, const Step&)> apply;
    /// Chain steps: check and pre-parse (before any work), then run (once per frame).
    std::function<void(PlanState&, Step&)> plan;
    std::function<void(FrameState&, const Step&)> run;
};

const std::vector<Command>& command_table();
const Command* find_command(const std::string& name);
/// Check and pre-parse the chain before any work (usage errors throw an Error of kind Usage). An input
/// alone gets --info. Returns warnings found while planning (an empty list); with --strict they
/// are errors instead.
std::vector<std::string> plan_chain(CommandLine& cl);
void run_step(FrameState& state, const Step& step);
std::string help_text();

// ---------------------------------------------------------------------------------------------
// Outputs (output.cpp)

/// The core's role (output.h) of a result of this kind.
ImageRole output_role(ResultKind kind, bool keyable);
/// Throws a Usage error when the -o `step` cannot write the result planned so far as `type`
/// ("default" or a type name): the core's check_output (format, folder, type, codec, an input
/// of the chain) while planning, plus what only the command writes (renders, decrypts).
void check_output_path(const PlanState& ps, const Step& step, const std::string& type);
/// Throws when the OCIO config has no such colour space ("none" is always fine).
void check_colorspace(const std::string& name);

struct WriteSettings {
    bool keep_metadata = false;
    std::string colorspace;  ///< "" = the config's default display view; "none" = raw
    std::string type;        ///< "" = default for the format
    std::string compression; ///< "" = the core's default (zip); EXR only
    std::vector<std::string> protect;  ///< the files this frame read (never replaced)
    /// --no-clobber: outputs that exist are left alone and their paths added here.
    std::vector<std::string>* kept = nullptr;
};

/// Write the current result to `path` (temporary name in the same folder, then rename).
/// Returns the paths written (not those settings.kept holds).
std::vector<std::string> write_result(const Result& result, const std::string& path,
                                      const WriteSettings& settings, int nthreads);

/// Render a scene to `path` (and its sibling files), each through a registered temporary file.
std::vector<std::string> write_render_output(const Scene& scene, const std::string& path,
                                             int nthreads);

/// Install the SIGINT/SIGTERM handler that removes in-flight temporary files.
void install_signal_handlers();

// ---------------------------------------------------------------------------------------------
// Node graphs (graph.cpp)

void plan_graph(PlanState& ps, Step& step);
void run_graph(FrameState& st, const Step& step);
/// Each -o of a --graph checked against the layout of the graph's output for `frame` (the
/// first frame to run), before any pixel is computed (nodes::Graph::check_write): a format
/// that cannot hold its channels, an output that is one of its sources. Throws Error (Usage).
/// A source that is missing or damaged on that frame is left to the frame to report.
void check_graph_outputs(const CommandLine& cl, int frame);
/// --set NODE.PARAM=VALUE: recorded on the --graph step before it, applied on every frame.
void plan_set(PlanState& ps, Step& step);
/// --export-looks PATH: after --graph, each CDL MatteGrade as an ASC CDL ColorCorrection in
/// PATH (.ccc) and looks.json beside it (nodes::Graph::export_looks), for each frame's lists.
void plan_export_looks(PlanState& ps, Step& step);
void run_export_looks(FrameState& st, const Step& step);

// Running (batch.cpp)

int run_batch(const CommandLine& cl);

// ---------------------------------------------------------------------------------------------
// The browser viewer (view.cpp)

/// `idmatte view ARGS...`: replaces the process with `python3 -m idmatte.view ARGS...`, the
/// package found next to the binary (build tree or install prefix). Returns only on failure.
int run_view(int argc, char** argv);

}  // namespace idmatte::cli
