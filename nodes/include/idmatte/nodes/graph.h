// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file graph.h
/// A small graph of nodes connected by name, evaluated on demand, saved and loaded as JSON:
///
///   { "version": 1,
///     "nodes": [ {"name": "src", "type": "CryptoSource", "params": {"file": "render.exr"}},
///                {"name": "key", "type": "Keyer", "inputs": {"source": "src"},
///                 "params": {"matte_list": "bunny1:*"}} ],
///     "output": "key" }
///
/// Relative `file` paths are relative to the graph file's folder. A graph is checked when it is
/// built: an unknown type, an unknown or missing input, a cycle, an unknown parameter or one of
/// the wrong type is refused with an idmatte::Error naming the graph file and the node.

#include <idmatte/nodes/node.h>
#include <idmatte/output.h>
#include <idmatte/write.h>

#include <string>
#include <vector>

namespace idmatte::nodes {

/// Where Graph::export_looks writes looks.json for a .ccc at `ccc_path` (its extension
/// replaced by .json: looks.ccc -> looks.json).
std::string looks_json_path(const std::string& ccc_path);

class Graph {
public:
    Graph() = default;

    /// Read and check a graph file. Throws Error naming the file and the node at fault.
    static Graph load(const std::string& path);
    /// Build from parsed JSON; `base_dir` is what relative file paths are relative to and
    /// `context` names the source in errors.
    static Graph from_json(const Value& json, const std::string& base_dir = {},
                           const std::string& context = "graph");
    /// The graph as JSON (the format above; parameters equal to their default are kept).
    Value to_json() const;
    /// Write to_json() to `path` (atomically), relative CryptoSource paths rewritten to be
    /// relative to `path`'s folder (so a graph saved elsewhere still finds its files; the
    /// graph in memory is unchanged). Throws Error naming the path.
    void save(const std::string& path) const;

    /// Add a node (its name must be unique and non-empty). Returns it.
    NodeRef add(NodeRef node);
    /// The node of that name, or null.
    NodeRef find(std::string_view name) const;
    /// The node of that name; throws Error listing the nodes there are.
    NodeRef node(std::string_view name) const;
    NodeRef operator[](std::string_view name) const { return node(name); }
    const std::vector<NodeRef>& nodes() const { return m_nodes; }

    /// The node evaluate() evaluates by default.
    const std::string& output() const { return m_output; }
    void set_output(std::string name);

    /// Set a parameter from command-line text "node.param=value": the value is read as JSON
    /// when it parses as JSON of the parameter's type, else taken as a string. Throws Error.
    void set_from_text(std::string_view assignment);
    /// True when some CryptoSource file holds a frame token.
    bool has_frame_token() const;
    /// The first CryptoSource file with a frame token, joined to the graph's folder (the
    /// pattern a batch run lists frames from); empty when none has one.
    std::string frame_pattern() const;

    /// What an output of node `name` (empty: output()) was made from, as the header attribute
    /// `idmatte/graph` records it: {"graph": to_json() (with any set_from_text applied),
    /// "sources": [the resolved files of the CryptoSources it reads], "lists": {keyer name:
    /// {"list": its list text, "names": [what the list selects, selected_names()]}}}. Only the
    /// nodes `name` depends on are listed; sources and names are ctx's (its frame's files).
    /// Throws Error as evaluate() would fail.
    Value provenance(std::string_view name = {}, const Context& ctx = {}) const;

    /// What each MatteGrade does, for the 3D side: {grade name: {"transform": its transform
    /// (a colorspace or look recorded by name), "list": its matte Keyer's list text, "names":
    /// what that list selects in the source's manifest (Keyer::selected_names), "keyer": the
    /// Keyer's name}}; list and names are empty when the matte is no Keyer. For ctx's frame.
    Value looks(const Context& ctx = {}) const;
    /// Write each MatteGrade whose transform is a CDL as an ASC CDL ColorCorrection (id = the
    /// node's name, Description = its list) in one ColorCorrectionCollection at `path` (OCIO's
    /// own CDL writer; read back by a FileTransform with that cccid), and looks() beside it at
    /// looks_json_path(path). Both written atomically. Throws Error naming the path.
    void export_looks(const std::string& path, const Context& ctx = {}) const;

    /// Check connections (every required input connected, inputs in the graph, no cycle).
    /// Throws Error naming `context` and the node.
    void check(const std::string& context = "graph") const;

    /// The resolved files of the CryptoSources node `name` (empty: output()) reads, for ctx's
    /// frame: what an output made from it must never replace.
    std::vector<std::string> sources(std::string_view name = {}, const Context& ctx = {}) const;
    /// The image of node `name` (empty: output()) in `ctx` as a file of it holds it: a copy of
    /// the shared result with the header attribute `idmatte/graph` (provenance()). Throws
    /// Error with the node's message and kind when it fails.
    OIIO::ImageBuf output_image(std::string_view name, const Context& ctx) const;
    /// Whether node `name`'s image in `ctx` can be written to `path` with `options`, decided
    /// from its layout alone (headers are read, no pixel is computed): check_output() as
    /// Colour (as Ids for an authoring node, whose file is its crypto layer), never over one of
    /// sources(name, ctx) or options.protect, and the layout's channels (check_output_channels).
    /// Returns the layout. Throws Error naming the path (kind Output) or the node (its layout's
    /// failure).
    Layout check_write(const std::string& path, std::string_view name, const Context& ctx,
                       WriteImageOptions options = {}) const;
    /// check_write(), then output_image(name, ctx) written to `path` as `idmatte --graph -o`
    /// writes it: write_unlayered_colour (write.h: atomic, the display transform for PNG, TIFF
    /// and JPEG, premultiplied colour when it has alpha); an authoring node (CryptoMerge,
    /// Encrypt) writes its crypto layer with that image as its beauty (write_layers: an EXR,
    /// float32 ids, lossless). Throws Error naming the path or the node.
    void write(const std::string& path, std::string_view name, const Context& ctx,
               const OutputOptions& options = {}) const;

    /// What relative CryptoSource files are relative to (the graph file's folder; empty for a
    /// graph built in memory without one).
    const std::string& base_dir() const { return m_base_dir; }

    /// Evaluate `name` (empty: output()) in `ctx`. Never throws: errors are on the ImageBuf;
    /// an unknown name is such an error too. A graph is evaluated for several contexts (frames,
    /// regions) at once from several threads.
    OIIO::ImageBuf evaluate(std::string_view name = {}, const Context& ctx = {}) const;
    /// The same as the shared result (no copy of the pixels); never throws.
    Result result(std::string_view name = {}, const Context& ctx = {}) const;

private:
    /// Why node(name) finds nothing, listing the nodes there are.
    std::string missing_node_message(std::string_view name) const;

    std::vector<NodeRef> m_nodes;
    std::string m_output;
    std::string m_base_dir;
};

}  // namespace idmatte::nodes
