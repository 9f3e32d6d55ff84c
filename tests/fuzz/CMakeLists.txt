# libFuzzer targets for every reader of files we do not write ourselves
# (ROCTOMAP_FUZZ=ON, clang only). Each target is tests/fuzz/fuzz_NAME.cpp with
# a seed corpus in tests/fuzz/corpus/NAME/; tests/fuzz/run.sh runs them all
# for a fixed time each.
file(GLOB ROCTOMAP_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
add_custom_target(fuzzers)
foreach(src ${ROCTOMAP_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE roctomap_mapping roctomap_data roctomap_nn hdf5::hdf5 ${HDF5_C_LIBRARIES})
  target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endforeach()

