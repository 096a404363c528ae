// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The authoring steps: --cryptomerge, --encrypt and --crypto-pack. Inputs stack as in oiiotool:
// a two-input step takes the two most recent inputs of the frame, the earlier is A; the result
// is a set of crypto layers (and a beauty) that -o writes as one EXR (author.h).
#include "steps.h"

#include <OpenImageIO/strutil.h>

namespace idmatte::cli {

namespace {

void need_inputs(const PlanState& ps, const Step& step, int n)
{
    if (ps.stacked < n)
        throw Error(ErrorKind::Usage, step.name, "needs " + std::to_string(n)
                                                     + " input files before it (oiiotool order: "
                                                       "A then B)");
}

// depth=N: a whole number >= 1 (0 when absent: the default).
int depth_modifier(const Step& step)
{
    auto it = step.mods.find("depth");
    if (it == step.mods.end())
        return 0;
    int v = 0;
    OIIO::string_view s = it->second;
    if (!OIIO::Strutil::parse_int(s, v) || !s.empty() || v < 1)
        throw Error(ErrorKind::Usage, step.name + ":depth",
                    "depth " + quoted_arg(it->second) + " must be a whole number >= 1");
    return v;
}

// The i-th most recent input of the frame (1: the last one), opened.
FileRef stacked(const FrameState& st, size_t i)
{
    return File::open(st.stack.at(st.stack.size() - i));
}

// The beauty of a file, or none.
OIIO::ImageBuf beauty_of(const File& file, int nthreads)
{
    return beauty_subimage(file) >= 0 ? read_beauty(file, {}, nthreads) : OIIO::ImageBuf();
}

// The layer a step is limited to: a --layer right after it, else the current --layer.
std::string layer_of(const FrameState& st, const Step& step)
{
    auto it = step.mods.find("layer");
    return it != step.mods.end() ? it->second : st.layer_name;
}

// The layers a merge works on: layer_of's, or (none) every layer of `a` that `b` has too.
std::vector<std::string> shared_layers(const std::string& layer, const File& a, const File& b)
{
    if (!layer.empty())
        return { a.layer(layer)->name() };
    std::vector<std::string> names;
    for (const LayerRef& l : a.layers())
        if (b.find_layer(l->name()))
            names.push_back(l->name());
    if (names.empty())
        throw Error(ErrorKind::Input, a.path() + " and " + b.path(), "have no crypto layer in common");
    return names;
}

void take_inputs(FrameState& st, std::initializer_list<const File*> files)
{
    for (const File* f : files)
        st.inputs_seen.push_back(f->path());
}

}  // namespace

void plan_cryptomerge(PlanState& ps, Step& step)
{
    need_inputs(ps, step, 2);
    step.text_value = word_modifier(step, "mode", "over", { "over", "plus" });
    step.int_value = depth_modifier(step);
    ps.authoring = &step;
    for (const char* list : { "drop-a", "drop-b" })
        if (auto it = step.mods.find(list); it != step.mods.end())
            parse_list(it->second);  // a malformed list is a usage error before any work
    ps.kind = ResultKind::Layers;
}

void run_cryptomerge(FrameState& st, const Step& step)
{
    const FileRef a = stacked(st, 2), b = stacked(st, 1);
    take_inputs(st, { a.get(), b.get() });
    MergeOptions options;
    options.mode = parse_merge_mode(step.text_value, "--cryptomerge:mode");
    if (step.int_value > 0)
        options.depth = step.int_value;
    if (auto it = step.mods.find("drop-a"); it != step.mods.end())
        options.drop_a = it->second;
    if (auto it = step.mods.find("drop-b"); it != step.mods.end())
        options.drop_b = it->second;
    options.warnings = &st.warnings;
    Result r;
    r.kind = ResultKind::Layers;
    for (const std::string& name : shared_layers(layer_of(st, step), *a, *b))
        r.layers.push_back(merge_layers(*a->layer(name), *b->layer(name), options, {},
                                        st.options->threads));
    r.beauty = merge_beauty(beauty_of(*a, st.options->threads), beauty_of(*b, st.options->threads),
                            options.mode, {}, st.options->threads);
    st.result = std::move(r);
}

void plan_encrypt(PlanState& ps, Step& step)
{
    need_inputs(ps, step, 2);
    auto name = step.mods.find("name");
    if (name == step.mods.end() || name->second.empty())
        throw Error(ErrorKind::Usage, "--encrypt", "needs :name=NAME (the new id's name)");
    step.text_value = word_modifier(step, "mode", "over", { "over", "under", "plus" });
    step.int_value = depth_modifier(step);
    ps.authoring = &step;
    ps.kind = ResultKind::Layers;
}

void run_encrypt(FrameState& st, const Step& step)
{
    const FileRef source = stacked(st, 2);
    const std::string matte_path = st.stack.back();
    take_inputs(st, { source.get() });
    st.inputs_seen.push_back(matte_path);
    OIIO::ImageBuf matte(matte_path);
    if (!matte.read(0, 0, true, OIIO::TypeDesc::FLOAT))
        throw Error(ErrorKind::Input, matte_path, "cannot read the matte: " + matte.geterror());
    // One layer: --layer's, or the file's only one (File::layer refuses an ambiguous choice).
    const LayerRef target = source->layer(layer_of(st, step));
    EncryptOptions options;
    options.mode = parse_encrypt_mode(step.text_value, "--encrypt:mode");
    if (auto it = step.mods.find("channel"); it != step.mods.end())
        options.channel = it->second;
    if (step.int_value > 0)
        options.depth = step.int_value;
    options.warnings = &st.warnings;
    Result r;
    r.kind = ResultKind::Layers;
    // The file again with that layer encrypted: its other layers and beauty unchanged.
    for (const LayerRef& l : source->layers())
        r.layers.push_back(l == target ? encrypt(*l, step.mods.at("name"), matte, options, {},
                                                 st.options->threads)
                                       : l);
    r.beauty = beauty_of(*source, st.options->threads);
    st.result = std::move(r);
}

namespace {

// rename=K/LAYER=NAME[,K/LAYER=NAME...]: the layer LAYER of the pack's K-th input (1: the
// first) is written as NAME. Checked against the `inputs` stacked before the step.
std::vector<PackInput> pack_inputs(const Step& step, const std::vector<std::string>& inputs)
{
    std::vector<PackInput> out(inputs.begin(), inputs.end());
    auto it = step.mods.find("rename");
    if (it == step.mods.end())
        return out;
    for (const std::string& item : OIIO::Strutil::splits(it->second, ",")) {
        const size_t slash = item.find('/');
        const size_t eq = slash == std::string::npos ? slash : item.find('=', slash);
        int k = 0;
        OIIO::string_view index(item.data(), slash == std::string::npos ? 0 : slash);
        const bool ok = eq != std::string::npos && OIIO::Strutil::parse_int(index, k)
                        && index.empty() && eq > slash + 1 && eq + 1 < item.size();
        if (!ok)
            throw Error(ErrorKind::Usage, "--crypto-pack:rename",
                        quoted_arg(item) + " is not K/LAYER=NAME (K: the input's position, 1 "
                                           "for the first)");
        if (k < 1 || size_t(k) > inputs.size())
            throw Error(ErrorKind::Usage, "--crypto-pack:rename",
                        quoted_arg(item) + ": there is no input " + std::to_string(k) + " (the "
                            + std::to_string(inputs.size()) + " inputs are numbered from 1)");
        out[size_t(k - 1)].rename[item.substr(slash + 1, eq - slash - 1)] = item.substr(eq + 1);
    }
    return out;
}

}  // namespace

void plan_crypto_pack(PlanState& ps, Step& step)
{
    need_inputs(ps, step, 1);
    // The grammar and the input numbers are checked now: one placeholder per stacked input.
    pack_inputs(step, std::vector<std::string>(size_t(ps.stacked)));
    ps.authoring = nullptr;
    ps.kind = ResultKind::Layers;
}

void run_crypto_pack(FrameState& st, const Step& step)
{
    PackContents contents = pack_contents(pack_inputs(step, st.stack), st.options->threads);
    st.inputs_seen.insert(st.inputs_seen.end(), contents.inputs.begin(), contents.inputs.end());
    Result r;
    r.kind = ResultKind::Layers;
    r.layers = std::move(contents.layers);
    r.names = std::move(contents.names);
    r.beauty = std::move(contents.beauty);
    st.result = std::move(r);
}

}  // namespace idmatte::cli
