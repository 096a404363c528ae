// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The shared OpenColorIO processors of the colour nodes.
#include <idmatte/nodes/node.h>

#include <OpenColorIO/OpenColorIO.h>

#include <string>

namespace idmatte::nodes {

/// The CPU processor of a checked transform under `config` (an .ocio path; empty: $OCIO, else
/// the shipped config), built once per (transform, config) and shared. Throws Error.
OCIO_NAMESPACE::ConstCPUProcessorRcPtr processor_for(const Value& transform,
                                                     const std::string& config);

}  // namespace idmatte::nodes
