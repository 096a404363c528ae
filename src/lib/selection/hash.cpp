// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/hash.h>

#include <OpenEXR/ImfIDManifest.h>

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

bool parse_id_hex(std::string_view text, uint32_t& bits)
{
    if (text.size() != 8)
        return false;
    uint32_t value = 0;
    for (char c : text) {
        int digit;
        if (c >= '0' && c <= '9')
            digit = c - '0';
        else if (c >= 'a' && c <= 'f')
            digit = c - 'a' + 10;
        else if (c >= 'A' && c <= 'F')
            digit = c - 'A' + 10;
        else
            return false;
        value = (value << 4) | uint32_t(digit);
    }
    bits = value;
    return true;
}

std::string layer_key(std::string_view layer_name)
{
    return id_hex(hash_name(layer_name)).substr(0, 7);
}

}  // namespace idmatte
