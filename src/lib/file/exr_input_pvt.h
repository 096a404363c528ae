// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The one way idmatte opens EXR files it was sent, shared by the header reader (File) and the
// pixel reader (Layer).

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace idmatte::pvt {

/// Names come from files: quoted with control characters escaped, so a message stays one line.
std::string in_quotes(std::string_view s);

/// A region in messages: "[xbegin,xend)x[ybegin,yend)".
std::string roi_text(const OIIO::ROI& r);

/// A cryptomatte manifest attribute as idmatte's own header walk read it: in one read.
/// OpenImageIO reads string attributes through OpenEXR 3.1, which reads them a byte at a time
/// (an 11 MB manifest took most of a second), so its reader is shown these attributes under a
/// type name it skips, and the values come from here instead.
struct BulkString {
    int part = 0;
    std::string name;   ///< the attribute's name as the file spells it
    std::string value;
};

/// What the walk of a file's headers found.
struct ExrHeaderScan {
    std::vector<BulkString> manifests;   ///< read only when asked for
    /// What OIIO's reader is shown instead of the file's bytes at these offsets: the hidden
    /// attributes' type names, and how their values are cut up (see hide_in_pieces).
    std::vector<std::pair<uint64_t, std::string>> overlays;
    /// Where the hidden values are, [offset, offset + size): the reader is not given those
    /// bytes at all (the buffers OpenEXR reads them into stay untouched, so cost no memory).
    std::vector<std::pair<uint64_t, uint64_t>> hidden_values;
    /// Where the headers end and the offset tables begin; 0 when the walk cannot tell (a
    /// malformed header, which OpenEXR reports).
    uint64_t table = 0;
};

/// Walk the headers of `path` with OpenEXR's rules, reading nothing but names, sizes, channel
/// lists and (when `read_manifests`) the manifest attributes' values. Throws Error when an
/// attribute's value would run past the end of the file (OpenEXR 3.1 allocates what a header
/// declares before reading it: a 1.5 KB file can cost gigabytes) or a channel has a pixel type
/// OpenEXR does not define (OpenImageIO 2.4 aborts on those). Anything else malformed is left
/// for OpenEXR to report.
ExrHeaderScan scan_exr_headers(const std::string& path, bool read_manifests);

/// Bytes [begin, begin + n) of a file into `buf` as `scan` shows them to OpenEXR: `read` (dst,
/// offset, count) gives the file's own bytes, the overlays are put over them, and the bytes of
/// hidden values are not read (`buf` keeps what it had there). False when `read` fails. OIIO's
/// reader (open_exr) and the rank decoder both read through this.
bool read_as_shown(const ExrHeaderScan& scan, char* buf, uint64_t begin, uint64_t n,
                   const std::function<bool(char* dst, uint64_t offset, uint64_t n)>& read);

/// OpenImageIO's OpenEXR reader on a file, with the proxy it reads through (which must outlive
/// it: the members are destroyed in reverse order).
struct ExrReader {
    std::unique_ptr<OIIO::Filesystem::IOProxy> proxy;
    std::unique_ptr<OIIO::ImageInput> in;
    OIIO::ImageInput* operator->() const { return in.get(); }
    /// Close the reader, then its proxy (in that order).
    void close()
    {
        in.reset();
        proxy.reset();
    }
    explicit operator bool() const { return bool(in); }
};

/// Files we were sent go to the OpenEXR reader only. OIIO's ImageInput::open() hands a file its
/// extension's reader rejects to every other plugin (DICOM, FFmpeg, RAW, ...): parsers that have
/// no business seeing it, slow, and memory hungry. The attributes the scan hid are skipped by
/// the reader (their values are the scan's). Null `in` with `error` set on failure.
ExrReader open_exr(const std::string& path, const ExrHeaderScan& scan, std::string& error);
/// The same, scanning the headers first (without reading the manifests).
ExrReader open_exr(const std::string& path, std::string& error);

/// What is wrong with the offset tables that start at byte `table` (ExrHeaderScan::table):
/// "truncated: ..." when they point past the end of the file or the file ends inside them, the
/// usual sign of a copy cut short; empty when sound or when `table` is 0.
std::string truncation_problem(const std::string& path, uint64_t table);

}  // namespace idmatte::pvt
