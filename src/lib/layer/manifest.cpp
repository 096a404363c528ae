// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
#include <idmatte/error.h>
#include <idmatte/hash.h>
#include <idmatte/manifest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

namespace idmatte {

Manifest::Manifest(std::vector<Entry> entries)
{
    // Stable sort keeps the first occurrence of a name first, then unique() drops the rest.
    std::stable_sort(entries.begin(), entries.end(),
                     [](const Entry& a, const Entry& b) { return a.name < b.name; });
    entries.erase(std::unique(entries.begin(), entries.end(),
                              [](const Entry& a, const Entry& b) { return a.name == b.name; }),
                  entries.end());
    m_by_name = std::move(entries);
    m_by_id.resize(m_by_name.size());
    std::iota(m_by_id.begin(), m_by_id.end(), 0u);
    std::sort(m_by_id.begin(), m_by_id.end(), [this](uint32_t a, uint32_t b) {
        return m_by_name[a].id != m_by_name[b].id ? m_by_name[a].id < m_by_name[b].id : a < b;
    });
}

std::optional<uint32_t> Manifest::find_id(std::string_view name) const
{
    auto it = std::lower_bound(m_by_name.begin(), m_by_name.end(), name,
                               [](const Entry& e, std::string_view n) { return e.name < n; });
    if (it != m_by_name.end() && it->name == name)
        return it->id;
    return std::nullopt;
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
    auto it = std::lower_bound(m_by_id.begin(), m_by_id.end(), id,
                               [this](uint32_t idx, uint32_t v) { return m_by_name[idx].id < v; });
    if (it != m_by_id.end() && m_by_name[*it].id == id)
        return &m_by_name[*it].name;
    return nullptr;
}

std::vector<std::vector<std::string>> Manifest::collisions() const
{
    std::vector<std::vector<std::string>> groups;
    for (size_t i = 0; i < m_by_id.size();) {
        size_t j = i + 1;
        while (j < m_by_id.size() && m_by_name[m_by_id[j]].id == m_by_name[m_by_id[i]].id)
            ++j;
        if (j - i > 1) {
            std::vector<std::string> names;
            for (size_t k = i; k < j; ++k)
                names.push_back(m_by_name[m_by_id[k]].name);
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
    for (const Entry& e : m_by_name) {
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

}  // namespace

Manifest Manifest::parse(std::string_view json, std::string_view context,
                         std::vector<std::string>* warnings)
{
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
            warnings->push_back(ctx + ": manifest lists " + std::to_string(n - m.size())
                                + " name(s) more than once; the first id of each is kept");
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
