# One test binary per unit of d2delta::calibration (prefixed: the server has
# a config_test of its own).
foreach(unit model_fk residuals coverage identifiability robust paper_extremes
        samples suggest calibrate options config report progress merge)
  d2delta_add_test(calib_${unit}_test ${unit}_test.cc d2delta::calibration)
endforeach()
# Imported targets are per directory: find Ceres here too.
find_package(Ceres REQUIRED)
# The templated model FK and the cost functions are internal
# (calibration/src) and are evaluated with Ceres (Jets, cost functions).
foreach(unit model_fk residuals)
  target_include_directories(calib_${unit}_test PRIVATE
    ${PROJECT_SOURCE_DIR}/calibration/src)
  target_link_libraries(calib_${unit}_test PRIVATE Ceres::ceres)
endforeach()
