// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The writer behind write_image, for the core's writers that have checked the output already
// (write_output checks it for its role, which write_image, a colour writer, would check again
// as colour).
#pragma once

#include <idmatte/output.h>

#include <OpenImageIO/imagebuf.h>

#include <string>

namespace idmatte::pvt {

/// write_image without check_output: the caller has called it for the image's role.
void write_checked_image(const OIIO::ImageBuf& image, const std::string& path,
                         const WriteImageOptions& options);

}  // namespace idmatte::pvt
