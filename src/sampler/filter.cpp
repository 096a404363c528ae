// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/filter.h>

#include <cmath>

namespace idmatte {

namespace {
    constexpr double k_pi = 3.14159265358979323846;

    // Mitchell-Netravali over [0, 2], B = C = 1/3 (the pair its authors recommend).
    double mitchell(double x)
    {
        constexpr double B = 1.0 / 3.0, C = 1.0 / 3.0;
        x = std::fabs(x);
        if (x < 1.0)
            return ((12 - 9 * B - 6 * C) * x * x * x + (-18 + 12 * B + 6 * C) * x * x
                    + (6 - 2 * B))
                   / 6.0;
        if (x < 2.0)
            return ((-B - 6 * C) * x * x * x + (6 * B + 30 * C) * x * x + (-12 * B - 48 * C) * x
                    + (8 * B + 24 * C))
                   / 6.0;
        return 0.0;
    }
}  // namespace

Filter::Filter(const FilterSpec& spec)
    : m_type(spec.type)
    , m_radius(spec.width / 2.0)
{
    if (!(spec.width > 0.0) || !std::isfinite(spec.width))
        throw Error(ErrorKind::Usage, {}, "filter width must be > 0");
    m_separable = m_type == FilterType::Box || m_type == FilterType::Triangle
                  || m_type == FilterType::Mitchell;
    // A sample in cell x + k lies in [x + k, x + k + 1); it can reach the centre x + 0.5 when
    // |k| < R + 0.5.
    m_reach_cells = int(std::ceil(m_radius + 0.5)) - 1;
}

double Filter::eval_1d(double d) const
{
    switch (m_type) {
    case FilterType::Box: return 1.0;
    case FilterType::Triangle: return 1.0 - std::fabs(d) / m_radius;
    case FilterType::Mitchell: return mitchell(2.0 * d / m_radius);
    default: return 0.0;
    }
}

double Filter::eval(double dx, double dy) const
{
    if (!reaches(dx, dy))
        return 0.0;
    if (m_separable)
        return eval_1d(dx) * eval_1d(dy);
    const double r2 = (dx * dx + dy * dy) / (m_radius * m_radius);  // (r/R)^2 in [0, 1)
    if (m_type == FilterType::Gaussian)
        return std::exp(-2.0 * r2);
    // Blackman-Harris as a radial window: the symmetric window's centre is at n = 1/2, its end
    // at n = 1.
    const double n = 0.5 + 0.5 * std::sqrt(r2);
    return 0.35875 - 0.48829 * std::cos(2 * k_pi * n) + 0.14128 * std::cos(4 * k_pi * n)
           - 0.01168 * std::cos(6 * k_pi * n);
}

}  // namespace idmatte
