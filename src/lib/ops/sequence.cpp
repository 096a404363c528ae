// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Frame sequences: path patterns, frame lists, farm chunks.
#include <idmatte/error.h>
#include <idmatte/sequence.h>

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <numeric>
#include <set>

namespace fs = std::filesystem;

namespace idmatte {

namespace {

bool all_digits(std::string_view s)
{
    return std::all_of(s.begin(), s.end(), [](char c) { return std::isdigit((unsigned char)c); });
}

// The frame token starting at or after `from`: its position, length and padding.
bool find_token(const std::string& text, size_t from, size_t& pos, size_t& len, int& pad)
{
    for (size_t i = from; i < text.size(); ++i) {
        const char c = text[i];
        if (c == '#' || c == '@') {
            size_t j = i;
            while (j < text.size() && text[j] == c)
                ++j;
            pos = i, len = j - i, pad = int(j - i);
            return true;
        }
        if (c == '%') {
            // %d or %0Nd; "%4d" (space padded) and a bare "%" are not frame tokens.
            size_t j = i + 1;
            int width = 0;
            const bool zero = j < text.size() && text[j] == '0';
            while (j < text.size() && std::isdigit((unsigned char)text[j]) && width < 100)
                width = width * 10 + (text[j++] - '0');
            if (j < text.size() && text[j] == 'd' && (width == 0 || zero) && width <= 9) {
                pos = i, len = j + 1 - i, pad = width;
                return true;
            }
        }
    }
    return false;
}

}  // namespace

PathPattern::PathPattern(std::string text) : m_text(std::move(text))
{
    size_t pos, len;
    int pad;
    if (find_token(m_text, 0, pos, len, pad)) {
        m_token_pos = pos, m_token_len = len, m_pad = pad;
        size_t pos2, len2;
        int pad2;
        if (find_token(m_text, pos + len, pos2, len2, pad2))
            throw Error(ErrorKind::Usage, m_text,
                        "has two frame tokens; use one (#### or %04d or @@@@)");
    }
}

std::string PathPattern::at(int frame) const
{
    if (!has_frame())
        return m_text;
    if (frame < 0)
        throw Error(ErrorKind::Usage, m_text,
                    "frame " + std::to_string(frame) + " is negative (frames are 0 or more)");
    char digits[32];
    std::snprintf(digits, sizeof digits, "%0*d", m_pad, frame);
    return m_text.substr(0, m_token_pos) + digits + m_text.substr(m_token_pos + m_token_len);
}

std::vector<int> PathPattern::frames_on_disk() const
{
    std::vector<int> frames;
    if (!has_frame())
        return frames;
    const std::string after = m_text.substr(m_token_pos + m_token_len);
    if (after.find('/') != std::string::npos)
        throw Error(ErrorKind::Usage, m_text, "a frame token in a folder name needs --frames");
    const std::string before = m_text.substr(0, m_token_pos);
    const size_t slash = before.rfind('/');
    const std::string folder = slash == std::string::npos ? "." : before.substr(0, slash + 1);
    const std::string prefix = slash == std::string::npos ? before : before.substr(slash + 1);
    std::error_code ec;
    std::set<int> found;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
        const std::string name = entry.path().filename().string();
        if (name.size() <= prefix.size() + after.size()
            || !OIIO::Strutil::starts_with(name, prefix) || !OIIO::Strutil::ends_with(name, after))
            continue;
        const std::string digits = name.substr(prefix.size(),
                                               name.size() - prefix.size() - after.size());
        if (digits.size() > 9 || !all_digits(digits))
            continue;
        // "####" holds 4 digits, or more for frames >= 10000 (which then have no leading zero).
        if (int(digits.size()) < m_pad || (int(digits.size()) > m_pad && m_pad > 0 && digits[0] == '0'))
            continue;
        if (m_pad == 0 && digits.size() > 1 && digits[0] == '0')
            continue;
        found.insert(std::stoi(digits));
    }
    return { found.begin(), found.end() };
}

size_t max_frame_list_size() { return 10'000'000; }

namespace {

[[noreturn]] void bad_frames(std::string_view whole, const std::string& message)
{
    throw Error(ErrorKind::Usage, "frames '" + std::string(whole) + "'", message);
}

// One number of `item` (the comma-separated item it is part of, for the message).
int parse_frame_number(std::string_view s, const std::string& item, std::string_view whole)
{
    if (!s.empty() && s.front() == '-')
        bad_frames(whole, "'" + item + "': frames are 0 or more");
    if (s.empty() || s.size() > 9 || !all_digits(s))
        bad_frames(whole, "'" + item
                              + "' is not a frame, range or stepped range (e.g. 1-240, 1-240x2, "
                                "1,5,10-12)");
    return std::stoi(std::string(s));
}

// Drop repeats, keeping each frame's first place: sort positions by frame (stable, so the first
// of equal frames leads), mark the others, compact. O(n log n) and two int arrays, where a set
// of seen frames would cost a node per frame.
std::vector<int> without_repeats(std::vector<int> frames)
{
    std::vector<uint32_t> order(frames.size());
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(),
                     [&](uint32_t a, uint32_t b) { return frames[a] < frames[b]; });
    std::vector<bool> repeat(frames.size(), false);
    for (size_t i = 1; i < order.size(); ++i)
        if (frames[order[i]] == frames[order[i - 1]])
            repeat[order[i]] = true;
    size_t kept = 0;
    for (size_t i = 0; i < frames.size(); ++i)
        if (!repeat[i])
            frames[kept++] = frames[i];
    frames.resize(kept);
    return frames;
}

}  // namespace

std::vector<int> parse_frame_list(std::string_view text)
{
    // Parse every item first and count the frames, so a typo such as 1-2000000000 is refused
    // before anything is allocated.
    struct Range {
        int first, last, step;
    };
    if (OIIO::Strutil::strip(text).empty())
        bad_frames(text, "empty frame list");
    std::vector<Range> ranges;
    size_t count = 0;
    for (std::string_view part : OIIO::Strutil::splitsv(text, ",")) {
        part = OIIO::Strutil::strip(part);
        const std::string item(part);
        int step = 1;
        if (size_t x = part.find('x'); x != std::string_view::npos) {
            step = parse_frame_number(part.substr(x + 1), item, text);
            if (step <= 0)
                bad_frames(text, "'" + item + "': the step after 'x' must be at least 1");
            part = part.substr(0, x);
        }
        int first, last;
        // A leading '-' is a sign (refused as such), not the range's dash.
        if (size_t dash = part.find('-', 1); dash != std::string_view::npos) {
            first = parse_frame_number(part.substr(0, dash), item, text);
            last = parse_frame_number(part.substr(dash + 1), item, text);
            if (last < first)
                bad_frames(text, "range '" + item + "' ends before it starts");
        } else {
            if (step != 1)
                bad_frames(text, "'" + item + "': a step needs a range (e.g. 1-240x2)");
            first = last = parse_frame_number(part, item, text);
        }
        ranges.push_back({ first, last, step });
        count += size_t((int64_t(last) - first) / step + 1);
        if (count > max_frame_list_size())
            bad_frames(text, "more than " + std::to_string(max_frame_list_size())
                                 + " frames; is it a typo?");
    }

    std::vector<int> frames;
    frames.reserve(count);
    for (const Range& r : ranges)
        for (int64_t f = r.first; f <= r.last; f += r.step)
            frames.push_back(int(f));
    if (ranges.size() == 1)
        return frames;  // one range never repeats a frame
    return without_repeats(std::move(frames));
}

std::vector<int> frame_list(std::vector<int> frames)
{
    for (const int f : frames)
        if (f < 0)
            throw Error(ErrorKind::Usage, "frames", "frame " + std::to_string(f)
                                                        + " is negative (frames are 0 or more)");
    if (frames.size() > max_frame_list_size())
        throw Error(ErrorKind::Usage, "frames", "more than " + std::to_string(max_frame_list_size())
                                                    + " frames; is it a typo?");
    return without_repeats(std::move(frames));
}

std::pair<int, int> parse_chunk(std::string_view text)
{
    const auto bad = [&] {
        throw Error(ErrorKind::Usage, "chunk '" + std::string(text) + "'",
                    "expected K/N with 1 <= K <= N, e.g. 3/10");
    };
    const size_t slash = text.find('/');
    if (slash == std::string_view::npos)
        bad();
    const auto number = [&](std::string_view s) {
        if (s.empty() || s.size() > 6 || !all_digits(s))
            bad();
        return std::stoi(std::string(s));
    };
    const int k = number(text.substr(0, slash));
    const int n = number(text.substr(slash + 1));
    if (n < 1 || k < 1 || k > n)
        bad();
    return { k, n };
}

std::vector<int> chunk_slice(const std::vector<int>& frames, int k, int n)
{
    if (n < 1 || k < 1 || k > n)
        throw Error(ErrorKind::Usage, "chunk " + std::to_string(k) + "/" + std::to_string(n),
                    "expected K/N with 1 <= K <= N");
    // Slice boundaries floor(i * M / N): sizes differ by at most one and tile the list.
    const size_t m = frames.size();
    const size_t begin = size_t(k - 1) * m / size_t(n);
    const size_t end = size_t(k) * m / size_t(n);
    return { frames.begin() + long(begin), frames.begin() + long(end) };
}

std::string PathPattern::digit_hint() const
{
    if (!has_frame() || (m_text[m_token_pos] != '#' && m_text[m_token_pos] != '@'))
        return {};
    const char c = m_text[m_token_pos];
    return std::string(" (") + c + " is one digit here: " + std::string(4, c) + " is four)";
}

std::vector<int> sequence_frames(const PathPattern& pattern, const std::vector<int>* given)
{
    if (!pattern.has_frame()) {
        if (given)
            throw Error(ErrorKind::Usage, pattern.text(),
                        "has no frame token (####, %04d or @@@@) for the frames to go in");
        return { 0 };
    }
    if (given)
        return *given;
    std::vector<int> frames = pattern.frames_on_disk();
    if (frames.empty())
        throw Error(ErrorKind::Usage, pattern.text(),
                    "no files match this sequence" + pattern.digit_hint());
    return frames;
}

std::vector<int> missing_frames(const PathPattern& pattern, const std::vector<int>& frames)
{
    // One listing of the folder when the token is in the file name, else a stat per frame.
    std::vector<int> on_disk;
    bool listed = pattern.has_frame();
    try {
        if (listed)
            on_disk = pattern.frames_on_disk();
    } catch (const Error&) {
        listed = false;  // the token is in a folder name: no listing to take
    }
    std::vector<int> missing;
    for (const int f : frames) {
        std::error_code ec;
        const bool found = listed ? std::binary_search(on_disk.begin(), on_disk.end(), f)
                                  : fs::is_regular_file(pattern.at(f), ec);
        if (!found)
            missing.push_back(f);
    }
    return missing;
}

namespace {

// Missing frames as compact runs, in list order: "4-2000000", "1, 5-7, 9-21x2". Only the
// first few runs are kept as text, so two million missing frames cost a few counters.
class FrameRuns {
public:
    static constexpr size_t max_shown = 20;

    void add(int frame)
    {
        if (m_open) {
            if (m_run.n == 1 && frame > m_run.first) {
                m_run.step = frame - m_run.first, m_run.last = frame, m_run.n = 2;
                return;
            }
            if (m_run.n == 2 && m_run.step != 1 && frame == m_run.last + 1) {
                // "1, 5, 6, 7" is "1, 5-7", not "1-5x4, 6-7".
                close({ m_run.first, m_run.first, 1, 1 });
                m_run = { m_run.last, frame, 1, 2 };
                return;
            }
            if (m_run.n >= 2 && int64_t(frame) == int64_t(m_run.last) + m_run.step) {
                m_run.last = frame, ++m_run.n;
                return;
            }
            close(m_run);
        }
        m_run = { frame, frame, 1, 1 };
        m_open = true;
    }
    /// The runs shown, and how many there are in all.
    std::string finish(size_t& runs)
    {
        if (m_open)
            close(m_run), m_open = false;
        runs = m_runs;
        return m_shown;
    }

private:
    struct Run {
        int first, last, step;
        size_t n;
    };
    void close(const Run& r)
    {
        if (++m_runs > max_shown)
            return;
        if (!m_shown.empty())
            m_shown += ", ";
        if (r.n == 1)
            m_shown += std::to_string(r.first);
        else if (r.n == 2 && r.step != 1)
            m_shown += std::to_string(r.first) + ", " + std::to_string(r.last);
        else if (r.step == 1)
            m_shown += std::to_string(r.first) + "-" + std::to_string(r.last);
        else
            m_shown += OIIO::Strutil::fmt::format("{}-{}x{}", r.first, r.last, r.step);
    }

    Run m_run { 0, 0, 1, 0 };
    bool m_open = false;
    size_t m_runs = 0;
    std::string m_shown;
};

}  // namespace

std::string missing_frames_text(const PathPattern& pattern, const std::vector<int>& missing,
                                size_t frames)
{
    if (missing.empty())
        return {};
    if (!pattern.has_frame())
        return "no such file";
    FrameRuns runs;
    for (const int f : missing)
        runs.add(f);
    size_t count = 0;
    const std::string shown = runs.finish(count);
    std::string text = (missing.size() == 1 ? "missing frame " : "missing frames ") + shown;
    if (count > FrameRuns::max_shown)
        text += OIIO::Strutil::fmt::format(", ... ({} ranges in all)", count);
    if (missing.size() > 1)
        text += OIIO::Strutil::fmt::format(" ({} frames)", missing.size());
    // Not one frame found: most likely the token's width is not the files' (#, not ####).
    if (missing.size() == frames)
        text += pattern.digit_hint();
    return text;
}

}  // namespace idmatte
