# One test binary per unit of d2delta::calibration (prefixed: the server has
# a config_test of its own).
foreach(unit model_fk residuals coverage identifiability robust paper_extremes
        samples suggest calibrate options config report result_proto progress
        merge)
  d2delta_add_test(calib_${unit}_test ${unit}_test.cc d2delta::calibration)
endforeach()
# Files written by earlier versions (result_proto_test).
target_compile_definitions(calib_result_proto_test PRIVATE
  D2DELTA_CALIBRATION_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
# d2calib links protobuf for its result's schema, but no gRPC.
add_test(NAME calib_d2calib_links_no_grpc
  COMMAND sh -c "ldd \"$1\" >/dev/null && ! ldd \"$1\" | grep -i grpc"
          sh $<TARGET_FILE:d2calib>)
# Imported targets are per directory: find Ceres here too.
find_package(Ceres REQUIRED)
# The templated model FK and the cost functions are internal
# (calibration/src) and are evaluated with Ceres (Jets, cost functions).
foreach(unit model_fk residuals)
  target_include_directories(calib_${unit}_test PRIVATE
    ${PROJECT_SOURCE_DIR}/calibration/src)
  target_link_libraries(calib_${unit}_test PRIVATE Ceres::ceres)
endforeach()
