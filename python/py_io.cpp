// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Writing results as EXR, atomically: a temporary name in the destination folder, renamed when
// complete, so a failure never leaves a half-written file and an input is never touched.
#include "py_common.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace idmatte;
using namespace idmatte::python;

namespace {

std::string temp_name_for(const std::string& path)
{
    static std::atomic<unsigned> counter { 0 };
    const fs::path p(path);
    const std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid())
                             + "-" + std::to_string(counter++);
    return (p.parent_path() / name).string();
}

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    return fs::exists(a, ec) && fs::exists(b, ec) && fs::equivalent(a, b, ec);
}

// Write `image` (float, local pixels) to `path` as OpenEXR through a temporary file.
void write_exr_atomic(const OIIO::ImageBuf& image, const std::string& path,
                      const std::string& compression,
                      const std::vector<std::pair<std::string, std::string>>& attributes,
                      const std::string& protect = {})
{
    if (!OIIO::Strutil::iends_with(path, ".exr"))
        throw Error(path, "output must be an .exr file");
    if (!protect.empty() && same_file(path, protect))
        throw Error(path, "refusing to overwrite the input file");
    OIIO::ImageSpec spec = image.spec();
    spec.attribute("compression", compression);
    // OIIO stamps EXRs with the current time unless DateTime is set; an empty one writes none,
    // so the same input and list give byte-identical files (farm caches, Dask vs local).
    if (!spec.find_attribute("DateTime"))
        spec.attribute("DateTime", "");
    for (const auto& [name, value] : attributes)
        spec.attribute(name, value);
    const std::string tmp = temp_name_for(path);
    auto out = OIIO::ImageOutput::create("openexr");
    if (!out)
        throw Error(path, "cannot create an EXR writer: " + OIIO::geterror());
    bool ok = out->open(tmp, spec);
    if (ok)
        ok = out->write_image(OIIO::TypeDesc::FLOAT, image.localpixels());
    if (ok)
        ok = out->close();
    if (!ok) {
        const std::string err = out->geterror();
        out.reset();
        std::error_code ec;
        fs::remove(tmp, ec);
        throw Error(path, "cannot write: " + (err.empty() ? std::string("unknown error") : err));
    }
    out.reset();
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        std::error_code ignored;
        fs::remove(tmp, ignored);
        throw Error(path, "cannot write: " + ec.message());
    }
}

std::vector<std::pair<std::string, std::string>> string_attributes(py::handle attrs)
{
    std::vector<std::pair<std::string, std::string>> out;
    if (attrs.is_none())
        return out;
    if (!py::isinstance<py::dict>(attrs))
        throw py::type_error("attributes: expected a dict {str: str}");
    for (auto item : py::reinterpret_borrow<py::dict>(attrs)) {
        if (!py::isinstance<py::str>(item.first) || !py::isinstance<py::str>(item.second))
            throw py::type_error("attributes: keys and values must be str");
        out.emplace_back(item.first.cast<std::string>(), item.second.cast<std::string>());
    }
    return out;
}

}  // namespace

void declare_io(py::module_& m)
{
    m.def(
        "_write_exr",
        [](py::object path_obj, py::object array_obj, py::object origin, py::object display,
           py::object channels_obj, py::object attrs, const std::string& compression) {
            const std::string path = path_argument(path_obj, "write_exr");
            py::object np = py::module_::import("numpy");
            py::array_t<float, py::array::c_style | py::array::forcecast> arr
                = np.attr("ascontiguousarray")(array_obj, py::arg("dtype") = np.attr("float32"));
            if (arr.ndim() != 2 && arr.ndim() != 3)
                throw py::type_error("write_exr: expected an array of shape (h, w) or (h, w, c)");
            const int h = int(arr.shape(0)), w = int(arr.shape(1));
            const int c = arr.ndim() == 3 ? int(arr.shape(2)) : 1;
            std::vector<std::string> channels;
            if (!channels_obj.is_none())
                channels = string_sequence(channels_obj, "write_exr: channels");
            else if (c == 1)
                channels = { "A" };
            else if (c == 3)
                channels = { "R", "G", "B" };
            else if (c == 4)
                channels = { "R", "G", "B", "A" };
            else
                throw Error(path, "name the channels of a " + std::to_string(c) + "-channel image");
            if (int(channels.size()) != c)
                throw Error(path, std::to_string(channels.size()) + " channel names for "
                                      + std::to_string(c) + " channels");
            OIIO::ImageSpec spec(w, h, c, OIIO::TypeDesc::FLOAT);
            if (!origin.is_none()) {
                auto o = origin.cast<std::pair<int, int>>();
                spec.x = o.first, spec.y = o.second;
            }
            spec.full_x = spec.x, spec.full_y = spec.y, spec.full_width = w, spec.full_height = h;
            if (!display.is_none()) {
                auto d = display.cast<std::tuple<int, int, int, int>>();
                spec.full_x = std::get<0>(d), spec.full_y = std::get<1>(d);
                spec.full_width = std::get<2>(d) - std::get<0>(d);
                spec.full_height = std::get<3>(d) - std::get<1>(d);
            }
            spec.channelnames = channels;
            spec.alpha_channel = -1;
            auto attributes = string_attributes(attrs);
            OIIO::ImageBuf buf(spec, OIIO::InitializePixels::No);
            std::memcpy(buf.localpixels(), arr.data(), size_t(w) * size_t(h) * size_t(c) * 4);
            py::gil_scoped_release release;
            write_exr_atomic(buf, path, compression, attributes);
        },
        py::arg("path"), py::arg("array"), py::arg("origin") = py::none(),
        py::arg("display_window") = py::none(), py::arg("channels") = py::none(),
        py::arg("attributes") = py::none(), py::arg("compression") = "zip",
        "Write an array as a float EXR atomically (internal; see idmatte.write_exr).");

    auto layer_cls = py::reinterpret_borrow<py::class_<PyLayer>>(m.attr("Layer"));
    layer_cls.def(
        "save_matte",
        [](const PyLayer& l, py::object items, py::object path_obj, const std::string& compression,
           int nthreads) {
            ListArg arg = list_argument(items, "save_matte");
            const std::string path = path_argument(path_obj, "save_matte");
            py::gil_scoped_release release;
            const Selection sel = arg.resolve(*l.layer);
            OIIO::ImageBuf buf = idmatte::matte(*l.layer->ranks(nthreads), sel, {}, nthreads);
            write_exr_atomic(buf, path, compression,
                             { { "idmatte/matte_list", format_list(arg.entries) },
                               { "idmatte/layer", l.layer->name() },
                               { "idmatte/source", l.layer->file_path() },
                               { "Software", std::string("idmatte ") + idmatte::version() } },
                             l.layer->file_path());
        },
        py::arg("items"), py::arg("path"), py::kw_only(), py::arg("compression") = "zip",
        py::arg("nthreads") = 0,
        R"doc(Write the matte of a list as an EXR, as the CLI's --matte ... -o does.

One float channel "A", the layer's data and display windows, and in the header the list it was
made from (``idmatte/matte_list``, list text), the layer (``idmatte/layer``) and the input
(``idmatte/source``), the same header the CLI writes (without a DateTime, so the same input
and list always give the same bytes). Written to a temporary name in the same folder and renamed when
complete: a failure leaves nothing behind, and the input file is never overwritten.
``items`` as for matte(). GIL released.
)doc");
}
