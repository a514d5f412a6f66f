# The test helpers of tests/ (and of the TSan build, which has only the
# core's tests).
include(GoogleTest)

# A GoogleTest skip (GTEST_SKIP) is a skip for CTest too, so ctest lists it
# at the end ("The following tests did not run") instead of as passed.
set(D2DELTA_GTEST_SKIP_REGEX "\\[  SKIPPED \\]")

# d2delta_add_test(NAME source.cc [libs...]): one test binary per unit,
# registered with CTest test by test.
function(d2delta_add_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  d2delta_target_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES SKIP_REGULAR_EXPRESSION
                                  "${D2DELTA_GTEST_SKIP_REGEX}")
endfunction()

# The same for tests that time a real-time loop against the plan: they run
# alone (RUN_SERIAL), because other tests running beside them on a 2-core
# machine make the loop wake late, which they would see as tracking error.
function(d2delta_add_realtime_test name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE GTest::gtest_main GTest::gmock ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  d2delta_target_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES RUN_SERIAL TRUE SKIP_REGULAR_EXPRESSION
                                  "${D2DELTA_GTEST_SKIP_REGEX}")
endfunction()

