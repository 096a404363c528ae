// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/manifest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <climits>
#include <cstdint>
#include <mutex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

namespace idmatte {

// The sorted form, built once: eagerly from entries, or on first use from a plain manifest.
struct Manifest::Sorted {
    std::once_flag once;
    std::vector<Entry> by_name;    // sorted by name, unique names
    std::vector<uint32_t> by_id;   // indices into by_name, sorted by (id, name)

    /// From entries in any order, a name given twice keeping its first id; or, when
    /// `sorted_unique`, entries already sorted by name without repeats.
    void build(std::vector<Entry> entries, bool sorted_unique = false)
    {
        if (!sorted_unique) {
            // Stable sort keeps a name's first occurrence first, then unique() drops the rest.
            std::stable_sort(entries.begin(), entries.end(),
                             [](const Entry& a, const Entry& b) { return a.name < b.name; });
            entries.erase(
                std::unique(entries.begin(), entries.end(),
                            [](const Entry& a, const Entry& b) { return a.name == b.name; }),
                entries.end());
        }
        by_name = std::move(entries);
        by_id.resize(by_name.size());
        std::iota(by_id.begin(), by_id.end(), 0u);
        std::sort(by_id.begin(), by_id.end(), [this](uint32_t a, uint32_t b) {
            return by_name[a].id != by_name[b].id ? by_name[a].id < by_name[b].id : a < b;
        });
    }
};

// A plain manifest: its JSON, its distinct names in text order (the first id of each), a hash
// table of them, and its collisions. Each slot holds the high half of its name's hash beside
// the name's index + 1 (0: an empty slot), so a probe reads a name's bytes (a cache miss into
// the text) only when the halves agree: nearly always the name itself.
struct Manifest::Plain {
    std::shared_ptr<const std::string> text;
    std::vector<PlainEntry> entries;
    std::vector<uint64_t> slots;
    std::vector<std::vector<std::string>> collisions;

    std::string_view name(const PlainEntry& e) const
    {
        return std::string_view(*text).substr(size_t(e.offset), e.length);
    }
    /// The slot of `name` (hash `h`): its entry's, or the empty one where it would go.
    size_t probe(std::string_view name, uint64_t h) const
    {
        const size_t mask = slots.size() - 1;
        const uint64_t tag = h >> 32;
        for (size_t slot = h & mask;; slot = (slot + 1) & mask) {
            const uint64_t s = slots[slot];
            if (s == 0 || ((s >> 32) == tag && this->name(entries[uint32_t(s) - 1]) == name))
                return slot;
        }
    }
    size_t index(std::vector<PlainEntry> in_text_order);
    void find_collisions();
};

Manifest::Manifest() : m_sorted(std::make_shared<Sorted>())
{
    std::call_once(m_sorted->once, [this] { m_sorted->build({}); });
}

Manifest::Manifest(std::vector<Entry> entries) : m_sorted(std::make_shared<Sorted>())
{
    std::call_once(m_sorted->once, [&] { m_sorted->build(std::move(entries)); });
}

const Manifest::Sorted& Manifest::sorted() const
{
    std::call_once(m_sorted->once, [this] {
        std::vector<Entry> entries;
        if (m_plain) {
            // Its names are distinct: sort their places in the text, then make each string
            // once, in order (sorting the strings themselves took a buffer of half of them).
            const std::vector<PlainEntry>& plain = m_plain->entries;
            std::vector<uint32_t> order(plain.size());
            std::iota(order.begin(), order.end(), 0u);
            std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
                return m_plain->name(plain[a]) < m_plain->name(plain[b]);
            });
            entries.reserve(plain.size());
            for (uint32_t i : order)
                entries.push_back({ std::string(m_plain->name(plain[i])), plain[i].id });
        }
        m_sorted->build(std::move(entries), true);
    });
    return *m_sorted;
}

size_t Manifest::size() const { return m_plain ? m_plain->entries.size() : sorted().by_name.size(); }

bool Manifest::empty() const { return m_plain ? m_plain->entries.empty() : sorted().by_name.empty(); }

const std::vector<Manifest::Entry>& Manifest::entries() const { return sorted().by_name; }

const Manifest::PlainEntry* Manifest::find_plain(std::string_view name) const
{
    const uint64_t s = m_plain->slots[m_plain->probe(name, std::hash<std::string_view>()(name))];
    return s ? &m_plain->entries[uint32_t(s) - 1] : nullptr;
}

// Keeps the first of each name (as parsing always did) in a hash table at most half full:
// no name is copied or sorted. Returns how many names were repeats.
size_t Manifest::Plain::index(std::vector<PlainEntry> in_text_order)
{
    size_t size = 16;
    while (size < 2 * in_text_order.size())
        size *= 2;
    slots.assign(size, 0);
    entries.reserve(in_text_order.size());
    size_t repeats = 0;
    for (const PlainEntry& e : in_text_order) {
        const std::string_view n = name(e);
        const uint64_t h = std::hash<std::string_view>()(n);
        uint64_t& slot = slots[probe(n, h)];
        if (slot != 0) {
            ++repeats;
            continue;
        }
        entries.push_back(e);
        slot = (h >> 32) << 32 | uint64_t(entries.size());
    }
    std::vector<PlainEntry>().swap(in_text_order);  // before the collision table is made
    find_collisions();
    return repeats;
}

// Names sharing an id, through a second table keyed by the id (ids are hashes, mixed once more
// for ids that are not): a sort of every id cost as much as the rest of the parse.
void Manifest::Plain::find_collisions()
{
    // Each slot: the id beside the index + 1 of its first name (0: empty), so a probe never
    // reads an entry.
    std::vector<uint64_t> by_id(slots.size(), 0);
    const size_t mask = by_id.size() - 1;
    std::vector<std::pair<uint32_t, uint32_t>> shared;  // (id, index) of names sharing an id
    for (uint32_t i = 0; i < entries.size(); ++i) {
        const uint32_t id = entries[i].id;
        size_t slot = (uint64_t(id) * 0x9E3779B97F4A7C15ull >> 32) & mask;
        while (by_id[slot] != 0 && uint32_t(by_id[slot] >> 32) != id)
            slot = (slot + 1) & mask;
        if (by_id[slot] == 0) {
            by_id[slot] = uint64_t(id) << 32 | (i + 1);
        } else {
            // The first name is pushed again with each later one: unique() below.
            shared.push_back({ id, uint32_t(by_id[slot]) - 1 });
            shared.push_back({ id, i });
        }
    }
    // Groups in id order, each sorted by name (as the sorted form gives them).
    std::sort(shared.begin(), shared.end());
    shared.erase(std::unique(shared.begin(), shared.end()), shared.end());
    for (size_t i = 0; i < shared.size();) {
        std::vector<std::string> names;
        size_t j = i;
        for (; j < shared.size() && shared[j].first == shared[i].first; ++j)
            names.emplace_back(name(entries[shared[j].second]));
        std::sort(names.begin(), names.end());
        collisions.push_back(std::move(names));
        i = j;
    }
}

std::optional<uint32_t> Manifest::find_id(std::string_view name) const
{
    if (m_plain) {
        const PlainEntry* e = find_plain(name);
        return e ? std::optional<uint32_t>(e->id) : std::nullopt;
    }
    const std::vector<Entry>& by_name = sorted().by_name;
    auto it = std::lower_bound(by_name.begin(), by_name.end(), name,
                               [](const Entry& e, std::string_view n) { return e.name < n; });
    if (it != by_name.end() && it->name == name)
        return it->id;
    return std::nullopt;
}

void Manifest::for_each(const std::function<void(std::string_view, uint32_t)>& visit) const
{
    if (m_plain) {
        for (const PlainEntry& e : m_plain->entries)
            visit(m_plain->name(e), e.id);
        return;
    }
    for (const Entry& e : entries())
        visit(e.name, e.id);
}

Manifest Manifest::read_file(const std::string& path, std::vector<std::string>* warnings)
{
    namespace fs = std::filesystem;
    constexpr uintmax_t max_bytes = uintmax_t(1) << 30;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
        throw Error(ErrorKind::Input, path, "manifest is missing or not a regular file");
    if (fs::file_size(path, ec) > max_bytes)
        throw Error(ErrorKind::Input, path, "manifest is larger than 1 GiB");
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    if (!in || !(text << in.rdbuf()))
        throw Error(ErrorKind::Input, path, "manifest cannot be read");
    return parse(text.str(), path, warnings);
}

const std::string* Manifest::find_name(uint32_t id) const
{
    const Sorted& s = sorted();
    auto it = std::lower_bound(s.by_id.begin(), s.by_id.end(), id,
                               [&s](uint32_t idx, uint32_t v) { return s.by_name[idx].id < v; });
    if (it != s.by_id.end() && s.by_name[*it].id == id)
        return &s.by_name[*it].name;
    return nullptr;
}

std::vector<std::vector<std::string>> Manifest::collisions() const
{
    if (m_plain)
        return m_plain->collisions;
    std::vector<std::vector<std::string>> groups;
    const Sorted& s = sorted();
    for (size_t i = 0; i < s.by_id.size();) {
        size_t j = i + 1;
        while (j < s.by_id.size() && s.by_name[s.by_id[j]].id == s.by_name[s.by_id[i]].id)
            ++j;
        if (j - i > 1) {
            std::vector<std::string> names;
            for (size_t k = i; k < j; ++k)
                names.push_back(s.by_name[s.by_id[k]].name);
            groups.push_back(std::move(names));
        }
        i = j;
    }
    return groups;
}

std::string Manifest::to_json() const
{
    // Written here rather than by nlohmann's dump(), which throws on names that are not UTF-8 (the
    // tolerant parser recovers such names from real files) or would replace their bytes: a name
    // must survive byte for byte, because its bytes are what was hashed.
    std::string out = "{";
    for (const Entry& e : entries()) {
        if (out.size() > 1)
            out += ',';
        out += '"';
        for (unsigned char c : e.name) {
            switch (c) {
            case '"': out += "\\\""; break;
            case '\\': out += "\\\\"; break;
            case '\n': out += "\\n"; break;
            case '\r': out += "\\r"; break;
            case '\t': out += "\\t"; break;
            case '\b': out += "\\b"; break;
            case '\f': out += "\\f"; break;
            default:
                if (c < 0x20) {
                    char buf[8];
                    std::snprintf(buf, sizeof buf, "\\u%04x", c);
                    out += buf;
                } else {
                    out += char(c);
                }
            }
        }
        out += "\":\"" + id_hex(e.id) + "\"";
    }
    out += '}';
    return out;
}

namespace {

// Streams a manifest object with nlohmann's SAX interface: it sees duplicate names (a DOM parse
// silently keeps the last) and tolerates non-string values without failing the whole manifest.
class ManifestSax final : public nlohmann::json_sax<nlohmann::json> {
public:
    ManifestSax(std::string_view context, std::vector<std::string>* warnings)
        : m_context(context), m_warnings(warnings)
    {
    }
    std::vector<Manifest::Entry> entries;
    std::string error;

    bool null() override { return value("null"); }
    bool boolean(bool) override { return value("a boolean"); }
    bool number_integer(number_integer_t) override { return value("a number"); }
    bool number_unsigned(number_unsigned_t) override { return value("a number"); }
    bool number_float(number_float_t, const string_t&) override { return value("a number"); }
    bool binary(binary_t&) override { return value("binary"); }
    bool string(string_t& val) override
    {
        if (m_depth == 0)
            return value("a string");
        if (m_depth != 1)
            return true;
        uint32_t bits;
        if (parse_id_hex(val, bits))
            entries.push_back({ m_key, fix_exponent(bits) });
        else
            warn("entry '" + m_key + "': id '" + val + "' is not 8 hex digits; skipped");
        return true;
    }
    bool start_object(std::size_t) override
    {
        if (m_depth == 1)
            warn("entry '" + m_key + "': value is an object, not an id; skipped");
        ++m_depth;
        return true;
    }
    bool end_object() override
    {
        --m_depth;
        return true;
    }
    bool start_array(std::size_t) override
    {
        if (m_depth == 0) {
            error = "manifest is a JSON array, not an object";
            return false;
        }
        if (m_depth == 1)
            warn("entry '" + m_key + "': value is an array, not an id; skipped");
        ++m_depth;
        return true;
    }
    bool end_array() override
    {
        --m_depth;
        return true;
    }
    bool key(string_t& val) override
    {
        if (m_depth == 1)
            m_key = val;
        return true;
    }
    bool parse_error(std::size_t, const std::string&,
                     const nlohmann::detail::exception& ex) override
    {
        error = ex.what();
        return false;
    }

private:
    bool value(const char* what)
    {
        if (m_depth == 0) {
            error = std::string("manifest is ") + what + ", not an object";
            return false;
        }
        if (m_depth == 1)
            warn("entry '" + m_key + "': value is " + what + ", not an id; skipped");
        return true;
    }
    void warn(std::string message)
    {
        if (m_warnings)
            m_warnings->push_back(m_context + ": manifest " + message);
    }
    std::string m_context;
    std::vector<std::string>* m_warnings;
    std::string m_key;
    int m_depth = 0;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

// Decode the JSON escapes that are valid and keep every other byte as written: the names Blender
// writes contain raw quotes and tabs, and those are exactly the bytes that were hashed.
std::string unescape_tolerant(std::string_view raw)
{
    std::string out;
    out.reserve(raw.size());
    for (size_t i = 0; i < raw.size(); ++i) {
        if (raw[i] != '\\' || i + 1 == raw.size()) {
            out += raw[i];
            continue;
        }
        const char c = raw[i + 1];
        const char* simple = nullptr;
        switch (c) {
        case '"': simple = "\""; break;
        case '\\': simple = "\\"; break;
        case '/': simple = "/"; break;
        case 'b': simple = "\b"; break;
        case 'f': simple = "\f"; break;
        case 'n': simple = "\n"; break;
        case 'r': simple = "\r"; break;
        case 't': simple = "\t"; break;
        default: break;
        }
        if (simple) {
            out += simple;
            ++i;
        } else if (c == 'u' && i + 5 < raw.size()) {
            // Let nlohmann decode \uXXXX (and surrogate pairs) from a tiny JSON string.
            size_t len = 6;
            if (i + 11 < raw.size() && raw[i + 6] == '\\' && raw[i + 7] == 'u')
                len = 12;
            try {
                out += nlohmann::json::parse("\"" + std::string(raw.substr(i, len)) + "\"")
                           .get<std::string>();
                i += len - 1;
            } catch (const nlohmann::json::exception&) {
                try {
                    out += nlohmann::json::parse("\"" + std::string(raw.substr(i, 6)) + "\"")
                               .get<std::string>();
                    i += 5;
                } catch (const nlohmann::json::exception&) {
                    out += raw[i];
                }
            }
        } else {
            out += raw[i];
        }
    }
    return out;
}

// The tolerant scanner. Ids are always `"xxxxxxxx"`, so an entry ends at the first
// `":"xxxxxxxx"` followed by `,` or `}`; everything between the previous separator's quote and
// that point is the name, raw quotes included.
std::vector<Manifest::Entry> scan_tolerant(std::string_view text)
{
    std::vector<Manifest::Entry> entries;
    size_t pos = text.find('{');
    if (pos == std::string_view::npos)
        return entries;
    ++pos;
    while (pos < text.size()) {
        while (pos < text.size() && is_space(text[pos]))
            ++pos;
        if (pos >= text.size() || text[pos] != '"')
            break;
        const size_t name_begin = pos + 1;
        bool found = false;
        for (size_t q = text.find('"', name_begin); q != std::string_view::npos;
             q = text.find('"', q + 1)) {
            size_t k = q + 1;
            while (k < text.size() && is_space(text[k]))
                ++k;
            if (k >= text.size() || text[k] != ':')
                continue;
            ++k;
            while (k < text.size() && is_space(text[k]))
                ++k;
            uint32_t bits;
            if (k + 10 > text.size() || text[k] != '"' || text[k + 9] != '"'
                || !parse_id_hex(text.substr(k + 1, 8), bits))
                continue;
            size_t end = k + 10;
            while (end < text.size() && is_space(text[end]))
                ++end;
            if (end < text.size() && text[end] != ',' && text[end] != '}')
                continue;
            entries.push_back(
                { unescape_tolerant(text.substr(name_begin, q - name_begin)), fix_exponent(bits) });
            pos = end + 1;
            found = true;
            break;
        }
        if (!found)
            break;
    }
    return entries;
}

size_t skip_space(std::string_view text, size_t pos)
{
    while (pos < text.size() && is_space(text[pos]))
        ++pos;
    return pos;
}

// The warning of a manifest that names `repeats` names again (both parsers keep the first id).
std::string repeats_warning(std::string_view context, size_t repeats)
{
    return std::string(context) + ": manifest lists " + std::to_string(repeats)
           + " name(s) more than once; the first id of each is kept";
}

// A name plain JSON spells byte for byte: printable ASCII, no quote, no backslash.
bool is_plain_name(std::string_view name)
{
    for (char c : name)
        if (c < 0x20 || c > 0x7e || c == '\\')
            return false;
    return true;
}

}  // namespace

// One pass over text of the form { "name" : "xxxxxxxx" , ... }, names plain (is_plain_name):
// it is valid JSON whose strict parse gives exactly these names and ids, in this order.
std::optional<Manifest> Manifest::parse_plain(const std::shared_ptr<const std::string>& text,
                                              std::string_view context,
                                              std::vector<std::string>* warnings)
{
    const std::string_view json(*text);
    Manifest m;
    std::vector<PlainEntry> plain;
    size_t pos = skip_space(json, 0);
    if (pos == json.size() || json[pos] != '{')
        return std::nullopt;
    pos = skip_space(json, pos + 1);
    bool more = pos < json.size() && json[pos] == '"';
    while (more) {
        const size_t name_begin = pos + 1;
        const size_t name_end = json.find('"', name_begin);
        if (name_end == std::string_view::npos || name_end - name_begin > UINT32_MAX
            || !is_plain_name(json.substr(name_begin, name_end - name_begin)))
            return std::nullopt;
        pos = skip_space(json, name_end + 1);
        if (pos == json.size() || json[pos] != ':')
            return std::nullopt;
        pos = skip_space(json, pos + 1);
        uint32_t bits;
        if (pos + 10 > json.size() || json[pos] != '"' || json[pos + 9] != '"'
            || !parse_id_hex(json.substr(pos + 1, 8), bits))
            return std::nullopt;
        plain.push_back({ name_begin, uint32_t(name_end - name_begin), fix_exponent(bits) });
        pos = skip_space(json, pos + 10);
        more = pos < json.size() && json[pos] == ',';
        if (more)
            pos = skip_space(json, pos + 1);
    }
    if (pos == json.size() || json[pos] != '}' || skip_space(json, pos + 1) != json.size())
        return std::nullopt;
    auto index = std::make_shared<Plain>();
    index->text = text;
    const size_t repeats = index->index(std::move(plain));
    m.m_plain = std::move(index);
    m.m_sorted = std::make_shared<Sorted>();
    if (repeats && warnings)
        warnings->push_back(repeats_warning(context, repeats));
    return m;
}

Manifest Manifest::parse(std::string_view json, std::string_view context,
                         std::vector<std::string>* warnings)
{
    return parse(std::make_shared<const std::string>(json), context, warnings);
}

Manifest Manifest::parse(std::shared_ptr<const std::string> text, std::string_view context,
                         std::vector<std::string>* warnings)
{
    if (std::optional<Manifest> plain = parse_plain(text, context, warnings))
        return std::move(*plain);
    const std::string_view json(*text);
    const std::string ctx(context);
    std::vector<std::string> strict_warnings;
    ManifestSax sax(ctx, &strict_warnings);
    const bool ok = nlohmann::json::sax_parse(json.begin(), json.end(), &sax);
    if (ok) {
        if (warnings)
            warnings->insert(warnings->end(), strict_warnings.begin(), strict_warnings.end());
        const size_t n = sax.entries.size();
        Manifest m(std::move(sax.entries));
        if (warnings && m.size() != n)
            warnings->push_back(repeats_warning(ctx, n - m.size()));
        return m;
    }
    std::vector<Entry> recovered = scan_tolerant(json);
    if (recovered.empty()) {
        if (json.find_first_not_of(" \t\r\n") == std::string_view::npos) {
            if (warnings)
                warnings->push_back(ctx + ": manifest is empty");
            return Manifest();
        }
        throw Error(ErrorKind::Format, ctx, "manifest is not valid JSON and no entry could be recovered ("
                             + sax.error + ")");
    }
    if (warnings)
        warnings->push_back(ctx + ": manifest is not valid JSON (" + sax.error
                            + "); recovered " + std::to_string(recovered.size())
                            + " name(s) with the tolerant parser");
    return Manifest(std::move(recovered));
}

}  // namespace idmatte
