// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// idmatte: the command. Parse, plan (all usage errors before any work), run, exit code.
#include "cli.h"

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/oiioversion.h>

#include <cstdio>
#include <string_view>

int main(int argc, char** argv)
{
    using namespace idmatte::cli;
    if (argc >= 2 && std::string_view(argv[1]) == "view")
        return run_view(argc - 1, argv + 1);  // the browser viewer lives in Python
    install_signal_handlers();
    try {
        CommandLine cl = parse_command_line(argc, argv);
        if (cl.options.help) {
            std::fputs(help_text().c_str(), stdout);
            return 0;
        }
        if (cl.options.version) {
            // OpenColorIO is used through OpenImageIO: report the version it was built with.
            const std::string ocio(OIIO::get_string_attribute("opencolorio_version"));
            std::printf("idmatte %s (OpenImageIO %s, OpenColorIO %s)\n", idmatte::version(),
                        OIIO_VERSION_STRING, ocio.c_str());
            return 0;
        }
        if (cl.chain.empty()) {
            std::fputs("usage: idmatte INPUT command... -o OUTPUT   (idmatte --help for more)\n",
                       stderr);
            return 2;
        }
        for (const std::string& w : plan_chain(cl))
            if (cl.options.verbosity > 0)
                std::fprintf(stderr, "idmatte: warning: %s\n", idmatte::one_line(w).c_str());
        return run_batch(cl);
    } catch (const idmatte::Error& e) {
        // Usage errors, and anything planning found wrong: nothing has been read or written.
        std::fprintf(stderr, "idmatte: error: %s\n", e.what());
        return exit_code(e.kind(), false);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "idmatte: error: %s\n", idmatte::one_line(e.what()).c_str());
        return 2;
    }
}
