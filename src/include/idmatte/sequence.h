// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file sequence.h
/// The frame-sequence grammar every front end shares (the CLI's --frames and --chunk, Python's
/// idmatte.jobs): path patterns with one frame token, frame lists and farm chunks. Bad text is
/// an Error of kind Usage naming the text at fault.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace idmatte {

/// A path that may hold one frame token: a run of `#` or `@` (one digit each, as Nuke writes
/// them: `####` is 4 digits, zero-padded), `%0Nd` (N digits) or `%d` (no padding). A frame
/// wider than the token is written in full. Immutable.
class PathPattern {
public:
    PathPattern() = default;
    /// Throws Usage when the text holds two frame tokens: most likely a typo, and it would
    /// silently send every frame to one name.
    explicit PathPattern(std::string text);

    const std::string& text() const { return m_text; }
    bool has_frame() const { return m_token_len > 0; }
    /// The path of `frame` (0 or more; the text itself when it has no token).
    std::string at(int frame) const;
    /// The frames of the files on disk that match the pattern, sorted. Each file name's digits
    /// must be exactly what at() writes for its frame. Throws Usage when the token is in a
    /// folder name (folders are listed, not searched).
    std::vector<int> frames_on_disk() const;
    /// " (# is one digit here: #### is four)" for a token of `#` (or `@`), else "": what to add
    /// when no file matches, since oiiotool reads one `#` as four digits.
    std::string digit_hint() const;

private:
    std::string m_text;
    size_t m_token_pos = 0, m_token_len = 0;
    int m_pad = 0;
};

/// Frames from a list: comma-separated items, each `N`, `A-B` (inclusive) or `A-BxS` (every
/// S-th frame), e.g. "1-240", "1-240x2", "1,5,10-12". Frames are 0 or more, in the order
/// given, duplicates dropped (the first stays). Throws Usage naming the item at fault for
/// anything else (negative frames, a range that ends before it starts, an empty list, more
/// than max_frame_list_size() frames).
std::vector<int> parse_frame_list(std::string_view text);

/// A frame list given as numbers, held to parse_frame_list()'s rules: each frame 0 or more,
/// at most max_frame_list_size(), repeats dropped (the first stays). Throws Usage otherwise.
std::vector<int> frame_list(std::vector<int> frames);

/// The most frames a list may hold (10 million): more is a typo, not a shot.
size_t max_frame_list_size();

/// "K/N" -> (K, N) with 1 <= K <= N: the K-th of N farm chunks. Throws Usage otherwise.
std::pair<int, int> parse_chunk(std::string_view text);

/// The K-th (1-based) of N contiguous, near-equal slices of `frames`: the N slices together
/// hold every frame exactly once, in order, and their sizes differ by at most one. Throws
/// Usage unless 1 <= K <= N.
std::vector<int> chunk_slice(const std::vector<int>& frames, int k, int n);

/// Frame resolution, once for every front end (the CLI's batch, idmatte.jobs, the viewer): the
/// frames of `pattern` to work on. `given` (a frame list, already parsed) when not null, else
/// the frames of the files on disk, sorted; none on disk is a Usage error naming the pattern
/// (with its digit_hint()). A pattern without a frame token is the one frame 0, and frames
/// given for it are a Usage error.
std::vector<int> sequence_frames(const PathPattern& pattern, const std::vector<int>* given = nullptr);

/// Those of `frames` whose file is not on disk, in order (one listing of the folder, or a stat
/// per frame when the token is in a folder name).
std::vector<int> missing_frames(const PathPattern& pattern, const std::vector<int>& frames);

/// The one line that reports `missing` frames (missing_frames()) of a run of `frames` frames,
/// "" when none: "missing frame 3", "missing frames 1, 5-7, 9-21x2 (6 frames)" (the first 20
/// runs, then how many in all), "no such file" for a pattern without a token. When every frame
/// is missing the pattern's digit_hint() follows.
std::string missing_frames_text(const PathPattern& pattern, const std::vector<int>& missing,
                                size_t frames);

}  // namespace idmatte
