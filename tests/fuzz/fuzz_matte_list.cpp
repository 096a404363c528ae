// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: the matte-list grammar (FORMAT.md "Mattes", level 1 and level 2).
// Properties checked on every input:
//   1. parse_list(text) returns entries or throws idmatte::Error (nothing else);
//      when it returns, format_list(entries) parses back to the same entries, and formatting
//      is idempotent (format(parse(format(e))) == format(e)).
//   2. Read as '\0'-separated entries, any vector of entries survives
//      parse_list(format_list(v)) == v (the printer must quote/escape whatever it is given).
//   3. For any name: escape_name(name) has no wildcards, unescapes to the name, matches the
//      name, and resolves (without a manifest) to the name's hash; with a manifest listing the
//      name, to the manifest's id.
//   4. Raw id entries: a finite id survives parse_raw_id_entry(raw_id_entry(id)).
#include "fuzz_common.h"

#include <idmatte/hash.h>
#include <idmatte/manifest.h>
#include <idmatte/matte_list.h>

#include <cmath>
#include <cstring>

using namespace idmatte;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string_view text(reinterpret_cast<const char*>(data), size);

    // 1. text -> entries -> text -> entries.
    std::vector<std::string> entries;
    if (fuzz::expect_ok_or_error("parse_list", [&] { entries = parse_list(text); })) {
        const std::string printed = format_list(entries);
        std::vector<std::string> again;
        const bool ok = fuzz::expect_ok_or_error("parse_list(format_list)",
                                                 [&] { again = parse_list(printed); });
        FUZZ_CHECK(ok, "format_list output does not parse: " + fuzz::printable(printed));
        FUZZ_CHECK(again == entries, "round trip changed the entries of "
                                         + fuzz::printable(text) + " -> "
                                         + fuzz::printable(printed));
        FUZZ_CHECK(format_list(again) == printed, "format_list is not idempotent");
    }

    // 2. Arbitrary entries -> text -> entries.
    const std::vector<std::string> given = fuzz::split_nul(text);
    {
        const std::string printed = format_list(given);
        std::vector<std::string> back;
        const bool ok = fuzz::expect_ok_or_error("parse_list(format_list(v))",
                                                 [&] { back = parse_list(printed); });
        FUZZ_CHECK(ok, "format_list output does not parse: " + fuzz::printable(printed));
        FUZZ_CHECK(back == given, "entries do not survive format_list -> parse_list: "
                                      + fuzz::printable(printed));
    }

    // 3. Names <-> entries (level 2).
    for (const std::string& name : given) {
        const std::string entry = escape_name(name);
        FUZZ_CHECK(!has_wildcards(entry), "escape_name leaves a wildcard: " + fuzz::printable(entry));
        FUZZ_CHECK(unescape_entry(entry) == name, "unescape_entry(escape_name(n)) != n for "
                                                      + fuzz::printable(name));
        FUZZ_CHECK(match_entry(entry, name), "escaped name does not match itself: "
                                                 + fuzz::printable(name));
        uint32_t raw = 0;
        if (parse_raw_id_entry(entry, raw))
            continue;  // "<1.5>" is a raw id entry by definition, not a name
        const Selection by_hash = Selection::resolve({ entry }, Manifest());
        FUZZ_CHECK(by_hash.size() == 1 && by_hash.contains(hash_name(name)),
                   "a plain name does not resolve to its hash: " + fuzz::printable(name));
        const Manifest m({ { name, 0x3f800000u } });
        const Selection by_manifest = Selection::resolve({ entry }, m);
        FUZZ_CHECK(by_manifest.size() == 1 && by_manifest.contains(0x3f800000u),
                   "a listed name does not resolve to its manifest id: " + fuzz::printable(name));
        FUZZ_CHECK(entry_for_id(0x3f800000u, m) == entry, "entry_for_id is not escape_name");
    }

    // 4. Raw ids from the first 4 bytes.
    if (size >= 4) {
        uint32_t id;
        std::memcpy(&id, data, 4);
        const std::string entry = raw_id_entry(id);
        uint32_t back = 0;
        bool parsed = false;
        const bool ok = fuzz::expect_ok_or_error("parse_raw_id_entry",
                                                 [&] { parsed = parse_raw_id_entry(entry, back); });
        if (!std::isfinite(id_to_float(id))) {
            // NaN and infinite ids print as <nan> / <inf>: refused as raw ids, with a message.
            FUZZ_CHECK(!ok, "a non-finite raw id entry was accepted: " + entry);
        } else {
            FUZZ_CHECK(ok && parsed && back == id, "raw id entry does not round trip: " + entry);
            FUZZ_CHECK(format_list(parse_list(format_list({ entry }))) == format_list({ entry }),
                       "raw id entry does not survive the list grammar");
        }
    }
    return 0;
}
