// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The scene the holdout tests split in two (test_sampler: the sampler's sums; test_author: the
// merges and encrypts over them): overlapping, transparent, moving and defocused discs in two
// groups, fg* and bg*.

#include <idmatte/scene.h>

namespace idtest {

inline idmatte::Scene holdout_scene(int depth = 10)
{
    idmatte::Scene s;
    s.width = 64;
    s.height = 48;
    s.samples = 9;
    s.filter = { idmatte::FilterType::Gaussian, 2.0 };
    s.seed = 3;
    s.depth = depth;  // deeper than the objects a pixel can see: nothing is truncated
    for (int i = 0; i < 8; ++i) {
        idmatte::SceneObject o;
        o.name = (i % 2 ? "fg" : "bg") + std::to_string(i);
        o.shape.type = idmatte::ShapeType::Disc;
        o.shape.center = { 10.0 + 6 * i, 12.0 + 3 * i };
        o.shape.radius = 7 + i % 3;
        o.opacity = i % 3 == 0 ? 1.0 : 0.35 + 0.08 * i;
        o.z = double((i * 5) % 4);
        o.motion = { double(i % 4) - 1.5, double(i % 3) };
        o.defocus = i == 5 ? 1.5 : 0.0;
        o.color = { (i % 3) / 2.0, (i % 5) / 4.0, (i % 7) / 6.0 };
        s.objects.push_back(o);
    }
    return s;
}

}  // namespace idtest
