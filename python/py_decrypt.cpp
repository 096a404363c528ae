// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Decrypt (decrypt.h): every manifest name's matte in one pass, kept cropped to its bounding
// box. The public Mapping (idmatte.Mattes, python/idmatte/_decrypt.py) wraps _SparseMattes.
#include "py_common.h"

#include <algorithm>
#include <unordered_map>

using namespace idmatte;
using namespace idmatte::python;

namespace {

struct SparseMattes {
    std::vector<SparseMatte> mattes;  // manifest name order
    std::unordered_map<std::string, size_t> index;
    OIIO::ROI region;   // the data window decrypted
    OIIO::ROI display;  // the display window
    LayerRef layer;     // the layer decrypted (the header of saved files names it)

    const SparseMatte& at(py::ssize_t i) const
    {
        if (i < 0 || size_t(i) >= mattes.size())
            throw py::index_error("matte index " + std::to_string(i) + " out of range");
        return mattes[size_t(i)];
    }
    /// The position of `name`, -1 when the manifest has no such name.
    py::ssize_t find(const std::string& name) const
    {
        auto it = index.find(name);
        return it == index.end() ? -1 : py::ssize_t(it->second);
    }
};

}  // namespace

void declare_decrypt(py::module_& m)
{
    py::class_<SparseMattes, std::shared_ptr<SparseMattes>>(m, "_SparseMattes",
        "The cropped mattes of Layer.decrypt() (internal; use the idmatte.Mattes mapping).")
        .def("__len__", [](const SparseMattes& s) { return s.mattes.size(); })
        .def_property_readonly(
            "names",
            [](const SparseMattes& s) {
                std::vector<std::string> names;
                names.reserve(s.mattes.size());
                for (const SparseMatte& sm : s.mattes)
                    names.push_back(sm.name);
                return names;
            })
        .def("index",
             [](const SparseMattes& s, const std::string& name) { return s.find(name); })
        .def("id", [](const SparseMattes& s, py::ssize_t i) { return id_hex(s.at(i).id); })
        .def("bbox",
             [](const SparseMattes& s, py::ssize_t i) -> py::object {
                 const SparseMatte& sm = s.at(i);
                 if (sm.pixels.empty())
                     return py::none();
                 return window_tuple(sm.bbox);
             })
        .def("crop",
             [](py::object self, const std::string& name) -> py::object {
                 // One call per name (index, view and box): a loop over 1,500 names pays the
                 // crossing into C++ once a name, not three times.
                 const SparseMattes& s = self.cast<const SparseMattes&>();
                 const py::ssize_t i = s.find(name);
                 if (i < 0)
                     throw py::key_error(name);
                 const SparseMatte& sm = s.at(i);
                 const py::ssize_t f = sizeof(float);
                 const py::ssize_t h = sm.pixels.empty() ? 0 : sm.bbox.height();
                 const py::ssize_t w = sm.pixels.empty() ? 0 : sm.bbox.width();
                 // A view into the crop; `self` stays alive as the array's base.
                 py::array a(py::dtype::of<float>(), { h, w }, { w * f, f }, sm.pixels.data(),
                             self);
                 make_read_only(a);
                 return py::make_tuple(a, sm.pixels.empty() ? py::object(py::none())
                                                            : py::object(window_tuple(sm.bbox)));
             })
        .def("expand",
             [](const SparseMattes& s, py::ssize_t i) {
                 const SparseMatte& sm = s.at(i);
                 const py::ssize_t h = s.region.height(), w = s.region.width();
                 // numpy.zeros takes calloc'd memory: a full-size array costs page faults only
                 // where it is written or read, not a memset plus a per-pixel copy. Only the
                 // crop's rows are copied in, with the GIL released.
                 py::array_t<float> a = py::module_::import("numpy").attr("zeros")(
                     py::make_tuple(h, w), py::dtype::of<float>());
                 float* out = a.mutable_data();
                 if (!sm.pixels.empty()) {
                     py::gil_scoped_release release;
                     const OIIO::ROI r = OIIO::roi_intersection(sm.bbox, s.region);
                     const size_t bw = size_t(sm.bbox.width());
                     for (int y = r.ybegin; y < r.yend; ++y)
                         std::copy_n(sm.pixels.data() + size_t(y - sm.bbox.ybegin) * bw
                                         + size_t(r.xbegin - sm.bbox.xbegin),
                                     size_t(r.width()),
                                     out + size_t(y - s.region.ybegin) * size_t(w)
                                         + size_t(r.xbegin - s.region.xbegin));
                 }
                 return a;
             })
        .def("save",
             [](const SparseMattes& s, py::object path_obj, bool split,
                const std::string& compression) {
                 const std::string path = path_argument(path_obj, "save");
                 require_exr(path);
                 py::gil_scoped_release release;
                 return write_decrypt(s.mattes, s.region, s.display, *s.layer, path, split,
                                      exr_options(compression, 0));
             },
             py::arg("path"), py::arg("split") = false, py::arg("compression") = "zip",
             "Write the mattes (internal; see idmatte.Mattes.save). GIL released.")
        .def_property_readonly("nbytes",
                               [](const SparseMattes& s) {
                                   size_t n = 0;
                                   for (const SparseMatte& sm : s.mattes)
                                       n += sm.pixels.size() * sizeof(float);
                                   return n;
                               })
        .def_property_readonly("data_window",
                               [](const SparseMattes& s) { return window_tuple(s.region); })
        .def_property_readonly("display_window",
                               [](const SparseMattes& s) { return window_tuple(s.display); });

    auto layer_cls = py::reinterpret_borrow<py::class_<PyLayer>>(m.attr("Layer"));
    layer_cls.def(
        "_decrypt",
        [](const PyLayer& l, int nthreads) {
            auto out = std::make_shared<SparseMattes>();
            {
                py::gil_scoped_release release;
                out->mattes = idmatte::decrypt(*l.layer, nthreads);
                out->region = l.layer->data_window();
                out->display = l.layer->display_window();
                out->layer = l.layer;
                out->index.reserve(out->mattes.size());
                for (size_t i = 0; i < out->mattes.size(); ++i)
                    out->index.emplace(out->mattes[i].name, i);
            }
            return out;
        },
        py::arg("nthreads") = 0,
        "Decrypt into cropped mattes (internal; Layer.decrypt() wraps it). GIL released.");
}
