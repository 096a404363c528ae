// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/hash.h>

#include <OpenEXR/ImfIDManifest.h>

#include <array>
#include <cstdint>
#include <cstdio>

namespace idmatte {

const char* hash_kind_name(HashKind kind)
{
    return kind == HashKind::DJB2 ? "DJB2" : "MurmurHash3_32";
}

HashKind parse_hash_kind(std::string_view text, std::string_view context)
{
    if (text == "MurmurHash3_32")
        return HashKind::Murmur3;
    if (text == "DJB2")
        return HashKind::DJB2;
    throw Error(ErrorKind::Usage, context, "unsupported hash '" + std::string(text)
                             + "' (expected MurmurHash3_32 or DJB2)");
}

uint32_t murmur3_32(std::string_view data)
{
    // OpenEXR's IDManifest carries the reference MurmurHash3_x86_32 with seed 0.
    return Imf::IDManifest::MurmurHash32(std::string(data));
}

uint32_t djb2(std::string_view data)
{
    uint32_t h = 5381;
    for (unsigned char c : data)
        h = h * 33u + c;
    return h;
}

uint32_t hash_name(std::string_view name, HashKind kind)
{
    return fix_exponent(kind == HashKind::DJB2 ? djb2(name) : murmur3_32(name));
}

std::string id_hex(uint32_t bits)
{
    char buf[9];
    std::snprintf(buf, sizeof buf, "%08x", bits);
    return buf;
}

namespace {

// Hex digit values by byte, -1 for any other byte: a manifest of 250,000 names is 2,000,000
// digits, and a branch per digit and per case was a tenth of its parse.
constexpr std::array<int8_t, 256> hex_values = [] {
    std::array<int8_t, 256> t{};
    for (int8_t& v : t)
        v = -1;
    for (int c = 0; c < 10; ++c)
        t[size_t('0' + c)] = int8_t(c);
    for (int c = 0; c < 6; ++c)
        t[size_t('a' + c)] = t[size_t('A' + c)] = int8_t(10 + c);
    return t;
}();

}  // namespace

bool parse_id_hex(std::string_view text, uint32_t& bits)
{
    if (text.size() != 8)
        return false;
    uint32_t value = 0;
    int invalid = 0;
    for (char c : text) {
        const int digit = hex_values[static_cast<unsigned char>(c)];
        invalid |= digit;  // negative once any byte is not a digit
        value = (value << 4) | uint32_t(digit & 15);
    }
    if (invalid < 0)
        return false;
    bits = value;
    return true;
}

std::string layer_key(std::string_view layer_name)
{
    return id_hex(hash_name(layer_name)).substr(0, 7);
}

}  // namespace idmatte
