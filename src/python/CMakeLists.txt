# The Python module `roctomap` (pybind11): a thin front-end over the pipeline
# and the libraries below it, built for Debian's interpreter (/usr/bin/python3,
# the one with numpy that the tests use). The package folder
# BUILD/python/roctomap holds __init__.py and the extension _roctomap, so
# PYTHONPATH=BUILD/python imports it from the build tree; `cmake --install`
# puts the same folder under PREFIX/lib/python3.X/dist-packages (Debian's
# layout: /usr/local is on Debian's sys.path).
find_program(ROCTOMAP_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT ROCTOMAP_SYSTEM_PYTHON)
  message(FATAL_ERROR "ROCTOMAP_PYTHON needs /usr/bin/python3 (or -DROCTOMAP_PYTHON=OFF)")
endif()
set(Python_EXECUTABLE ${ROCTOMAP_SYSTEM_PYTHON})
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 REQUIRED CONFIG)

# A shared object links the static libraries: they are built position independent.
set_target_properties(roctomap_core roctomap_nn roctomap_data roctomap_mapping roctomap_sim roctomap_train
                      roctomap_pipeline PROPERTIES POSITION_INDEPENDENT_CODE ON)

set(ROCTOMAP_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/roctomap)
file(GLOB ROCTOMAP_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
# NO_EXTRAS: no LTO (the static libraries are not built for it) and no strip.
pybind11_add_module(_roctomap MODULE NO_EXTRAS ${ROCTOMAP_PYTHON_SOURCES})
target_link_libraries(_roctomap PRIVATE roctomap_pipeline roctomap_train roctomap_mapping roctomap_data roctomap_nn
                      roctomap_core roctomap_options)
set_target_properties(_roctomap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ROCTOMAP_PYTHON_PACKAGE_DIR})
add_custom_target(roctomap_python DEPENDS _roctomap)  # the module by a name of ours

# The pure-Python part of the package, next to the extension (copied again
# whenever it changes: configure_file makes it a configure dependency).
file(GLOB ROCTOMAP_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/roctomap/*.py)
foreach(f ${ROCTOMAP_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${ROCTOMAP_PYTHON_PACKAGE_DIR}/${name} COPYONLY)
endforeach()

set(ROCTOMAP_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where cmake --install puts the package roctomap, relative to the prefix")
install(TARGETS _roctomap LIBRARY DESTINATION ${ROCTOMAP_PYTHON_INSTALL_DIR}/roctomap)
install(FILES ${ROCTOMAP_PYTHON_FILES} DESTINATION ${ROCTOMAP_PYTHON_INSTALL_DIR}/roctomap)
