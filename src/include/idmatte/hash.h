// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#pragma once

/// @file hash.h
/// Ids from names. An id is the 32 bits of a hash, made a valid finite float by the exponent fix
/// and then read as float32 by bit copy. Everywhere in idmatte an id is a `uint32_t` holding those
/// bits; `float` appears only where a file or an image stores it.

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace idmatte {

/// The hash a layer declares in `cryptomatte/<key>/hash`.
enum class HashKind {
    Murmur3,  ///< "MurmurHash3_32", the standard (seed 0)
    DJB2,     ///< "DJB2", the seed paper's own encoding
};

/// The metadata spelling of a hash kind ("MurmurHash3_32" or "DJB2").
const char* hash_kind_name(HashKind kind);
/// Parse the metadata spelling; throws Error naming `context` for anything else.
HashKind parse_hash_kind(std::string_view text, std::string_view context);

/// MurmurHash3_x86_32, seed 0, over the bytes of `data` (no exponent fix).
uint32_t murmur3_32(std::string_view data);
/// DJB2: h = h * 33 + c from 5381, over the bytes as unsigned (no exponent fix).
uint32_t djb2(std::string_view data);

/// Flip bit 23 when the float exponent of `h` is 0 or 255, so the id is a normal finite float.
/// Idempotent; applied to every hash and every id read from a manifest.
constexpr uint32_t fix_exponent(uint32_t h)
{
    const uint32_t exponent = (h >> 23) & 0xffu;
    return (exponent == 0 || exponent == 0xffu) ? (h ^ (1u << 23)) : h;
}

/// The id bits of a name: the hash with the exponent fix.
uint32_t hash_name(std::string_view name, HashKind kind = HashKind::Murmur3);

/// Bit copies between an id and its float32 storage (never a numeric cast).
inline float id_to_float(uint32_t bits)
{
    float f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}
inline uint32_t float_to_id(float f)
{
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    return bits;
}

/// The float32 id of a name, as stored in a file.
inline float name_to_id(std::string_view name, HashKind kind = HashKind::Murmur3)
{
    return id_to_float(hash_name(name, kind));
}

/// "%08x" of the id bits, the manifest spelling.
std::string id_hex(uint32_t bits);
/// Parse exactly 8 hex digits; returns false for anything else.
bool parse_id_hex(std::string_view text, uint32_t& bits);

/// The `<key>` of `cryptomatte/<key>/...` metadata that writers derive from a layer name: the
/// first 7 hex digits of its MurmurHash3 id. Readers treat keys as opaque; writers use this.
std::string layer_key(std::string_view layer_name);

}  // namespace idmatte
