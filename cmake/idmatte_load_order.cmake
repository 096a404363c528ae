# Start-up time: Debian's libOpenImageIO pulls in about 260 shared libraries (its format plugins
# and theirs: OpenVDB, GDAL, Xerces, GEOS, ...), and the dynamic loader binds every symbol they
# import by walking the libraries in load order until one defines it. The few that bind tens of
# thousands of their own symbols that way (libopenvdb alone: 57,000) sit deep in that order, so
# each of their lookups walks ~150 libraries first: most of the start-up of the command and of
# `import idmatte`, before any work (62 M cycles of relocation for `idmatte --version`, by
# LD_DEBUG=statistics; 32 M with this). Naming them first in libidmatte's DT_NEEDED puts them
# near the front of the order; nothing else changes (they are loaded anyway, and define what
# they defined before).
#
# idmatte_load_heavy_dependencies_first(target): for a shared library linking OpenImageIO.
function(idmatte_load_heavy_dependencies_first target)
    if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR NOT BUILD_SHARED_LIBS)
        return()
    endif()
    find_program(IDMATTE_LDD ldd)
    find_library(IDMATTE_OIIO_LIBRARY NAMES OpenImageIO)
    if(NOT IDMATTE_LDD OR NOT IDMATTE_OIIO_LIBRARY)
        return()
    endif()
    execute_process(COMMAND ${IDMATTE_LDD} ${IDMATTE_OIIO_LIBRARY} OUTPUT_VARIABLE deps
                    RESULT_VARIABLE rc ERROR_QUIET)
    if(NOT rc EQUAL 0)
        return()
    endif()
    # The heaviest self-binders of Debian 12's OpenImageIO 2.4 closure (LD_DEBUG=bindings).
    set(heavy)
    foreach(name openvdb xerces-c gdal geos)
        if(deps MATCHES "[\t ]lib${name}[-.0-9]*\\.so[.0-9]* => ([^ \t\n]+)")
            list(APPEND heavy "${CMAKE_MATCH_1}")
        endif()
    endforeach()
    if(heavy)
        message(STATUS "idmatte: loading first (start-up time): ${heavy}")
        target_link_options(${target} PRIVATE "LINKER:--push-state,--no-as-needed" ${heavy}
                                              "LINKER:--pop-state")
    endif()
endfunction()
