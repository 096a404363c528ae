// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Private helpers of the node implementations.
#include <idmatte/error.h>
#include <idmatte/nodes/node.h>

#include <OpenImageIO/imagebuf.h>

#include <stdexcept>
#include <string>

namespace idmatte::nodes {

/// An input's error, passed on unchanged (it already names the node that failed).
/// An idmatte::Error, so hosts calling a node's helpers directly see the one error type.
/// Keeps the input's kind: a missing file upstream is an input error downstream too.
struct InputFailed : Error {
    InputFailed(ErrorKind kind, const std::string& message) : Error(kind, {}, message) {}
};

/// The kind of a failure passed on: an idmatte::Error's own, else Input.
ErrorKind error_kind(const std::exception& e);

/// `message` as an error of the node `name`: prefixed "name: " unless it already starts with
/// the node's name ("name: ..." or "name.param: ...").
std::string named(const std::string& name, const std::string& message);

/// The intersection of a requested ROI with what an image holds (undefined request: all of it).
inline OIIO::ROI clip_roi(OIIO::ROI request, const OIIO::ROI& available)
{
    if (!request.defined())
        return available;
    OIIO::ROI r = OIIO::roi_intersection(request, available);
    r.chbegin = available.chbegin;
    r.chend = available.chend;
    return r;
}

/// The channel of a matte image that holds the matte: "A" when it has one, else the first.
int matte_channel(const OIIO::ImageBuf& matte);

/// A float one-channel copy of the matte over `roi` (0 outside its data window).
OIIO::ImageBuf matte_plane(const OIIO::ImageBuf& matte, OIIO::ROI roi, int nthreads);

}  // namespace idmatte::nodes
