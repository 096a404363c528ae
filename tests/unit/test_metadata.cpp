// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// set_cryptomatte_metadata: the attribute names and values FORMAT.md fixes, the manifest byte
// for byte, a sidecar instead of the manifest, and a written declaration read back as a layer.
#include <idmatte/file.h>
#include <idmatte/hash.h>
#include <idmatte/idmatte.h>
#include <idmatte/manifest.h>
#include <idmatte/metadata.h>

#include "test_util.h"

using namespace idmatte;
using namespace idtest;

namespace {

std::string attr(const OIIO::ParamValueList& a, const std::string& name)
{
    const OIIO::ParamValue* p = a.find_pv(name);
    return p ? p->get_string() : std::string("<absent>");
}

// A manifest whose JSON needs escaping and holds a name that is not UTF-8.
Manifest awkward_manifest()
{
    return Manifest({ { "b\"quote", 0x3f000001u }, { "a\xff", 0x40000002u }, { "plain", 0x3e000003u } });
}

}  // namespace

TEST(CryptomatteMetadata, InlineManifest)
{
    OIIO::ParamValueList a;
    const Manifest m = awkward_manifest();
    set_cryptomatte_metadata(a, "CryptoObject", HashKind::Murmur3, m);
    // The key writers derive: the first 7 hex digits of the name's MurmurHash3.
    const std::string key = id_hex(hash_name("CryptoObject")).substr(0, 7);
    const std::string p = "cryptomatte/" + key + "/";
    EXPECT_EQ(attr(a, p + "name"), "CryptoObject");
    EXPECT_EQ(attr(a, p + "hash"), "MurmurHash3_32");
    EXPECT_EQ(attr(a, p + "conversion"), "uint32_to_float32");
    // Sorted by name, escaped as JSON, the non-UTF-8 byte kept as it is.
    EXPECT_EQ(attr(a, p + "manifest"),
              "{\"a\xff\":\"40000002\",\"b\\\"quote\":\"3f000001\",\"plain\":\"3e000003\"}");
    EXPECT_EQ(attr(a, p + "manif_file"), "<absent>");
    EXPECT_EQ(a.size(), 4u);
}

TEST(CryptomatteMetadata, SidecarInsteadOfManifest)
{
    OIIO::ParamValueList a;
    set_cryptomatte_metadata(a, "CryptoAsset", HashKind::DJB2, awkward_manifest(), "x.json");
    const std::string p = "cryptomatte/" + id_hex(hash_name("CryptoAsset")).substr(0, 7) + "/";
    EXPECT_EQ(attr(a, p + "hash"), std::string(hash_kind_name(HashKind::DJB2)));
    EXPECT_EQ(attr(a, p + "manif_file"), "x.json");
    EXPECT_EQ(attr(a, p + "manifest"), "<absent>");
}

TEST(CryptomatteMetadata, LayerDeclaredAgainReadsBack)
{
    // A layer with a sidecar manifest and an odd key, declared again in a new file: the new
    // file's layer has the same name, hash and manifest, carried inline.
    const std::string dir = temp_dir();
    const uint32_t a = hash_name("a"), b = hash_name("b");
    TinyLayer L { "Obj", pattern_ranks(4, 3, 2, { a, b }) };
    L.key = "0000abc";
    L.sidecar = "side.json";
    write_text(dir + "/side.json", "{\"a\":\"" + id_hex(a) + "\",\"b\":\"" + id_hex(b) + "\"}");
    write_exr(dir + "/in.exr", one_layer_part(L));
    const FileRef in = File::open(dir + "/in.exr");
    const Layer& layer = *in->layer("Obj");

    TinyLayer copy { "Obj", pattern_ranks(4, 3, 2, { a, b }) };
    copy.declare = false;
    TinyPart part = one_layer_part(copy);
    std::vector<float> pixels;
    OIIO::ImageSpec spec = part_spec(part, pixels);
    set_cryptomatte_metadata(spec.extra_attribs, layer);
    auto out = OIIO::ImageOutput::create(dir + "/out.exr");
    ASSERT_TRUE(out->open(dir + "/out.exr", spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()));
    ASSERT_TRUE(out->close());

    const FileRef back = File::open(dir + "/out.exr");
    const Layer& l2 = *back->layer("Obj");
    EXPECT_EQ(l2.manifest_source(), ManifestSource::Inline);
    EXPECT_EQ(l2.manifest(), layer.manifest());
    EXPECT_EQ(l2.manifest().size(), 2u);
    EXPECT_EQ(l2.hash(), HashKind::Murmur3);
    EXPECT_EQ(l2.info().conversion, "uint32_to_float32");
    EXPECT_TRUE(l2.warnings().empty());
}

TEST(CryptomatteMetadata, LayerWithoutManifestGetsNone)
{
    const std::string dir = temp_dir();
    TinyLayer L { "Obj", pattern_ranks(2, 2, 1, { 7u << 23 }) };
    write_exr(dir + "/in.exr", one_layer_part(L));
    const FileRef in = File::open(dir + "/in.exr");
    OIIO::ParamValueList a;
    set_cryptomatte_metadata(a, *in->layer("Obj"));
    const std::string p = "cryptomatte/" + id_hex(hash_name("Obj")).substr(0, 7) + "/";
    EXPECT_EQ(attr(a, p + "name"), "Obj");
    EXPECT_EQ(attr(a, p + "manifest"), "<absent>");
}

TEST(OutputMetadata, MatteHeader)
{
    TinyLayer L;
    L.name = "CryptoObject";
    L.ranks = RankData(2, 2, 2);
    const std::string path = temp_dir() + "/in.exr";
    write_exr(path, one_layer_part(L));
    LayerRef layer = File::open(path)->layer("");

    OIIO::ParamValueList a;
    set_matte_metadata(a, *layer, "bunny*, \"a, b\"");
    OIIO::ImageSpec spec;
    spec.extra_attribs = a;
    EXPECT_EQ(spec.get_string_attribute("Software"), std::string("idmatte ") + version());
    EXPECT_EQ(spec.get_string_attribute("idmatte/layer"), "CryptoObject");
    EXPECT_EQ(spec.get_string_attribute("idmatte/source"), path);
    EXPECT_EQ(spec.get_string_attribute("idmatte/matte_list"), "bunny*, \"a, b\"");
    EXPECT_EQ(a.size(), 4u);

    OIIO::ParamValueList plain;
    set_output_metadata(plain, nullptr);
    EXPECT_EQ(plain.size(), 1u);
}
