// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file nodes.h
/// idmatte's compositing nodes for host applications (link idmatte::nodes):
///   node.h   the node interface (contexts, inputs, typed parameters, evaluate, layout)
///   result_cache.h  the one shared cache of node results
///   crypto.h CryptoSource, Keyer (with pick / unpick), Keyable, Preview, Decrypt
///   color.h  MatteGrade, ColorConvert (OpenColorIO through a matte)
///   merge.h  Merge (over, through an optional mask)
///   author.h CryptoMerge, Encrypt (authoring: crypto layers merged, a matte added as an id)
///   graph.h  Graph: nodes connected by name, JSON files, evaluate on demand
///
///   idmatte::nodes::Graph g = idmatte::nodes::Graph::load("comp.json");
///   OIIO::ImageBuf out = g.evaluate();   // the graph's "output" node; g.evaluate("key")

#include <idmatte/nodes/author.h>
#include <idmatte/nodes/color.h>
#include <idmatte/nodes/crypto.h>
#include <idmatte/nodes/graph.h>
#include <idmatte/nodes/merge.h>
#include <idmatte/nodes/node.h>
#include <idmatte/nodes/result_cache.h>
