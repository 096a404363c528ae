// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Running: each step of the chain, once per frame, calls one library function on the frame's
// state (FrameState); planning has parsed every argument already.
#include "steps.h"

#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <filesystem>

namespace fs = std::filesystem;

namespace idmatte::cli {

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
    l->check_decodable();  // the error, rather than the same text as a warning
    // The layer's own warnings (a missing or broken manifest, no hash metadata), once however
    // many commands of the chain use it.
    if (std::find(warned_layers.begin(), warned_layers.end(), l) == warned_layers.end()) {
        warned_layers.push_back(l);
        for (const std::string& w : l->warnings())
            warnings.push_back(w);
    }
    return l;
}

namespace {

// A doubtful list: a warning, or with --strict an error (the frame fails, nothing is written).
void warn(FrameState& st, const std::string& context, const std::string& message)
{
    if (st.options && st.options->strict)
        throw Error(ErrorKind::Usage, context, message + " (--strict)");
    st.warnings.push_back(Error(ErrorKind::Usage, context, message).what());
}

// The list's match diagnostics (list_check.h), each a warning. An empty list was warned about
// when planning, once for every frame.
void warn_unmatched(FrameState& st, const Layer& layer, const CheckedList& checked)
{
    for (const std::string& d : checked.diagnostics)
        if (!checked.entries.empty())
            warn(st, layer.context(), d);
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
    std::vector<CheckedList> checked;
    std::vector<Selection> selections;
    for (const Step& s : *st.chain)
        if (s.name == "--matte" || s.name == "--matte-file") {
            steps.push_back(&s);
            checked.push_back(check_list(layer, s.entries));
            selections.push_back(checked.back().selection);
        }
    std::vector<OIIO::ImageBuf> images = mattes(layer, selections);
    for (size_t i = 0; i < steps.size(); ++i)
        st.prepared_mattes[steps[i]] = { std::move(images[i]), std::move(checked[i]) };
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
        warn_unmatched(st, *layer, prepared.checked);
    } else {
        const CheckedList checked = check_list(*layer, st.entries);
        warn_unmatched(st, *layer, checked);
        r.image = st.options->keep_ranks ? matte(*layer->ranks(), checked.selection)
                                         : matte(*layer, checked.selection);
    }
    warn_empty(st, *layer, r.image);
    r.layer = layer;
    r.list_text = format_list(st.entries);
    st.result = std::move(r);
}

}  // namespace

void run_input(FrameState& st, const Step& step)
{
    st.input = step.path.at(st.frame);
    st.stack.push_back(st.input);
    st.file.reset();
    st.result = Result();
}

void run_info(FrameState& st, const Step& step)
{
    DescribeOptions options;
    options.check = step.int_value != 0;
    // -v adds detail, as oiiotool --info -v does: the names.
    options.names = flag_modifier(step, "names", 0) != 0 || st.options->verbosity > 1;
    options.tree = flag_modifier(step, "tree", 0) != 0;
    options.tree_depth = tree_depth_modifier(step);
    options.nthreads = st.options->threads;
    const FileInfo info = describe(st.open_file(), options);
    if (!info.problems.empty())
        st.status = 1;
    st.out += step.text_value == "json" ? to_json(info) + "\n" : to_text(info);
}

void run_layer(FrameState& st, const Step& step)
{
    if (step.text_value == "authoring")
        return;  // it named the layer of the --cryptomerge / --encrypt before it
    st.layer_name = step.arg;
    if (st.file || !st.input.empty())
        st.layer();  // fail here, naming the layer, rather than at the next command
}

void run_matte(FrameState& st, const Step& step)
{
    st.entries = step.entries;
    st.has_list = true;
    make_matte(st, &step);
}

void run_invert(FrameState& st, const Step&)
{
    st.result.image = OIIO::ImageBufAlgo::invert(st.result.image);
    st.result.inverted = !st.result.inverted;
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

void run_keyable(FrameState& st, const Step&)
{
    LayerRef layer = st.layer();
    Result r;
    r.kind = ResultKind::Color;
    r.image = keyable(*layer->ranks());
    r.layer = layer;
    r.ids = true;
    st.result = std::move(r);
}

void run_preview(FrameState& st, const Step& step)
{
    LayerRef layer = st.layer();
    Selection highlight;
    if (step.has_entries) {
        const CheckedList checked = check_list(*layer, step.entries);
        warn_unmatched(st, *layer, checked);
        highlight = checked.selection;
    }
    Result r;
    r.kind = ResultKind::Color;
    r.image = preview(*layer->ranks(), parse_preview_mode(step.text_value), highlight);
    r.layer = layer;
    st.result = std::move(r);
}

void run_pick(FrameState& st, const Step& step)
{
    LayerRef layer = st.layer();
    const PickMode mode = parse_pick_mode(step.text_value);
    const auto ranks = layer->ranks();  // a decoding error stays as the layer gives it
    PickRecord picked;
    try {
        picked = pick_record(*ranks, layer->manifest(), layer->hash(), step.x, step.y, mode,
                             st.entries, step.bottom_origin);
    } catch (const Error& e) {
        // The pick's own refusal (a position outside the image) names the option.
        throw Error(e.kind(), e.context(), "--" + e.message() + (step.bottom_origin ? " (:origin=bottom)" : ""));
    }
    const std::vector<std::string> before = st.entries;
    st.entries = picked.entries;
    st.has_list = true;
    if (!picked.pick.found)
        st.warnings.push_back(layer->context() + ": nothing to " + step.text_value + " at "
                              + std::to_string(step.x) + "," + std::to_string(step.y));
    const std::string prefix = st.batch ? st.input + ": " : "";
    st.out += prefix + (step.int_value ? picked.to_json() : format_list(st.entries)) + "\n";
    // The matte on the stack follows the edited list, so `--pick ... -o` writes it.
    if (st.result.kind == ResultKind::Matte && st.entries != before)
        make_matte(st);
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

void run_render(FrameState& st, const Step& step)
{
    Result r;
    r.kind = ResultKind::Render;
    r.scene = load_scene(step.path.at(st.frame));
    if (auto it = step.mods.find("holdout"); it != step.mods.end())
        set_holdouts(*r.scene, it->second, "--render:holdout");
    st.result = std::move(r);
}

void run_output(FrameState& st, const Step& step)
{
    const std::string path = step.path.at(st.frame);
    std::error_code ec;
    if (st.options->no_clobber && st.result.kind == ResultKind::Render && fs::exists(path, ec)) {
        st.warnings.push_back(path + ": exists; not overwritten (--no-clobber)");
        return;
    }
    if (st.result.kind == ResultKind::Render) {
        const auto written = write_render_output(*st.result.scene, path, st.options->threads);
        st.written.insert(st.written.end(), written.begin(), written.end());
        st.input = written.front();
        st.stack.push_back(st.input);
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
    ws.protect = st.inputs_seen;  // the core's writer refuses to replace what this frame read
    std::vector<std::string> kept;
    if (st.options->no_clobber)
        ws.kept = &kept;
    const auto written = write_result(st.result, path, ws, st.options->threads);
    for (const std::string& k : kept)
        st.warnings.push_back(k + ": exists; not overwritten (--no-clobber)");
    st.written.insert(st.written.end(), written.begin(), written.end());
    if (st.result.kind == ResultKind::Layers && !written.empty()) {
        // The authored file is the input of what follows (as a render's is).
        st.input = path;
        st.stack.push_back(path);
        st.file.reset();
        st.result = Result();
    }
}

void run_step(FrameState& state, const Step& step)
{
    if (step.name == "input")
        run_input(state, step);
    else
        find_command(step.name)->run(state, step);
}

}  // namespace idmatte::cli
