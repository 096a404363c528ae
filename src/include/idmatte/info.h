// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file info.h
/// What a file holds, as one model built once (describe) and rendered for people (to_text) or
/// programs (to_json): its parts, its layers with their manifests and warnings, and with a
/// check the problems validate() finds. The CLI's --info prints it; Python's File.info()
/// returns it as a dict.

#include <idmatte/file.h>
#include <idmatte/name_tree.h>

#include <OpenImageIO/imageio.h>

#include <cstddef>
#include <string>
#include <vector>

namespace idmatte {

/// One part (subimage) of a file.
struct PartInfo {
    int index = 0;
    std::string name;  ///< the part name, empty when it has none
    int nchannels = 0;
    bool tiled = false;
    OIIO::ROI data_window, display_window;
};

/// One layer: what its header declares and what its manifest holds.
struct LayerSummary {
    std::string name, key;
    int subimage = 0;
    std::string hash;        ///< as written; empty when the header has none
    std::string conversion;  ///< as written; empty when the header has none
    int depth = 0;
    std::vector<std::string> channels;  ///< rank channels, id then coverage, in rank order
    std::string id_channel_type;
    ManifestSource manifest_source = ManifestSource::None;
    std::string manifest_path;  ///< the sidecar as the header names it; empty for none
    size_t manifest_names = 0;  ///< names the manifest holds (0 when it cannot be read)
    size_t manifest_ids = 0;    ///< distinct ids among them
    OIIO::ROI data_window, display_window;
    std::vector<std::string> warnings;  ///< Layer::warnings()
    /// With DescribeOptions::names: the manifest whose entries() (every name and its id, by
    /// name) are listed. The layer's own, shared: a copy of a million names' entries would
    /// double what a listing holds.
    Manifest listed;
    /// With DescribeOptions::tree: the names as a tree (name_tree.h).
    NameTree tree;
};

struct FileInfo {
    std::string path;
    std::vector<PartInfo> parts;
    std::vector<LayerSummary> layers;
    std::vector<std::string> warnings;  ///< File::warnings()
    bool checked = false;               ///< described with DescribeOptions::check
    bool named = false;                 ///< described with DescribeOptions::names
    bool treed = false;                 ///< described with DescribeOptions::tree
    /// With check: the file's warnings, then every layer's validate() problems.
    std::vector<std::string> problems;
};

struct DescribeOptions {
    /// Validate every layer against FORMAT.md (reads the pixels).
    bool check = false;
    /// List every manifest name with its id (LayerSummary::entries): how a user finds the
    /// names to put in a list.
    bool names = false;
    /// The names as a tree (LayerSummary::tree), `tree_depth` levels deep (< 0: all).
    bool tree = false;
    int tree_depth = -1;
    int nthreads = 0;
};

/// Describe `file`. Reads manifests; with `options.check`, pixels too. Never throws for a
/// broken layer: what is wrong is in the warnings and problems.
FileInfo describe(const File& file, const DescribeOptions& options = {});

/// Lines for people: a summary line, one per part, a few per layer, warnings, and with a check
/// the problems and a verdict ("check: OK" or "check: N problem(s)"). Named: under each layer's
/// manifest line, one line per name: its id in hex, two spaces, the name. Treed: a "tree:"
/// line, then one line per node, indented two spaces a level: its name and "(count)".
/// Ends with a newline.
std::string to_text(const FileInfo& info);

/// One JSON object: {"file", "subimages": [{"index", "name", "nchannels", "tiled",
/// "data_window", "display_window"}], "layers": [{"name", "key", "subimage", "hash",
/// "conversion", "depth", "channels", "id_channel_type", "manifest": {"source", "path",
/// "names", "ids"}, "data_window", "display_window", "warnings"}], "warnings", and when checked
/// "problems"}; when named each manifest also holds "entries": {name: id_hex}; when treed
/// "tree": a node {"path", "count", "is_name", "has_children", "entries", "children": {name:
/// node}} (name_tree.h; the root's path is "" and its entries []). Windows are {"x", "y",
/// "width", "height"}; absent values are null. `indent` < 0 writes one line. Bytes that are not UTF-8 are replaced (U+FFFD).
std::string to_json(const FileInfo& info, int indent = 2);

}  // namespace idmatte
