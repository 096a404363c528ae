// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Frame sequences: path patterns, frame lists, farm chunks.
#include "cli.h"

#include <OpenImageIO/strutil.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <set>

namespace fs = std::filesystem;

namespace idmatte::cli {

PathPattern::PathPattern(std::string text) : m_text(std::move(text))
{
    // The first frame token wins; a second one is most likely a typo and would silently write
    // every frame to one name, so it is refused.
    auto find_token = [&](size_t from, size_t& pos, size_t& len, int& pad) {
        for (size_t i = from; i < m_text.size(); ++i) {
            const char c = m_text[i];
            if (c == '#' || c == '@') {
                size_t j = i;
                while (j < m_text.size() && m_text[j] == c)
                    ++j;
                pos = i, len = j - i, pad = int(j - i);
                return true;
            }
            if (c == '%') {
                size_t j = i + 1;
                int width = 0;
                bool zero = j < m_text.size() && m_text[j] == '0';
                while (j < m_text.size() && isdigit((unsigned char)m_text[j]))
                    width = width * 10 + (m_text[j++] - '0');
                if (j < m_text.size() && m_text[j] == 'd' && (width == 0 || zero)) {
                    pos = i, len = j + 1 - i, pad = width;
                    return true;
                }
            }
        }
        return false;
    };
    size_t pos, len;
    int pad;
    if (find_token(0, pos, len, pad)) {
        m_token_pos = pos, m_token_len = len, m_pad = pad;
        size_t pos2, len2;
        int pad2;
        if (find_token(pos + len, pos2, len2, pad2))
            throw UsageError(m_text, "has two frame tokens; use one (#### or %04d or @@@@)");
    }
}

std::string PathPattern::at(int frame) const
{
    if (!has_frame())
        return m_text;
    char digits[32];
    std::snprintf(digits, sizeof digits, "%0*d", m_pad, frame);
    return m_text.substr(0, m_token_pos) + digits + m_text.substr(m_token_pos + m_token_len);
}

std::vector<int> PathPattern::frames_on_disk() const
{
    std::vector<int> frames;
    if (!has_frame())
        return frames;
    // The token must be in the file name, not in a folder: folders are listed, not searched.
    const std::string after = m_text.substr(m_token_pos + m_token_len);
    if (after.find('/') != std::string::npos)
        throw UsageError(m_text, "a frame token in a folder name needs --frames");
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
        if (digits.size() > 9 || !std::all_of(digits.begin(), digits.end(), ::isdigit))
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

namespace {
int parse_frame_number(std::string_view s, const std::string& whole)
{
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), ::isdigit))
        throw UsageError("--frames " + whole, "'" + std::string(s)
                                                  + "' is not a frame number (expected e.g. 1-240, "
                                                    "1-240x2, 1,5,10-12)");
    return std::stoi(std::string(s));
}
}  // namespace

std::vector<int> parse_frame_list(const std::string& text)
{
    std::vector<int> frames;
    std::set<int> seen;
    for (std::string_view part : OIIO::Strutil::splitsv(text, ",")) {
        part = OIIO::Strutil::strip(part);
        int step = 1;
        if (size_t x = part.find('x'); x != std::string_view::npos) {
            step = parse_frame_number(part.substr(x + 1), text);
            if (step <= 0)
                throw UsageError("--frames " + text, "the step after 'x' must be at least 1");
            part = part.substr(0, x);
        }
        int first, last;
        if (size_t dash = part.find('-'); dash != std::string_view::npos) {
            first = parse_frame_number(part.substr(0, dash), text);
            last = parse_frame_number(part.substr(dash + 1), text);
            if (last < first)
                throw UsageError("--frames " + text, "range '" + std::string(part)
                                                         + "' ends before it starts");
        } else {
            if (step != 1)
                throw UsageError("--frames " + text, "a step needs a range (e.g. 1-240x2)");
            first = last = parse_frame_number(part, text);
        }
        for (int64_t f = first; f <= last; f += step)
            if (seen.insert(int(f)).second)
                frames.push_back(int(f));
    }
    if (frames.empty())
        throw UsageError("--frames", "empty frame list");
    return frames;
}

std::pair<int, int> parse_chunk(const std::string& text)
{
    const size_t slash = text.find('/');
    auto number = [&](std::string_view s) {
        if (s.empty() || s.size() > 6 || !std::all_of(s.begin(), s.end(), ::isdigit))
            throw UsageError("--chunk " + text, "expected K/N with 1 <= K <= N, e.g. 3/10");
        return std::stoi(std::string(s));
    };
    if (slash == std::string::npos)
        number("");
    const int k = number(std::string_view(text).substr(0, slash));
    const int n = number(std::string_view(text).substr(slash + 1));
    if (n < 1 || k < 1 || k > n)
        throw UsageError("--chunk " + text, "expected K/N with 1 <= K <= N, e.g. 3/10");
    return { k, n };
}

std::vector<int> chunk_slice(const std::vector<int>& frames, int k, int n)
{
    // Slice boundaries floor(i * M / N): sizes differ by at most one and tile the list.
    const size_t m = frames.size();
    const size_t begin = size_t(k - 1) * m / size_t(n);
    const size_t end = size_t(k) * m / size_t(n);
    return { frames.begin() + long(begin), frames.begin() + long(end) };
}

}  // namespace idmatte::cli
