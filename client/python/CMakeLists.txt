# Stages the Python package in build/python: the hand-written wrapper next to
# the generated stubs (proto/CMakeLists.txt), plus pyproject.toml, the README
# and the LICENSE so a wheel can be built from there (scripts/test.sh), and
# d2delta/_version.py from the repository's VERSION (the one version source).
set(_py_sources
  d2delta/__init__.py d2delta/py.typed d2delta/_client.py d2delta/_base.py
  d2delta/_ops.py d2delta/_kinematics_ops.py d2delta/_motion_ops.py
  d2delta/_cell_ops.py d2delta/_calibration_ops.py
  d2delta/_motion.py d2delta/_lease.py d2delta/_lease_policy.py
  d2delta/_calibration.py d2delta/_cell.py d2delta/_jog.py
  d2delta/_channel.py d2delta/_tracking.py d2delta/_errors.py d2delta/_rpc.py
  d2delta/_chunk_feed.py d2delta/_error_reason.py
  d2delta/aio/__init__.py d2delta/aio/_client.py d2delta/aio/_base.py
  d2delta/aio/_motion.py d2delta/aio/_lease.py d2delta/aio/_jog.py
  d2delta/aio/_cell.py d2delta/aio/_calibration.py
  pyproject.toml README.md)
set(_staged)
foreach(f ${_py_sources})
  add_custom_command(OUTPUT ${D2DELTA_PYTHON_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f}
            ${D2DELTA_PYTHON_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND _staged ${D2DELTA_PYTHON_DIR}/${f})
endforeach()
add_custom_command(OUTPUT ${D2DELTA_PYTHON_DIR}/LICENSE
  COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/LICENSE
          ${D2DELTA_PYTHON_DIR}/LICENSE
  DEPENDS ${PROJECT_SOURCE_DIR}/LICENSE)
list(APPEND _staged ${D2DELTA_PYTHON_DIR}/LICENSE)
# PROJECT_VERSION is read from VERSION (the top-level CMakeLists.txt);
# file(GENERATE) rewrites it only when the text changes.
file(GENERATE OUTPUT ${D2DELTA_PYTHON_DIR}/d2delta/_version.py CONTENT
  "\"\"\"The package's version: the repository's VERSION file (written by\nclient/python/CMakeLists.txt).\"\"\"\n__version__ = \"${PROJECT_VERSION}\"\n")
add_custom_target(d2delta_python ALL DEPENDS ${_staged} d2delta_python_stubs)
