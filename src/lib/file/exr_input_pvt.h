// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The one way idmatte opens EXR files it was sent, shared by the header reader (File) and the
// pixel reader (Layer).

#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace idmatte::pvt {

/// Names come from files: quoted with control characters escaped, so a message stays one line.
std::string in_quotes(std::string_view s);

/// A region in messages: "[xbegin,xend)x[ybegin,yend)".
std::string roi_text(const OIIO::ROI& r);

/// Files we were sent go to the OpenEXR reader only. OIIO's ImageInput::open() hands a file its
/// extension's reader rejects to every other plugin (DICOM, FFmpeg, RAW, ...): parsers that have
/// no business seeing it, slow, and memory hungry. Null with `error` set on failure.
std::unique_ptr<OIIO::ImageInput> open_exr(const std::string& path, std::string& error);

/// Throws Error when a header attribute's value, as OpenEXR 3.1 would read it, runs past the end
/// of the file (OpenEXR allocates what a header declares before reading it). Returns where the
/// headers end and the offset tables begin, 0 when the walk cannot tell (OpenEXR reports it).
uint64_t refuse_header_sizes_past_the_end(const std::string& path);

/// What is wrong with the offset tables that start at byte `table` (from
/// refuse_header_sizes_past_the_end): "truncated: ..." when they point past the end of the
/// file or the file ends inside them, the usual sign of a copy cut short; empty when sound or
/// when `table` is 0.
std::string truncation_problem(const std::string& path, uint64_t table);

/// Throws Error when a part of the file declares a channel of a pixel type OpenEXR does not
/// define (OpenImageIO 2.4 aborts on those). Other problems are left for OIIO to report.
void refuse_undefined_channel_types(const std::string& path);

}  // namespace idmatte::pvt
