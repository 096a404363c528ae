// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Hashing: FORMAT.md's test vectors, the exponent fix, DJB2, hex ids, layer keys, and the
// 32,166-name bunny manifest as a corpus (its stored ids are the ground truth).
#include <idmatte/hash.h>

#include "test_util.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

using namespace idmatte;

namespace {
// FORMAT.md: name -> hex of the float's bits (MurmurHash3, exponent fix).
const std::vector<std::pair<std::string, std::string>> kVectors = {
    { "hello", "248bfa47" },      { "cube", "d9682f08" },       { "sphere", "591e9a8d" },
    { "plane", "2e2136b8" },      { "torus", "f19c73fd" },      { "bunny", "13851a76" },
    { "set", "5ecc6fe8" },        { "heroflower", "6b2b718d" }, { "равнина", "9623511e" },
    { "mädchen", "6a4e5613" },    { "", "00800000" },
};
}  // namespace

TEST(Hash, FormatVectorsMurmur3)
{
    for (const auto& [name, hex] : kVectors) {
        EXPECT_EQ(id_hex(hash_name(name)), hex) << "name '" << name << "'";
        EXPECT_EQ(id_hex(hash_name(name, HashKind::Murmur3)), hex) << "name '" << name << "'";
    }
}

TEST(Hash, CyrillicAndUmlautAreUtf8Bytes)
{
    // The names are hashed as their UTF-8 bytes: spell them as bytes to be sure.
    EXPECT_EQ(id_hex(hash_name("\xd1\x80\xd0\xb0\xd0\xb2\xd0\xbd\xd0\xb8\xd0\xbd\xd0\xb0")), "9623511e");
    EXPECT_EQ(id_hex(hash_name("m\xc3\xa4" "dchen")), "6a4e5613");
    // Latin-1 bytes of mädchen are another name.
    EXPECT_NE(id_hex(hash_name("m\xe4" "dchen")), "6a4e5613");
}

TEST(Hash, ExponentFixVector)
{
    const std::string name = "flowerA.flowerA_petal11.:778";
    EXPECT_EQ(murmur3_32(name), 0x000586a5u);
    EXPECT_EQ(hash_name(name), 0x008586a5u);
    EXPECT_EQ(id_hex(hash_name(name)), "008586a5");
    // The empty string: murmur3 of nothing is 0, exponent 0, fixed to 00800000.
    EXPECT_EQ(murmur3_32(""), 0u);
    EXPECT_EQ(hash_name(""), 0x00800000u);
    EXPECT_TRUE(std::isnormal(name_to_id("")));
    EXPECT_TRUE(std::isnormal(name_to_id(name)));
}

TEST(Hash, Djb2)
{
    EXPECT_EQ(djb2("hello"), 0x0f923099u);
    EXPECT_EQ(djb2(""), 5381u);
    // DJB2 over bytes as unsigned: computed here by the definition.
    const std::string s = "\xd1\x80x\xff";
    uint32_t h = 5381;
    for (unsigned char c : s)
        h = h * 33u + c;
    EXPECT_EQ(djb2(s), h);
    EXPECT_EQ(hash_name("hello", HashKind::DJB2), fix_exponent(0x0f923099u));
    EXPECT_EQ(hash_name("hello", HashKind::DJB2), 0x0f923099u);  // exponent 0x1f, no fix
}

TEST(Hash, Djb2GetsTheExponentFix)
{
    // Find names whose DJB2 (computed here by the definition) has exponent 0 or 255, then check
    // that hash_name applies the fix to them as well.
    int checked = 0;
    uint32_t x = 1u;
    for (int trial = 0; trial < 2000000 && checked < 5; ++trial) {
        std::string s;
        for (int k = 0; k < 7; ++k) {
            x = x * 1664525u + 1013904223u;
            s += char(33 + (x >> 24) % 94);
        }
        uint32_t h = 5381;
        for (unsigned char ch : s)
            h = h * 33u + ch;
        const uint32_t e = (h >> 23) & 0xffu;
        if (e != 0 && e != 0xff)
            continue;
        EXPECT_EQ(djb2(s), h) << s;
        EXPECT_EQ(hash_name(s, HashKind::DJB2), h ^ 0x00800000u) << s;
        ++checked;
    }
    EXPECT_EQ(checked, 5);
}

TEST(Hash, FixExponent)
{
    // exponent 0 and 255 flip bit 23; anything else is unchanged.
    EXPECT_EQ(fix_exponent(0x00000000u), 0x00800000u);
    EXPECT_EQ(fix_exponent(0x000586a5u), 0x008586a5u);
    EXPECT_EQ(fix_exponent(0x7f800000u), 0x7f000000u);  // +inf
    EXPECT_EQ(fix_exponent(0xff800001u), 0xff000001u);  // NaN, sign set
    EXPECT_EQ(fix_exponent(0x80000000u), 0x80800000u);  // -0
    EXPECT_EQ(fix_exponent(0x7fffffffu), 0x7f7fffffu);
    EXPECT_EQ(fix_exponent(0x3f800000u), 0x3f800000u);  // 1.0
    EXPECT_EQ(fix_exponent(0x00800000u), 0x00800000u);
    EXPECT_EQ(fix_exponent(0x7f7fffffu), 0x7f7fffffu);
    // Idempotent and always a normal float, over a spread of bit patterns.
    uint32_t x = 12345u;
    for (int i = 0; i < 200000; ++i) {
        x = x * 1664525u + 1013904223u;
        const uint32_t f = fix_exponent(x);
        EXPECT_EQ(fix_exponent(f), f);
        const uint32_t e = (f >> 23) & 0xffu;
        ASSERT_TRUE(e != 0 && e != 0xff) << std::hex << x;
        ASSERT_EQ(f ^ x, ((x >> 23) & 0xffu) == 0 || ((x >> 23) & 0xffu) == 0xff ? 0x00800000u : 0u);
    }
    static_assert(fix_exponent(0u) == 0x00800000u, "fix_exponent is constexpr");
}

TEST(Hash, BitCopiesNotCasts)
{
    EXPECT_EQ(float_to_id(1.0f), 0x3f800000u);
    EXPECT_EQ(id_to_float(0x3f800000u), 1.0f);
    const float f = name_to_id("bunny");
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    EXPECT_EQ(bits, 0x13851a76u);
    EXPECT_EQ(float_to_id(id_to_float(0x008586a5u)), 0x008586a5u);
}

TEST(Hash, IdHex)
{
    EXPECT_EQ(id_hex(0), "00000000");
    EXPECT_EQ(id_hex(0xffffffffu), "ffffffff");
    EXPECT_EQ(id_hex(0x0abcdef1u), "0abcdef1");
}

TEST(Hash, ParseIdHex)
{
    uint32_t bits = 7;
    EXPECT_TRUE(parse_id_hex("13851a76", bits));
    EXPECT_EQ(bits, 0x13851a76u);
    EXPECT_TRUE(parse_id_hex("ABCDEF01", bits));
    EXPECT_EQ(bits, 0xabcdef01u);
    EXPECT_TRUE(parse_id_hex("00000000", bits));
    EXPECT_EQ(bits, 0u);
    EXPECT_TRUE(parse_id_hex("ffffffff", bits));
    EXPECT_EQ(bits, 0xffffffffu);
    for (const char* bad : { "", "1234567", "123456789", "0x123456", "1234567g", " 1234567",
                             "1234567 ", "-1234567", "+1234567", "12 34567", "1234\x00" "567" }) {
        bits = 42;
        EXPECT_FALSE(parse_id_hex(bad, bits)) << "'" << bad << "'";
        EXPECT_EQ(bits, 42u) << "bits changed on failure for '" << bad << "'";
    }
    // A string_view with an embedded NUL of length 8. ("1234\0567" was "1234" "\056" "7",
    // six bytes: the view of 8 read past it, which make sanitize found once every byte of the
    // view was read.)
    EXPECT_FALSE(parse_id_hex(std::string_view("1234\0" "567", 8), bits));
    // Every byte value in every place: a digit only when it is one of 0-9, a-f, A-F.
    const std::string_view digits = "0123456789abcdefABCDEF";
    for (int pos = 0; pos < 8; ++pos)
        for (int b = 0; b < 256; ++b) {
            std::string text(8, '0');
            text[size_t(pos)] = char(b);
            const bool hex = digits.find(char(b)) != std::string_view::npos;
            bits = 42;
            ASSERT_EQ(parse_id_hex(text, bits), hex) << "byte " << b << " at " << pos;
            if (hex) {
                const uint32_t value = uint32_t(std::stoul(std::string(1, char(b)), nullptr, 16));
                ASSERT_EQ(bits, value << (4 * (7 - pos))) << "byte " << b << " at " << pos;
            }
        }
    // Every id round-trips through id_hex.
    uint32_t x = 99u;
    for (int i = 0; i < 10000; ++i) {
        x = x * 1664525u + 1013904223u;
        uint32_t back = 0;
        ASSERT_TRUE(parse_id_hex(id_hex(x), back));
        ASSERT_EQ(back, x);
    }
}

TEST(Hash, LayerKey)
{
    // The fixtures' keys are the first 7 hex digits of the layer name's id.
    EXPECT_EQ(layer_key("uCryptoWildcard"), "2ae4678");
    EXPECT_EQ(layer_key("crypto_asset"), "28322e9");
    EXPECT_EQ(layer_key("crypto_material"), "bda530a");
    EXPECT_EQ(layer_key("crypto_object"), "f834d0a");
    EXPECT_EQ(layer_key("special_chars"), "fbb35e3");
    EXPECT_EQ(layer_key("bunny"), "13851a7");
    EXPECT_EQ(layer_key("").size(), 7u);
    EXPECT_EQ(layer_key(""), "0080000");
}

TEST(Hash, HashKindNames)
{
    EXPECT_STREQ(hash_kind_name(HashKind::Murmur3), "MurmurHash3_32");
    EXPECT_STREQ(hash_kind_name(HashKind::DJB2), "DJB2");
    EXPECT_EQ(parse_hash_kind("MurmurHash3_32", "f.exr"), HashKind::Murmur3);
    EXPECT_EQ(parse_hash_kind("DJB2", "f.exr"), HashKind::DJB2);
    EXPECT_ERROR_WITH(parse_hash_kind("md5", "f.exr: layer 'L'"), "f.exr: layer 'L'", "md5",
                      "MurmurHash3_32");
    EXPECT_ERROR_WITH(parse_hash_kind("murmurhash3_32", "ctx"), "murmurhash3_32");
}

TEST(Hash, BunnyManifestCorpus)
{
    std::ifstream in(idtest::psyop("bunny_CryptoObject_manifest.json"), std::ios::binary);
    ASSERT_TRUE(in) << "missing fixture " << idtest::psyop("bunny_CryptoObject_manifest.json");
    std::stringstream ss;
    ss << in.rdbuf();
    const auto j = nlohmann::json::parse(ss.str());
    ASSERT_TRUE(j.is_object());
    EXPECT_EQ(j.size(), 32166u);
    size_t fixed = 0, mismatches = 0;
    std::map<uint32_t, std::vector<std::string>> by_id;
    for (const auto& [name, value] : j.items()) {
        const std::string hex = value.get<std::string>();
        uint32_t stored = 0;
        ASSERT_TRUE(parse_id_hex(hex, stored)) << name;
        const uint32_t id = hash_name(name);
        if (id != stored) {
            ++mismatches;
            ADD_FAILURE() << "'" << name << "': stored " << hex << ", hash_name " << id_hex(id);
        }
        if (murmur3_32(name) != id)
            ++fixed;
        by_id[stored].push_back(name);
    }
    EXPECT_EQ(mismatches, 0u);
    EXPECT_EQ(fixed, 249u);
    std::vector<std::vector<std::string>> collisions;
    for (auto& [id, names] : by_id)
        if (names.size() > 1)
            collisions.push_back(names);
    ASSERT_EQ(collisions.size(), 1u);
    std::sort(collisions[0].begin(), collisions[0].end());
    EXPECT_EQ(collisions[0],
              (std::vector<std::string> { "flowerA.flowerA_stem.:2841", "plant.smallLeaf2.:133" }));
    EXPECT_EQ(id_hex(hash_name("plant.smallLeaf2.:133")), "4fda530c");
}
