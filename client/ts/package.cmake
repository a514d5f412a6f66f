# The npm package @d2delta/client (issue 19), included by web/CMakeLists.txt
# (same directory scope: it needs the generated code's ${_gen}/stamp):
#   1. client/ts/build.mjs compiles client/ts/src with the generated code
#      (tsc --strict, .d.ts) into ${CMAKE_BINARY_DIR}/ts/package and packs
#      ${CMAKE_BINARY_DIR}/ts/d2delta-client-VERSION.tgz (npm pack);
#   2. client/ts/examples compiled against that package into
#      ${CMAKE_BINARY_DIR}/ts/examples (run by scripts/test.sh and the
#      tests: node build/ts/examples/fk_ik.js [grpc|connect]), which find
#      it through ${CMAKE_BINARY_DIR}/ts/node_modules/@d2delta/client.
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

file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/ts/node_modules/@d2delta)
file(CREATE_LINK ${_package} ${CMAKE_BINARY_DIR}/ts/node_modules/@d2delta/client SYMBOLIC)
# The examples as a user's project compiles them: module resolution by the
# package's "exports" (nodenext), Node's types.
set(_examples_out ${CMAKE_BINARY_DIR}/ts/examples)
file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/ts/tsconfig.examples.json CONTENT
"{
  \"extends\": \"${_ts_dir}/tsconfig.node.json\",
  \"compilerOptions\": {
    \"module\": \"nodenext\",
    \"moduleResolution\": \"nodenext\",
    \"noEmit\": false,
    \"rootDir\": \"${_ts_dir}/examples\",
    \"outDir\": \"${_examples_out}\",
    \"typeRoots\": [\"${PROJECT_SOURCE_DIR}/node_modules/@types\"],
    \"paths\": {
      \"@d2delta/client\": [\"${_package}/dist/index.d.ts\"],
      \"@d2delta/client/node\": [\"${_package}/dist/node.d.ts\"]
    }
  },
  \"include\": [\"${_ts_dir}/examples/*.ts\"]
}
")
file(CONFIGURE OUTPUT ${_examples_out}/package.json CONTENT "{ \"type\": \"module\" }\n")
file(GLOB _examples CONFIGURE_DEPENDS ${_ts_dir}/examples/*.ts)
set(_example_outputs)
foreach(example ${_examples})
  get_filename_component(_name ${example} NAME_WE)
  list(APPEND _example_outputs ${_examples_out}/${_name}.js)
endforeach()
add_custom_command(
  OUTPUT ${_example_outputs}
  COMMAND ${_tsc} -p ${CMAKE_BINARY_DIR}/ts/tsconfig.examples.json
  DEPENDS ${_package}/dist/index.js ${_package}/dist/node.js ${_examples}
          ${CMAKE_BINARY_DIR}/ts/tsconfig.examples.json
  COMMENT "Compiling client/ts/examples against @d2delta/client"
  VERBATIM)
add_custom_target(d2delta_ts_package ALL DEPENDS ${_tarball} ${_example_outputs})
add_dependencies(d2delta_ts_package d2delta_ts_gen)  # web/CMakeLists.txt says why
