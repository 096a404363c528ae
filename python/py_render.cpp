// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The reference sampler (scene.h, sampler.h). idmatte.render (python/idmatte/__init__.py)
// turns a dict into Scene JSON and calls these, so a dict is checked by exactly the same
// strict parser as a scene file.
#include "py_common.h"

#include <idmatte/sampler.h>
#include <idmatte/scene.h>

using namespace idmatte;
using namespace idmatte::python;

void declare_render(py::module_& m)
{
    m.def(
        "_render_json",
        [](const std::string& json, const std::string& context, py::object out_obj, int nthreads,
           const std::string& compression) {
            const std::string out = path_argument(out_obj, "render");
            py::gil_scoped_release release;
            const Scene scene = parse_scene(json, context);
            WriteOptions options;
            options.compression = compression;
            return render_to_file(scene, out, nthreads, options);
        },
        py::arg("json"), py::arg("context"), py::arg("path"), py::arg("nthreads") = 0,
        py::arg("compression") = "zips",
        "Render Scene JSON text to `path` (internal; see idmatte.render). GIL released.");

    m.def(
        "_render_file",
        [](py::object scene_obj, py::object out_obj, int nthreads, const std::string& compression) {
            const std::string scene_path = path_argument(scene_obj, "render");
            const std::string out = path_argument(out_obj, "render");
            py::gil_scoped_release release;
            const Scene scene = load_scene(scene_path);
            WriteOptions options;
            options.compression = compression;
            return render_to_file(scene, out, nthreads, options);
        },
        py::arg("scene_path"), py::arg("path"), py::arg("nthreads") = 0,
        py::arg("compression") = "zips",
        "Render a scene file to `path` (internal; see idmatte.render). GIL released.");

    m.def(
        "render_output_paths",
        [](const std::string& json, py::object out_obj) {
            const std::string out = path_argument(out_obj, "render_output_paths");
            return idmatte::render_output_paths(parse_scene(json, "scene"), out);
        },
        py::arg("scene_json"), py::arg("path"),
        "The files render() would write for Scene JSON text at `path`, in order (internal).");
}
