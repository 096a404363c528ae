// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file suggest.h
/// "Did you mean": the known word closest to a mistyped one (an option, a layer, a manifest
/// name), so an error or warning can offer the fix instead of only the list of choices.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

/// The candidate closest to `word` by edit distance (insertions, deletions, substitutions and
/// swaps of neighbours, ignoring case), if it is close enough to be a likely typo: at most a
/// third of the longer word's length, and at least 1. "" when no candidate is that close, or
/// `word` is itself a candidate. Ties go to the first candidate.
std::string closest_name(std::string_view word, const std::vector<std::string>& candidates);

/// " (did you mean 'x'?)" for closest_name(word, candidates), or "" when there is none.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

/// closest_name over candidates offered one at a time, for a manifest's names without copying
/// them (a city scene lists hundreds of thousands): the same distance and threshold, but ties
/// go to the smallest candidate in byte order, so the answer does not depend on the order the
/// names come in. Most candidates are dismissed by their length or their letters alone (a
/// bound of the distance), and the limit tightens as closer names are found.
class ClosestName {
public:
    explicit ClosestName(std::string_view word);
    void offer(std::string_view candidate);
    /// The closest candidate offered so far, "" when none is close enough or `word` itself
    /// was offered.
    std::string best() const { return m_exact ? std::string() : m_best; }
    /// " (did you mean 'x'?)" for best(), or "" (as did_you_mean()).
    std::string did_you_mean() const;

private:
    std::string m_word;
    std::array<int32_t, 256> m_letters {};  // the word's letters, folded, for the bound
    std::string m_best;
    size_t m_best_distance = 0;
    bool m_exact = false;
    std::vector<size_t> m_rows[3];  // the distance's rows, kept between candidates
};

}  // namespace idmatte
