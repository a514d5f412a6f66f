# The npm package @d2delta/client (issue 19), included by web/CMakeLists.txt
# (same directory scope: it needs the generated code's ${_gen}/stamp):
# client/ts/build.mjs compiles client/ts/src with the generated code
# (tsc --strict, .d.ts) into ${CMAKE_BINARY_DIR}/ts/package and packs
# ${CMAKE_BINARY_DIR}/ts/d2delta-client-VERSION.tgz (npm pack).
set(_package ${CMAKE_BINARY_DIR}/ts/package)
set(_tarball ${CMAKE_BINARY_DIR}/ts/d2delta-client-${PROJECT_VERSION}.tgz)
set(_ts_dir ${PROJECT_SOURCE_DIR}/client/ts)

file(GLOB _package_sources CONFIGURE_DEPENDS ${_ts_dir}/src/*.ts)
add_custom_command(
  OUTPUT ${_package}/dist/index.js ${_package}/dist/node.js ${_tarball}
  COMMAND ${D2DELTA_NODE} ${_ts_dir}/build.mjs ${_package} ${_gen}
  DEPENDS ${_gen}/stamp ${_package_sources} ${_ts_dir}/build.mjs ${_ts_dir}/package.json
          ${_ts_dir}/README.md ${_ts_dir}/tsconfig.json ${_ts_dir}/tsconfig.node.json
          ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/VERSION
          ${PROJECT_SOURCE_DIR}/package-lock.json
  COMMENT "Building the npm package @d2delta/client (tsc, npm pack)"
  VERBATIM)

add_custom_target(d2delta_ts_package ALL DEPENDS ${_tarball})
