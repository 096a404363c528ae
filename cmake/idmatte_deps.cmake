# Finds the libraries idmatte builds on, and repairs what Debian's packages get wrong (the repair
# lives in idmatte_imported_fixes.cmake, which the installed idmatteConfig.cmake runs too).

find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Threads REQUIRED)
include(${CMAKE_CURRENT_LIST_DIR}/idmatte_imported_fixes.cmake)
