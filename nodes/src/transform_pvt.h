// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The transform schema's OpenColorIO side (check_transform, its checking side, is public).
#include <idmatte/nodes/node.h>

#include <OpenColorIO/OpenColorIO.h>

namespace idmatte::nodes {

namespace OCIO = OCIO_NAMESPACE;

/// The OpenColorIO transform of a checked transform object; `config` gives a display's
/// default view.
OCIO::ConstTransformRcPtr make_transform(const Value& transform,
                                         const OCIO::ConstConfigRcPtr& config);

}  // namespace idmatte::nodes
