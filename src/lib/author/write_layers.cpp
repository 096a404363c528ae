// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// write_layers and pack: several layers (and a beauty) into one Cryptomatte EXR through the one
// metadata writer and the core's atomic image writer.
#include "authored_layer_pvt.h"

#include "../file/exr_input_pvt.h"
#include "../ops/output_pvt.h"

#include <idmatte/author.h>
#include <idmatte/beauty.h>
#include <idmatte/error.h>
#include <idmatte/metadata.h>
#include <idmatte/write.h>

#include <OpenImageIO/parallel.h>

#include <algorithm>

namespace idmatte {

using pvt::in_quotes;
using pvt::roi_text;

namespace {

    // The name layer i is written under.
    const std::string& written_name(const std::vector<LayerRef>& layers,
                                    const WriteLayersOptions& options, size_t i)
    {
        const bool renamed = i < options.names.size() && !options.names[i].empty();
        return renamed ? options.names[i] : layers[i]->name();
    }

    // The checks before anything is read: an EXR, lossless, no input replaced, one name per
    // layer, one display window.
    void check_layers(const std::string& path, const std::vector<LayerRef>& layers,
                      const OIIO::ImageBuf& beauty, const WriteLayersOptions& options)
    {
        if (output_format(path) != "openexr")
            throw Error(ErrorKind::Usage, path, "layers are written as EXR (ids need float32 channels)");
        exact_exr_compression(options.compression, path);
        if (layers.empty())
            throw Error(ErrorKind::Usage, path, "no layer to write");
        // The files the layers came from are inputs too: check_output refuses them, once (the
        // write below trusts this check).
        WriteImageOptions checked = options;
        checked.protect.insert(checked.protect.end(), options.inputs.begin(), options.inputs.end());
        for (const LayerRef& layer : layers)
            checked.protect.push_back(layer->file_path());
        check_output(path, ImageRole::Ids, checked);
        const OIIO::ROI display = layers.front()->display_window();
        for (size_t i = 0; i < layers.size(); ++i) {
            const Layer& layer = *layers[i];
            const std::string name = written_name(layers, options, i);
            for (size_t j = 0; j < i; ++j)
                if (written_name(layers, options, j) == name)
                    throw Error(ErrorKind::Usage, path,
                                "two layers are named " + in_quotes(name) + ": in "
                                    + layers[j]->file_path() + " and in " + layer.file_path()
                                    + " (rename one)");
            if (layer.display_window() != display)
                throw Error(ErrorKind::Usage, path,
                            "the display windows differ: " + roi_text(display) + " in "
                                + layers.front()->file_path() + ", " + roi_text(layer.display_window())
                                + " in " + layer.file_path());
        }
        if (beauty.initialized() && beauty.nchannels() != 4)
            throw Error(ErrorKind::Usage, path, "the beauty must have R, G, B, A channels, not "
                                                    + std::to_string(beauty.nchannels()));
    }

    // The header: what made it, every layer's declaration, the largest truncation loss.
    OIIO::ParamValueList layer_attributes(const std::vector<LayerRef>& layers,
                                          const WriteLayersOptions& options)
    {
        OIIO::ParamValueList attributes;
        set_output_metadata(attributes, nullptr);
        float max_dropped = -1.f;
        for (size_t i = 0; i < layers.size(); ++i) {
            const LayerRef& layer = layers[i];
            const std::string& name = written_name(layers, options, i);
            if (name == layer->name())
                set_cryptomatte_metadata(attributes, *layer);
            else  // the key the spec derives from the new name; the manifest inline
                set_cryptomatte_metadata(attributes, name, layer->hash(), layer->manifest());
            const OIIO::ParamValue* p = layer->spec().find_attribute(pvt::k_max_dropped_attribute,
                                                                     OIIO::TypeDesc::FLOAT);
            if (p)
                max_dropped = std::max(max_dropped, p->get_float());
        }
        if (max_dropped >= 0.f)
            attributes.attribute(pvt::k_max_dropped_attribute, max_dropped);
        return attributes;
    }

}  // namespace

void write_layers(const std::string& path, const std::vector<LayerRef>& layers,
                  const OIIO::ImageBuf& beauty, const WriteLayersOptions& options)
{
    check_layers(path, layers, beauty, options);
    std::vector<std::shared_ptr<const RankImage>> ranks;
    OIIO::ROI region = beauty.initialized() ? beauty.roi() : OIIO::ROI();
    OIIO::ImageSpec spec(0, 0, 0, OIIO::TypeDesc::FLOAT);
    if (beauty.initialized())
        spec.channelnames = { "R", "G", "B", "A" };
    for (size_t i = 0; i < layers.size(); ++i) {
        const Layer& layer = *layers[i];
        ranks.push_back(layer.ranks(options.nthreads));
        region = pvt::window_union(region, layer.data_window());
        for (const std::string& ch :
             rank_channel_names(written_name(layers, options, i), layer.depth()))
            spec.channelnames.push_back(ch);
    }
    const OIIO::ROI display = layers.front()->display_window();
    spec.width = region.width(), spec.height = region.height();
    spec.x = region.xbegin, spec.y = region.ybegin;
    spec.full_x = display.xbegin, spec.full_y = display.ybegin;
    spec.full_width = display.width(), spec.full_height = display.height();
    spec.nchannels = int(spec.channelnames.size());
    spec.alpha_channel = beauty.initialized() ? 3 : -1;
    OIIO::ImageBuf image(spec, OIIO::InitializePixels::Yes);
    if (beauty.initialized()) {
        OIIO::ROI rgba = OIIO::roi_intersection(beauty.roi(), region);
        rgba.chbegin = 0, rgba.chend = 4;
        std::vector<float> pixels(size_t(rgba.npixels()) * 4);
        if (!beauty.get_pixels(rgba, OIIO::TypeDesc::FLOAT, pixels.data())
            || !image.set_pixels(rgba, OIIO::TypeDesc::FLOAT, pixels.data()))
            throw Error(ErrorKind::Input, path, "cannot copy the beauty: " + beauty.geterror());
    }

    // Rank planes interleaved into the file's channels; ids stay bit copies (never a cast).
    float* pixels = static_cast<float*>(image.localpixels());
    const int nch = spec.nchannels;
    OIIO::parallel_for(
        region.ybegin, region.yend,
        [&](int y) {
            float* row = pixels + size_t(y - region.ybegin) * size_t(region.width()) * nch;
            for (int x = region.xbegin; x < region.xend; ++x) {
                float* px = row + size_t(x - region.xbegin) * nch + (beauty.initialized() ? 4 : 0);
                for (const auto& r : ranks) {
                    const uint32_t* ids = r->ids(x, y);
                    const float* cov = r->coverage(x, y);
                    for (int k = 0; ids && k < r->depth(); ++k) {
                        px[2 * k] = id_to_float(ids[k]);
                        px[2 * k + 1] = cov[k];
                    }
                    px += 2 * r->depth();
                }
            }
        },
        OIIO::paropt(options.nthreads));

    WriteImageOptions write = options;
    write.type = OIIO::TypeDesc::FLOAT;
    for (const OIIO::ParamValue& p : layer_attributes(layers, options))
        write.attributes.add_or_replace(p, false);
    pvt::write_checked_image(image, path, write);  // checked as Ids by check_layers
}

PackContents pack_contents(const std::vector<PackInput>& inputs, int nthreads)
{
    PackContents out;
    for (const PackInput& input : inputs) {
        const FileRef file = File::open(input.path);
        if (out.inputs.empty() && beauty_subimage(*file) >= 0)
            out.beauty = read_beauty(*file, {}, nthreads);
        std::map<std::string, std::string> names;  // full layer name -> new name
        for (const auto& [layer, name] : input.rename) {
            if (name.empty())
                throw Error(ErrorKind::Usage, input.path,
                            "layer " + in_quotes(layer) + " cannot be renamed to nothing");
            names[file->layer(layer)->name()] = name;
        }
        for (const LayerRef& layer : file->layers()) {
            auto it = names.find(layer->name());
            out.layers.push_back(layer);
            out.names.push_back(it == names.end() ? layer->name() : it->second);
        }
        out.inputs.push_back(input.path);
    }
    return out;
}

void pack(const std::vector<PackInput>& inputs, const std::string& out,
          const WriteLayersOptions& options)
{
    if (inputs.empty())
        throw Error(ErrorKind::Usage, out, "pack needs at least one input file");
    const PackContents contents = pack_contents(inputs, options.nthreads);
    WriteLayersOptions write = options;
    write.inputs.insert(write.inputs.end(), contents.inputs.begin(), contents.inputs.end());
    write.names = contents.names;
    write_layers(out, contents.layers, contents.beauty, write);
}

}  // namespace idmatte
