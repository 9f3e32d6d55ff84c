find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<area>/test_*.cpp is one test executable; its cases are discovered by CTest.
# Under ThreadSanitizer only the engine's tests are built (docs/DESIGN.md, "Sanitizers").
if(ROCTOMAP_TSAN)
  file(GLOB ROCTOMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nn/test_*.cpp)
  set(ROCTOMAP_TEST_LIBS roctomap_nn)
else()
  file(GLOB ROCTOMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
  list(FILTER ROCTOMAP_TEST_SOURCES EXCLUDE REGEX "/rosbag/")  # below, with the ROS libraries
  set(ROCTOMAP_TEST_LIBS roctomap_pipeline roctomap_odometry roctomap_mapping roctomap_nn roctomap_train roctomap_data roctomap_sim roctomap_core)
endif()
foreach(src ${ROCTOMAP_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${ROCTOMAP_TEST_LIBS} GTest::gtest GTest::gtest_main
                        hdf5::hdf5 ${HDF5_C_LIBRARIES})
  target_include_directories(${name} PRIVATE ${HDF5_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ROCTOMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             ROCTOMAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
                             ROCTOMAP_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # Tests run two at a time on two cores: OpenMP threads must not spin-wait.
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endforeach()

# Our PCD / PLY readers are compared with PCL's.
if(TARGET test_point_cloud_parse)
  target_include_directories(test_point_cloud_parse PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(test_point_cloud_parse PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(test_point_cloud_parse PRIVATE ${PCL_LIBRARIES})
endif()

if(ROCTOMAP_TSAN)
  return()  # the engine's unit tests only
endif()

# The bag importer: test bags written with the rosbag API (a C++17 helper, as
# ROS 1's message headers need) and read back through `roctomap import bag`'s job.
if(TARGET roctomap_rosbag)
  add_library(roctomap_test_bag_writer STATIC rosbag/bag_writer.cpp)
  set_target_properties(roctomap_test_bag_writer PROPERTIES CXX_STANDARD 17)
  target_include_directories(roctomap_test_bag_writer SYSTEM PRIVATE ${ROCTOMAP_ROS_INCLUDE_DIRS})
  target_include_directories(roctomap_test_bag_writer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(roctomap_test_bag_writer PUBLIC roctomap_data PRIVATE ${ROCTOMAP_ROS_LIBRARIES})
  add_executable(test_bag_import rosbag/test_bag_import.cpp)
  target_link_libraries(test_bag_import PRIVATE roctomap_test_bag_writer roctomap_rosbag ${ROCTOMAP_TEST_LIBS}
                        GTest::gtest GTest::gtest_main)
  target_include_directories(test_bag_import PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_bag_import PRIVATE ROCTOMAP_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  add_executable(make_test_bag rosbag/make_test_bag.cpp)
  target_link_libraries(make_test_bag PRIVATE roctomap_test_bag_writer roctomap_data)
  gtest_discover_tests(test_bag_import WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
endif()

# Python tests (PyTorch references); each script is one CTest test.
find_program(ROCTOMAP_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
file(GLOB ROCTOMAP_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
list(FILTER ROCTOMAP_PY_TESTS EXCLUDE REGEX "/test_module_[^/]*$")  # pytest files, below
foreach(src ${ROCTOMAP_PY_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME py_${name} COMMAND ${ROCTOMAP_SYSTEM_PYTHON} ${src} --build-dir ${PROJECT_BINARY_DIR}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()

# The Python module (src/python): each tests/python/test_module_*.py is one
# pytest run (skipped, 77, without pytest), on the module of the build tree.
if(TARGET _roctomap)
  file(GLOB ROCTOMAP_PY_MODULE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module_*.py)
  foreach(src ${ROCTOMAP_PY_MODULE_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_test(NAME py_${name}
             COMMAND bash -c "\"$0\" -c 'import pytest' 2> /dev/null || exit 77; exec \"$0\" -m pytest -q -p no:cacheprovider \"$1\""
                     ${ROCTOMAP_SYSTEM_PYTHON} ${src}
             WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    set_tests_properties(py_${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;ROCTOMAP_BINARY=$<TARGET_FILE:roctomap>;ROCTOMAP_DUMP_REFERENCE=$<TARGET_FILE:dump_reference>;ROCTOMAP_SHARED_DATA_DIR=${PROJECT_SOURCE_DIR}/../shared/data;OMP_WAIT_POLICY=PASSIVE;MPLBACKEND=Agg")
  endforeach()
  # cmake --install puts an importable package under the prefix.
  add_test(NAME py_module_install COMMAND bash -c "d=$(mktemp -d) && \"$0\" --install \"$1\" --prefix $d > /dev/null && PYTHONPATH=$d/$2 \"$3\" -c 'import sys, roctomap; assert roctomap.__file__.startswith(sys.argv[1]), roctomap.__file__; roctomap.MapConfig()' $d; r=$?; rm -rf $d; exit $r"
           ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR} ${ROCTOMAP_PYTHON_INSTALL_DIR} ${ROCTOMAP_SYSTEM_PYTHON})
endif()

# Writes the models, inputs and results that tests/python/test_torch_reference.py
# replays in PyTorch.
add_executable(dump_reference reference/dump_reference.cpp)
target_link_libraries(dump_reference PRIVATE roctomap_nn)

# Writes the bundle and runtime outputs that tests/python/test_bundle_reference.py
# replays with tools/load_bundle.py.
add_executable(dump_bundle_reference reference/dump_bundle_reference.cpp)
target_link_libraries(dump_bundle_reference PRIVATE roctomap_mapping roctomap_train roctomap_nn)
# roctomap export on the reference weights: a full bundle and a bayes-only one.
add_test(NAME cli_export_bundle COMMAND bash -c "d=$(mktemp -d) && $<TARGET_FILE:dump_reference> --out $d > /dev/null && $<TARGET_FILE:roctomap> export --detector $d/pointnet.h5 --fusion $d/lstm.h5 --out $d/bundle.h5 && test -s $d/bundle.h5 && $<TARGET_FILE:roctomap> export --detector $d/pointnet.h5 --fusion-type bayes --out $d/bayes.h5 && test -s $d/bayes.h5 && ! $<TARGET_FILE:roctomap> export --detector $d/pointnet.h5 --out $d/no.h5 2> /dev/null; r=$?; rm -rf $d; exit $r")

# The command line, end to end.
add_test(NAME cli_help COMMAND roctomap --help)
add_test(NAME cli_train_detector_help COMMAND roctomap train detector --help)
add_test(NAME cli_smoke_train_detector COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/smoke_train_detector.sh $<TARGET_FILE:roctomap>)
set_tests_properties(cli_smoke_train_detector PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
add_test(NAME cli_simulate_groundtruth_tiny COMMAND bash -c "d=$(mktemp -d) && $<TARGET_FILE:roctomap> simulate --out $d/sim --days 2 --scans-per-day 3 --azimuth-steps 128 && test -s $d/sim/summary.json && test -s $d/sim/bev_day01.png && test -s $d/sim/sequences/02/poses.txt && $<TARGET_FILE:roctomap> groundtruth --data $d/sim --day 02 --out $d/gt02.ply && test -s $d/gt02.ply && grep -q resolution $d/gt02.ply.json; r=$?; rm -rf $d; exit $r")
set_tests_properties(cli_simulate_groundtruth_tiny PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
add_test(NAME cli_smoke_eval_detector COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/smoke_eval_detector.sh $<TARGET_FILE:roctomap> ${PROJECT_SOURCE_DIR}/../shared/data/kitti_object/training)
set_tests_properties(cli_smoke_eval_detector PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 300)
add_test(NAME cli_crash_resume_train COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/crash_resume_train.sh $<TARGET_FILE:roctomap> 3)
add_test(NAME cli_crash_resume_train_fusion COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/crash_resume_train.sh $<TARGET_FILE:roctomap> 3 fusion)
set_tests_properties(cli_crash_resume_train cli_crash_resume_train_fusion PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
# With the ROS libraries, bad_input.sh and import_map.sh also write bags (make_test_bag).
set(ROCTOMAP_MAKE_TEST_BAG "")
if(TARGET make_test_bag)
  set(ROCTOMAP_MAKE_TEST_BAG $<TARGET_FILE:make_test_bag>)
endif()
add_test(NAME cli_bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh $<TARGET_FILE:roctomap> ${ROCTOMAP_MAKE_TEST_BAG})
add_test(NAME cli_experiment_tiny COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/experiment_tiny.sh $<TARGET_FILE:roctomap>)
set_tests_properties(cli_bad_input cli_experiment_tiny PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 900)
add_test(NAME cli_import_map COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/import_map.sh $<TARGET_FILE:roctomap>
         ${PROJECT_SOURCE_DIR}/../shared/data/kitti_raw/2011_09_26/2011_09_26_drive_0001_sync
         ${ROCTOMAP_MAKE_TEST_BAG})
set_tests_properties(cli_import_map PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" SKIP_RETURN_CODE 77 TIMEOUT 300)
add_test(NAME cli_crash_resume_infer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/crash_resume_infer.sh $<TARGET_FILE:roctomap> 3)
set_tests_properties(cli_crash_resume_infer PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 600)

# The map page in headless Chromium (tests/browser/browser_view.py): console
# errors, class colours where the map has cells, hiding a class, a clicked
# cell, the day slider. Skipped (77) without Chromium.
add_executable(make_view_fixture browser/make_view_fixture.cpp)
target_link_libraries(make_view_fixture PRIVATE roctomap_mapping nlohmann_json::nlohmann_json)
add_test(NAME browser_view COMMAND ${ROCTOMAP_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/browser/browser_view.py
         $<TARGET_FILE:roctomap> $<TARGET_FILE:make_view_fixture>)
set_tests_properties(browser_view PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
