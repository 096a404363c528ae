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
        idmatte::WriteImageOptions out;                                // atomic, no time stamp
        idmatte::set_matte_metadata(out.attributes, *layer, argv[3]);  // the list, the source
        out.protect = argv[1];                                         // never the input
        idmatte::write_image(matte, argv[4], out);
    } catch (const idmatte::Error& e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    return 0;
}
