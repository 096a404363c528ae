// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Manifests: strict parsing, the tolerant fallback for Blender's invalid JSON, round trips,
// warnings, collisions, the exponent fix on stored values, and the bunny manifest's load time.
#include <idmatte/manifest.h>

#include <idmatte/error.h>
#include <idmatte/hash.h>

#include "test_util.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <sys/stat.h>

using namespace idmatte;
using idtest::any_contains;

namespace {
using Entries = std::vector<Manifest::Entry>;

Manifest parse_ok(const std::string& text, std::vector<std::string>* warnings = nullptr)
{
    return Manifest::parse(text, "test.exr: layer 'L'", warnings);
}

std::string read_file(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}
}  // namespace

TEST(Manifest, StrictParse)
{
    std::vector<std::string> warnings;
    const Manifest m = parse_ok(R"({"bunny":"13851a76", "cube" : "d9682f08",
        "\u0440\u0430\u0432\u043d\u0438\u043d\u0430":"9623511e", "a\"b\\c":"5ecc6fe8"})",
                                &warnings);
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    ASSERT_EQ(m.size(), 4u);
    EXPECT_EQ(m.find_id("bunny"), 0x13851a76u);
    EXPECT_EQ(m.find_id("cube"), 0xd9682f08u);
    EXPECT_EQ(m.find_id("равнина"), 0x9623511eu);
    EXPECT_EQ(m.find_id("a\"b\\c"), 0x5ecc6fe8u);
    EXPECT_FALSE(m.find_id("bunn").has_value());
    EXPECT_FALSE(m.find_id("bunny ").has_value());
    // entries() sorted by name (byte order).
    const auto& e = m.entries();
    for (size_t i = 1; i < e.size(); ++i)
        EXPECT_LT(e[i - 1].name, e[i].name);
    ASSERT_NE(m.find_name(0x13851a76u), nullptr);
    EXPECT_EQ(*m.find_name(0x13851a76u), "bunny");
    EXPECT_EQ(m.find_name(0x12345678u), nullptr);
    EXPECT_EQ(m.find_name(0u), nullptr);
}

TEST(Manifest, ConstructorSortsAndKeepsFirstOfDuplicates)
{
    const Manifest m(Entries { { "b", 2 }, { "a", 1 }, { "b", 3 }, { "c", 1 } });
    ASSERT_EQ(m.size(), 3u);
    EXPECT_EQ(m.entries()[0], (Manifest::Entry { "a", 1 }));
    EXPECT_EQ(m.entries()[1], (Manifest::Entry { "b", 2 }));
    EXPECT_EQ(m.entries()[2], (Manifest::Entry { "c", 1 }));
    // find_name: the first name in name order.
    ASSERT_NE(m.find_name(1), nullptr);
    EXPECT_EQ(*m.find_name(1), "a");
}

TEST(Manifest, RoundTrip)
{
    std::mt19937 rng(20240601u);
    const std::vector<std::string> pieces = { "a", "Z", "0", " ", "\"", "\\", "\t", "\n", "/",
                                              ",", ":", "*", "?", "[", "]", "{", "}", "<1>",
                                              "равнина", "mädchen", "😀", "\x01", "\x7f" };
    Entries entries;
    for (int i = 0; i < 2000; ++i) {
        std::string name;
        const int len = int(rng() % 12);
        for (int k = 0; k < len; ++k)
            name += pieces[rng() % pieces.size()];
        entries.push_back({ name, fix_exponent(uint32_t(rng())) });
    }
    const Manifest m(entries);
    std::vector<std::string> warnings;
    const std::string json = m.to_json();
    const Manifest back = parse_ok(json, &warnings);
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    EXPECT_EQ(back, m);
    EXPECT_EQ(back.size(), m.size());
    // The JSON is valid and holds name -> "%08x" (checked with nlohmann directly).
    const auto j = nlohmann::json::parse(json);
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j.size(), m.size());
    for (const auto& e : m.entries())
        ASSERT_EQ(j.at(e.name).get<std::string>(), id_hex(e.id)) << e.name;
    // Empty manifest round trip.
    EXPECT_EQ(Manifest().to_json(), "{}");
    EXPECT_EQ(parse_ok(Manifest().to_json()), Manifest());
}

TEST(Manifest, BlenderInvalidJsonRecovered)
{
    // Blender 3.x writes names verbatim: raw quotes and raw tabs inside the JSON strings.
    const std::string text = "{\"say \"hi\", bob\":\"0a1b2c3d\",\"tab\there\":\"13851a76\","
                             "\"plain\":\"d9682f08\",\"end\"quote\"\":\"5ecc6fe8\", "
                             "\"emoji \"\\ud83d\\ude00\\u0041\":\"591e9a8d\", "
                             // valid escapes next to raw quotes: \" and \\ are decoded
                             "\"mixed \\\"esc\\\" and \"raw\"\":\"6b2b718d\","
                             "\"back\\\\slash \"q\"\":\"2e2136b8\"}";
    EXPECT_FALSE(nlohmann::json::accept(text));
    std::vector<std::string> warnings;
    const Manifest m = parse_ok(text, &warnings);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_TRUE(any_contains(warnings, "test.exr: layer 'L'")) << warnings[0];
    EXPECT_TRUE(any_contains(warnings, "not valid JSON")) << warnings[0];
    EXPECT_TRUE(any_contains(warnings, "recovered 7")) << warnings[0];
    const Manifest expected(Entries { { "say \"hi\", bob", 0x0a1b2c3du },
                                      { "tab\there", 0x13851a76u },
                                      { "plain", 0xd9682f08u },
                                      { "end\"quote\"", 0x5ecc6fe8u },
                                      { "emoji \"\xf0\x9f\x98\x80" "A", 0x591e9a8du },
                                      { "mixed \"esc\" and \"raw\"", 0x6b2b718du },
                                      { "back\\slash \"q\"", 0x2e2136b8u } });
    EXPECT_EQ(m, expected);
}

TEST(Manifest, BlenderInvalidJsonWithWhitespace)
{
    const std::string text = "{\n  \"a \"b\" c\" : \"13851a76\" ,\n  \"x\ty\" :\"d9682f08\"\n}\n";
    std::vector<std::string> warnings;
    const Manifest m = parse_ok(text, &warnings);
    EXPECT_TRUE(any_contains(warnings, "not valid JSON"));
    EXPECT_EQ(m, Manifest(Entries { { "a \"b\" c", 0x13851a76u }, { "x\ty", 0xd9682f08u } }));
}

TEST(Manifest, TolerantFallbackAppliesExponentFix)
{
    std::vector<std::string> warnings;
    const Manifest m = parse_ok("{\"q\"uote\":\"000586a5\"}", &warnings);
    EXPECT_TRUE(any_contains(warnings, "not valid JSON"));
    EXPECT_EQ(m.find_id("q\"uote"), 0x008586a5u);
}

TEST(Manifest, Empty)
{
    std::vector<std::string> warnings;
    EXPECT_TRUE(parse_ok("{}", &warnings).empty());
    EXPECT_TRUE(warnings.empty());
    EXPECT_TRUE(parse_ok("  { }  ", &warnings).empty());
    EXPECT_TRUE(warnings.empty());
    // An empty text (a writer that wrote nothing) is an empty manifest and a warning.
    EXPECT_TRUE(parse_ok("", &warnings).empty());
    EXPECT_TRUE(any_contains(warnings, "empty")) << (warnings.empty() ? "" : warnings[0]);
    warnings.clear();
    EXPECT_TRUE(parse_ok(" \n\t ", &warnings).empty());
    EXPECT_TRUE(any_contains(warnings, "empty"));
}

TEST(Manifest, NotAnObject)
{
    EXPECT_ERROR_WITH(parse_ok(R"(["bunny", "13851a76"])"), "test.exr: layer 'L'", "array");
    EXPECT_ERROR_WITH(parse_ok("42"), "test.exr: layer 'L'", "not an object");
    EXPECT_ERROR_WITH(parse_ok("null"), "test.exr: layer 'L'", "not an object");
    EXPECT_ERROR_WITH(parse_ok("garbage"), "test.exr: layer 'L'", "not valid JSON");
}

TEST(Manifest, TopLevelStringIsNotAnObject)
{
    // A manifest that is a JSON string is not a manifest: it must say so (error or warning),
    // not silently give an empty manifest.
    std::vector<std::string> warnings;
    bool reported = false;
    try {
        const Manifest m = parse_ok("\"bunny\"", &warnings);
        EXPECT_TRUE(m.empty());
        reported = !warnings.empty();
    } catch (const Error& e) {
        reported = idtest::contains(e.what(), "not an object");
    }
    EXPECT_TRUE(reported) << "a JSON string manifest passed without a warning";
}

TEST(Manifest, NonHexIdsSkippedWithWarning)
{
    std::vector<std::string> warnings;
    const Manifest m = parse_ok(
        R"({"a":"xyz","b":"0000000g","c":"13851a76","d":"0x13851a","e":5,"f":null,"g":{"h":"13851a76"},"i":["13851a76"],"j":"13851a7600"})",
        &warnings);
    EXPECT_EQ(m, Manifest(Entries { { "c", 0x13851a76u } }));
    EXPECT_TRUE(any_contains(warnings, "entry 'a'"));
    EXPECT_TRUE(any_contains(warnings, "'xyz'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'b'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'd'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'e'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'f'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'g'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'i'"));
    EXPECT_TRUE(any_contains(warnings, "entry 'j'"));
    EXPECT_FALSE(any_contains(warnings, "entry 'c'"));
    EXPECT_FALSE(any_contains(warnings, "entry 'h'"));  // nested keys are not entries
    for (const auto& w : warnings)
        EXPECT_EQ(w.rfind("test.exr: layer 'L'", 0), 0u) << w;
}

TEST(Manifest, DuplicateNamesKeepFirstWithWarning)
{
    std::vector<std::string> warnings;
    const Manifest m = parse_ok(R"({"a":"13851a76","b":"d9682f08","a":"591e9a8d"})", &warnings);
    EXPECT_EQ(m, Manifest(Entries { { "a", 0x13851a76u }, { "b", 0xd9682f08u } }));
    EXPECT_TRUE(any_contains(warnings, "more than once")) << (warnings.empty() ? "" : warnings[0]);
}

TEST(Manifest, Collisions)
{
    const Manifest m = parse_ok(
        R"({"x":"4fda530c","y":"13851a76","w":"4fda530c","z":"d9682f08","v":"d9682f08","u":"d9682f08"})");
    const auto groups = m.collisions();
    ASSERT_EQ(groups.size(), 2u);
    std::vector<std::vector<std::string>> sorted = groups;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(sorted[0], (std::vector<std::string> { "u", "v", "z" }));
    EXPECT_EQ(sorted[1], (std::vector<std::string> { "w", "x" }));
    EXPECT_TRUE(parse_ok(R"({"a":"13851a76","b":"d9682f08"})").collisions().empty());
}

TEST(Manifest, ExponentFixAppliedToStoredValues)
{
    // Blender and appleseed store the raw hash: 000586a5 must become 008586a5, and so on.
    const Manifest m = parse_ok(
        R"({"flowerA.flowerA_petal11.:778":"000586a5","inf":"7f800000","nan":"ff800001","zero":"00000000","fine":"3f800000"})");
    EXPECT_EQ(m.find_id("flowerA.flowerA_petal11.:778"), 0x008586a5u);
    EXPECT_EQ(m.find_id("flowerA.flowerA_petal11.:778"), hash_name("flowerA.flowerA_petal11.:778"));
    EXPECT_EQ(m.find_id("inf"), 0x7f000000u);
    EXPECT_EQ(m.find_id("nan"), 0xff000001u);
    EXPECT_EQ(m.find_id("zero"), 0x00800000u);
    EXPECT_EQ(m.find_id("fine"), 0x3f800000u);
    ASSERT_NE(m.find_name(0x008586a5u), nullptr);
    EXPECT_EQ(m.find_name(0x000586a5u), nullptr);
}

TEST(Manifest, UppercaseHexAccepted)
{
    const Manifest m = parse_ok(R"({"bunny":"13851A76"})");
    EXPECT_EQ(m.find_id("bunny"), 0x13851a76u);
}

TEST(Manifest, BunnyLoadsFast)
{
    const std::string path = idtest::psyop("bunny_CryptoObject_manifest.json");
    const std::string text = read_file(path);
    ASSERT_EQ(text.size(), 1222797u) << path;
    std::vector<std::string> warnings;
    const auto t0 = std::chrono::steady_clock::now();
    const Manifest m = Manifest::parse(text, path, &warnings);
    const auto t1 = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    std::printf("[ timing   ] bunny manifest (32,166 names, 1.2 MB): parsed in %.1f ms\n", ms);
    RecordProperty("bunny_parse_ms", std::to_string(ms));
    EXPECT_TRUE(warnings.empty()) << warnings.front();
    EXPECT_EQ(m.size(), 32166u);
    // Every entry is its name's hash (stored ids are already fixed in this file).
    size_t bad = 0;
    for (const auto& e : m.entries())
        bad += e.id != hash_name(e.name);
    EXPECT_EQ(bad, 0u);
    const auto groups = m.collisions();
    ASSERT_EQ(groups.size(), 1u);
    EXPECT_EQ(groups[0],
              (std::vector<std::string> { "flowerA.flowerA_stem.:2841", "plant.smallLeaf2.:133" }));
    EXPECT_EQ(m.find_id("bunny"), 0x13851a76u);
    // Round trip of a big manifest.
    EXPECT_EQ(Manifest::parse(m.to_json(), "rt"), m);
}

TEST(Manifest, InvalidUtf8NamesSerializeWithoutThrowing)
{
    // The tolerant parser recovers names that are not UTF-8 (an old writer's Latin-1): such a
    // manifest must still serialize (to_json is what a decrypt output carries), and read back.
    std::vector<std::string> warnings;
    const Manifest m = parse_ok("{\"caf\xe9\":\"3f800000\",\"ok\":\"13851a76\"}", &warnings);
    ASSERT_EQ(m.size(), 2u);
    EXPECT_EQ(m.find_id("caf\xe9"), 0x3f800000u);
    std::string json;
    try {
        json = m.to_json();
    } catch (const Error& e) {
        ADD_FAILURE() << "to_json threw idmatte::Error: " << e.what();
        return;
    } catch (const std::exception& e) {
        ADD_FAILURE() << "to_json threw a non-idmatte exception: " << e.what();
        return;
    }
    EXPECT_EQ(parse_ok(json), m);
}

// Manifest files (sidecars, a node's override) are read only when they are regular files: a
// FIFO would block the reader forever. Each refusal names the path and is an input error.
TEST(Manifest, ReadFileRefusesWhatIsNotARegularFile)
{
    const std::string dir = idtest::temp_dir();
    const std::string good = dir + "/m.json";
    idtest::write_text(good, R"({"a": "3f000000", "b": "3e800000"})");
    const idmatte::Manifest m = idmatte::Manifest::read_file(good);
    ASSERT_EQ(m.size(), 2u);
    EXPECT_EQ(m.find_id("b").value(), 0x3e800000u);

    const std::string fifo = dir + "/fifo.json";
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    EXPECT_ERROR_KIND(idmatte::Manifest::read_file(fifo), idmatte::ErrorKind::Input, fifo);
    EXPECT_ERROR_KIND(idmatte::Manifest::read_file(dir), idmatte::ErrorKind::Input, dir);
    EXPECT_ERROR_KIND(idmatte::Manifest::read_file(dir + "/none.json"), idmatte::ErrorKind::Input,
                      dir + "/none.json");
}

// ---------------------------------------------------------------------------------------------
// The lazy manifest (plain JSON: a flat list in text order, sorted on first use) against the
// eager one (Manifest(entries): sorted at once) and against the same names behind JSON escapes
// (the general parser).

namespace {

// A plain manifest with repeated names (the first id must win) and two names sharing one id.
struct PlainCase {
    std::string text;
    Entries in_text_order;
};

PlainCase plain_case(int n)
{
    PlainCase c;
    c.text = "{";
    const auto add = [&c](const std::string& name, uint32_t id) {
        if (c.text.size() > 1)
            c.text += ", ";
        c.text += "\"" + name + "\" : \"" + id_hex(id) + "\"";
        c.in_text_order.push_back({ name, fix_exponent(id) });
    };
    std::mt19937 rng(22);
    for (int i = 0; i < n; ++i) {
        const std::string name = "/city/block_" + std::to_string(rng() % 50) + "/prop_"
                                 + std::to_string(i) + "/geo";
        add(name, hash_name(name));
    }
    add(c.in_text_order[3].name, 0x12345678u);  // a repeat: its first id stays
    add("collides_a", 0x0badcafeu);
    add("collides_b", 0x0badcafeu);
    add("denormal", 0x00000007u);  // stored without the exponent fix
    c.text += "}";
    return c;
}

void expect_same_answers(const Manifest& lazy, const Manifest& eager, const Entries& names)
{
    for (const Manifest::Entry& e : names) {
        EXPECT_EQ(lazy.find_id(e.name), eager.find_id(e.name)) << e.name;
        const std::string* a = lazy.find_name(e.id);
        const std::string* b = eager.find_name(e.id);
        ASSERT_EQ(a == nullptr, b == nullptr);
        if (a)
            EXPECT_EQ(*a, *b);
    }
    EXPECT_FALSE(lazy.find_id("/city/nowhere").has_value());
    std::vector<std::pair<std::string, uint32_t>> visited_lazy, visited_eager;
    lazy.for_each([&](std::string_view n, uint32_t id) { visited_lazy.emplace_back(n, id); });
    eager.for_each([&](std::string_view n, uint32_t id) { visited_eager.emplace_back(n, id); });
    std::sort(visited_lazy.begin(), visited_lazy.end());
    std::sort(visited_eager.begin(), visited_eager.end());
    EXPECT_EQ(visited_lazy, visited_eager);
    EXPECT_EQ(lazy.size(), eager.size());
    EXPECT_EQ(lazy.empty(), eager.empty());
    EXPECT_TRUE(lazy.entries() == eager.entries());  // iteration order: by name
    EXPECT_EQ(lazy.collisions(), eager.collisions());
    EXPECT_TRUE(lazy == eager);
    EXPECT_EQ(lazy.to_json(), eager.to_json());
}

}  // namespace

TEST(LazyManifest, SameAnswersAsTheEagerOne)
{
    const PlainCase c = plain_case(3000);
    std::vector<std::string> warnings;
    // Lookups first: they must not need the sorted form, and must agree before and after it.
    const Manifest lazy = parse_ok(c.text, &warnings);
    const std::string repeated = c.in_text_order[3].name;
    EXPECT_EQ(lazy.find_id(repeated), std::optional<uint32_t>(hash_name(repeated)));
    EXPECT_EQ(lazy.find_id("denormal"), std::optional<uint32_t>(0x00800007u));
    const Manifest eager(c.in_text_order);
    expect_same_answers(lazy, eager, c.in_text_order);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("lists 1 name(s) more than once"), std::string::npos) << warnings[0];
    ASSERT_EQ(lazy.collisions().size(), 1u);
    EXPECT_EQ(lazy.collisions()[0], (std::vector<std::string>{ "collides_a", "collides_b" }));

    // The same names spelled with escapes go through the general parser: same answers.
    std::string escaped = c.text;
    for (size_t at = escaped.find("/city"); at != std::string::npos; at = escaped.find("/city", at + 3))
        escaped.replace(at, 1, "\\/");
    const Manifest general = parse_ok(escaped);
    expect_same_answers(general, eager, c.in_text_order);
}

TEST(LazyManifest, FirstUseFromManyThreadsSortsOnce)
{
    const PlainCase c = plain_case(20000);
    const Manifest eager(c.in_text_order);
    for (int round = 0; round < 3; ++round) {
        const Manifest lazy = parse_ok(c.text);
        std::vector<std::thread> threads;
        std::atomic<int> wrong{ 0 };
        for (int t = 0; t < 4; ++t)
            threads.emplace_back([&, t] {
                const bool ok = t % 2 ? lazy.entries() == eager.entries()
                                      : lazy.find_name(c.in_text_order[100].id) != nullptr
                                            && lazy.size() == eager.size();
                wrong += !ok;
            });
        for (auto& th : threads)
            th.join();
        EXPECT_EQ(wrong.load(), 0);
    }
}

TEST(LazyManifest, PlainEdgeCases)
{
    EXPECT_TRUE(parse_ok("{}").empty());
    EXPECT_TRUE(parse_ok(" { } ").empty());
    EXPECT_EQ(parse_ok("{\"a\":\"13851a76\"}").find_id("a"), std::optional<uint32_t>(0x13851a76u));
    // Trailing garbage, a missing brace, a short id: not plain, and the general parser's
    // answers (and warnings) stay what they were.
    std::vector<std::string> w;
    EXPECT_EQ(parse_ok("{\"a\":\"13851a76\"} x", &w).find_id("a"), std::optional<uint32_t>(0x13851a76u));
    EXPECT_FALSE(w.empty());
    w.clear();
    EXPECT_FALSE(parse_ok("{\"a\":\"13851a7\", \"b\":\"13851a76\"}", &w).find_id("a").has_value());
    EXPECT_TRUE(any_contains(w, "not 8 hex digits"));
}
