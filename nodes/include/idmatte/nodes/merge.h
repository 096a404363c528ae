// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file merge.h
/// Merge: one image over another, optionally through a mask. Shared rules as in node.h.

#include <idmatte/nodes/node.h>

namespace idmatte::nodes {

/// `fg` over `bg` (associated alpha), optionally limited by `mask` (its A channel):
/// out = bg + mask * (over(fg, bg) - bg). Inputs `fg`, `bg`, optional `mask`.
class Merge : public Node {
public:
    explicit Merge(std::string name = {});
    const char* type() const override { return "Merge"; }

protected:
    OIIO::ImageBuf compute(const Context& ctx) override;
    Layout compute_layout(const Context& ctx) const override;
    void check_param(const std::string& name, const Value& value) const override;
};

}  // namespace idmatte::nodes
