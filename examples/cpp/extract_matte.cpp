// Extract one matte from a Cryptomatte EXR with the idmatte C++ API.
//   extract_matte IN.exr LAYER 'LIST' OUT.exr
#include <idmatte/idmatte.h>

#include <cstdio>

int main(int argc, char** argv)
{
    if (argc != 5) {
        std::fprintf(stderr, "usage: %s IN.exr LAYER LIST OUT.exr\n", argv[0]);
        return 2;
    }
    try {
        idmatte::FileRef file = idmatte::File::open(argv[1]);        // headers only
        idmatte::LayerRef layer = file->layer(argv[2]);               // exact name or suffix
        idmatte::Selection sel = layer->select(argv[3]);              // list -> sorted id bits
        OIIO::ImageBuf matte = idmatte::matte(*layer, sel);  // "A", streamed from the file
        std::printf("%s: %zu id(s) selected in layer %s (%d ranks)\n", argv[1], sel.size(),
                    layer->name().c_str(), layer->depth());
        // Atomic, no time stamp, the list and the source in the header; never over the
        // layer's own file (OutputOptions::overwrite_input would allow it).
        idmatte::write_matte(matte, *layer, argv[3], argv[4]);
    } catch (const idmatte::Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    return 0;
}
