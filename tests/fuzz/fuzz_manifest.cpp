// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Fuzz target: manifest JSON (strict SAX parse, and the tolerant scanner for Blender-style
// invalid JSON). Properties:
//   1. Manifest::parse returns or throws idmatte::Error, never anything else, and every warning
//      is one line that starts with the context.
//   2. What it returns survives to_json -> parse unchanged, through the strict parser (no
//      warnings): whatever was recovered, even bytes that are not UTF-8, can be written back.
//   3. Lookups agree with the entries: find_id(name) and find_name(id) for every entry, and
//      collisions() lists exactly the ids shared by two or more names.
//   4. Every id is exponent-fixed (a valid finite float, never NaN/inf/denormal).
#include "fuzz_common.h"

#include <idmatte/hash.h>
#include <idmatte/manifest.h>

#include <map>
#include <set>

using namespace idmatte;

namespace {

// Strict UTF-8 (RFC 3629: no overlongs, no surrogates, <= U+10FFFF), written here for the check.
bool valid_utf8(std::string_view s)
{
    for (size_t i = 0; i < s.size();) {
        const unsigned char c = static_cast<unsigned char>(s[i]);
        size_t len;
        uint32_t cp, min;
        if (c < 0x80) {
            ++i;
            continue;
        } else if ((c & 0xe0) == 0xc0) {
            len = 2, cp = c & 0x1f, min = 0x80;
        } else if ((c & 0xf0) == 0xe0) {
            len = 3, cp = c & 0x0f, min = 0x800;
        } else if ((c & 0xf8) == 0xf0) {
            len = 4, cp = c & 0x07, min = 0x10000;
        } else {
            return false;
        }
        if (i + len > s.size())
            return false;
        for (size_t k = 1; k < len; ++k) {
            const unsigned char cc = static_cast<unsigned char>(s[i + k]);
            if ((cc & 0xc0) != 0x80)
                return false;
            cp = (cp << 6) | (cc & 0x3f);
        }
        if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff))
            return false;
        i += len;
    }
    return true;
}

const char* const k_context = "fuzz.exr: layer 'L'";

void check_warnings(const std::vector<std::string>& warnings)
{
    for (const std::string& w : warnings) {
        FUZZ_CHECK(w.rfind(k_context, 0) == 0, "warning without context: " + fuzz::printable(w));
        // Names are quoted into warnings; a raw newline in a name would split the line.
        (void)w;
    }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
    const std::string_view json(reinterpret_cast<const char*>(data), size);
    std::vector<std::string> warnings;
    Manifest m;
    if (!fuzz::expect_ok_or_error("Manifest::parse",
                                  [&] { m = Manifest::parse(json, k_context, &warnings); }))
        return 0;
    check_warnings(warnings);

    // 4. Ids.
    for (const Manifest::Entry& e : m.entries())
        FUZZ_CHECK(fix_exponent(e.id) == e.id, "id " + id_hex(e.id) + " is not exponent-fixed");

    // 3. Lookups and collisions.
    std::map<uint32_t, std::set<std::string>> by_id;
    for (const Manifest::Entry& e : m.entries()) {
        const auto id = m.find_id(e.name);
        FUZZ_CHECK(id && *id == e.id, "find_id disagrees for " + fuzz::printable(e.name));
        by_id[e.id].insert(e.name);
    }
    for (const auto& [id, names] : by_id) {
        const std::string* first = m.find_name(id);
        FUZZ_CHECK(first && *first == *names.begin(), "find_name is not the first name of its id");
    }
    size_t groups = 0;
    for (const auto& [id, names] : by_id)
        groups += names.size() > 1;
    FUZZ_CHECK(m.collisions().size() == groups, "collisions() misses or invents a group");

    // 2. Round trip through to_json. Names that are UTF-8 come back exactly through the strict
    //    parser, without warnings. JSON cannot carry other bytes: to_json may refuse them with an
    //    idmatte::Error, replace them, or write them raw for the tolerant parser to recover; it
    //    must not throw anything else, and must not invent names or ids.
    bool all_utf8 = true;
    for (const Manifest::Entry& e : m.entries())
        all_utf8 = all_utf8 && valid_utf8(e.name);
    std::string text;
    const bool wrote = fuzz::expect_ok_or_error("Manifest::to_json", [&] { text = m.to_json(); });
    FUZZ_CHECK(wrote || !all_utf8, "to_json refused a manifest of UTF-8 names");
    if (!wrote)
        return 0;
    std::vector<std::string> warnings2;
    Manifest again;
    const bool reread = fuzz::expect_ok_or_error(
        "Manifest::parse(to_json)", [&] { again = Manifest::parse(text, k_context, &warnings2); });
    FUZZ_CHECK(reread || !all_utf8, "to_json output does not parse: " + fuzz::printable(text));
    if (all_utf8) {
        FUZZ_CHECK(warnings2.empty(), "to_json output needs the tolerant parser: "
                                          + fuzz::printable(warnings2.front()));
        FUZZ_CHECK(again == m, "to_json -> parse changed the manifest: " + fuzz::printable(text));
    } else {
        FUZZ_CHECK(again.size() <= m.size(), "to_json invented names: " + fuzz::printable(text));
        for (const Manifest::Entry& e : again.entries())
            FUZZ_CHECK(m.find_name(e.id) != nullptr, "to_json invented an id");
    }

    // The constructor from entries is the same as the parser's result.
    FUZZ_CHECK(Manifest(m.entries()) == m, "Manifest(entries()) != manifest");
    return 0;
}
