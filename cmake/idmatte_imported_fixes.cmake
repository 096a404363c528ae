# Repairs of what Debian's packages get wrong, applied after OpenImageIO has been found. Included
# by the build (cmake/idmatte_deps.cmake) and by the installed idmatteConfig.cmake, so the build
# tree and a host application see the same targets.

# Debian's OpenImageIO target lists /usr/include/opencv4 even without OpenCV installed, and CMake
# refuses a non-existent include dir: keep only the directories that exist.
foreach(_idmatte_tgt OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
    if(TARGET ${_idmatte_tgt})
        get_target_property(_idmatte_dirs ${_idmatte_tgt} INTERFACE_INCLUDE_DIRECTORIES)
        if(_idmatte_dirs)
            set(_idmatte_kept)
            foreach(_idmatte_d ${_idmatte_dirs})
                if(EXISTS "${_idmatte_d}" OR _idmatte_d MATCHES "^\\$<")
                    list(APPEND _idmatte_kept "${_idmatte_d}")
                endif()
            endforeach()
            set_target_properties(${_idmatte_tgt} PROPERTIES
                INTERFACE_INCLUDE_DIRECTORIES "${_idmatte_kept}")
        endif()
    endif()
endforeach()
