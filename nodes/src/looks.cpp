// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The grades handed back to 3D: each CDL MatteGrade as an ASC CDL ColorCorrection (written by
// OpenColorIO's own CDL writer), and looks.json naming what each grade's matte selects.
#include <idmatte/error.h>
#include <idmatte/nodes/color.h>
#include <idmatte/nodes/crypto.h>
#include <idmatte/nodes/graph.h>
#include <idmatte/output.h>

#include "transform_pvt.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace idmatte::nodes {

namespace fs = std::filesystem;

namespace {

// The ColorCorrection of a CDL transform: id = the node's name, description = its list.
OCIO::TransformRcPtr color_correction(const Value& transform, const std::string& id,
                                      const std::string& list)
{
    const OCIO::ConstTransformRcPtr t = make_transform(transform, OCIO::Config::CreateRaw());
    OCIO::CDLTransformRcPtr cdl
        = OCIO::DynamicPtrCast<OCIO::CDLTransform>(t->createEditableCopy());
    cdl->getFormatMetadata().addAttribute("id", id.c_str());
    cdl->getFormatMetadata().addChildElement("Description", list.c_str());
    return cdl;
}

void write_text(const std::string& path, const std::string& text)
{
    TemporaryFile tmp(path);
    {
        std::ofstream out(tmp.path(), std::ios::binary);
        out << text;
        if (!out)
            throw Error(ErrorKind::Output, path, "cannot write");
    }
    tmp.commit();
}

}  // namespace

std::string looks_json_path(const std::string& ccc_path)
{
    return fs::path(ccc_path).replace_extension(".json").string();
}

Value Graph::looks(const Context& ctx) const
{
    Value out = Value::object();
    for (const NodeRef& n : m_nodes) {
        if (std::string(n->type()) != "MatteGrade")
            continue;
        Value entry = { { "transform", n->param("transform") }, { "list", "" },
                        { "names", Value::array() } };
        if (auto key = std::dynamic_pointer_cast<Keyer>(n->input("matte"))) {
            entry["list"] = key->param("matte_list");
            entry["names"] = key->selected_names(ctx);
            entry["keyer"] = key->name();
        }
        out[n->name()] = entry;
    }
    return out;
}

void Graph::export_looks(const std::string& path, const Context& ctx) const
{
    const Value looks = this->looks(ctx);
    OCIO::GroupTransformRcPtr group = OCIO::GroupTransform::Create();
    for (auto it = looks.begin(); it != looks.end(); ++it)
        if (it.value()["transform"]["type"] == "cdl")
            group->appendTransform(color_correction(it.value()["transform"], it.key(),
                                                    it.value()["list"].get<std::string>()));
    std::ostringstream ccc;
    try {
        if (group->getNumTransforms() == 0)  // OCIO's writer wants one: an empty collection
            ccc << "<ColorCorrectionCollection xmlns=\"urn:ASC:CDL:v1.01\">\n"
                   "</ColorCorrectionCollection>\n";
        else
            group->write(OCIO::Config::CreateRaw(), "ColorCorrectionCollection", ccc);
    } catch (const OCIO::Exception& e) {
        throw Error(ErrorKind::Output, path, std::string("cannot write the CDL: ") + e.what());
    }
    write_text(path, ccc.str());
    write_text(looks_json_path(path), looks.dump(2) + "\n");
}

}  // namespace idmatte::nodes
