// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// `idmatte view`: the browser viewer is the Python package idmatte.view (a server over the
// nodes); the command only finds that package and hands the process over to Python, so there
// is one viewer, started two ways.
#include "cli.h"

#include <OpenImageIO/sysutil.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;

namespace idmatte::cli {

namespace {

/// The folder holding the idmatte package: the build tree's python/ next to bin/, or the
/// install prefix's site-packages; empty when neither has it (an installed wheel may still).
std::string package_root()
{
    const fs::path exe_dir = fs::path(OIIO::Sysutil::this_program_path()).parent_path();
    const fs::path candidates[] = {
        exe_dir / ".." / "python",
#ifdef IDMATTE_PYTHON_INSTALL_DIR
        exe_dir / ".." / fs::path(IDMATTE_PYTHON_INSTALL_DIR).parent_path(),
#endif
    };
    std::error_code ec;
    for (const fs::path& c : candidates)
        if (fs::exists(c / "idmatte" / "view" / "__main__.py", ec))
            return fs::weakly_canonical(c, ec).string();
    return {};
}

}  // namespace

int run_view(int argc, char** argv)
{
#ifdef IDMATTE_PYTHON
    const char* python = IDMATTE_PYTHON;  // the interpreter the bindings were built for
#else
    const char* python = "python3";
#endif
    const std::string root = package_root();
    if (!root.empty()) {
        const char* old = std::getenv("PYTHONPATH");
        const std::string path = old && *old ? root + ":" + old : root;
        setenv("PYTHONPATH", path.c_str(), 1);
    }
    std::vector<char*> args = {const_cast<char*>(python), const_cast<char*>("-m"),
                               const_cast<char*>("idmatte.view")};
    for (int i = 1; i < argc; ++i)
        args.push_back(argv[i]);
    args.push_back(nullptr);
    execvp(python, args.data());
    std::fprintf(stderr, "idmatte: error: view: cannot run %s: %s\n", python,
                 std::strerror(errno));
    return 2;
}

}  // namespace idmatte::cli
