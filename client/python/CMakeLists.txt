# Stages the Python package in build/python: the hand-written wrapper next to
# the generated stubs (proto/CMakeLists.txt), plus pyproject.toml so a wheel
# can be built from there (scripts/test.sh).
set(_py_sources d2delta/__init__.py d2delta/_client.py d2delta/_motion.py
                d2delta/_calibration.py d2delta/_cell.py d2delta/_jog.py
                d2delta/_channel.py d2delta/_tracking.py d2delta/_errors.py
                pyproject.toml)
set(_staged)
foreach(f ${_py_sources})
  add_custom_command(OUTPUT ${D2DELTA_PYTHON_DIR}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f}
            ${D2DELTA_PYTHON_DIR}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
  list(APPEND _staged ${D2DELTA_PYTHON_DIR}/${f})
endforeach()
add_custom_target(d2delta_python ALL DEPENDS ${_staged} d2delta_python_stubs)
