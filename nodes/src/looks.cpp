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
#include <vector>

namespace idmatte::nodes {

namespace fs = std::filesystem;

namespace {

// OCIO's CDL writer (2.1, Debian 12's) escapes a Description twice (a list `"a"` came out as
// `&amp;quot;a&amp;quot;`, which every XML reader gives back as `&quot;a&quot;`). So each
// description is written as a placeholder that needs no escaping, and the placeholder is then
// replaced by the list escaped once.
std::string description_placeholder(size_t i)
{
    return "idmatte-description-" + std::to_string(i) + "-";
}

std::string xml_escaped(const std::string& text)
{
    std::string out;
    for (char c : text) {
        switch (c) {
        case '&': out += "&amp;"; break;
        case '<': out += "&lt;"; break;
        case '>': out += "&gt;"; break;
        case '"': out += "&quot;"; break;
        case '\'': out += "&apos;"; break;
        default: out += c;
        }
    }
    return out;
}

// The ColorCorrection of a CDL transform: id = the node's name, description = a placeholder.
OCIO::TransformRcPtr color_correction(const Value& transform, const std::string& id,
                                      const std::string& description)
{
    const OCIO::ConstTransformRcPtr t = make_transform(transform, OCIO::Config::CreateRaw());
    OCIO::CDLTransformRcPtr cdl
        = OCIO::DynamicPtrCast<OCIO::CDLTransform>(t->createEditableCopy());
    cdl->getFormatMetadata().addAttribute("id", id.c_str());
    cdl->getFormatMetadata().addChildElement("Description", description.c_str());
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
    std::vector<std::string> lists;
    for (auto it = looks.begin(); it != looks.end(); ++it)
        if (it.value()["transform"]["type"] == "cdl") {
            group->appendTransform(color_correction(it.value()["transform"], it.key(),
                                                    description_placeholder(lists.size())));
            lists.push_back(it.value()["list"].get<std::string>());
        }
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
    // Placeholders in the order written, each looked for as a whole element after the one
    // before: a node id or a list that holds placeholder-like text is never mistaken for one.
    std::string text = ccc.str();
    size_t from = 0;
    for (size_t i = 0; i < lists.size(); ++i) {
        const std::string element = "<Description>" + description_placeholder(i) + "</Description>";
        const size_t at = text.find(element, from);
        if (at == std::string::npos)
            throw Error(ErrorKind::Output, path, "OCIO's CDL writer lost a description");
        const std::string written = "<Description>" + xml_escaped(lists[i]) + "</Description>";
        text.replace(at, element.size(), written);
        from = at + written.size();
    }
    write_text(path, text);
    write_text(looks_json_path(path), looks.dump(2) + "\n");
}

}  // namespace idmatte::nodes
