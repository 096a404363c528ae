// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// How a node reads a matte input: its A channel (else its first), as a float plane.
#include <idmatte/error.h>

#include "node_pvt.h"

#include <OpenImageIO/imagebufalgo.h>

namespace idmatte::nodes {

namespace IBA = OIIO::ImageBufAlgo;

int matte_channel(const OIIO::ImageBuf& matte)
{
    const int a = matte.spec().channelindex("A");
    return a >= 0 ? a : 0;
}

OIIO::ImageBuf matte_plane(const OIIO::ImageBuf& matte, OIIO::ROI roi, int nthreads)
{
    const int ch[1] = { matte_channel(matte) };
    OIIO::ImageBuf plane = IBA::channels(matte, 1, ch, {}, {}, false, nthreads);
    if (plane.spec().format != OIIO::TypeDesc::FLOAT || plane.roi() != roi) {
        OIIO::ImageBuf cropped = IBA::crop(plane, roi, nthreads);
        plane = IBA::copy(cropped, OIIO::TypeDesc::FLOAT, {}, nthreads);
    }
    if (plane.has_error())
        throw Error("matte", plane.geterror());
    return plane;
}

}  // namespace idmatte::nodes
