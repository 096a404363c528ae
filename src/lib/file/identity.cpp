// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// FileIdentity: what tells a file re-rendered at the same path from the one read before, and
// whether two paths name one file.
#include <idmatte/error.h>
#include <idmatte/file_identity.h>
#include <idmatte/output.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <sys/stat.h>

namespace idmatte {

namespace {
FileIdentity from_stat(const struct stat& st, const std::string& path)
{
    FileIdentity id;
    id.path = path;
    id.size = uint64_t(st.st_size);
    id.inode = uint64_t(st.st_ino);
    id.device = uint64_t(st.st_dev);
    id.mtime_ns = int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
    id.ctime_ns = int64_t(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec;
    return id;
}
}  // namespace

FileIdentity FileIdentity::of(const std::string& path)
{
    struct stat st;
    if (::stat(path.c_str(), &st) != 0)
        throw Error(ErrorKind::Input, path, errno == ENOENT ? std::string("no such file")
                                          : std::string("cannot stat: ") + std::strerror(errno));
    return from_stat(st, path);
}

FileIdentity FileIdentity::of_descriptor(int fd, const std::string& path)
{
    struct stat st;
    if (::fstat(fd, &st) != 0)
        throw Error(ErrorKind::Input, path, std::string("cannot stat: ") + std::strerror(errno));
    return from_stat(st, path);
}

std::string FileIdentity::fingerprint() const
{
    // Numbers first, the path last: a path may contain any separator.
    return std::to_string(device) + ":" + std::to_string(inode) + ":" + std::to_string(size) + ":"
           + std::to_string(mtime_ns) + ":" + std::to_string(ctime_ns) + ":" + path;
}

bool same_file(const std::string& a, const std::string& b)
{
    struct stat sa, sb;
    if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
        return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
    std::error_code ec;
    const auto normal = [&](const std::string& p) {
        return std::filesystem::absolute(p, ec).lexically_normal();
    };
    return normal(a) == normal(b);
}

}  // namespace idmatte
