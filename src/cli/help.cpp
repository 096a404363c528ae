// Copyright idmatte contributors. SPDX-License-Identifier: BSD-3-Clause
// The text of `idmatte --help`: the command table's own help, then the rules that hold for all.
#include "steps.h"

#include <sstream>

namespace idmatte::cli {

namespace {

// The rules that hold for every command, after the table's own help.
const char* const rules = R"(
Coordinates: --pick X,Y uses OpenImageIO's pixel coordinates: x from the left, and
y counts DOWN from the top of the image. --pick X,Y:origin=bottom counts y up from the bottom,
as Nuke does. A pixel outside the image is an error naming the image's size.

Lists: a name the manifest lacks (still matched by its hash, as in Nuke), a list that selects no
pixel, and an empty list are warnings; --strict makes them errors. A raw id is <number> (the
float, <0.25>) or <0x> and 8 hex digits (the bits, as --info prints ids: <0x3f800000>); a
malformed one (<zzz>, <>, <3f800000>) is an error. A result that no -o writes is an error.

Sequences: INPUT, -o and --render paths may hold one frame token: #### or @@@@ (one digit per
character, Nuke style; unlike oiiotool, # is ONE digit), %04d, or %d. Without --frames, the
frames are the files on disk that match the input pattern. Frames run in parallel; each frame is
read once for every output of the chain.

Outputs: written to a temporary file in the target folder and renamed, so no half-written file
ever has the final name (also on SIGINT/SIGTERM). An output that is an input is refused. An
existing output IS overwritten: writing it with -o is the explicit request (as with oiiotool);
use --skip-existing to leave finished frames alone. EXR outputs are float and keep the data and
display windows; a matte is one channel "A" with idmatte/matte_list and idmatte/layer in the
header. PNG, TIFF and JPEG are expanded to the display window; colour images go through an
OpenColorIO display transform ($OCIO, else the config shipped next to the binary), mattes and
other data are written as they are.

--info:format=json prints one object: {"file", "subimages": [{"index", "name", "nchannels",
"tiled", "data_window", "display_window"}], "layers": [{"name", "key", "subimage", "hash",
"conversion", "depth", "channels", "id_channel_type", "manifest": {"source" (inline, sidecar or
none), "path", "names", "ids", with :names=1 or -v "entries": {name: id_hex}, with :tree=1 "tree":
{"count", "children": {name: {"path", "count", "is_name", "children"}}}}, "data_window", "display_window", "warnings"}], "warnings", and
with :check=1 "problems"}. Windows are {"x", "y", "width", "height"}; absent values are null.

Exit codes: 0 ok (warnings may be printed); 1 some frames failed (the rest were written), an
output could not be written, or --info:check=1 found problems; 2 bad usage or an unreadable
input. Errors are one line each on stderr, naming the file and the problem.

Examples:
  idmatte render.exr --info
  idmatte render.exr --info:format=json:check=1
  idmatte render.exr --layer CryptoObject --matte 'bunny*, "comma, inside", <0.25>' -o matte.exr
  idmatte render.exr --layer CryptoObject --matte-file names.txt --invert -o holdout.exr
  idmatte render.exr --layer CryptoObject --matte 'bunny1:*' --premult -o bunny_rgba.exr
  idmatte render.exr --layer CryptoObject --keyable -o keyable.exr
  idmatte render.exr --layer CryptoObject --preview -o:compression=dwaa:45 preview.exr
  idmatte -n 'shot.####.exr' --frames 1-3 --matte 'hero*' -o 'matte.####.exr'
  idmatte render.exr --layer CryptoObject --preview:mode=edges:highlight='bunny1:*' -o p.png
  idmatte render.exr --layer CryptoObject --pick 120,45
  idmatte render.exr --layer CryptoObject --pick 120,1034:origin=bottom
  idmatte render.exr --layer CryptoObject --matte 'a, b' --pick 120,45:mode=remove:format=json
  idmatte render.exr --layer CryptoObject --decrypt -o all.exr
  idmatte render.exr --layer CryptoObject --decrypt:split=1 -o 'mattes/{name}.exr'
  idmatte render.exr --layer CryptoObject --matte a -o a.exr --matte b -o b.exr --keyable -o k.exr
  idmatte --render scene.json -o render.exr --layer CryptoObject --matte 'bunny*' -o bunny.exr
  idmatte 'shot.####.exr' --frames 1-240 --layer CryptoObject --matte 'hero*' -o 'matte.####.exr'
  idmatte 'shot.%04d.exr' --frames 1-240x2 --chunk 3/10 --matte 'hero*' -o 'out/m.%04d.exr'
)";

}  // namespace

std::string help_text()
{
    std::ostringstream h;
    h << "idmatte " << version()
      << ": mattes and images from ranked ID-coverage (Cryptomatte) EXRs.\n\n"
         "Usage: idmatte [options] INPUT command... -o OUTPUT [command... -o OUTPUT]...\n"
         "Arguments are read left to right, as oiiotool does: an input, then commands that make\n"
         "a result, then -o to write it. Modifiers follow a colon and combine:\n"
         "--op:name=value:name2=value (for -o too: -o:type=half PATH). An input alone prints\n"
         "its --info.\n"
         "idmatte view INPUT [--frames LIST] [--port N] [--save-dir DIR] keys and grades INPUT\n"
         "in a browser (a local server; idmatte view --help for more).\n\n"
         "Commands:\n";
    auto option_line = [&](const Command& c) {
        std::string head = std::string("  ") + c.name + (c.alias ? std::string(", ") + c.alias : "")
                           + (c.arg_name ? std::string(" ") + c.arg_name : "");
        h << head;
        if (head.size() < 24)
            h << std::string(24 - head.size(), ' ');
        else
            h << "\n" << std::string(24, ' ');
        h << c.help << "\n";
        for (const ModifierHelp& m : c.modifiers)
            h << std::string(26, ' ') << ":" << m.name << "=  " << m.help << "\n";
    };
    for (const Command& c : command_table())
        if (!c.global)
            option_line(c);
    h << "\nOptions:\n";
    for (const Command& c : command_table())
        if (c.global)
            option_line(c);
    h << rules;
    return h.str();
}

}  // namespace idmatte::cli
