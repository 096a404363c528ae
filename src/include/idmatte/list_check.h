// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file list_check.h
/// A matte list checked against a layer: resolved once, with what is doubtful about it told in
/// words. Every front end reports the same diagnostics its own way: the CLI prints warnings
/// (errors with --strict), Python's Layer.matte emits idmatte.UnmatchedWarning (an error with
/// strict=True), the viewer shows them beside the list. The nodes do not report them (a Keyer
/// of a typo is black, as a host's own keyer would be).

#include <idmatte/layer.h>
#include <idmatte/matte_list.h>

#include <string>
#include <string_view>
#include <vector>

namespace idmatte {

/// What a list selects in one layer and what is doubtful about it.
struct CheckedList {
    std::vector<std::string> entries;  ///< the list's entries (one pattern each)
    Selection selection;               ///< what they select (Layer::select)
    std::vector<std::string> unmatched;  ///< entries that name nothing in the manifest
    /// One message per doubtful thing, without the layer's context (Layer::context() names it):
    /// "pattern 'x' matches no name (did you mean 'y'?)", "'x' is not in the manifest (did you
    /// mean 'y'?) (matched by its hash)", "the list is empty: the matte is black".
    std::vector<std::string> diagnostics;
};

/// Resolve `entries` against `layer` and say what is doubtful: a wildcard pattern that matches
/// no manifest name, a plain name the manifest lacks (still matched by its hash), an empty
/// list. The did-you-mean is the closest manifest name (suggest.h). Throws Error for a layer
/// that cannot be decoded or a malformed raw id, as Layer::select does.
CheckedList check_list(const Layer& layer, const std::vector<std::string>& entries);

/// List text parsed (parse_list) and each raw id checked (parse_raw_id_entry) before any work:
/// the entries, or an Error naming `where` (an option, a file) and the bad entry.
std::vector<std::string> parse_checked_list(std::string_view text, std::string_view where);

/// The entries of `entries` checked as parse_checked_list checks them; throws Error naming
/// `where`.
void check_raw_ids(const std::vector<std::string>& entries, std::string_view where);

}  // namespace idmatte
