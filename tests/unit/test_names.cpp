// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// Browsing names (name_tree.h, name_search.h): subtrees by path whatever the separators, the
// entries of a node, and a search's first names against a sort of every match.
#include <idmatte/matte_list.h>
#include <idmatte/name_search.h>
#include <idmatte/name_tree.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

using namespace idmatte;

namespace {

Manifest manifest_of(std::vector<std::string> names)
{
    std::vector<Manifest::Entry> entries;
    uint32_t id = 1;
    for (std::string& n : names)
        entries.push_back({ std::move(n), id++ });
    return Manifest(std::move(entries));
}

}  // namespace

TEST(NameTree, SubtreeUnderAPathMatchesItsParts)
{
    const Manifest m = manifest_of({ "/city/a/x", "city:a/y", "/city/a", "/city/b/z", "cityz" });
    for (const char* under : { "/city", "city", "city/", ":city" }) {
        const NameTree t = name_tree(m, 1, under);
        EXPECT_EQ(t.name, "city") << under;
        EXPECT_EQ(t.path, "/city") << under;  // the first spelling in byte order
        EXPECT_EQ(t.count, 4u) << under;
        ASSERT_EQ(t.children.size(), 2u) << under;
        const NameTree& a = t.children[0];
        EXPECT_EQ(a.name, "a");
        EXPECT_EQ(a.count, 3u);
        EXPECT_TRUE(a.is_name);
        EXPECT_TRUE(a.has_children);
        EXPECT_TRUE(a.children.empty());  // below the depth asked for
        EXPECT_EQ(a.entries, (std::vector<std::string>{ "/city/a", "/city/a/*", "city:a/*" }));
    }
    EXPECT_EQ(name_tree(m, -1, "nowhere").count, 0u);
    EXPECT_EQ(name_tree(m, -1, "city/a/x/deeper").count, 0u);
    const NameTree whole = name_tree(m);
    EXPECT_EQ(whole.count, 5u);
    EXPECT_TRUE(whole.entries.empty());
    EXPECT_TRUE(whole.has_children);
}

TEST(NameTree, EntriesAreEscapedAndSelectExactlyTheNodesNames)
{
    const Manifest m = manifest_of({ "set/lamp*1/geo", "set/lamp*1/cable", "set/lamp12/geo",
                                     "<odd>/x" });
    const NameTree t = name_tree(m);
    ASSERT_EQ(t.children.size(), 2u);
    const NameTree& lamp = t.children[1].children[0];  // "set" -> "lamp*1"
    EXPECT_EQ(lamp.name, "lamp*1");
    EXPECT_EQ(lamp.entries, std::vector<std::string>{ "set/lamp\\*1/*" });
    const Selection s = Selection::resolve(lamp.entries, m);
    EXPECT_EQ(s.ids(), (std::vector<uint32_t>{ 1, 2 }));  // not set/lamp12/geo
    EXPECT_EQ(t.children[0].entries, std::vector<std::string>{ "\\<odd>/*" });
}

TEST(NameSearch, FirstNamesInOrderWhateverTheManifestOrder)
{
    std::vector<std::string> names;
    for (int i = 0; i < 5000; ++i)
        names.push_back("/set/Prop_" + std::to_string(i) + (i % 3 ? "/geo" : "/cable"));
    std::shuffle(names.begin(), names.end(), std::mt19937(7));
    const Manifest m = manifest_of(names);

    std::vector<std::string> want;
    for (const std::string& n : names)
        if (n.find("cable") != std::string::npos)
            want.push_back(n);
    std::sort(want.begin(), want.end());
    const NameSearch found = find_names(m, "CABLE", 25);
    EXPECT_EQ(found.total, want.size());
    EXPECT_EQ(found.names, std::vector<std::string>(want.begin(), want.begin() + 25));

    const NameSearch pattern = find_names(m, "/set/prop_1?/*", 100);  // case-sensitive
    EXPECT_EQ(pattern.total, 0u);
    const NameSearch exact = find_names(m, "/set/Prop_1?/geo", 100);
    EXPECT_EQ(exact.total, 7u);  // 10..19 without 12, 15, 18 (cables)
    EXPECT_EQ(exact.names.front(), "/set/Prop_10/geo");
    EXPECT_EQ(find_names(m, "geo", 0).total, names.size() - want.size());
    EXPECT_TRUE(find_names(m, "geo", 0).names.empty());
    EXPECT_EQ(find_names(m, "", 10).total, 0u);
}
