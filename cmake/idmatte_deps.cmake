# Finds the libraries idmatte builds on, and repairs what Debian's packages get wrong.

find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Threads REQUIRED)

# Debian's OpenImageIO target lists /usr/include/opencv4 even without OpenCV installed, and CMake
# refuses a non-existent include dir: keep only the directories that exist.
foreach(_tgt OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
    if(TARGET ${_tgt})
        get_target_property(_dirs ${_tgt} INTERFACE_INCLUDE_DIRECTORIES)
        if(_dirs)
            set(_kept)
            foreach(_d ${_dirs})
                if(EXISTS "${_d}" OR _d MATCHES "^\\$<")
                    list(APPEND _kept "${_d}")
                endif()
            endforeach()
            set_target_properties(${_tgt} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
        endif()
    endif()
endforeach()

# Debian's OpenColorIO ships no usable CMake config: make an imported target from pkg-config.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO>=2.1)
if(NOT TARGET idmatte::OpenColorIO)
    add_library(idmatte::OpenColorIO INTERFACE IMPORTED)
    target_link_libraries(idmatte::OpenColorIO INTERFACE PkgConfig::OCIO)
endif()
