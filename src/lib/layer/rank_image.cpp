// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/rank_image.h>

namespace idmatte {

RankImage::RankImage(OIIO::ROI roi, OIIO::ROI display, int depth, Plane<uint32_t> ids,
                     Plane<float> coverage, std::string context)
    : m_roi(roi), m_display(display), m_depth(depth), m_ids(std::move(ids)),
      m_coverage(std::move(coverage)),
      m_context(context.empty() ? std::string("ranks") : std::move(context))
{
    m_roi.zbegin = 0, m_roi.zend = 1, m_roi.chbegin = 0, m_roi.chend = 1;
    const size_t n = depth < 0 ? 0 : size_t(m_roi.npixels()) * size_t(depth);
    if (depth < 0 || m_ids.size() != n || m_coverage.size() != n)
        throw Error(ErrorKind::Usage, m_context, "sample count does not match region and depth");
}

}  // namespace idmatte
