# Finds the libraries idmatte builds on, and repairs what Debian's packages get wrong (the repair
# lives in idmatte_imported_fixes.cmake, which the installed idmatteConfig.cmake runs too).

find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Threads REQUIRED)
include(${CMAKE_CURRENT_LIST_DIR}/idmatte_imported_fixes.cmake)

# Debian's OpenColorIO ships no usable CMake config: make idmatte::OpenColorIO from pkg-config.
# Only the nodes link it, privately: no host needs it, so the installed config never looks.
if(NOT TARGET idmatte::OpenColorIO)
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(idmatte_OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
    add_library(idmatte::OpenColorIO INTERFACE IMPORTED)
    target_link_libraries(idmatte::OpenColorIO INTERFACE PkgConfig::idmatte_OCIO)
endif()
