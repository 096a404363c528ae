// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file filter.h
/// The pixel filters of the reference sampler. A filter of width w reaches R = w/2 pixels from
/// a sample: a sample at p contributes filter(p - c) to every pixel whose centre c is within
/// reach. Reach is half-open so that the box filter of width 1 gives every sample to exactly
/// one pixel: separable filters reach -R <= d < R on each axis, radial ones |d| < R.
///
///   box              separable  1
///   triangle         separable  (1 - |dx|/R) (1 - |dy|/R)
///   gaussian         radial     exp(-8 r^2 / w^2) = exp(-2 (r/R)^2), Arnold's (not 0 at R)
///   blackman-harris  radial     the 4-term Blackman-Harris window, peak at r = 0, ~0 at R
///   mitchell         separable  Mitchell-Netravali B = C = 1/3 over [-2, 2] scaled to R;
///                               negative lobes for 1 < |2d/R| < 2
///
/// Values are not normalised: the sampler divides by the summed weight of each pixel, so only
/// the filter's shape matters. A Filter is immutable and safe to share between threads.

#include <idmatte/scene.h>

namespace idmatte {

class Filter {
public:
    explicit Filter(const FilterSpec& spec);

    /// R = width / 2, in pixels.
    double radius() const { return m_radius; }
    bool separable() const { return m_separable; }
    /// Whether an offset (sample - pixel centre) is within reach.
    bool reaches(double dx, double dy) const
    {
        if (m_separable)
            return dx >= -m_radius && dx < m_radius && dy >= -m_radius && dy < m_radius;
        return dx * dx + dy * dy < m_radius * m_radius;
    }
    /// The weight of an offset; 0 outside reach.
    double eval(double dx, double dy) const;
    /// How many whole pixels a sample's cell can be away from a pixel it reaches: cells
    /// x - k .. x + k reach pixel x.
    int reach_cells() const { return m_reach_cells; }

private:
    double eval_1d(double d) const;  // separable filters
    FilterType m_type;
    double m_radius;
    bool m_separable;
    int m_reach_cells;
};

}  // namespace idmatte
