// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The command table: one small function per command. Planning (before any work) checks and
// pre-parses each step; running (per frame) calls one library function on the current state.
#include "cli.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace idmatte::cli {

const char* result_kind_name(ResultKind kind)
{
    switch (kind) {
    case ResultKind::Matte: return "matte";
    case ResultKind::Color: return "colour image";
    case ResultKind::Rgba: return "RGBA image";
    case ResultKind::Decrypt: return "decrypt";
    case ResultKind::Render: return "render";
    default: return "nothing";
    }
}

// ---------------------------------------------------------------------------------------------
// FrameState

const File& FrameState::open_file()
{
    if (!file) {
        if (input.empty())
            throw Error(ErrorKind::Usage, "idmatte", "no input file before this command");
        file = File::open(input);
        inputs_seen.push_back(input);
    }
    return *file;
}

LayerRef FrameState::layer()
{
    LayerRef l = open_file().layer(layer_name);
    l->check_decodable();
    return l;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Modifier helpers (planning)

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

// A list checked to the entry: malformed raw ids are usage errors found before any work.
std::vector<std::string> parse_list_arg(const std::string& where, const std::string& text)
{
    try {
        std::vector<std::string> entries = parse_list(text);
        uint32_t id = 0;
        for (const std::string& e : entries)
            (void)parse_raw_id_entry(e, id);
        return entries;
    } catch (const Error& e) {
        throw Error(e.kind(), where, e.what());
    }
}

std::string quoted_arg(const std::string& text) { return "'" + text + "'"; }

void need_layer_input(const PlanState& ps, const Step& step)
{
    if (!ps.has_input)
        throw Error(ErrorKind::Usage, step.name, "needs an input file before it");
}

void need_kind(const PlanState& ps, const Step& step, ResultKind kind, const char* what)
{
    if (ps.kind != kind)
        throw Error(ErrorKind::Usage, step.name, std::string("needs ") + what + " before it (the current result is "
                                        + result_kind_name(ps.kind) + ")");
}

// A doubtful list: a warning, or with --strict an error (the frame fails, nothing is written).
void warn(FrameState& st, const std::string& context, const std::string& message)
{
    if (st.options && st.options->strict)
        throw Error(ErrorKind::Usage, context, message + " (--strict)");
    st.warnings.push_back(Error(ErrorKind::Usage, context, message).what());
}

void warn_unmatched(FrameState& st, const Layer& layer, const std::vector<std::string>& unmatched)
{
    if (unmatched.empty())
        return;
    std::vector<std::string> names;
    for (const Manifest::Entry& e : layer.manifest().entries())
        names.push_back(e.name);
    for (const std::string& u : unmatched) {
        if (has_wildcards(u))
            warn(st, layer.context(), "pattern '" + u + "' matches no name"
                         + did_you_mean(u, names));
        else
            warn(st, layer.context(), "'" + u + "' is not in the manifest"
                         + did_you_mean(unescape_entry(u), names) + " (matched by its hash)");
    }
}

// Whether every pixel of `image` is 0. A matte is local float: scanned until its first
// covered pixel (ImageBufAlgo::nonzero_region walks all of it with iterators, ~40 ms at UHD).
bool all_zero(const OIIO::ImageBuf& image)
{
    if (!image.localpixels() || image.spec().format != OIIO::TypeDesc::FLOAT)
        return OIIO::ImageBufAlgo::nonzero_region(image).npixels() == 0;  // all zero: an empty ROI
    const float* p = static_cast<const float*>(image.localpixels());
    const size_t n = size_t(image.spec().image_pixels()) * size_t(image.nchannels());
    return std::all_of(p, p + n, [](float v) { return v == 0.f; });
}

// Entries that select nothing: a warning naming them (a typo in a pipeline must not pass as
// an empty matte).
void warn_empty(FrameState& st, const Layer& layer, const OIIO::ImageBuf& matte)
{
    if (st.entries.empty())
        return;  // planning warned about the empty list already
    if (all_zero(matte))
        warn(st, layer.context(), "'" + format_list(st.entries) + "' selects no pixel");
}

// The mattes of every --matte and --matte-file step of the chain, in one pass over the layer
// (Options::one_pass_mattes), kept for the steps to take in turn.
void prepare_mattes(FrameState& st, const Layer& layer)
{
    std::vector<const Step*> steps;
    std::vector<Selection> selections;
    std::vector<std::vector<std::string>> unmatched;
    for (const Step& s : *st.chain)
        if (s.name == "--matte" || s.name == "--matte-file") {
            steps.push_back(&s);
            unmatched.emplace_back();
            selections.push_back(layer.select(s.entries, &unmatched.back()));
        }
    std::vector<OIIO::ImageBuf> images = mattes(layer, selections);
    for (size_t i = 0; i < steps.size(); ++i)
        st.prepared_mattes[steps[i]] = { std::move(images[i]), std::move(unmatched[i]) };
}

// The matte of the current list, as the current result. `step` is the --matte or --matte-file
// step that set the list (null when a pick edited it).
void make_matte(FrameState& st, const Step* step = nullptr)
{
    LayerRef layer = st.layer();
    Result r;
    r.kind = ResultKind::Matte;
    // A chain that reads the ranks once streams them (the memory of the matte alone), and so
    // does one of several mattes of one layer (all made in the same pass, each list resolved
    // there once); any other decodes them once into the cache.
    if (step && st.options->one_pass_mattes && st.chain) {
        if (st.prepared_mattes.empty())
            prepare_mattes(st, *layer);
        PreparedMatte& prepared = st.prepared_mattes.at(step);
        r.image = std::move(prepared.image);
        warn_unmatched(st, *layer, prepared.unmatched);
    } else {
        std::vector<std::string> unmatched;
        const Selection sel = layer->select(st.entries, &unmatched);
        warn_unmatched(st, *layer, unmatched);
        r.image = st.options->keep_ranks ? matte(*layer->ranks(), sel) : matte(*layer, sel);
    }
    warn_empty(st, *layer, r.image);
    r.layer = layer;
    r.list_text = format_list(st.entries);
    st.result = std::move(r);
}

// ---------------------------------------------------------------------------------------------
// Chain steps

void plan_input(PlanState& ps, Step& step)
{
    step.path = PathPattern(step.arg);
    ps.has_input = true;
    ps.kind = ResultKind::None;
    ps.inputs.push_back(step.arg);
}
void run_input(FrameState& st, const Step& step)
{
    st.input = step.path.at(st.frame);
    st.file.reset();
    st.result = Result();
}

void plan_info(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    step.text_value = word_modifier(step, "format", "text", { "text", "json" });
    step.int_value = flag_modifier(step, "check", 0);
    flag_modifier(step, "names", 0);
}
void run_info(FrameState& st, const Step& step)
{
    DescribeOptions options;
    options.check = step.int_value != 0;
    // -v adds detail, as oiiotool --info -v does: the names.
    options.names = flag_modifier(step, "names", 0) != 0 || st.options->verbosity > 1;
    options.nthreads = st.options->threads;
    const FileInfo info = describe(st.open_file(), options);
    if (!info.problems.empty())
        st.status = 1;
    st.out += step.text_value == "json" ? to_json(info) + "\n" : to_text(info);
}

void plan_layer(PlanState& ps, Step& step)
{
    if (step.arg.empty())
        throw Error(ErrorKind::Usage, "--layer", "empty layer name");
    if (ps.rank_readers > 0)
        ps.only_mattes_read_ranks = false;  // mattes of two layers: not one pass over one
}
void run_layer(FrameState& st, const Step& step)
{
    st.layer_name = step.arg;
    if (st.file || !st.input.empty())
        st.layer();  // fail here, naming the layer, rather than at the next command
}

void plan_matte(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    step.entries = parse_list_arg("--matte", step.arg);
    if (step.entries.empty())
        ps.warnings.push_back("--matte " + quoted_arg(step.arg)
                              + ": the list is empty: the matte is black");
    ps.kind = ResultKind::Matte;
}
void run_matte(FrameState& st, const Step& step)
{
    st.entries = step.entries;
    st.has_list = true;
    make_matte(st, &step);
}

void plan_matte_file(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    // One entry per line, as a Python list holds one entry per item: no comma splitting, so
    // names pasted from a manifest need no quoting. Empty lines are skipped.
    std::ifstream in(step.arg, std::ios::binary);
    if (!in)
        throw Error(ErrorKind::Usage, step.arg, "cannot read the names file");
    std::string line;
    while (std::getline(in, line)) {
        if (!line.empty() && line.back() == '\r')
            line.pop_back();
        if (!line.empty())
            step.entries.push_back(line);
    }
    if (in.bad())
        throw Error(ErrorKind::Usage, step.arg, "cannot read the names file");
    try {
        uint32_t id = 0;
        for (const std::string& e : step.entries)
            (void)parse_raw_id_entry(e, id);
    } catch (const Error& e) {
        throw Error(e.kind(), step.arg, e.what());
    }
    if (step.entries.empty())
        ps.warnings.push_back(step.arg + ": no entries: the matte is black");
    ps.kind = ResultKind::Matte;
}

void plan_invert(PlanState& ps, Step& step) { need_kind(ps, step, ResultKind::Matte, "a matte"); }
void run_invert(FrameState& st, const Step&)
{
    st.result.image = OIIO::ImageBufAlgo::invert(st.result.image);
    st.result.inverted = !st.result.inverted;
}

void plan_premult(PlanState& ps, Step& step)
{
    need_kind(ps, step, ResultKind::Matte, "a matte");
    ps.kind = ResultKind::Rgba;
}
void run_premult(FrameState& st, const Step&)
{
    OIIO::ImageBuf rgba;
    try {
        rgba = read_beauty(st.open_file(), *st.result.layer, {}, st.options->threads);
    } catch (const Error& e) {
        throw Error(e.kind(), e.context(), e.message() + " (--premult needs the beauty R, G, B)");
    }
    st.result.image = premultiply(rgba, st.result.image, {}, st.options->threads);
    st.result.kind = ResultKind::Rgba;
}

void plan_keyable(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    ps.only_mattes_read_ranks = false;
    ps.kind = ResultKind::Color;
    ps.keyable = true;
}
void run_keyable(FrameState& st, const Step&)
{
    LayerRef layer = st.layer();
    Result r;
    r.kind = ResultKind::Color;
    r.image = keyable(*layer->ranks());
    r.layer = layer;
    st.result = std::move(r);
}

void plan_preview(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    ps.only_mattes_read_ranks = false;
    step.text_value = word_modifier(step, "mode", "colors", { "colors", "colours", "edges" });
    if (auto it = step.mods.find("highlight"); it != step.mods.end()) {
        step.entries = parse_list_arg("--preview:highlight", it->second);
        step.has_entries = true;
    }
    ps.kind = ResultKind::Color;
    ps.keyable = false;
}
void run_preview(FrameState& st, const Step& step)
{
    LayerRef layer = st.layer();
    Selection highlight;
    if (step.has_entries) {
        std::vector<std::string> unmatched;
        highlight = layer->select(step.entries, &unmatched);
        warn_unmatched(st, *layer, unmatched);
    }
    Result r;
    r.kind = ResultKind::Color;
    r.image = preview(*layer->ranks(), parse_preview_mode(step.text_value), highlight);
    r.layer = layer;
    st.result = std::move(r);
}

void plan_pick(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    ps.only_mattes_read_ranks = false;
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
void run_pick(FrameState& st, const Step& step)
{
    LayerRef layer = st.layer();
    const PickMode mode = parse_pick_mode(step.text_value);
    const Selection current = layer->select(st.entries);
    const auto ranks = layer->ranks();
    // Nuke counts y up from the bottom of the format (the display window); OIIO down from its top.
    const OIIO::ROI& display = ranks->display_window();
    const int y = step.bottom_origin ? display.yend - 1 - (step.y - display.ybegin) : step.y;
    if (!display.contains(step.x, y) && !ranks->ids(step.x, y))
        throw Error(ErrorKind::Usage, st.input, OIIO::Strutil::fmt::format(
                                       "--pick {}: outside the image: {}x{} (x {}..{}, y {}..{} "
                                       "counted from the {})",
                                       step.arg, display.width(), display.height(), display.xbegin,
                                       display.xend - 1, display.ybegin, display.yend - 1,
                                       step.bottom_origin ? "bottom (:origin=bottom)" : "top"));
    const Pick picked = pick(*ranks, step.x, y, mode, current);
    const std::vector<std::string> before = st.entries;
    st.entries = apply_pick(st.entries, picked, mode, layer->manifest(), layer->hash());
    st.has_list = true;
    const std::string list = format_list(st.entries);
    if (!picked.found)
        st.warnings.push_back(layer->context() + ": nothing to " + step.text_value + " at "
                              + std::to_string(step.x) + "," + std::to_string(step.y));
    const std::string prefix = st.batch ? st.input + ": " : "";
    if (step.int_value) {
        nlohmann::ordered_json j;
        j["x"] = step.x;
        j["y"] = step.y;
        j["mode"] = step.text_value;
        j["found"] = picked.found;
        j["id"] = picked.found ? nlohmann::ordered_json(id_hex(picked.id)) : nullptr;
        const std::string* name = picked.found ? layer->manifest().find_name(picked.id) : nullptr;
        j["name"] = name ? nlohmann::ordered_json(*name) : nullptr;
        j["coverage"] = picked.found ? nlohmann::ordered_json(picked.coverage) : nullptr;
        j["rank"] = picked.found ? nlohmann::ordered_json(picked.rank) : nullptr;
        j["entry"] = picked.found ? nlohmann::ordered_json(entry_for_id(picked.id, layer->manifest()))
                                  : nullptr;
        j["list"] = list;
        st.out += prefix + j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    } else {
        st.out += prefix + list + "\n";
    }
    // The matte on the stack follows the edited list, so `--pick ... -o` writes it.
    if (st.result.kind == ResultKind::Matte && st.entries != before)
        make_matte(st);
}

void plan_decrypt(PlanState& ps, Step& step)
{
    need_layer_input(ps, step);
    ++ps.rank_readers;
    ps.only_mattes_read_ranks = false;
    step.int_value = flag_modifier(step, "split", 0);
    ps.kind = ResultKind::Decrypt;
    ps.split = step.int_value != 0;
}
void run_decrypt(FrameState& st, const Step& step)
{
    LayerRef layer = st.layer();
    const Manifest& manifest = layer->manifest();
    if (manifest.empty())
        throw Error(ErrorKind::Input, layer->context(), "has no manifest names: nothing to decrypt");
    Result r;
    r.kind = ResultKind::Decrypt;
    r.mattes = st.options->keep_ranks ? decrypt(*layer->ranks(), manifest) : decrypt(*layer);
    r.region = layer->data_window();
    r.display = layer->display_window();
    r.layer = layer;
    r.split = step.int_value != 0;
    st.result = std::move(r);
}

void plan_render(PlanState& ps, Step& step)
{
    step.path = PathPattern(step.arg);
    ps.kind = ResultKind::Render;
    ps.render_pending = true;
    ps.inputs.push_back(step.arg);
}
void run_render(FrameState& st, const Step& step)
{
    Result r;
    r.kind = ResultKind::Render;
    r.scene = load_scene(step.path.at(st.frame));
    st.result = std::move(r);
}

void plan_default_type(PlanState& ps, Step& step)
{
    static const std::vector<std::string> types = { "float", "half", "uint8", "uint16" };
    if (std::count(types.begin(), types.end(), step.arg) == 0)
        throw Error(ErrorKind::Usage, "-d " + step.arg, "expected float, half, uint8 or uint16"
                                               + did_you_mean(step.arg, types));
    ps.default_type = step.arg;
}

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
    for (const std::string& i : ps.inputs)
        if (i == step.arg)
            throw Error(ErrorKind::Usage, "-o " + step.arg, "is also an input; refusing to overwrite an input");
    ps.outputs.push_back(step.arg);
    // The result a split decrypt writes is a set of files, one per name.
    if (ps.kind == ResultKind::Decrypt && ps.split)
        step.text_value = "split";
    step.int_value = int(ps.kind);
    // The folder can be checked now unless it changes per frame or per name.
    const size_t slash = step.arg.rfind('/');
    const std::string folder = slash == std::string::npos ? "" : step.arg.substr(0, slash);
    const bool folder_known = !PathPattern(folder).has_frame()
                              && folder.find("{name}") == std::string::npos;
    check_output_path(step.arg, ps.kind, ps.split && ps.kind == ResultKind::Decrypt, folder_known);
    const std::string format = output_format(step.arg);
    if (format == "openexr" && (type == "uint8" || type == "uint16"))
        throw Error(ErrorKind::Usage, "-o " + step.arg, "EXR holds no " + type
                                               + ": use float or half (or a .png/.tif output)");
    if (ps.kind == ResultKind::Color && ps.keyable) {
        // B holds the rank-0 id's bits as a float: only a float EXR keeps them.
        if (format != "openexr")
            throw Error(ErrorKind::Usage, "-o " + step.arg, "--keyable keeps the id in channel B, which needs "
                                               "a float .exr (use --preview for a picture)");
        if (type == "half")
            throw Error(ErrorKind::Usage, "-o " + step.arg, "--keyable keeps the id in channel B, which half "
                                               "cannot hold: write float");
    }
    if (auto it = step.mods.find("compression"); it != step.mods.end()) {
        const ExrCompression compression
            = parse_exr_compression(it->second, "-o:compression=" + it->second);
        if (format != "openexr")
            throw Error(ErrorKind::Usage, "-o:compression=" + it->second, "applies to .exr outputs only");
        if (ps.kind == ResultKind::Render)
            throw Error(ErrorKind::Usage, "-o:compression=" + it->second, "a render is written as the "
                                                             "sampler writes it (zips)");
        // Lossy codecs change values: fine for pictures, never for ids (keyable, renders) or
        // coverage (mattes, decrypts), which must stay exact.
        const bool colour = ps.kind == ResultKind::Rgba
                            || (ps.kind == ResultKind::Color && !ps.keyable);
        if (compression.lossy && !colour)
            throw Error(ErrorKind::Usage, "-o:compression=" + it->second,
                             std::string("is lossy: only colour images (--preview, --premult) "
                                         "may use it, not a ")
                                 + (ps.keyable && ps.kind == ResultKind::Color
                                        ? "keyable image (ids)"
                                        : result_kind_name(ps.kind))
                                 + " (use zip, zips, piz or none)");
    }
    if (auto it = step.mods.find("colorspace"); it != step.mods.end())
        check_colorspace(it->second);
    if (ps.kind == ResultKind::Render) {
        // After the render is written, it is the input of what follows.
        ps.render_pending = false;
        ps.has_input = true;
        ps.kind = ResultKind::None;
        ps.inputs.push_back(step.arg);
    }
}
void run_output(FrameState& st, const Step& step)
{
    const std::string path = step.path.at(st.frame);
    // Refuse to replace anything this frame read (the same file under another spelling too).
    std::error_code ec;
    const fs::path target = fs::weakly_canonical(path, ec);
    for (const std::string& in : st.inputs_seen) {
        std::error_code ec2;
        if (!ec && fs::weakly_canonical(in, ec2) == target && !ec2)
            throw Error(ErrorKind::Output, path, "is an input of this chain; refusing to overwrite it");
    }
    if (st.options->no_clobber && st.result.kind == ResultKind::Render && fs::exists(path, ec)) {
        st.warnings.push_back(path + ": exists; not overwritten (--no-clobber)");
        return;
    }
    if (st.result.kind == ResultKind::Render) {
        const auto written = write_render_output(*st.result.scene, path, st.options->threads);
        st.written.insert(st.written.end(), written.begin(), written.end());
        st.input = written.front();
        st.file.reset();
        st.result = Result();
        return;
    }
    WriteSettings ws;
    ws.keep_metadata = flag_modifier(step, "keep-metadata", 0) != 0;
    if (auto it = step.mods.find("colorspace"); it != step.mods.end())
        ws.colorspace = it->second;
    if (auto it = step.mods.find("type"); it != step.mods.end() && it->second != "default")
        ws.type = it->second;
    if (auto it = step.mods.find("compression"); it != step.mods.end())
        ws.compression = it->second;
    std::vector<std::string> kept;
    if (st.options->no_clobber)
        ws.kept = &kept;
    const auto written = write_result(st.result, path, ws, st.options->threads);
    for (const std::string& k : kept)
        st.warnings.push_back(k + ": exists; not overwritten (--no-clobber)");
    st.written.insert(st.written.end(), written.begin(), written.end());
}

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
               { "names", "1: list every manifest name with its id, per layer (also with -v)" } },
             "Describe the current input: parts, windows, layers, depth, manifests, warnings.",
             plan_info, run_info),
        step("--layer", "NAME", {},
             "Choose the crypto layer by full name or unambiguous suffix (CryptoObject matches "
             "ViewLayer.CryptoObject); optional when the file has one layer.",
             plan_layer, run_layer),
        step("--matte", "LIST", {},
             "Matte of a Nuke-style list (commas, \"quotes\", \\ escapes, wildcards, <raw id>).",
             plan_matte, run_matte),
        step("--matte-file", "FILE", {},
             "Matte of the entries in FILE, one entry (name or pattern) per line, no quoting.",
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
        step("--render", "SCENE", {},
             "Render a scene JSON with the reference sampler; the next -o writes it (.exr), and "
             "the written file becomes the input of what follows.",
             plan_render, run_render),
        step("--graph", "GRAPH",  {},
             "Evaluate a node graph file (JSON, see the README) for each frame; -o writes its "
             "output node. A CryptoSource file with #### makes a sequence (--frames).",
             plan_graph, run_graph),
        step("--set", "NODE.PARAM=VALUE", {},
             "After --graph: override a parameter for this run (--set key.matte_list=bunny2; "
             "JSON for non-string parameters).",
             plan_set, [](FrameState&, const Step&) {}),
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
        global("-q", "--quiet", nullptr, "Quiet: errors only.",
               [](Options& o, const Step&) { o.verbosity = 0; }),
        global("-v", "--verbose", nullptr, "Verbose: every file written, timings.",
               [](Options& o, const Step&) { o.verbosity = 2; }),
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
           || name == "--preview" || name == "--decrypt";
}

}  // namespace

std::vector<std::string> plan_chain(CommandLine& cl)
{
    std::vector<Step>& chain = cl.chain;
    // An input alone is a question about the file: answer it as --info does.
    const bool inputs_only = std::all_of(chain.begin(), chain.end(),
                                         [](const Step& s) { return s.name == "input"; });
    if (inputs_only) {
        std::vector<Step> with_info;
        for (Step& s : chain) {
            Step info;
            info.name = "--info";
            info.position = s.position;
            with_info.push_back(std::move(s));
            with_info.push_back(std::move(info));
        }
        chain = std::move(with_info);
    }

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
        else if (step.name == "-o" || step.name == "--pick")
            unwritten = nullptr;  // written, or printed (a pick prints the edited list)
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

void run_step(FrameState& state, const Step& step)
{
    if (step.name == "input")
        run_input(state, step);
    else
        find_command(step.name)->run(state, step);
}

std::string help_text()
{
    std::ostringstream h;
    h << "idmatte " << version()
      << ": mattes and images from ranked ID-coverage (Cryptomatte) EXRs.\n\n"
         "Usage: idmatte [options] INPUT command... -o OUTPUT [command... -o OUTPUT]...\n"
         "Arguments are read left to right, as oiiotool does: an input, then commands that make\n"
         "a result, then -o to write it. Modifiers follow a colon and combine:\n"
         "--op:name=value:name2=value (for -o too: -o:type=half PATH). An input alone prints\n"
         "its --info.\n"
         "idmatte view INPUT [--frames LIST] [--port N] [--save-dir DIR] keys and grades INPUT\n"
         "in a browser (a local server; idmatte view --help for more).\n\n"
         "Commands:\n";
    auto option_line = [&](const Command& c) {
        std::string head = std::string("  ") + c.name + (c.alias ? std::string(", ") + c.alias : "")
                           + (c.arg_name ? std::string(" ") + c.arg_name : "");
        h << head;
        if (head.size() < 24)
            h << std::string(24 - head.size(), ' ');
        else
            h << "\n" << std::string(24, ' ');
        h << c.help << "\n";
        for (const ModifierHelp& m : c.modifiers)
            h << std::string(26, ' ') << ":" << m.name << "=  " << m.help << "\n";
    };
    for (const Command& c : command_table())
        if (!c.global)
            option_line(c);
    h << "\nOptions:\n";
    for (const Command& c : command_table())
        if (c.global)
            option_line(c);
    h << R"(
Coordinates: --pick X,Y uses OpenImageIO's pixel coordinates: x from the left, and
y counts DOWN from the top of the image. --pick X,Y:origin=bottom counts y up from the bottom,
as Nuke does. A pixel outside the image is an error naming the image's size.

Lists: a name the manifest lacks (still matched by its hash, as in Nuke), a list that selects no
pixel, and an empty list are warnings; --strict makes them errors. A malformed raw id (<zzz>,
<>) is an error. A result that no -o writes is an error.

Sequences: INPUT, -o and --render paths may hold one frame token: #### or @@@@ (one digit per
character, Nuke style; unlike oiiotool, # is ONE digit), %04d, or %d. Without --frames, the
frames are the files on disk that match the input pattern. Frames run in parallel; each frame is
read once for every output of the chain.

Outputs: written to a temporary file in the target folder and renamed, so no half-written file
ever has the final name (also on SIGINT/SIGTERM). An output that is an input is refused. An
existing output IS overwritten: writing it with -o is the explicit request (as with oiiotool);
use --skip-existing to leave finished frames alone. EXR outputs are float and keep the data and
display windows; a matte is one channel "A" with idmatte/matte_list and idmatte/layer in the
header. PNG, TIFF and JPEG are expanded to the display window; colour images go through an
OpenColorIO display transform ($OCIO, else the config shipped next to the binary), mattes and
other data are written as they are.

--info:format=json prints one object: {"file", "subimages": [{"index", "name", "nchannels",
"tiled", "data_window", "display_window"}], "layers": [{"name", "key", "subimage", "hash",
"conversion", "depth", "channels", "id_channel_type", "manifest": {"source" (inline, sidecar or
none), "path", "names", "ids", with :names=1 or -v "entries": {name: id_hex}}, "data_window", "display_window", "warnings"}], "warnings", and
with :check=1 "problems"}. Windows are {"x", "y", "width", "height"}; absent values are null.

Exit codes: 0 ok (warnings may be printed); 1 some frames failed (the rest were written), an
output could not be written, or --info:check=1 found problems; 2 bad usage or an unreadable
input. Errors are one line each on stderr, naming the file and the problem.

Examples:
  idmatte render.exr --info
  idmatte render.exr --info:format=json:check=1
  idmatte render.exr --layer CryptoObject --matte 'bunny*, "comma, inside", <0.25>' -o matte.exr
  idmatte render.exr --layer CryptoObject --matte-file names.txt --invert -o holdout.exr
  idmatte render.exr --layer CryptoObject --matte 'bunny1:*' --premult -o bunny_rgba.exr
  idmatte render.exr --layer CryptoObject --keyable -o keyable.exr
  idmatte render.exr --layer CryptoObject --preview -o:compression=dwaa:45 preview.exr
  idmatte -n 'shot.####.exr' --frames 1-3 --matte 'hero*' -o 'matte.####.exr'
  idmatte render.exr --layer CryptoObject --preview:mode=edges:highlight='bunny1:*' -o p.png
  idmatte render.exr --layer CryptoObject --pick 120,45
  idmatte render.exr --layer CryptoObject --pick 120,1034:origin=bottom
  idmatte render.exr --layer CryptoObject --matte 'a, b' --pick 120,45:mode=remove:format=json
  idmatte render.exr --layer CryptoObject --decrypt -o all.exr
  idmatte render.exr --layer CryptoObject --decrypt:split=1 -o 'mattes/{name}.exr'
  idmatte render.exr --layer CryptoObject --matte a -o a.exr --matte b -o b.exr --keyable -o k.exr
  idmatte --render scene.json -o render.exr --layer CryptoObject --matte 'bunny*' -o bunny.exr
  idmatte 'shot.####.exr' --frames 1-240 --layer CryptoObject --matte 'hero*' -o 'matte.####.exr'
  idmatte 'shot.%04d.exr' --frames 1-240x2 --chunk 3/10 --matte 'hero*' -o 'out/m.%04d.exr'
)";
    return h.str();
}

}  // namespace idmatte::cli
