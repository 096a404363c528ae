// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Matte lists: FORMAT.md's examples, the CSV level (quotes, escapes, commas, spaces, errors),
// the pattern level (escape_name, wildcards on UTF-8 names), raw ids, and Selection::resolve.
#include <idmatte/matte_list.h>

#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/suggest.h>

#include "test_util.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <random>

using namespace idmatte;
using Strings = std::vector<std::string>;

// ---------------------------------------------------------------------------------------------
// List text <-> entries

TEST(MatteList, FormatExampleTextToEntries)
{
    EXPECT_EQ(parse_list(R"(str, "str with space", "with comma, and \"quotes\"", <123.45>)"),
              (Strings { "str", "str with space", "with comma, and \"quotes\"", "<123.45>" }));
}

TEST(MatteList, FormatExampleStarPattern)
{
    const Strings entries = parse_list(R"(*ster\\*sk)");
    ASSERT_EQ(entries, (Strings { R"(*ster\*sk)" }));
    const std::string& p = entries[0];
    EXPECT_TRUE(has_wildcards(p));
    // Any prefix, then `ster*sk` literally.
    EXPECT_TRUE(match_entry(p, "ster*sk"));
    EXPECT_TRUE(match_entry(p, "monster*sk"));
    EXPECT_TRUE(match_entry(p, "a ster*sk"));
    EXPECT_FALSE(match_entry(p, "monsterXsk"));
    EXPECT_FALSE(match_entry(p, "monster*skx"));
    EXPECT_FALSE(match_entry(p, "ster\\*sk"));
}

TEST(MatteList, FormatExampleNameToEntryToText)
{
    const std::string name = R"(\brack*[et])";
    const std::string entry = escape_name(name);
    EXPECT_EQ(entry, R"(\\brack\*\[et\])");
    const std::string text = format_list({ entry });
    EXPECT_EQ(text, R"("\\\\brack\\*\\[et\\]")");
    EXPECT_EQ(parse_list(text), Strings { entry });
    EXPECT_FALSE(has_wildcards(entry));
    EXPECT_EQ(unescape_entry(entry), name);
    EXPECT_TRUE(match_entry(entry, name));
    EXPECT_FALSE(match_entry(entry, "\\brackX[et]"));
}

TEST(MatteList, InterfaceExamples)
{
    EXPECT_EQ(parse_list(R"(a, "b c")"), (Strings { "a", "b c" }));
    EXPECT_EQ(format_list({ "a", "b c" }), R"(a, "b c")");
    EXPECT_EQ(escape_name("a*b"), R"(a\*b)");
    EXPECT_EQ(parse_list(R"(bunny*, "comma, inside", <0.25>)"),
              (Strings { "bunny*", "comma, inside", "<0.25>" }));
}

TEST(MatteList, CommasAndSpaces)
{
    EXPECT_EQ(parse_list("a,b"), (Strings { "a", "b" }));
    EXPECT_EQ(parse_list("a, b"), (Strings { "a", "b" }));
    EXPECT_EQ(parse_list("a,     b"), (Strings { "a", "b" }));
    EXPECT_EQ(parse_list("   a"), (Strings { "a" }));
    EXPECT_EQ(parse_list("single"), (Strings { "single" }));
    EXPECT_EQ(parse_list(""), Strings {});
    // Spaces inside a bare entry are kept; after a comma they are skipped.
    EXPECT_EQ(parse_list("a b, c d"), (Strings { "a b", "c d" }));
    // Quotes keep commas and leading/trailing spaces.
    EXPECT_EQ(parse_list(R"("a,b", "  x  ")"), (Strings { "a,b", "  x  " }));
    EXPECT_EQ(parse_list(R"(" lead", "trail ")"), (Strings { " lead", "trail " }));
    // An empty quoted entry is an entry.
    EXPECT_EQ(parse_list(R"("")"), (Strings { "" }));
    EXPECT_EQ(parse_list(R"(a, "", b)"), (Strings { "a", "", "b" }));
}

TEST(MatteList, BackslashEscapes)
{
    // Bare and quoted: a backslash makes the next character literal.
    EXPECT_EQ(parse_list(R"(a\,b)"), (Strings { "a,b" }));
    EXPECT_EQ(parse_list(R"(\"q\")"), (Strings { "\"q\"" }));
    EXPECT_EQ(parse_list(R"("a\\b")"), (Strings { "a\\b" }));
    EXPECT_EQ(parse_list(R"("a\"b")"), (Strings { "a\"b" }));
    EXPECT_EQ(parse_list(R"(a\\b)"), (Strings { "a\\b" }));
    EXPECT_EQ(parse_list(R"(x\ y)"), (Strings { "x y" }));
    EXPECT_EQ(parse_list(R"("\,")"), (Strings { "," }));
    EXPECT_EQ(parse_list(R"(a\\\\b)"), (Strings { "a\\\\b" }));
    // Multi-byte characters pass through untouched.
    EXPECT_EQ(parse_list("равнина, \"mädchen x\""), (Strings { "равнина", "mädchen x" }));
}

TEST(MatteList, UnclosedQuoteError)
{
    EXPECT_ERROR_WITH(parse_list(R"(a, "unclosed)"), "matte list", "unclosed quote",
                      "\"unclosed");
    EXPECT_ERROR_WITH(parse_list(R"(")"), "unclosed quote");
    EXPECT_ERROR_WITH(parse_list(R"("ends with escaped quote\")"), "unclosed quote");
}

TEST(MatteList, DanglingBackslashError)
{
    EXPECT_ERROR_WITH(parse_list(R"(a, b\)"), "matte list", "dangling backslash");
    EXPECT_ERROR_WITH(parse_list(R"(\)"), "dangling backslash");
    EXPECT_ERROR_WITH(parse_list(R"("abc\)"), "dangling backslash");
}

TEST(MatteList, FormatQuotesOnlyWhenNeeded)
{
    EXPECT_EQ(format_list({}), "");
    EXPECT_EQ(format_list({ "plain" }), "plain");
    EXPECT_EQ(format_list({ "a*b", "<0>", "x[1]" }), "a*b, <0>, x[1]");
    EXPECT_EQ(format_list({ "with space" }), "\"with space\"");
    EXPECT_EQ(format_list({ "with,comma" }), "\"with,comma\"");
    EXPECT_EQ(format_list({ "q\"uote" }), R"("q\"uote")");
    EXPECT_EQ(format_list({ "back\\slash" }), R"("back\\slash")");
    EXPECT_EQ(format_list({ "with comma, and \"quotes\"" }), R"("with comma, and \"quotes\"")");
    EXPECT_EQ(format_list({ "a", "b", "c" }), "a, b, c");
}

TEST(MatteList, RandomRoundTrip)
{
    std::mt19937 rng(4242u);
    const Strings alphabet = { "a", "b", "Z", "0", " ", " ", ",", "\"", "\\", "*", "?", "[", "]",
                               "!", "-", "<", ">", ".", ":", "/", "\t", "ä", "я", "😀", "'" };
    for (int trial = 0; trial < 3000; ++trial) {
        Strings entries(rng() % 6);
        for (std::string& e : entries) {
            const int len = int(rng() % 10);
            for (int k = 0; k < len; ++k)
                e += alphabet[rng() % alphabet.size()];
        }
        const std::string text = format_list(entries);
        Strings back;
        ASSERT_NO_THROW(back = parse_list(text)) << text;
        ASSERT_EQ(back, entries) << "text: " << text;
        ASSERT_EQ(format_list(back), text);
    }
}

TEST(MatteList, RandomNamesRoundTripThroughBothLevels)
{
    std::mt19937 rng(777u);
    const Strings alphabet = { "a", "B", " ", ",", "\"", "\\", "*", "?", "[", "]", "!", "-",
                               "<", ">", "ä", "я", "😀" };
    for (int trial = 0; trial < 3000; ++trial) {
        std::string name;
        const int len = 1 + int(rng() % 12);
        for (int k = 0; k < len; ++k)
            name += alphabet[rng() % alphabet.size()];
        const std::string entry = escape_name(name);
        ASSERT_FALSE(has_wildcards(entry)) << entry;
        ASSERT_EQ(unescape_entry(entry), name);
        ASSERT_TRUE(match_entry(entry, name)) << entry;
        const Strings back = parse_list(format_list({ entry }));
        ASSERT_EQ(back, Strings { entry });
        // Resolving the entry selects exactly the name's hash (no manifest needed).
        uint32_t raw;
        if (!parse_raw_id_entry(entry, raw))
            ASSERT_EQ(Selection::resolve({ entry }, Manifest()).ids(),
                      std::vector<uint32_t> { hash_name(name) })
                << entry;
    }
}

// ---------------------------------------------------------------------------------------------
// Entry <-> name

TEST(MatteList, EscapeName)
{
    EXPECT_EQ(escape_name("plain"), "plain");
    EXPECT_EQ(escape_name(""), "");
    EXPECT_EQ(escape_name(R"(\*?[])"), R"(\\\*\?\[\])");
    EXPECT_EQ(escape_name("has_*_asterisk"), R"(has_\*_asterisk)");
    EXPECT_EQ(escape_name("rect_[_top"), R"(rect_\[_top)");
    EXPECT_EQ(escape_name("a, \"b\" c!-<>"), "a, \"b\" c!-<>");  // only \ * ? [ ] are escaped
    EXPECT_EQ(escape_name("равнина"), "равнина");
}

TEST(MatteList, UnescapeEntry)
{
    EXPECT_EQ(unescape_entry(R"(a\*b)"), "a*b");
    EXPECT_EQ(unescape_entry(R"(\\)"), "\\");
    EXPECT_EQ(unescape_entry(R"(\[x\])"), "[x]");
    EXPECT_EQ(unescape_entry(R"(\a)"), "a");
    EXPECT_EQ(unescape_entry("plain"), "plain");
}

TEST(MatteList, HasWildcards)
{
    EXPECT_TRUE(has_wildcards("*"));
    EXPECT_TRUE(has_wildcards("a?"));
    EXPECT_TRUE(has_wildcards("[ab]"));
    EXPECT_TRUE(has_wildcards("x[!a]y"));
    EXPECT_FALSE(has_wildcards("plain"));
    EXPECT_FALSE(has_wildcards(R"(a\*b)"));
    EXPECT_FALSE(has_wildcards(R"(a\?)"));
    EXPECT_FALSE(has_wildcards(R"(\[ab\])"));
    EXPECT_FALSE(has_wildcards(R"(\[ab])"));  // the ']' closes nothing
    EXPECT_FALSE(has_wildcards("rect_[_top"));  // unclosed '[' is literal
    EXPECT_FALSE(has_wildcards("a]b"));
    EXPECT_FALSE(has_wildcards(R"(\\\*)"));
    EXPECT_TRUE(has_wildcards(R"(\\*)"));  // escaped backslash, then a live star
}

TEST(MatteList, StarAndQuestion)
{
    EXPECT_TRUE(match_entry("*", ""));
    EXPECT_TRUE(match_entry("*", "anything at all"));
    EXPECT_TRUE(match_entry("bunny*", "bunny"));
    EXPECT_TRUE(match_entry("bunny*", "bunny1:body"));
    EXPECT_FALSE(match_entry("bunny*", "Bunny1"));  // case-sensitive
    EXPECT_TRUE(match_entry("*:body", "bunny1:body"));
    EXPECT_TRUE(match_entry("*a*b*c*", "xxaxxbxxcxx"));
    EXPECT_FALSE(match_entry("*a*b*c*", "xxaxxcxxbxx"));
    EXPECT_TRUE(match_entry("a**b", "ab"));
    EXPECT_TRUE(match_entry("?", "x"));
    EXPECT_FALSE(match_entry("?", ""));
    EXPECT_FALSE(match_entry("?", "xy"));
    EXPECT_TRUE(match_entry("sphere_?_2", "sphere_?_2"));
    EXPECT_TRUE(match_entry("sphere_?_2", "sphere_x_2"));
    EXPECT_FALSE(match_entry("sphere_?_2", "sphere__2"));
    EXPECT_FALSE(match_entry("abc", "abcd"));
    EXPECT_FALSE(match_entry("abcd", "abc"));
    EXPECT_TRUE(match_entry("", ""));
    EXPECT_FALSE(match_entry("", "a"));
    // A long hostile pattern finishes (iterative matching).
    const std::string s(5000, 'a');
    EXPECT_FALSE(match_entry("*a*a*a*a*a*a*a*a*b", s));
    EXPECT_TRUE(match_entry("*a*a*a*a*a*a*a*a*", s));
}

TEST(MatteList, QuestionCountsUtf8Characters)
{
    EXPECT_TRUE(match_entry("?", "ä"));        // 2 bytes, 1 character
    EXPECT_TRUE(match_entry("?", "я"));
    EXPECT_TRUE(match_entry("?", "€"));        // 3 bytes
    EXPECT_TRUE(match_entry("?", "😀"));       // 4 bytes
    EXPECT_FALSE(match_entry("??", "ä"));
    EXPECT_TRUE(match_entry("m?dchen", "mädchen"));
    EXPECT_FALSE(match_entry("m??dchen", "mädchen"));
    EXPECT_TRUE(match_entry("???????", "равнина"));  // 7 characters, 14 bytes
    EXPECT_FALSE(match_entry("??????", "равнина"));
    EXPECT_FALSE(match_entry("????????", "равнина"));
    EXPECT_TRUE(match_entry("р*а", "равнина"));
    EXPECT_TRUE(match_entry("*?на", "равнина"));
    EXPECT_TRUE(match_entry("*😀?", "x😀ä"));
    EXPECT_FALSE(match_entry("*😀??", "x😀ä"));
}

TEST(MatteList, CharacterClasses)
{
    EXPECT_TRUE(match_entry("[abc]", "b"));
    EXPECT_FALSE(match_entry("[abc]", "d"));
    EXPECT_FALSE(match_entry("[abc]", "ab"));
    EXPECT_TRUE(match_entry("x[0-9]", "x7"));
    EXPECT_FALSE(match_entry("x[0-9]", "xa"));
    EXPECT_TRUE(match_entry("[a-cx-z]", "y"));
    EXPECT_FALSE(match_entry("[a-cx-z]", "m"));
    EXPECT_TRUE(match_entry("[!a-c]", "d"));
    EXPECT_FALSE(match_entry("[!a-c]", "b"));
    EXPECT_FALSE(match_entry("[!a-c]", ""));
    EXPECT_TRUE(match_entry("[]]", "]"));     // a leading ']' is a member
    EXPECT_TRUE(match_entry("[!]]", "a"));
    EXPECT_FALSE(match_entry("[!]]", "]"));
    EXPECT_TRUE(match_entry("[a-]", "-"));    // a trailing '-' is literal
    EXPECT_TRUE(match_entry("[a-]", "a"));
    EXPECT_FALSE(match_entry("[a-]", "b"));
    EXPECT_TRUE(match_entry(R"([\]])", "]"));  // escaped ']' inside a class
    EXPECT_TRUE(match_entry("[*?]", "*"));    // wildcards are literal inside a class
    EXPECT_FALSE(match_entry("[*?]", "x"));
    // UTF-8 members and ranges are characters.
    EXPECT_TRUE(match_entry("[äö]", "ö"));
    EXPECT_FALSE(match_entry("[äö]", "o"));
    EXPECT_TRUE(match_entry("[а-я]авнина", "равнина"));
    EXPECT_FALSE(match_entry("[!а-я]авнина", "равнина"));
    EXPECT_TRUE(match_entry("*[_][[]_top", "rect_[_top"));
    EXPECT_TRUE(match_entry("Rect_[[]]_right", "Rect_[]_right"));
}

TEST(MatteList, EscapedWildcardsAreLiteral)
{
    EXPECT_TRUE(match_entry(R"(a\*)", "a*"));
    EXPECT_FALSE(match_entry(R"(a\*)", "ab"));
    EXPECT_TRUE(match_entry(R"(a\?)", "a?"));
    EXPECT_FALSE(match_entry(R"(a\?)", "ab"));
    EXPECT_TRUE(match_entry(R"(\[ab\])", "[ab]"));
    EXPECT_FALSE(match_entry(R"(\[ab\])", "a"));
    EXPECT_TRUE(match_entry(R"(a\\b)", "a\\b"));
    EXPECT_TRUE(match_entry(R"(*\*)", "x*"));
    EXPECT_FALSE(match_entry(R"(*\*)", "x"));
}

TEST(MatteList, UnclosedBracketIsLiteral)
{
    EXPECT_TRUE(match_entry("rect_[_top", "rect_[_top"));
    EXPECT_FALSE(match_entry("rect_[_top", "rect__top"));
    EXPECT_TRUE(match_entry("[ab", "[ab"));
    EXPECT_TRUE(match_entry("*[", "x["));
    EXPECT_TRUE(match_entry("x[!", "x[!"));
}

// ---------------------------------------------------------------------------------------------
// Raw ids

TEST(MatteList, RawIdEntries)
{
    uint32_t id = 1;
    EXPECT_EQ(raw_id_entry(0u), "<0>");
    ASSERT_TRUE(parse_raw_id_entry("<0>", id));
    EXPECT_EQ(id, 0u);
    ASSERT_TRUE(parse_raw_id_entry("<123.45>", id));
    EXPECT_EQ(id, float_to_id(123.45f));
    ASSERT_TRUE(parse_raw_id_entry("<0.25>", id));
    EXPECT_EQ(id, 0x3e800000u);
    EXPECT_EQ(raw_id_entry(0x3e800000u), "<0.25>");
    EXPECT_EQ(raw_id_entry(0x3f800000u), "<1>");
    EXPECT_EQ(raw_id_entry(0xbf800000u), "<-1>");
    EXPECT_EQ(raw_id_entry(float_to_id(123.45f)), "<123.449996948>");  // 123.4499969482421875
    // FORMAT.md's example round-trips as text.
    // FORMAT.md's example is the float nearest that number; printed back it re-parses to it.
    ASSERT_TRUE(parse_raw_id_entry("<6.0705627102e-17>", id));
    EXPECT_EQ(id, float_to_id(6.0705627102e-17f));
    uint32_t again = 0;
    ASSERT_TRUE(parse_raw_id_entry(raw_id_entry(id), again));
    EXPECT_EQ(again, id);
    for (const char* name : { "1.0>", "0", "", "\\<0.25>" }) {
        id = 77;
        EXPECT_FALSE(parse_raw_id_entry(name, id)) << name;  // names, not raw ids
    }
    // A '<' starts a raw id: anything else after it is an error naming the entry, never a
    // name hashed into an empty matte.
    for (const char* bad : { "<>", "<abc>", "<zzz>", "<1.0", "<", "<1.0x>", "<inf>", "<nan>",
                             "<1e50>", "< 1>" }) {
        id = 77;
        try {
            (void)parse_raw_id_entry(bad, id);
            ADD_FAILURE() << bad << " was accepted";
        } catch (const Error& e) {
            EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos)
                << e.what();
        }
        EXPECT_EQ(id, 77u);
        EXPECT_THROW(Selection::resolve({ "a", bad }, Manifest()), Error) << bad;
    }
    // A name that starts with '<' is escaped, and selects its hash.
    EXPECT_EQ(escape_name("<weird>"), "\\<weird>");
    EXPECT_EQ(Selection::resolve({ escape_name("<weird>") }, Manifest()).ids(),
              std::vector<uint32_t> { hash_name("<weird>") });
    EXPECT_FALSE(has_wildcards("<0.25>"));
}

TEST(MatteList, HexRawIdsAreTheirBits)
{
    uint32_t id = 1;
    ASSERT_TRUE(parse_raw_id_entry("<0x5def0d04>", id));
    EXPECT_EQ(id, 0x5def0d04u);
    ASSERT_TRUE(parse_raw_id_entry("<0X3F800000>", id));
    EXPECT_EQ(id, 0x3f800000u);
    // Any bits, even those of no finite float (a NaN, a denormal): the hex form names them.
    ASSERT_TRUE(parse_raw_id_entry("<0x7fc00001>", id));
    EXPECT_EQ(id, 0x7fc00001u);
    ASSERT_TRUE(parse_raw_id_entry("<0x00000000>", id));
    EXPECT_EQ(id, 0u);
    // Each id --info prints (id_hex) reads back as the same id.
    for (uint32_t bits : { 0x13851a76u, 0xd9682f08u, 0x008586a5u, 0xffffffffu }) {
        ASSERT_TRUE(parse_raw_id_entry("<0x" + id_hex(bits) + ">", id));
        EXPECT_EQ(id, bits);
    }
    EXPECT_EQ(Selection::resolve({ "<0x13851a76>" }, Manifest()).ids(),
              std::vector<uint32_t> { hash_name("bunny") });
    // Not 8 hex digits after 0x, a sign, or hex without 0x: errors, never a hex float.
    for (const char* bad : { "<0x5def>", "<0x5def0d04a>", "<0x5def0d0g>", "<-0x3f800000>",
                             "<0x1p3>", "<0x>", "<x5def0d04>" }) {
        id = 77;
        EXPECT_THROW(parse_raw_id_entry(bad, id), Error) << bad;
        EXPECT_EQ(id, 77u);
    }
    try {
        (void)parse_raw_id_entry("<5def0d04>", id);
        ADD_FAILURE() << "<5def0d04> was accepted";
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find("<0x5def0d04>"), std::string::npos) << e.what();
    }
}

TEST(MatteList, RawIdRoundTripManyIds)
{
    std::mt19937 rng(99u);
    for (int i = 0; i < 100000; ++i) {
        const uint32_t id = fix_exponent(uint32_t(rng()));
        uint32_t back = 0;
        const std::string e = raw_id_entry(id);
        ASSERT_EQ(e.front(), '<');
        ASSERT_EQ(e.back(), '>');
        ASSERT_TRUE(parse_raw_id_entry(e, back)) << e;
        ASSERT_EQ(back, id) << e;
        // And through the list text.
        if (i % 97 == 0)
            ASSERT_EQ(parse_list(format_list({ e })), Strings { e });
    }
    for (const auto& name : { "bunny", "hello", "", "flowerA.flowerA_petal11.:778" }) {
        uint32_t back = 0;
        ASSERT_TRUE(parse_raw_id_entry(raw_id_entry(hash_name(name)), back));
        EXPECT_EQ(back, hash_name(name));
    }
}

// ---------------------------------------------------------------------------------------------
// Selection

TEST(Selection, FromIdsSortedUnique)
{
    const Selection s(std::vector<uint32_t> { 5, 1, 5, 3, 1 });
    EXPECT_EQ(s.ids(), (std::vector<uint32_t> { 1, 3, 5 }));
    EXPECT_TRUE(s.contains(3));
    EXPECT_FALSE(s.contains(2));
    EXPECT_EQ(s.size(), 3u);
    EXPECT_TRUE(Selection().empty());
}

TEST(Selection, ResolveManifestWinsMissingHashed)
{
    // "odd" is listed with an id that is not its hash: the manifest wins.
    const Manifest m(std::vector<Manifest::Entry> { { "odd", 0x11111111u },
                                                    { "bunny1:body", hash_name("bunny1:body") },
                                                    { "bunny2:body", hash_name("bunny2:body") },
                                                    { "has_*_asterisk", 0x22222222u },
                                                    { "ground", hash_name("ground") } });
    Strings unmatched;
    const Selection s = Selection::resolve({ "odd" }, m, HashKind::Murmur3, &unmatched);
    EXPECT_EQ(s.ids(), std::vector<uint32_t> { 0x11111111u });
    EXPECT_TRUE(unmatched.empty());

    // A name the manifest lacks is hashed (with the layer's hash).
    EXPECT_EQ(Selection::resolve({ "notlisted" }, m, HashKind::Murmur3, &unmatched).ids(),
              std::vector<uint32_t> { hash_name("notlisted") });
    EXPECT_EQ(unmatched, Strings { "notlisted" });  // hashed, but reported: likely a typo
    unmatched.clear();
    (void)Selection::resolve({ "notlisted" }, Manifest(), HashKind::Murmur3, &unmatched);
    EXPECT_TRUE(unmatched.empty());  // no manifest: nothing to check against
    EXPECT_EQ(Selection::resolve({ "notlisted" }, m, HashKind::DJB2).ids(),
              std::vector<uint32_t> { hash_name("notlisted", HashKind::DJB2) });
    EXPECT_EQ(Selection::resolve({ "notlisted" }, Manifest()).ids(),
              std::vector<uint32_t> { hash_name("notlisted") });

    // Wildcards match manifest names only.
    unmatched.clear();
    const Selection w
        = Selection::resolve({ "bunny*", "zz*", "<0>", R"(has_\*_asterisk)" }, m,
                             HashKind::Murmur3, &unmatched);
    std::vector<uint32_t> expected { hash_name("bunny1:body"), hash_name("bunny2:body"), 0u,
                                     0x22222222u };
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(w.ids(), expected);
    EXPECT_EQ(unmatched, Strings { "zz*" });

    // An unescaped `has_*_asterisk` is a pattern: it matches the literal name too.
    EXPECT_EQ(Selection::resolve({ "has_*_asterisk" }, m).ids(),
              std::vector<uint32_t> { 0x22222222u });
    // Everything.
    EXPECT_EQ(Selection::resolve({ "*" }, m).size(), 5u);
    // Nothing and no crash without unmatched.
    EXPECT_TRUE(Selection::resolve({ "q?q" }, m).empty());
    EXPECT_TRUE(Selection::resolve({}, m).empty());
}

TEST(Selection, EntryForId)
{
    const Manifest m(std::vector<Manifest::Entry> { { "a*b", 0x3f800000u }, { "z", 0x40000000u } });
    EXPECT_EQ(entry_for_id(0x3f800000u, m), R"(a\*b)");
    EXPECT_EQ(entry_for_id(0x40000000u, m), "z");
    EXPECT_EQ(entry_for_id(0x40400000u, m), "<3>");
    EXPECT_EQ(Selection::resolve({ entry_for_id(0x3f800000u, m) }, m).ids(),
              std::vector<uint32_t> { 0x3f800000u });
    EXPECT_EQ(Selection::resolve({ entry_for_id(0x40400000u, m) }, m).ids(),
              std::vector<uint32_t> { 0x40400000u });
}

// ---------------------------------------------------------------------------------------------
// Suggestions

TEST(Suggest, ClosestNameForTypos)
{
    const Strings options = { "--layer", "--matte", "--matte-file", "--info" };
    EXPECT_EQ(closest_name("--lyer", options), "--layer");        // deletion
    EXPECT_EQ(closest_name("--mtate", options), "--matte");       // swap
    EXPECT_EQ(closest_name("--LAYER", options), "--layer");       // case
    EXPECT_EQ(closest_name("--layer", options), "");              // not a typo
    EXPECT_EQ(closest_name("--frobnicate", options), "");         // nothing close
    EXPECT_EQ(closest_name("x", Strings {}), "");
    EXPECT_EQ(did_you_mean("grund", { "ground", "body" }), " (did you mean 'ground'?)");
    EXPECT_EQ(did_you_mean("zzzzzz", { "ground", "body" }), "");
    // Many candidates, most far away: still the close one.
    Strings many;
    for (int i = 0; i < 5000; ++i)
        many.push_back("object_" + std::to_string(i * 7919));
    many.push_back("sphere");
    EXPECT_EQ(closest_name("sphere_typo", many), "");  // 5 edits on 11: too far to guess
    EXPECT_EQ(closest_name("spehre", many), "sphere");
}

namespace {
// The textbook optimal string alignment distance, case-insensitive, with no cut-offs: the
// truth ClosestName's bounds and early exits must agree with.
size_t plain_osa(const std::string& a, const std::string& b)
{
    const auto f = [](char c) { return char(std::tolower(static_cast<unsigned char>(c))); };
    std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
    for (size_t i = 0; i <= a.size(); ++i)
        d[i][0] = i;
    for (size_t j = 0; j <= b.size(); ++j)
        d[0][j] = j;
    for (size_t i = 1; i <= a.size(); ++i)
        for (size_t j = 1; j <= b.size(); ++j) {
            d[i][j] = std::min({ d[i - 1][j] + 1, d[i][j - 1] + 1,
                                 d[i - 1][j - 1] + (f(a[i - 1]) == f(b[j - 1]) ? 0 : 1) });
            if (i > 1 && j > 1 && f(a[i - 1]) == f(b[j - 2]) && f(a[i - 2]) == f(b[j - 1]))
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
    return d[a.size()][b.size()];
}

// The closest of `names` within a third of the longer length, ties to the smallest name.
std::string plain_closest(const std::string& word, const Strings& names)
{
    std::string best;
    size_t best_d = 0;
    for (const std::string& n : names) {
        if (n == word)
            return {};
        const size_t d = plain_osa(word, n);
        if (d > std::max<size_t>(1, std::max(word.size(), n.size()) / 3))
            continue;
        if (best.empty() || d < best_d || (d == best_d && n < best))
            best = n, best_d = d;
    }
    return best;
}
}  // namespace

TEST(Suggest, ClosestNameOverStreamedNamesAgreesWithThePlainDistance)
{
    // City names (issue 22): thousands of names one or two edits apart, offered in a shuffled
    // order; the answer must be the plain distance's, ties to the smallest name.
    Strings names;
    for (int b = 0; b < 40; ++b)
        for (int p = 0; p < 50; ++p) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "/city/block_%04d/prop_%03d/geo", b, p);
            names.push_back(buf);
        }
    names.push_back("bunny1:body");
    names.push_back("Bunny1:Body");  // case-folded equal to the one above: distance 0
    std::mt19937 rng(22);
    std::shuffle(names.begin(), names.end(), rng);
    const Strings words = { "/city/block_0003/prop_017/gep", "/city/block_0003/prop_017/geo",
                            "/city/blok_0012/prop_040/geo", "/city/block_00*/prop_01?/gep",
                            "/city/block_9999/prop_999/xyz", "bunny1:bdoy", "BUNNY1:BODY",
                            "/city/block_0039/prop_049/ge", "x" };
    for (const std::string& w : words) {
        ClosestName c(w);
        for (const std::string& n : names)
            c.offer(n);
        EXPECT_EQ(c.best(), plain_closest(w, names)) << w;
    }
    ClosestName none("anything");
    EXPECT_EQ(none.best(), "");
}
