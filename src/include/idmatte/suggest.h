// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file suggest.h
/// "Did you mean": the known word closest to a mistyped one (an option, a layer, a manifest
/// name), so an error or warning can offer the fix instead of only the list of choices.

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

}  // namespace idmatte
