find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<area>/test_*.cpp is one test executable; its cases are discovered by CTest.
# Under ThreadSanitizer only the engine's tests are built (docs/DESIGN.md, "Sanitizers").
if(ROCTOMAP_TSAN)
  file(GLOB ROCTOMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nn/test_*.cpp)
  set(ROCTOMAP_TEST_LIBS roctomap_nn)
else()
  file(GLOB ROCTOMAP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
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

# Python tests (PyTorch references); each script is one CTest test.
find_program(ROCTOMAP_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
file(GLOB ROCTOMAP_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
foreach(src ${ROCTOMAP_PY_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME py_${name} COMMAND ${ROCTOMAP_SYSTEM_PYTHON} ${src} --build-dir ${PROJECT_BINARY_DIR}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(py_${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endforeach()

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
add_test(NAME cli_bad_input COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_input.sh $<TARGET_FILE:roctomap>)
add_test(NAME cli_experiment_tiny COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/experiment_tiny.sh $<TARGET_FILE:roctomap>)
set_tests_properties(cli_bad_input cli_experiment_tiny PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 900)
add_test(NAME cli_crash_resume_infer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/crash_resume_infer.sh $<TARGET_FILE:roctomap> 3)
set_tests_properties(cli_crash_resume_infer PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE" TIMEOUT 600)
